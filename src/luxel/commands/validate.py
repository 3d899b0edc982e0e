"""``luxel validate``: render third-party scenes and print how they compare with their
reference images (the measurement is :mod:`luxel.tools.validate`)."""

from __future__ import annotations

import argparse

from luxel.commands.argtypes import positive_int

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``validate`` subcommand's parser."""
    v = subparsers.add_parser(
        "validate",
        help="render third-party scenes and compare with their reference images",
        description="Render the pbrt-v4 and Mitsuba 3 scenes of the shared assets "
        "(Cornell box, Veach MIS, Veach Ajar) at a reduced resolution and print, per "
        "scene, luxel's image mean per channel, the reference's, their ratio and the "
        "relative MSE after downsampling the reference to the same size. Scenes whose "
        "published file is not what their reference was rendered from are also "
        "rendered with the differences put back (see docs/validation.md).",
    )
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
    return v


def run(args: argparse.Namespace) -> int:
    """Validate the scenes ``args`` selects and print the table; returns 1 if any
    failed to render, else 0.
    """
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
