"""``luxel raster``: draw a scene with the OpenGL pipeline (:mod:`luxel.raster`).

Prints the GL version and renderer, the time per frame and the vertex memory (bytes
per vertex of each layout and in total), and any approximation taken; writes the image
through :func:`luxel.io.images.write_image` (PNG sRGB, EXR linear).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from luxel.commands.argtypes import finite_float, positive_int, resolution
from luxel.commands.common import check_outputs
from luxel.textures.bump import BUMP_METHODS

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``raster`` subcommand's parser."""
    from luxel.raster.renderer import OUTPUTS

    r = subparsers.add_parser(
        "raster",
        help="draw a scene in real time with OpenGL (headless EGL)",
        description="Draw SCENE (luxel .toml, pbrt-v4 or Mitsuba 3; none = the bundled "
        "Cornell box) with the OpenGL 4.5 raster pipeline: the path tracer's camera and "
        "image orientation, Lambert + normalised Blinn-Phong with the scene's lights "
        "(area lights as point samples, no shadows), and every bump method in GLSL. "
        "See docs/derivative-maps.md.",
    )
    r.add_argument(
        "scene",
        nargs="?",
        default=None,
        help="scene file (default: the bundled Cornell box)",
    )
    r.add_argument(
        "-o",
        "--output",
        default="raster.png",
        metavar="FILE",
        help="image to write: .png (sRGB 8-bit) or .exr (linear float); "
        "default raster.png",
    )
    r.add_argument(
        "--resolution",
        type=resolution,
        default=None,
        metavar="WxH",
        help="image size (default: the scene's)",
    )
    r.add_argument(
        "--show",
        choices=list(OUTPUTS),
        default="shaded",
        help="shaded radiance (default), the shading normal ('normal': raw "
        "[-1, 1] in EXR, 0.5 (n + 1) in PNG) or the base colour ('albedo')",
    )
    r.add_argument(
        "--bump-method",
        choices=list(BUMP_METHODS),
        default=None,
        help="use this method for every height map instead of the "
        "material's own bump_method",
    )
    r.add_argument(
        "--frames",
        type=positive_int,
        default=1,
        metavar="N",
        help="draw N frames and report the median time of frames 2..N (default 1)",
    )
    r.add_argument(
        "--exposure",
        type=finite_float,
        default=None,
        metavar="STOPS",
        help="PNG exposure in stops (default: the scene's)",
    )
    r.add_argument(
        "--stats",
        metavar="FILE.json",
        default=None,
        help="also write the timings, GL version and memory as JSON",
    )
    return r


def run(args: argparse.Namespace) -> int:
    """Run ``luxel raster``; errors are LuxelErrors for the CLI to report."""
    import numpy as np

    import luxel
    from luxel.io.images import write_image
    from luxel.raster.renderer import render_raster

    scene = luxel.load(args.scene) if args.scene else luxel.load()
    result = render_raster(
        scene,
        output=args.show,
        resolution=args.resolution,
        method=args.bump_method,
        frames=args.frames,
    )
    out = Path(args.output)
    check_outputs({"the output image": out},
                  dict.fromkeys(scene.inputs, "a file the scene reads"))  # fmt: skip
    pixels = result.pixels
    exposure = scene.settings.exposure if args.exposure is None else args.exposure
    if args.show == "normal" and out.suffix.lower() != ".exr":
        pixels = np.where(result.coverage[..., None], 0.5 * (pixels + 1.0), 0.0)
        write_image(out, pixels.astype(np.float32), srgb=False)
    else:
        write_image(out, pixels, exposure=exposure if args.show == "shaded" else 0.0)
    mem = result.memory
    gl = result.gl
    h, w = pixels.shape[:2]
    lines = [
        f"OpenGL {gl.version_string} ({gl.renderer})",
        f"{w}x{h}, {args.show}: first frame {result.first_frame_s * 1e3:.1f} ms"
        + (
            f", {result.ms_per_frame:.2f} ms per frame (median of {len(result.frame_ms)})"
            if result.frame_ms
            else ""
        ),
        f"vertices: {mem['vertex_count']} ({mem['vertices_with_tangents']} with tangents "
        f"at 48 B, {mem['vertices_without_tangents']} without at 32 B) = "
        f"{mem['vertex_bytes']} B; indices {mem['index_bytes']} B",
    ]
    if mem["texture_bytes"]:
        lines.append(
            "textures: "
            + ", ".join(f"{k} {v} B" for k, v in mem["texture_bytes"].items())
        )
    lines += [f"note: {n}" for n in result.notes]
    lines.append(f"-> {out}")
    sys.stdout.write("\n".join(lines) + "\n")
    if args.stats:
        from luxel.util.atomic import atomic_path

        stats = {
            "gl_version": gl.version_string,
            "gl_renderer": gl.renderer,
            "derivative_control": gl.derivative_control,
            "resolution": [w, h],
            "first_frame_ms": result.first_frame_s * 1e3,
            "frame_ms": result.frame_ms,
            "memory": mem,
            "notes": result.notes,
        }
        with atomic_path(Path(args.stats), "stats") as tmp:
            tmp.write_text(json.dumps(stats, indent=2))
    return 0
