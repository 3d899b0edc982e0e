"""The one error type users see: a problem with their input, named precisely.

The CLI prints ``str(error)`` on one line and exits with status 2; no traceback.
"""

from __future__ import annotations

import warnings
from os import PathLike

__all__ = ["LuxelError", "LuxelWarning", "shorten", "warn"]


class LuxelError(Exception):
    """Bad input: a malformed scene, a missing file, an unknown option, NaN geometry.

    Parameters
    ----------
    problem : str
        What is wrong, as one short sentence without a trailing period.
    file : path-like, optional
        The file the problem is in.
    element : str, optional
        Where in the file: ``"shape 'floor'"``, ``"line 12"``, ``"material.albedo"``.
    """

    def __init__(
        self,
        problem: str,
        *,
        file: str | PathLike[str] | None = None,
        element: str | None = None,
    ) -> None:
        self.problem = problem
        self.file = None if file is None else str(file)
        self.element = element
        super().__init__(str(self))

    def __str__(self) -> str:
        return _line(self.file, self.element, self.problem)


class LuxelWarning(UserWarning):
    """Input luxel can use, but not exactly: an approximated material, an ignored option.

    The CLI prints each one on its own line (``luxel: warning: ...``).
    """


def warn(
    problem: str,
    *,
    file: str | PathLike[str] | None = None,
    element: str | None = None,
) -> None:
    """Issue a :class:`LuxelWarning` worded like a :class:`LuxelError`."""
    warnings.warn(_line(file, element, problem), LuxelWarning, stacklevel=2)


#: Longest part of a message: names and values quoted from a file are cut to this.
_MAX_PART = 400


def _clean(text: str) -> str:
    """``text`` safe to print on one line: control characters (newlines, terminal
    escape sequences a hostile file might carry) shown escaped, and long quotes cut."""
    if any(ord(c) < 32 or 127 <= ord(c) < 160 for c in text):
        text = "".join(
            c if not (ord(c) < 32 or 127 <= ord(c) < 160) else repr(c)[1:-1] for c in text
        )
    return shorten(text, _MAX_PART, keep=_MAX_PART - 40)


def shorten(text: str, limit: int = 24, *, keep: int | None = None,
            unit: str = "characters") -> str:  # fmt: skip
    """``text``, or its first ``keep`` characters (default ``limit - 4``) and its length
    when it is longer than ``limit``: a value quoted from a file (a 400-digit number, a
    300-character name) shown without flooding the message."""
    if len(text) <= limit:
        return text
    return f"{text[: limit - 4 if keep is None else keep]}... ({len(text)} {unit})"


def _line(file: object, element: object, problem: str) -> str:
    parts = [_clean(str(p)) for p in (file, element) if p]
    parts.append(_clean(problem))
    return ": ".join(parts)
