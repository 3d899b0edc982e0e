"""Tokenizer for pbrt-v4 scene files.

A pbrt file is a stream of tokens separated by whitespace: bare words (directives such as
``Shape``, and ``true``/``false``), quoted strings (``"float fov"``, with the escapes
``\\n \\t \\b \\f \\r \\\\ \\"``), numbers (``1``, ``-0.5``, ``.5``, ``1e-3``, ``+2.``)
and the brackets ``[`` ``]``. ``#`` starts a comment that runs to the end of the line
(outside strings). Every token remembers its line, for messages.

:func:`tokenize` raises :class:`~luxel.errors.LuxelError` with ``element="line N"`` for
an unterminated string, a bad escape or a character that starts no token.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from os import PathLike
from typing import Literal

from luxel.errors import LuxelError, shorten

__all__ = ["Token", "tokenize"]

TokenKind = Literal["word", "string", "number", "[", "]"]

_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_ESCAPES = {"n": "\n", "t": "\t", "b": "\b", "f": "\f", "r": "\r", "\\": "\\", '"': '"'}
# A number must end at a delimiter: "1.5x" is not a number followed by a word.
_DELIMITERS = ' \t\r\n\f\v[]"#'


@dataclass(frozen=True)
class Token:
    """One token: its kind, value (str, or float for numbers) and 1-based line."""

    kind: TokenKind
    value: str | float
    line: int
    text: str  # the source text, e.g. "1e3" (integer parameters check it)

    @property
    def is_integer_text(self) -> bool:
        return self.kind == "number" and re.fullmatch(r"[+-]?\d+", self.text) is not None


#: pbrt-v4 reads numbers as 32-bit floats: anything larger is infinite there, and here
#: would overflow the transforms' arithmetic.
_FLOAT32_MAX = 3.4028234663852886e38


def tokenize(text: str, file: str | PathLike[str] | None = None) -> list[Token]:
    """Split pbrt scene text into tokens.

    Parameters
    ----------
    text : str
        The file's contents.
    file : path-like, optional
        Used in error messages.
    """
    tokens: list[Token] = []
    i, n, line = 0, len(text), 1
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
        elif c in " \t\r\f\v":
            i += 1
        elif c == "#":
            end = text.find("\n", i)
            i = n if end < 0 else end
        elif c in "[]":
            tokens.append(Token(c, c, line, c))  # type: ignore[arg-type]
            i += 1
        elif c == '"':
            start_line = line
            out: list[str] = []
            j = i + 1
            while True:
                if j >= n or text[j] == "\n":
                    raise LuxelError(
                        "unterminated string", file=file, element=f"line {start_line}"
                    )
                ch = text[j]
                if ch == '"':
                    break
                if ch == "\\":
                    if j + 1 >= n or text[j + 1] not in _ESCAPES:
                        bad = text[j + 1] if j + 1 < n else "end of file"
                        raise LuxelError(
                            f"unknown escape '\\{bad}' in string",
                            file=file,
                            element=f"line {line}",
                        )
                    out.append(_ESCAPES[text[j + 1]])
                    j += 2
                    continue
                out.append(ch)
                j += 1
            tokens.append(Token("string", "".join(out), start_line, text[i : j + 1]))
            i = j + 1
        else:
            m = _NUMBER.match(text, i)
            if m is not None and (m.end() == n or text[m.end()] in _DELIMITERS):
                value = float(m.group())
                if not abs(value) <= _FLOAT32_MAX:
                    raise LuxelError(
                        f"number {shorten(m.group())} is beyond pbrt-v4's 32-bit floats",
                        file=file,
                        element=f"line {line}",
                    )
                tokens.append(Token("number", value, line, m.group()))
                i = m.end()
                continue
            m = _WORD.match(text, i)
            if m is not None and (m.end() == n or text[m.end()] in _DELIMITERS):
                tokens.append(Token("word", m.group(), line, m.group()))
                i = m.end()
                continue
            end = i
            while end < n and text[end] not in _DELIMITERS:
                end += 1
            raise LuxelError(
                f"unexpected text {text[i:end]!r}", file=file, element=f"line {line}"
            )
    return tokens
