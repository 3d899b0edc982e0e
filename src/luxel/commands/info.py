"""``luxel info``: print what a scene holds (camera, shapes, materials, lights,
render settings)."""

from __future__ import annotations

import argparse

__all__ = ["add_parser", "run"]


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``info`` subcommand's parser."""
    i = subparsers.add_parser(
        "info",
        help="print what a scene holds",
        description="Print the camera, shapes, materials, lights and "
        "render settings of SCENE (none = the bundled Cornell box).",
    )
    i.add_argument(
        "scene", nargs="?", default=None, help="scene file (.toml, .pbrt or .xml)"
    )
    i.add_argument(
        "--confine",
        default=None,
        metavar="DIR",
        help="refuse to read any file outside DIR while loading the scene",
    )
    return i


def run(args: argparse.Namespace) -> int:
    """Print the summary of the scene ``args`` names; returns the exit status."""
    from rich.console import Console
    from rich.table import Table

    import luxel

    scene = luxel.load(args.scene, confine=args.confine)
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
