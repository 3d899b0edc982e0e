"""What every subcommand shares: the parser that reports a usage error on one line,
the exit status of bad input, usage errors found after parsing, and the refusal to
write an output over an input."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import NoReturn

from luxel.errors import LuxelError

__all__ = ["EXIT_BAD_INPUT", "Parser", "check_outputs", "usage_error"]

#: Exit status of every error the user can fix: bad options, files, scenes.
EXIT_BAD_INPUT = 2


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line, like every other luxel error.

    A subcommand's parser is named ``luxel NAME`` (argparse builds its ``prog`` from
    the main parser's), so the error can point at that subcommand's ``--help``.
    """

    def parse_args(self, args=None, namespace=None):  # type: ignore[override]
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            # A subcommand's parser leaves what it does not know to the main parser,
            # which would report it as its own: name the subcommand instead.
            message = f"unrecognized arguments: {' '.join(extras)}"
            self.error(message, command=getattr(parsed, "command", None))
        return parsed

    def error(self, message: str, command: str | None = None) -> NoReturn:
        """Print ``message`` on one line, pointing at ``command``'s ``--help`` (default:
        this parser's subcommand, if it is one), and exit with ``EXIT_BAD_INPUT``."""
        command = command or self.prog.partition(" ")[2]
        hint = f" (see 'luxel {command} --help')" if command else ""
        sys.stderr.write(f"luxel: error: {message}{hint}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def usage_error(args: argparse.Namespace, message: str) -> LuxelError:
    """A usage error that parsing cannot catch (options that only make sense together).

    Parameters
    ----------
    args
        The parsed command line; its ``command`` (the subcommand's name, set by
        :mod:`luxel.cli`) picks the ``--help`` the message points at.
    message
        What is wrong, one line.

    Returns
    -------
    LuxelError
        To raise; the CLI prints it on one line and exits with ``EXIT_BAD_INPUT``.
    """
    return LuxelError(f"{message} (see 'luxel {args.command} --help')")


def check_outputs(outputs: dict[str, Path], inputs: dict[str, str]) -> None:
    """Refuse an output that is a file the command reads, or another output.

    Parameters
    ----------
    outputs
        What each output is (``"the output image"``) and its path.
    inputs
        Paths read, and what each is (``"a file the scene reads"``): a scene's
        ``inputs``, a checkpoint, a height map.

    Raises
    ------
    LuxelError
        Naming the output and what it would overwrite.
    """
    read = {os.path.realpath(p): what for p, what in inputs.items()}
    seen: dict[str, str] = {}
    for what, path in outputs.items():
        real = os.path.realpath(path)
        if real in read:
            raise LuxelError(
                f"{what} would overwrite {read[real]}: choose another file", file=path
            )
        if real in seen:
            raise LuxelError(f"{what} and {seen[real]} are the same file", file=path)
        seen[real] = what
