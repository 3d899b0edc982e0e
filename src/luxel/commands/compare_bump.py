"""``luxel compare-bump``: every bump method against the true displaced surface.

The command line of :mod:`luxel.tools.compare_bump`, which holds the measurement and
explains it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from luxel.commands.argtypes import positive_int, resolution

__all__ = ["add_parser", "run"]


def _names(table: dict[str, Any]) -> Any:
    """An argument type: comma-separated keys of ``table``, each checked."""

    def parse(text: str) -> list[str]:
        names = [t.strip() for t in text.split(",") if t.strip()]
        for n in names:
            if n not in table:
                raise argparse.ArgumentTypeError(
                    f"unknown name {n!r} (use {', '.join(table)})"
                )
        return names

    return parse


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``compare-bump`` subcommand's parser."""
    from luxel.tools.compare_bump import DISTANCES, HEIGHTS, METHODS, SURFACES

    c = subparsers.add_parser(
        "compare-bump",
        help="compare every bump method against the true displaced surface",
        description="Render height maps from ../shared/assets on a plane and a sphere "
        "with every bump method in the raster pipeline and the path tracer, at three "
        "viewing distances, and measure normal error against the displaced surface, "
        "shaded-image error, time and memory. Writes DIR/report.json, DIR/report.md "
        "and DIR/grid-*.png. See docs/derivative-maps.md.",
    )
    c.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="DIR",
        help="folder for report.json, report.md and the PNG grids",
    )
    c.add_argument(
        "--heights",
        type=_names(HEIGHTS),
        default=None,
        metavar="A,B",
        help=f"height maps (default all: {', '.join(HEIGHTS)})",
    )
    c.add_argument(
        "--surfaces",
        type=_names(SURFACES),
        default=None,
        metavar="A,B",
        help=f"surfaces (default all: {', '.join(SURFACES)})",
    )
    c.add_argument(
        "--methods",
        type=_names(METHODS),
        default=None,
        metavar="A,B",
        help=f"methods (default all: {', '.join(METHODS)})",
    )
    c.add_argument(
        "--distances",
        type=_names(DISTANCES),
        default=None,
        metavar="A,B",
        help=f"viewing distances (default all: {', '.join(DISTANCES)})",
    )
    c.add_argument(
        "--resolution",
        type=resolution,
        default=(256, 192),
        metavar="WxH",
        help="image size (default 256x192)",
    )
    c.add_argument(
        "--frames",
        type=positive_int,
        default=5,
        metavar="N",
        help="raster frames per timing; median of frames 2..N (default 5)",
    )
    c.add_argument(
        "--spp",
        type=positive_int,
        default=4,
        metavar="N",
        help="path-tracer samples per pixel of the timed direct render (default 4)",
    )
    c.add_argument(
        "--assets",
        default=None,
        metavar="DIR",
        help="folder holding the height maps (default ../shared/assets)",
    )
    c.add_argument("-q", "--quiet", action="store_true", help="no progress lines")
    return c


def run(args: argparse.Namespace) -> int:
    """Run ``luxel compare-bump``; errors are LuxelErrors for the CLI to report."""
    from luxel.tools.compare_bump import compare

    report = compare(
        args.output,
        heights=args.heights,
        surfaces=args.surfaces,
        methods=args.methods,
        distances=args.distances,
        resolution=args.resolution,
        frames=args.frames,
        spp=args.spp,
        assets=args.assets,
        progress=None if args.quiet else (lambda m: print(m, file=sys.stderr)),
    )
    print(
        f"wrote {Path(args.output) / 'report.md'} ({len(report['rows'])} rows, "
        f"{report['seconds']:.0f} s)"
    )
    return 0
