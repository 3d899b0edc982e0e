"""``luxel view``: the interactive viewer (:mod:`luxel.viewer`), in a window or
headless from a script of input events."""

from __future__ import annotations

import argparse
import sys
from typing import Any

from luxel.commands.argtypes import define, finite_float, positive_int, resolution
from luxel.commands.common import usage_error

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``view`` subcommand's parser."""
    from luxel.integrators import INTEGRATORS

    w = subparsers.add_parser(
        "view",
        help="open SCENE in the interactive viewer (or run it headless from a script)",
        description="Show SCENE (none = the bundled Cornell box) in a window: the "
        "path-traced image refines in the background while a panel sets the "
        "integrator, exposure, bump method and max depth and saves the image. "
        "Left drag orbits around the look-at point, right/middle or shift+left "
        "drag pans, the wheel zooms, r resets the camera, q quits. While the camera "
        "moves it shows the raster preview (the scene on OpenGL, at a resolution "
        "that keeps the UI smooth; see --preview). With --script it opens no "
        "window: the scripted input runs through the same viewer on a headless "
        "OpenGL (EGL) context, or the software rasterizer, and --frames-out "
        "captures each frame as PNG. The window needs glfw and moderngl "
        "(pip install 'luxel[gl]'). See docs/ui.md, 'The viewer'.",
    )
    w.add_argument(
        "scene", nargs="?", default=None, help="scene file (.toml, .pbrt or .xml)"
    )
    w.add_argument(
        "--resolution",
        type=resolution,
        default=None,
        metavar="WxH",
        help="window and render size, e.g. 640x480; default: the scene's, scaled up "
        "(aspect kept) to at least 640 pixels on its longer side, to leave room for "
        "the panel",
    )
    w.add_argument(
        "--integrator",
        choices=sorted(INTEGRATORS),
        default=None,
        help="starting integrator (the panel switches it); default: the scene's",
    )
    w.add_argument(
        "--spp",
        type=positive_int,
        default=1024,
        help="stop refining a view after this many samples per pixel (it is the "
        "sampler's spp; default: 1024)",
    )
    w.add_argument(
        "--exposure",
        type=finite_float,
        default=None,
        help="starting display exposure in stops (the panel's slider, -8 to 8); "
        "default: the scene's",
    )
    w.add_argument(
        "--max-depth",
        type=int,
        default=None,
        help="starting path length limit for path/randomwalk, 0 = unlimited "
        "(the panel's slider, 0 to 32); default: the scene's",
    )
    w.add_argument(
        "--threads",
        type=positive_int,
        default=None,
        help="render threads; default: all cores (the render runs at a lower "
        "priority, see --render-nice)",
    )
    w.add_argument(
        "--render-nice",
        type=int,
        default=None,
        metavar="N",
        help="lower the render thread's priority by N (its nice value, Linux), so "
        "the UI gets a core when it wants one; default: 10; 0: the UI's priority "
        "(docs/ui.md, 'Measured frame rate')",
    )
    w.add_argument(
        "--preview",
        choices=["auto", "raster", "cpu"],
        default="auto",
        help="what shows while the camera moves: the raster preview where an OpenGL "
        "context can be had, else the path tracer's albedo preview (auto, the "
        "default; the panel says which); raster, or an error; cpu: always the albedo "
        "preview (1 spp, quarter resolution)",
    )
    w.add_argument(
        "--save",
        default="luxel-view.png",
        metavar="FILE",
        help="where 'Save image' writes: .png (display-referred, with the exposure) "
        "or .exr (linear); default: luxel-view.png",
    )
    w.add_argument(
        "--script",
        default=None,
        metavar="FILE",
        help="headless: run the input events of this JSON script (a list of frames "
        "{'events': [...], 'wait_spp': n}; see luxel.viewer.events) instead of "
        "opening a window",
    )
    w.add_argument(
        "--frames-out",
        default=None,
        metavar="DIR",
        help="headless: write every frame as DIR/frame-NNNN.png (atomically)",
    )
    w.add_argument(
        "--sync",
        action="store_true",
        help="headless: render one pass per frame in the UI thread instead of in the "
        "background, so the frames are the same on every machine",
    )
    w.add_argument(
        "--backend",
        choices=["auto", "gl", "software"],
        default="auto",
        help="headless: draw frames with OpenGL (EGL), the software rasterizer, or "
        "OpenGL when available (default: auto); the window always uses OpenGL",
    )
    w.add_argument(
        "-D",
        "--define",
        type=define,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a Mitsuba scene parameter (<default name=...>), repeatable",
    )
    return w


def run(args: argparse.Namespace) -> int:
    """Open the viewer on the scene, or run its ``--script`` headless; returns the
    exit status.
    """
    import luxel

    if args.script is None:
        if args.frames_out is not None or args.sync or args.backend != "auto":
            raise usage_error(args, "--frames-out, --sync and --backend need --script")
        from luxel.viewer.window import require, run_window

        require("glfw", "moderngl")  # before loading anything: say what is missing
    elif args.backend == "gl":
        from luxel.viewer.window import require

        require("moderngl")
    from luxel.viewer.core import default_resolution

    scene = luxel.load(args.scene, defines=dict(args.define) or None)
    options: dict[str, Any] = dict(
        resolution=args.resolution or default_resolution(scene),
        integrator=args.integrator,
        spp=args.spp,
        exposure=args.exposure,
        max_depth=args.max_depth,
        save_path=args.save,
        threads=args.threads,
        preview=args.preview,
        render_nice=args.render_nice,
    )
    if args.script is None:
        return run_window(scene, **options)

    from luxel.viewer import Viewer, read_script
    from luxel.viewer.headless import run_script

    frames = read_script(args.script)
    viewer = Viewer(scene, background=not args.sync, backend=args.backend, **options)
    try:
        written = run_script(viewer, frames, args.frames_out)
    finally:
        viewer.close()
    if written:
        sys.stderr.write(f"luxel: wrote {len(written)} frames to {args.frames_out}\n")
    return 0
