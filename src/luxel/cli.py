"""The ``luxel`` command line: routes each subcommand to its module in
:mod:`luxel.commands`.

Every subcommand module has ``add_parser(subparsers)`` (its options) and ``run(args)``
(its work, returning the exit status). Bad input (a malformed scene, an unknown option,
a missing file) is reported on one line on stderr with exit status 2 and no traceback;
outputs are written atomically, so an existing image is never left half-written.
"""

from __future__ import annotations

import argparse
import os
import sys
from importlib import import_module
from types import ModuleType

from luxel.commands.common import EXIT_BAD_INPUT, Parser

__all__ = ["COMMANDS", "EXIT_BAD_INPUT", "main"]

#: Subcommand -> its module, in the order ``luxel --help`` lists them.
COMMANDS = {
    "render": "luxel.commands.render",
    "info": "luxel.commands.info",
    "bake": "luxel.commands.bake",
    "raster": "luxel.commands.raster",
    "compare-bump": "luxel.commands.compare_bump",
    "view": "luxel.commands.view",
    "ui-bench": "luxel.commands.ui_bench",
    "validate": "luxel.commands.validate",
}


def command_module(name: str) -> ModuleType:
    """The module of subcommand ``name`` (imported on first use)."""
    return import_module(COMMANDS[name])


def _build_parser(argv: list[str]) -> argparse.ArgumentParser:
    """The parser of ``luxel``, with the subparsers ``argv`` can need.

    Some subcommands' modules take a while to import (the raster pipeline, the bump
    comparison's kernels): a command line that starts with a subcommand's name only
    imports that one. Any other (``--help``, a typo, nothing) gets them all, for the
    list of subcommands or the error that names them.
    """
    parser = Parser(
        prog="luxel",
        description="luxel, a physically based renderer. 'luxel render' with no scene "
        "renders the bundled Cornell box.",
    )
    sub = parser.add_subparsers(dest="command", required=True, parser_class=Parser)
    names = argv[:1] if argv[:1] and argv[0] in COMMANDS else list(COMMANDS)
    for name in names:
        command_module(name).add_parser(sub)
    return parser


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    from luxel.errors import LuxelWarning

    if issubclass(category, LuxelWarning):
        sys.stderr.write(f"luxel: warning: {message}\n")
    else:
        sys.stderr.write(f"luxel: warning: {category.__name__}: {message}\n")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``luxel`` command.

    Parameters
    ----------
    argv
        The arguments after ``luxel`` (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0, ``EXIT_BAD_INPUT`` (2) for bad input, 130 on Ctrl-C, or
        what the subcommand returns.
    """
    import warnings

    from luxel.errors import LuxelError

    warnings.showwarning = _show_warning

    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = _build_parser(argv).parse_args(argv)
        # The command line as parsed, for the subcommands that record it (a render's
        # checkpoint, ui-bench's report).
        args.argv = argv
        return command_module(args.command).run(args)
    except LuxelError as err:
        sys.stderr.write(f"luxel: error: {err}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        from luxel.util import interrupt

        interrupt.clear()
        sys.stderr.write("luxel: interrupted\n")
        return 130
    except OSError as err:
        name = f"{err.filename}: " if getattr(err, "filename", None) else ""
        sys.stderr.write(f"luxel: error: {name}{err.strerror or err}\n")
        return EXIT_BAD_INPUT


def entry() -> None:
    """The ``luxel`` executable and ``python -m luxel``: :func:`main` with Ctrl-C
    recorded (:mod:`luxel.util.interrupt`), ended with the status it chose."""
    from luxel.util import interrupt

    interrupt.install()
    code = main()
    # The status luxel chose is final: a Ctrl-C is handled inside main() (one line,
    # 130); one raised while the interpreter shuts down (in a thread's last bytecodes,
    # or in a finaliser) would otherwise end the process by SIGINT (-2) or with a
    # traceback after the message.
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    entry()
