"""Checks of the values material constructors take: numbers and RGB colours in range,
with messages naming the parameter (the caller adds the file and element)."""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import numpy as np

from luxel.errors import LuxelError

__all__ = ["is_number", "real", "rgb"]


def is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def check_range(
    name: str, value: float, lo: float | None, lo_open: bool, hi: float | None
) -> None:
    if not math.isfinite(value):
        raise LuxelError(f"{name!r} must be finite, got {value!r}")
    if lo is not None and (value <= lo if lo_open else value < lo):
        raise LuxelError(
            f"{name!r} must be {'>' if lo_open else '>='} {lo:g}, got {value!r}"
        )
    if hi is not None and value > hi:
        raise LuxelError(f"{name!r} must be <= {hi:g}, got {value!r}")


def real(
    name: str,
    value: object,
    *,
    lo: float | None = None,
    lo_open: bool = False,
    hi: float | None = None,
) -> float:
    """``value`` as a float in the given range, or a LuxelError naming ``name``."""
    if not is_number(value):
        raise LuxelError(f"{name!r} must be a number, got {value!r}")
    x = float(value)  # type: ignore[arg-type]
    check_range(name, x, lo, lo_open, hi)
    return x


def rgb(
    name: str,
    value: object,
    *,
    lo: float = 0.0,
    lo_open: bool = False,
    hi: float | None = None,
) -> tuple[float, float, float]:
    """``value`` (one number, or three) as an RGB tuple with every channel in range."""
    if is_number(value):
        x = float(value)  # type: ignore[arg-type]
        check_range(name, x, lo, lo_open, hi)
        return (x, x, x)
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if (
        not isinstance(value, Sequence)
        or isinstance(value, str)
        or len(value) != 3
        or not all(is_number(c) for c in value)
    ):
        raise LuxelError(f"{name!r} must be a number or 3 numbers (RGB), got {value!r}")
    rgb = (float(value[0]), float(value[1]), float(value[2]))
    for c in rgb:
        check_range(name, c, lo, lo_open, hi)
    return rgb
