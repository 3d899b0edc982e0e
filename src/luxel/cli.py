"""The ``luxel`` command line: ``luxel render``, ``luxel view``, ``luxel info``.

Bad input (a malformed scene, an unknown option, a missing file) is reported on one line
on stderr with exit status 2 and no traceback; outputs are written atomically, so an
existing image is never left half-written.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any, NoReturn

from luxel.commands.argtypes import int_pair, positive_float, positive_int, resolution

__all__ = ["main"]

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line, like every other luxel error."""

    def error(self, message: str) -> NoReturn:
        sys.stderr.write(
            f"luxel: error: {message} (see 'luxel {self._sub} --help')\n"
            if getattr(self, "_sub", None)
            else f"luxel: error: {message}\n"
        )
        raise SystemExit(EXIT_BAD_INPUT)


def _crop(text: str) -> tuple[int, int, int, int]:
    try:
        x0, y0, x1, y1 = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x0,y0,x1,y1, got {text!r}") from None
    return x0, y0, x1, y1


def _pixel(text: str) -> tuple[int, int]:
    return int_pair(text, ",", "x,y")


def _option(text: str) -> tuple[str, Any]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    key, raw = text.split("=", 1)
    value: Any = raw
    for conv in (int, float):
        try:
            value = conv(raw)
            break
        except ValueError:
            pass
    if raw.lower() in ("true", "false"):
        value = raw.lower() == "true"
    return key.strip(), value


def _define(text: str) -> tuple[str, str]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    name, value = text.split("=", 1)
    return name.strip(), value.strip()


def _build_parser() -> argparse.ArgumentParser:
    from luxel.integrators import INTEGRATORS
    from luxel.samplers import SAMPLERS

    parser = _Parser(
        prog="luxel",
        description="luxel, a physically based renderer. 'luxel render' with no scene "
        "renders the bundled Cornell box.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)

    r = sub.add_parser(
        "render",
        help="render a scene to an image",
        description="Render SCENE (a luxel .toml, pbrt-v4 .pbrt or Mitsuba 3 .xml "
        "file; none = the bundled Cornell box). Options given here override what the "
        "scene file says, the same way for every format.",
    )
    r._sub = "render"  # type: ignore[attr-defined]
    r.add_argument(
        "scene",
        nargs="?",
        default=None,
        help="scene file (.toml, .pbrt or .xml); omit for the default Cornell box",
    )
    r.add_argument(
        "-o",
        "--output",
        default=None,
        help="output image; the extension picks the format (.png sRGB 8-bit, "
        ".exr linear float32). A .png also gets an .exr beside it unless "
        "--no-exr. Default: the file the scene names (pbrt's Film filename), else "
        "SCENE_NAME.png in the current directory",
    )
    r.add_argument(
        "--spp",
        type=positive_int,
        default=None,
        help="samples per pixel; default: the scene's (with --time-limit: the most "
        "to take, default unlimited)",
    )
    r.add_argument(
        "--integrator",
        choices=sorted(INTEGRATORS),
        default=None,
        help="integrator; default: the scene's",
    )
    r.add_argument(
        "--max-depth",
        type=int,
        default=None,
        help="longest path in segments for path/randomwalk (1 = emitters "
        "only, 2 = direct light, -1 = unlimited)",
    )
    r.add_argument(
        "--sampler",
        choices=sorted(SAMPLERS),
        default=None,
        help="sample generator; default: the scene's",
    )
    r.add_argument(
        "--resolution",
        type=resolution,
        default=None,
        metavar="WxH",
        help="image size, e.g. 512x512; default: the scene's",
    )
    r.add_argument(
        "--seed",
        type=int,
        default=None,
        help="random seed; the same seed gives the same image bit for bit, "
        "whatever the thread count",
    )
    r.add_argument(
        "--threads",
        type=positive_int,
        default=None,
        help="worker threads; default: all cores",
    )
    r.add_argument(
        "--crop",
        type=_crop,
        default=None,
        metavar="x0,y0,x1,y1",
        help="render only this pixel window (x1, y1 exclusive)",
    )
    r.add_argument(
        "--pixel",
        type=_pixel,
        default=None,
        metavar="x,y",
        help="render one pixel and print its value (for debugging)",
    )
    r.add_argument(
        "--time-limit",
        type=positive_float,
        default=None,
        metavar="SECONDS",
        help="render progressively until this many seconds are spent",
    )
    r.add_argument(
        "--checkpoint",
        default=None,
        metavar="FILE",
        help="write the film's sums to FILE (atomically) every --checkpoint-interval "
        "seconds, at the end and on Ctrl-C, so a killed render can be resumed",
    )
    r.add_argument(
        "--checkpoint-interval",
        type=positive_float,
        default=60.0,
        metavar="SECONDS",
        help="seconds between checkpoints (default 60)",
    )
    r.add_argument(
        "--resume",
        default=None,
        metavar="FILE",
        help="continue the render a checkpoint holds; alone ('luxel render --resume "
        "FILE'), with the command line stored in it; with other options, they must "
        "describe the same render. The image is bitwise the uninterrupted one",
    )
    r.add_argument(
        "--pass-spp",
        type=positive_int,
        default=None,
        metavar="N",
        help="samples per pixel of one pass (default 8): each pass is summed from "
        "zero and the passes are added in order, on one machine and on a cluster "
        "alike, so it is part of what defines the image bit for bit (and of a "
        "checkpoint). Larger passes send less data per sample to a cluster's client",
    )
    r.add_argument(
        "--workers",
        type=positive_int,
        default=None,
        metavar="N",
        help="render on a local Dask cluster of N worker processes, each using "
        "--threads threads (default: the cores / N); the image is bitwise the "
        "single-process one. Needs pip install 'luxel[distributed]'",
    )
    r.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="render on an existing Dask cluster, e.g. tcp://host:8786 (start it with "
        "'dask scheduler' and 'dask worker ADDRESS --nthreads 1' on each machine; "
        "see docs/distributed.md). Same image as on one machine",
    )
    r.add_argument(
        "--tiles",
        type=positive_int,
        default=1,
        metavar="N",
        help="with --workers/--scheduler: split every pass into N bands of rows, for "
        "more tasks than passes on large images (the image does not change)",
    )
    r.add_argument(
        "--preview",
        default=None,
        metavar="FILE.png",
        help="rewrite this PNG (atomically) with the image so far as passes are "
        "merged, at most once a second, and at the end",
    )
    r.add_argument(
        "--cache-file",
        default=None,
        metavar="FILE",
        help="for integrators with a pre-pass (irradiance_cache): reuse what it built "
        "from FILE when FILE matches the scene and settings, else build it and save "
        "it there",
    )
    r.add_argument(
        "--diagnostics",
        default=None,
        metavar="PNG",
        help="irradiance_cache: also write the image overlaid with the records' "
        "positions (white dots) and a blue-to-red heat map of their radii",
    )
    r.add_argument(
        "--exposure",
        type=float,
        default=None,
        help="exposure in stops applied to PNG output; default: the scene's",
    )
    r.add_argument(
        "--option",
        type=_option,
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="integrator option, repeatable (e.g. --option sampling=uniform "
        "for ao); see the integrator's documentation",
    )
    r.add_argument(
        "-D",
        "--define",
        type=_define,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a Mitsuba scene parameter (<default name=...>), repeatable, "
        "e.g. -D spp=64 -D resx=256",
    )
    r.add_argument(
        "--no-exr",
        action="store_true",
        help="with a .png output, do not write the .exr beside it",
    )
    r.add_argument("-q", "--quiet", action="store_true", help="no progress bar")

    i = sub.add_parser(
        "info",
        help="print what a scene holds",
        description="Print the camera, shapes, materials, lights and "
        "render settings of SCENE (none = the bundled Cornell box).",
    )
    i._sub = "info"  # type: ignore[attr-defined]
    i.add_argument(
        "scene", nargs="?", default=None, help="scene file (.toml, .pbrt or .xml)"
    )
    from luxel.commands import bake
    from luxel.commands import raster as raster_command
    from luxel.tools import compare_bump

    bake.add_parser(sub)._sub = "bake"  # type: ignore[attr-defined]
    raster_command.add_parser(sub)._sub = "raster"  # type: ignore[attr-defined]
    compare_bump.add_parser(sub)._sub = "compare-bump"  # type: ignore[attr-defined]
    w = sub.add_parser(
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
    w._sub = "view"  # type: ignore[attr-defined]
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
        type=float,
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
        type=_define,
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set a Mitsuba scene parameter (<default name=...>), repeatable",
    )
    u = sub.add_parser(
        "ui-bench",
        help="measure the UI's feathered anti-aliasing against exact coverage and cairo",
        description="See `luxel ui-bench --help` (docs/ui.md).",
        add_help=False,  # its own parser (luxel.tools.ui_bench) explains every option
    )
    u._sub = "ui-bench"  # type: ignore[attr-defined]
    v = sub.add_parser(
        "validate",
        help="render third-party scenes and compare with their reference images",
        description="Render the pbrt-v4 and Mitsuba 3 scenes of the shared assets "
        "(Cornell box, Veach MIS, Veach Ajar) at a reduced resolution and print, per "
        "scene, luxel's image mean per channel, the reference's, their ratio and the "
        "relative MSE after downsampling the reference to the same size. Scenes whose "
        "published file is not what their reference was rendered from are also "
        "rendered with the differences put back (see docs/validation.md).",
    )
    v._sub = "validate"  # type: ignore[attr-defined]
    v.add_argument(
        "--assets",
        default=None,
        metavar="DIR",
        help="folder of the shared test assets (default: ../shared/assets)",
    )
    v.add_argument(
        "--width",
        type=positive_int,
        default=256,
        help="largest render width; the reference is box-downsampled by an "
        "integer factor to the render's size (default: 256)",
    )
    v.add_argument(
        "--spp", type=positive_int, default=64, help="samples per pixel (default: 64)"
    )
    v.add_argument(
        "--peer",
        choices=["mitsuba"],
        default=None,
        help="also render the Mitsuba 3 scenes with Mitsuba (needs "
        "'pip install luxel[peers]')",
    )
    v.add_argument(
        "--scene",
        action="append",
        default=None,
        metavar="TEXT",
        help="only the scenes whose name contains TEXT (repeatable), e.g. "
        "--scene veach-mis",
    )
    v.add_argument(
        "-o",
        "--output",
        default=None,
        metavar="DIR",
        help="write each render and its downsampled reference as PNG here",
    )
    return parser


def _validate(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    from luxel.tools.validate import select_scenes, validate

    console = Console()
    results = validate(
        args.assets,
        width=args.width,
        spp=args.spp,
        peer=args.peer,
        output=args.output,
        scenes=select_scenes(args.scene),
    )
    table = Table(title=f"luxel validate ({args.spp} spp)")
    table.add_column("scene", no_wrap=True)
    for col in (
        "size",
        "luxel mean (R G B)",
        "reference mean",
        "ratio",
        "relMSE",
        "time",
    ):
        table.add_column(col)

    def rgb(v) -> str:
        return " ".join(f"{c:.4f}" for c in v)

    failed = 0
    for r in results:
        size = f"{r.resolution[0]}x{r.resolution[1]}"
        if r.error:
            failed += 1
            table.add_row(r.scene.name, size, f"[red]error: {r.error}[/]", "", "", "", "")
            continue
        table.add_row(
            r.scene.name,
            size,
            rgb(r.mean),
            rgb(r.reference_mean),
            rgb(r.ratio),
            f"{r.rel_mse:.4f}",
            f"{r.time:.1f} s",
        )
        if r.peer_mean is not None:
            table.add_row(
                "  Mitsuba 3",
                size,
                rgb(r.peer_mean),
                rgb(r.reference_mean),
                rgb(r.peer_mean / r.reference_mean),
                f"{r.peer_rel_mse:.4f}",
                f"{r.peer_time:.1f} s",
            )
    console.print(table)
    for r in results:
        if r.scene.note:
            console.print(f"note: {r.scene.name}: {r.scene.note}")
    # Variants of one file repeat its import warnings: print each once.
    seen: set[str] = set()
    for r in results:
        for w in r.warnings:
            if w not in seen:
                seen.add(w)
                console.print(f"warning: {w}")
    return 1 if failed else 0


def _without_resume(argv: list[str]) -> list[str]:
    out, skip = [], False
    for a in argv:
        if skip:
            skip = False
        elif a == "--resume":
            skip = True
        elif not a.startswith("--resume="):
            out.append(a)
    return out


def _resumed_argv(argv: list[str]) -> list[str]:
    """``render --resume F`` alone continues with the command line stored in F."""
    from luxel.errors import LuxelError

    rest = [a for a in argv[1:] if a not in ("-q", "--quiet")]
    if len(rest) == 2 and rest[0] == "--resume":
        from luxel.rendering.checkpoint import load_checkpoint

        stored = load_checkpoint(rest[1]).argv
        if not stored or stored[:1] != ["render"]:
            raise LuxelError("checkpoint holds no command line to resume", file=rest[1])
        quiet = [a for a in argv[1:] if a in ("-q", "--quiet")]
        return stored + quiet + ["--resume", rest[1]]
    return argv


def _kernels_cached(integrator: str) -> bool:
    """Whether Numba's on-disk cache already holds ``integrator``'s render kernel."""
    from luxel.integrators import INTEGRATORS
    from luxel.rendering.job import render_pass

    if integrator not in INTEGRATORS:
        return True  # render() reports the unknown name
    cache = getattr(render_pass(integrator), "_cache", None)
    path = getattr(cache, "_cache_path", None)
    pattern = f"renderer.render_pass_{integrator}-*.nbi"
    return path is not None and any(Path(path).glob(pattern))


def _render(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.progress import (
        BarColumn,
        Progress,
        TaskProgressColumn,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )

    import luxel
    from luxel.errors import LuxelError
    from luxel.rendering.session import RenderInterrupted

    console = Console(stderr=True)
    scene = luxel.load(args.scene, defines=dict(args.define) or None)
    if args.output:
        out = Path(args.output)
    elif scene.settings.output:
        # The file the scene asks for (pbrt's Film "filename"); an .exr keeps its name.
        out = Path(scene.settings.output)
    else:
        out = Path(Path(args.scene).stem + ".png" if args.scene else "cornell-box.png")
    if out.suffix.lower() not in (".png", ".exr"):
        raise LuxelError(
            f"unsupported output format {out.suffix!r} (use .png or .exr)", file=out
        )
    if not out.parent.exists():
        raise LuxelError("output directory does not exist", file=out.parent)
    integrator = args.integrator or scene.settings.integrator
    if not args.quiet and not _kernels_cached(integrator):
        console.print(
            "[yellow]Compiling kernels (first run only; takes about a minute)...[/]"
        )
    options = dict(args.option)
    show = not args.quiet and args.pixel is None
    progress = Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TaskProgressColumn(),
        TextColumn("{task.fields[spp]}"),
        TextColumn("[cyan]{task.fields[rate]}"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        console=console,
        disable=not show,
    )
    # The bar starts with the first finished pass, so that an error found before any
    # rendering is the only thing printed.
    # ... and the task is created then too, so its clock leaves out kernel compilation.
    task = None
    started = False

    def report(p: Any) -> None:
        nonlocal started, task
        if not started:
            task = progress.add_task("rendering", total=None, rate="", spp="")
            progress.start()
            started = True
        rate = p.samples_done * p.pixels / max(p.elapsed, 1e-9)
        if args.time_limit is not None:
            # A time-limited render ends with the clock: the bar shows the time spent.
            done, total = min(p.elapsed, args.time_limit), args.time_limit
            spp = f"{p.samples_done} spp"
        else:
            # On a cluster: every finished sample, merged or waiting for an earlier
            # pass; the rate is the merged image's.
            done, total = max(p.samples_done, p.samples_finished), p.samples_total
            spp = f"{p.samples_done}/{p.samples_total} spp"
        progress.update(
            task,
            completed=done,
            total=total,
            rate=f"{rate / 1e6:.2f} M samples/s",
            spp=spp,
        )

    diagnostics = _diagnostics_setup(args, scene)
    try:
        image = luxel.render(
            scene,
            spp=args.spp,
            integrator=args.integrator,
            max_depth=args.max_depth,
            seed=args.seed,
            sampler=args.sampler,
            resolution=args.resolution,
            crop=args.crop,
            pixel=args.pixel,
            threads=args.threads,
            time_limit=args.time_limit,
            options=options,
            progress=report,
            cache_file=args.cache_file or diagnostics.cache_file,
            checkpoint=args.checkpoint,
            checkpoint_interval=args.checkpoint_interval,
            resume=args.resume,
            argv=args.argv,
            workers=args.workers,
            scheduler=args.scheduler,
            tiles=args.tiles,
            preview=args.preview,
            **({} if args.pass_spp is None else {"pass_spp": args.pass_spp}),
        )
    except RenderInterrupted as stop:
        # Ctrl-C: the samples done so far (and the checkpoint, if any) are kept.
        if started:
            progress.stop()
            started = False
        stop.image.save(out, exposure=scene.settings.exposure if args.exposure is None
                        else args.exposure)  # fmt: skip
        kept = f"; checkpoint {args.checkpoint}" if args.checkpoint else ""
        sys.stderr.write(
            f"luxel: interrupted after {stop.image.metadata['spp']} spp: partial image "
            f"{out}{kept}\n"
        )
        return 130
    finally:
        if started:
            progress.stop()
    exposure = scene.settings.exposure if args.exposure is None else args.exposure
    if args.pixel is not None:
        r, g, b = (float(c) for c in image.pixels[0, 0])
        print(f"pixel {args.pixel[0]},{args.pixel[1]}: {r:.6g} {g:.6g} {b:.6g}")
        return 0
    image.save(out, exposure=exposure)
    written = [out]
    if out.suffix.lower() == ".png" and not args.no_exr:
        image.save(out.with_suffix(".exr"))
        written.append(out.with_suffix(".exr"))
    if args.diagnostics is not None:
        written.append(diagnostics.write(scene, image))
    m = image.metadata
    if not args.quiet:
        cluster = m.get("distributed")
        n = cluster["workers"] if cluster else 0
        on = f" on {n} worker{'s' if n > 1 else ''}" if cluster else ""
        console.print(
            f"{m['integrator']}, {m['spp']} spp, {image.width}x{image.height}{on} in "
            f"{m['time']:.2f} s ({m['samples_per_second'] / 1e6:.2f} M samples/s) -> "
            + ", ".join(str(w) for w in written)
        )
        if m["invalid_samples"]:
            console.print(
                f"[yellow]{m['invalid_samples']} samples were NaN or infinite "
                "and were dropped[/]"
            )
    return 0


class _Diagnostics:
    """``--diagnostics``: the cache the render builds goes to a file (the user's
    ``--cache-file`` or a temporary one) so that the overlay reads the same records
    instead of building them again."""

    def __init__(self, path: Path | None, cache_file: Path | None) -> None:
        self.path = path
        self.cache_file = cache_file
        self._tmp: Any = None

    def write(self, scene: Any, image: Any) -> Path:
        from luxel.integrators.irradiance_cache import diagnostic_image
        from luxel.io.images import write_image

        assert self.path is not None
        m = image.metadata
        options = dict(m["options"])
        from luxel.scene.compile import compile_scene

        sized = type(scene)(
            **{**scene.__dict__,
               "camera": scene.camera.with_resolution(tuple(m["resolution"]))}
        )  # fmt: skip
        overlay = diagnostic_image(image.pixels, compile_scene(sized), options=options,
                                   seed=m["seed"],
                                   cache_file=self.cache_file)  # fmt: skip
        write_image(self.path, overlay, srgb=False)
        if self._tmp is not None:
            self._tmp.cleanup()
        return self.path


def _diagnostics_setup(args: argparse.Namespace, scene: Any) -> _Diagnostics:
    if args.diagnostics is None:
        return _Diagnostics(None, None)
    if (args.integrator or scene.settings.integrator) != "irradiance_cache":
        raise _usage("--diagnostics needs --integrator irradiance_cache")
    path = Path(args.diagnostics)
    if path.suffix.lower() != ".png":
        raise _usage(f"--diagnostics writes a PNG, not {path.name!r}")
    if args.cache_file is not None:
        return _Diagnostics(path, Path(args.cache_file))
    import tempfile

    tmp = tempfile.TemporaryDirectory(prefix="luxel-irc-")
    diag = _Diagnostics(path, Path(tmp.name) / "records.npz")
    diag._tmp = tmp
    return diag


def _view(args: argparse.Namespace) -> int:
    import luxel

    if args.script is None:
        if args.frames_out is not None or args.sync or args.backend != "auto":
            raise _usage("--frames-out, --sync and --backend need --script")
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


def _usage(message: str) -> Exception:
    from luxel.errors import LuxelError

    return LuxelError(f"{message} (see 'luxel view --help')")


def _info(args: argparse.Namespace) -> int:
    from rich.console import Console
    from rich.table import Table

    import luxel

    scene = luxel.load(args.scene)
    info = scene.summary()
    table = Table(title=str(info["source"]), show_header=False)
    table.add_column("what", style="bold")
    table.add_column("value")
    settings = info.pop("settings")
    for key, value in info.items():
        if key == "source":
            continue
        table.add_row(key, str(value))
    table.add_row("integrator", f"{settings.integrator} {settings.integrator_options}")
    table.add_row(
        "sampler", f"{settings.sampler}, {settings.spp} spp, seed {settings.seed}"
    )
    Console().print(table)
    return 0


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    from luxel.errors import LuxelWarning

    if issubclass(category, LuxelWarning):
        sys.stderr.write(f"luxel: warning: {message}\n")
    else:
        sys.stderr.write(f"luxel: warning: {category.__name__}: {message}\n")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``luxel`` command; returns the exit status."""
    import warnings

    from luxel.errors import LuxelError

    warnings.showwarning = _show_warning

    argv = sys.argv[1:] if argv is None else list(argv)
    if argv[:1] == ["render"]:
        try:
            argv = _resumed_argv(argv)
        except LuxelError as err:
            sys.stderr.write(f"luxel: error: {err}\n")
            return EXIT_BAD_INPUT
    if argv[:1] == ["ui-bench"]:
        # Its options belong to its own parser (luxel.tools.ui_bench), --help included.
        from luxel.tools.ui_bench import main as ui_bench

        return ui_bench(argv[1:])
    parser = _build_parser()
    args = parser.parse_args(argv)
    # The command line a checkpoint stores, without the --resume that continued it.
    args.argv = _without_resume(argv)
    try:
        if args.command == "render":
            return _render(args)
        if args.command == "validate":
            return _validate(args)
        if args.command == "bake":
            from luxel.commands import bake

            return bake.run(args)
        if args.command == "view":
            return _view(args)
        if args.command == "raster":
            from luxel.commands import raster as raster_command

            return raster_command.run(args)
        if args.command == "compare-bump":
            from luxel.tools import compare_bump

            return compare_bump.run(args)

        return _info(args)
    except LuxelError as err:
        sys.stderr.write(f"luxel: error: {err}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("luxel: interrupted\n")
        return 130
    except OSError as err:
        name = f"{err.filename}: " if getattr(err, "filename", None) else ""
        sys.stderr.write(f"luxel: error: {name}{err.strerror or err}\n")
        return EXIT_BAD_INPUT


if __name__ == "__main__":  # pragma: no cover
    os._exit(main())
