"""``luxel bake``: a derivative map and a normal map from one height map.

Scale convention (so that every bump method shows the same surface)
    A height texel ``t`` in [0, 1] (read as plain data, not sRGB) displaces the surface
    by ``scale * t`` world units along its normal. The *derivative map* stores the
    texel-space derivatives of ``t`` itself (``dt/di`` per texel to the right, ``dt/dj``
    per texel upwards, central differences, repeat wrapping) in the R and G channels of
    a float EXR (B is 0); the renderer scales them by the texture size and the
    material's bump scale, so one map serves any scale and any uv mapping. A *normal
    map* cannot be independent of them: it is baked for a given ``scale`` and for a
    texture repeat spanning ``size`` world units (``--size W,H``), as tangent-space
    normals (x along +u, y along +v, z out), stored as ``0.5 n + 0.5`` in plain 8-bit
    PNG or float EXR. See :mod:`luxel.textures.bump`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from luxel.commands.argtypes import finite_float
from luxel.commands.common import check_outputs
from luxel.errors import LuxelError
from luxel.io.images import read_image, write_image
from luxel.textures.bump import bake_derivative_map, bake_normal_map

__all__ = ["add_parser", "run"]


def _size(text: str) -> tuple[float, float]:
    try:
        w, h = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected W,H, got {text!r}") from None
    if not (w > 0 and h > 0):
        raise argparse.ArgumentTypeError(f"sizes must be positive, got {text!r}")
    return w, h


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``bake`` subcommand's parser."""
    b = subparsers.add_parser(
        "bake",
        help="bake a derivative map and/or a normal map from a height map",
        description="Read HEIGHT (plain data, not sRGB; grey or the mean of RGB) and "
        "write its derivative map and/or its tangent-space normal map. The scale "
        "convention is in docs/derivative-maps.md and luxel/textures/bake.py.",
    )
    b.add_argument("height", help="height map image (.png, .exr, ...)")
    b.add_argument(
        "--derivative-map",
        metavar="FILE.exr",
        default=None,
        help="write the texel-space derivatives (dh/di, dh/dj) here (float EXR)",
    )
    b.add_argument(
        "--normal-map",
        metavar="FILE",
        default=None,
        help="write the tangent-space normal map here (.png 8-bit plain, or .exr)",
    )
    b.add_argument(
        "--scale",
        type=finite_float,
        default=0.05,
        help="normal map: world units of displacement per unit height (default 0.05)",
    )
    b.add_argument(
        "--size",
        type=_size,
        default=(1.0, 1.0),
        metavar="W,H",
        help="normal map: world size of one texture repeat along u and v (default 1,1)",
    )
    return b


def run(args: argparse.Namespace) -> int:
    """Bake what ``args`` asks for; returns the exit status."""
    if args.derivative_map is None and args.normal_map is None:
        raise LuxelError("nothing to bake: give --derivative-map and/or --normal-map")
    if args.derivative_map is not None and Path(args.derivative_map).suffix.lower() != (
        ".exr"
    ):
        raise LuxelError("a derivative map needs a float .exr", file=args.derivative_map)
    outputs = {
        "the derivative map": args.derivative_map,
        "the normal map": args.normal_map,
    }
    check_outputs({k: Path(v) for k, v in outputs.items() if v is not None},
                  {args.height: "the height map"})  # fmt: skip
    rgb = read_image(args.height, srgb=False)
    heights = rgb.astype(np.float64).mean(axis=2)
    if args.derivative_map is not None:
        d = bake_derivative_map(heights)
        out = np.concatenate([d, np.zeros(d.shape[:2] + (1,), np.float32)], axis=2)
        write_image(args.derivative_map, out)
    if args.normal_map is not None:
        n = bake_normal_map(heights, args.scale, args.size)
        write_image(args.normal_map, 0.5 * n + 0.5, srgb=False)
    return 0
