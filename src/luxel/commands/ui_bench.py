"""``luxel ui-bench``: how close each anti-aliasing method of the UI comes to the true
coverage. The command line of :mod:`luxel.tools.ui_bench`, which holds the benchmark
and explains its figures."""

from __future__ import annotations

import argparse
from pathlib import Path

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``ui-bench`` subcommand's parser."""
    p = subparsers.add_parser(
        "ui-bench",
        help="measure the UI's feathered anti-aliasing against exact coverage and cairo",
        description="Measure the UI's anti-aliasing (no AA, feathering outward and "
        "centered, supersampling, cairo) against the exact coverage of each shape, "
        "and write report.json, report.md, grid.png and checkbox.png.",
    )
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        default=Path("ui-bench"),
        metavar="DIR",
        help="folder for the reports and images (created; default: ui-bench)",
    )
    p.add_argument(
        "--widths",
        default="0.5,1,1.5",
        metavar="W,W,...",
        help="feather widths in pixels to measure, comma separated (default: 0.5,1,1.5)",
    )
    p.add_argument(
        "--shapes",
        default=None,
        metavar="NAME,...",
        help="only these shapes of the suite, comma separated (see --list)",
    )
    p.add_argument(
        "--list", action="store_true", help="print the suite's shapes and exit"
    )
    p.add_argument(
        "--reference-samples",
        type=int,
        default=16,
        metavar="N",
        help="reference samples per pixel axis: N x N per pixel (default: 16)",
    )
    p.add_argument(
        "--ssaa",
        type=int,
        default=4,
        metavar="N",
        help="also measure N x N supersampling without feathering; "
        "0 or 1 leaves it out (default: 4)",
    )
    p.add_argument(
        "--no-cairo",
        action="store_true",
        help="leave cairo out even when pycairo or cairocffi is installed",
    )
    p.add_argument(
        "--zoom",
        type=int,
        default=8,
        help="magnification of grid.png and checkbox.png, nearest-neighbour "
        "(default: 8, i.e. 800 %%)",
    )
    return p


def run(args: argparse.Namespace) -> int:
    """List the suite, or run the benchmark and print its tables; returns the exit
    status (2 for an unknown shape)."""
    from rich.console import Console

    from luxel.tools.ui_bench import SUITE, benchmark

    console = Console()
    if args.list:
        for s in SUITE:
            console.print(
                f"{s.name}\t{s.size[0]}x{s.size[1]}\t"
                f"{'convex' if s.convex else 'not convex'}"
            )
        return 0
    shapes = SUITE
    if args.shapes:
        wanted = [n.strip() for n in args.shapes.split(",")]
        unknown = [n for n in wanted if n not in {s.name for s in SUITE}]
        if unknown:
            console.print(f"[red]unknown shape(s): {', '.join(unknown)} (see --list)")
            return 2
        shapes = tuple(s for s in SUITE if s.name in wanted)
    widths = [float(w) for w in args.widths.split(",") if w.strip()]
    out: Path = args.output
    report = benchmark(
        out,
        shapes,
        widths,
        ssaa=args.ssaa,
        cairo=not args.no_cairo,
        reference_samples=args.reference_samples,
        zoom=args.zoom,
        # The report names the command as typed (args.argv starts at "ui-bench").
        command=" ".join(["luxel", *args.argv]).strip(),
    )
    console.print((out / "report.md").read_text(), markup=False, highlight=False)
    console.print(
        f"wrote {out}/report.json, report.md, grid.png, checkbox.png "
        f"({report['seconds']:.1f} s)"
    )
    return 0
