"""Building blocks of the hostile inputs: numbers, names, byte mutations, file references.

The strategies build files that look valid (so that a reader gets past its first line)
and lie in one or a few places. Each composite strategy draws a :class:`Knobs` first:
how hostile its numbers are and whether the finished bytes are mutated, so that some
files are entirely valid and reach the deepest code, and others break in many places.
"""

from __future__ import annotations

import io
import struct
import zlib
from dataclasses import dataclass
from functools import lru_cache

from hypothesis import strategies as st

from luxel_fuzz.sandbox import Fifo, Folder, Link

__all__ = [
    "HOSTILE_INTS",
    "HOSTILE_NUMBERS",
    "Knobs",
    "knobs",
    "number_text",
    "int_text",
    "json_number",
    "json_int",
    "mutate",
    "reference",
    "tiny_png",
    "png_chunk",
]

#: Numbers as text that readers get wrong: non-finite, beyond float and integer ranges,
#: 400 digits, other bases and separators, empty, not numbers at all.
HOSTILE_NUMBERS = (
    "nan",
    "-nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "-Infinity",
    "1e308",
    "-1e308",
    "1e309",
    "-1e400",
    "1e-400",
    "4.9e-324",
    "-0",
    "-0.0",
    "2147483647",
    "2147483648",
    "-2147483649",
    "4294967295",
    "4294967296",
    "9223372036854775807",
    "9223372036854775808",
    "-9223372036854775809",
    "18446744073709551616",
    "99999999999",
    "1" * 400,
    "-" + "9" * 400,
    "0x1F",
    "1_000",
    "1e",
    ".",
    "",
    "+",
    "-",
    "1.5.2",
    "1,5",
    "\u0661",
    "1e5",
    "3.0",
    "abc",
    "true",
    "[1]",
)
#: Integers (as Python ints) around every boundary a count or an index may cross.
HOSTILE_INTS = (
    -(2**63) - 1,
    -(2**63),
    -(2**31) - 1,
    -(2**31),
    -65536,
    -1,
    0,
    1,
    2,
    3,
    255,
    256,
    65535,
    65536,
    2**31 - 1,
    2**31,
    2**32 - 1,
    2**32,
    10**9,
    99999999999,
    2**53 + 1,
    2**63 - 1,
    2**63,
    2**64,
    10**400,
)


@dataclass(frozen=True)
class Knobs:
    """How hostile one generated file is."""

    #: Replace numbers by :data:`HOSTILE_NUMBERS` (about one in three).
    numbers: bool
    #: Break the structure: cycles, missing or extra parts, statements out of order.
    structure: bool
    #: Apply byte mutations (truncation, insertion, repetition, BOMs, ...) at the end.
    bytes: bool


def knobs() -> st.SearchStrategy[Knobs]:
    """Each kind of damage in about a third of the files (the bytes in a quarter)."""
    third = st.sampled_from([False, False, True])
    return st.builds(Knobs, third, third, st.sampled_from([False, False, False, True]))


def number_text(k: Knobs, lo: float = -10.0, hi: float = 10.0) -> st.SearchStrategy[str]:
    """A decimal number in [lo, hi] as text, or (when ``k.numbers``) sometimes a hostile
    one."""
    valid = st.one_of(
        st.integers(int(lo), int(hi)).map(str),
        st.floats(lo, hi, allow_nan=False).map(lambda x: f"{x:.6g}"),
    )
    if not k.numbers:
        return valid
    return st.one_of(valid, valid, st.sampled_from(HOSTILE_NUMBERS))


def int_text(k: Knobs, lo: int = 0, hi: int = 8) -> st.SearchStrategy[str]:
    """An integer in [lo, hi] as text, or sometimes a hostile number."""
    valid = st.integers(lo, hi).map(str)
    if not k.numbers:
        return valid
    return st.one_of(
        valid,
        valid,
        st.sampled_from(HOSTILE_INTS).map(str),
        st.sampled_from(HOSTILE_NUMBERS),
    )


def json_number(k: Knobs, lo: float = -10.0, hi: float = 10.0):
    """A JSON value where a number belongs: a number, or sometimes NaN, 1e308, a
    400-digit integer, a string, null, a list or an object."""
    valid = st.floats(lo, hi, allow_nan=False)
    if not k.numbers:
        return valid
    wrong = st.sampled_from(
        [
            float("nan"),
            float("inf"),
            -float("inf"),
            1e308,
            -1e308,
            10**400,
            "1",
            None,
            True,
            [],
            [1.0],
            {},
        ]
    )
    return st.one_of(valid, valid, valid, wrong)


def json_int(k: Knobs, lo: int = 0, hi: int = 8):
    """A JSON value where a count, an offset or an index belongs."""
    valid = st.integers(lo, hi)
    if not k.numbers:
        return valid
    wrong = st.sampled_from(
        [*HOSTILE_INTS, 1.5, float("nan"), 1e300, "0", None, True, [0]]
    )
    return st.one_of(valid, valid, valid, wrong)


# ---- byte mutations ----------------------------------------------------------------

_BOMS = (b"\xef\xbb\xbf", b"\xff\xfe", b"\xfe\xff", b"\x00\x00\xfe\xff")


def mutate(draw, data: bytes) -> bytes:
    """One to three byte-level mutations of ``data``: truncation (the most common
    damage), cut, insertion of random bytes, overwrite, repetition of a slice, a byte
    order mark, re-encoding as UTF-16, a NUL, invalid UTF-8, one flipped bit."""
    for _ in range(draw(st.integers(1, 3))):
        n = len(data)
        op = draw(
            st.sampled_from(
                [
                    "truncate",
                    "truncate",
                    "cut",
                    "insert",
                    "overwrite",
                    "repeat",
                    "bom",
                    "utf16",
                    "nul",
                    "invalid",
                    "flip",
                ]
            )
        )
        i = draw(st.integers(0, n))
        j = draw(st.integers(i, n))
        if op == "truncate":
            data = data[:i]
        elif op == "cut":
            data = data[:i] + data[j:]
        elif op == "insert":
            data = data[:i] + draw(st.binary(min_size=1, max_size=16)) + data[i:]
        elif op == "overwrite":
            junk = draw(st.binary(min_size=1, max_size=8))
            data = data[:i] + junk + data[i + len(junk) :]
        elif op == "repeat":
            data = data[:j] + data[i:j] * draw(st.integers(2, 64)) + data[j:]
        elif op == "bom":
            data = draw(st.sampled_from(_BOMS)) + data
        elif op == "utf16":
            data = data.decode("latin-1").encode("utf-16")
        elif op == "nul":
            data = data[:i] + b"\x00" + data[i:]
        elif op == "invalid":
            data = (
                data[:i]
                + draw(st.sampled_from([b"\xff", b"\xc0\x80", b"\xed\xa0\x80"]))
                + data[i:]
            )
        elif op == "flip" and n:
            k = min(i, n - 1)
            data = (
                data[:k]
                + bytes([data[k] ^ (1 << draw(st.integers(0, 7)))])
                + data[k + 1 :]
            )
    return data


# ---- references to other files -----------------------------------------------------

#: What a file name inside a file may point at, besides a generated file.
REFERENCE_KINDS = (
    "file",
    "file",
    "file",
    "missing",
    "folder",
    "self-loop",
    "loop",
    "dangling",
    "dev-zero",
    "fifo",
    "nul",
    "long",
    "empty",
    "dot",
    "parent",
    "absolute",
    "spaces",
)


def reference(draw, name: str, content: bytes | None, *, hostile: bool = True):
    """A file name to write into a file, and the files it needs.

    Parameters
    ----------
    name : str
        The generated file's name (``"m.ply"``), used when the reference is to it.
    content : bytes or None
        Its content; None for "the reader decides what exists".
    hostile : bool
        Draw also references to missing files, folders, symbolic-link loops, devices,
        named pipes, names with NUL bytes or 300 characters, ``..`` and absolute paths.

    Returns
    -------
    (str, dict): the text to write and the files to add to the case.
    """
    kind = draw(st.sampled_from(REFERENCE_KINDS)) if hostile else "file"
    suffix = name[name.rfind(".") :] if "." in name else ""
    if kind == "file":
        return name, ({} if content is None else {name: content})
    if kind == "missing":
        return "gone" + suffix, {}
    if kind == "folder":
        return "dir" + suffix, {"dir" + suffix: Folder()}
    if kind == "self-loop":
        return "loop" + suffix, {"loop" + suffix: Link("loop" + suffix)}
    if kind == "loop":
        return "a" + suffix, {
            "a" + suffix: Link("b" + suffix),
            "b" + suffix: Link("a" + suffix),
        }
    if kind == "dangling":
        return "dangling" + suffix, {"dangling" + suffix: Link("nowhere/at/all")}
    if kind == "dev-zero":
        return "zero" + suffix, {"zero" + suffix: Link("/dev/zero")}
    if kind == "fifo":
        return "pipe" + suffix, {"pipe" + suffix: Fifo()}
    if kind == "nul":
        return "a\x00b" + suffix, {}
    if kind == "long":
        return "x" * 300 + suffix, {}
    if kind == "empty":
        return "", {}
    if kind == "dot":
        return ".", {}
    if kind == "parent":
        return "../" * 12 + "etc/hostname", {}
    if kind == "absolute":
        return "/etc/hostname", {}
    return " " + name + " ", {}  # "spaces"


# ---- small images -------------------------------------------------------------------


def png_chunk(kind: bytes, data: bytes, *, crc: bool = True) -> bytes:
    body = kind + data
    check = zlib.crc32(body) if crc else zlib.crc32(body) ^ 1
    return struct.pack(">I", len(data)) + body + struct.pack(">I", check)


@lru_cache(maxsize=8)
def tiny_png(width: int = 2, height: int = 2, grey: int = 128) -> bytes:
    """A valid 8-bit RGB PNG."""
    from PIL import Image

    out = io.BytesIO()
    Image.new("RGB", (width, height), (grey, grey, grey)).save(out, format="PNG")
    return out.getvalue()
