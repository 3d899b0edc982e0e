"""Argument types of the command line: each parses one option's text or raises
:class:`argparse.ArgumentTypeError` with a one-line reason (argparse turns it into the
usage error every subcommand reports the same way)."""

from __future__ import annotations

import argparse
import math
from typing import Any

__all__ = [
    "crop",
    "define",
    "finite_float",
    "int_pair",
    "memory_size",
    "option",
    "pixel",
    "positive_float",
    "positive_int",
    "resolution",
]


def int_pair(text: str, sep: str, what: str) -> tuple[int, int]:
    """``"AsepB"`` as two integers; ``what`` names the expected form in the error."""
    try:
        a, b = (int(v) for v in text.lower().split(sep))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    return a, b


def resolution(text: str) -> tuple[int, int]:
    """``"WIDTHxHEIGHT"``, both positive."""
    w, h = int_pair(text, "x", "WIDTHxHEIGHT (e.g. 512x512)")
    if w <= 0 or h <= 0:
        raise argparse.ArgumentTypeError(f"resolution must be positive, got {text!r}")
    return w, h


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {value}")
    return value


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def positive_float(text: str) -> float:
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def finite_float(text: str) -> float:
    value = _number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def crop(text: str) -> tuple[int, int, int, int]:
    """``"x0,y0,x1,y1"``: a pixel window (checked against the image by the renderer)."""
    try:
        x0, y0, x1, y1 = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected x0,y0,x1,y1, got {text!r}") from None
    return x0, y0, x1, y1


def pixel(text: str) -> tuple[int, int]:
    """``"x,y"``: one pixel."""
    return int_pair(text, ",", "x,y")


def option(text: str) -> tuple[str, Any]:
    """``"KEY=VALUE"``: VALUE as an int, a float or a bool when it reads as one, else
    the text (the integrator checks the key and the value)."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected KEY=VALUE, got {text!r}")
    key, raw = text.split("=", 1)
    value: Any = raw
    for conv in (int, float):
        try:
            value = conv(raw)
            break
        except ValueError:
            pass
    if raw.lower() in ("true", "false"):
        value = raw.lower() == "true"
    return key.strip(), value


def define(text: str) -> tuple[str, str]:
    """``"NAME=VALUE"``: a scene parameter, both sides stripped."""
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    name, value = text.split("=", 1)
    return name.strip(), value.strip()


def memory_size(text: str) -> int:
    """``"8G"``, ``"512M"``, ``"1.5GiB"``: bytes (``luxel.util.memory.parse_size``)."""
    from luxel.util.memory import parse_size

    try:
        return parse_size(text)
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
