"""Argument types of the command line: each parses one option's text or raises
:class:`argparse.ArgumentTypeError` with a one-line reason (argparse turns it into the
usage error every subcommand reports the same way)."""

from __future__ import annotations

import argparse
import math

__all__ = ["int_pair", "resolution", "positive_int", "positive_float", "finite_float"]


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
