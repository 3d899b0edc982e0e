"""Checks of the values light constructors take, with messages naming the element."""

from __future__ import annotations

import math

import numpy as np

from luxel.errors import LuxelError

__all__ = ["vec3", "nonnegative", "unit_vector"]


def vec3(value: object, element: str, *, nonneg: bool) -> tuple[float, float, float]:
    """Three finite numbers (non-negative with ``nonneg``), as a tuple of floats.

    A non-negative triple is a colour, and one number given for it is grey (as scene
    files write ``intensity = 5``)."""
    try:
        a = np.asarray(value, dtype=np.float64)
        if nonneg and a.shape == ():
            a = np.full(3, a)
    except (TypeError, ValueError, OverflowError):
        a = np.full(1, np.nan)
    if a.shape != (3,) or not np.all(np.isfinite(a)) or nonneg and np.any(a < 0.0):
        kind = "non-negative " if nonneg else ""
        raise LuxelError(f"must be three finite {kind}numbers", element=element)
    return (float(a[0]), float(a[1]), float(a[2]))


def nonnegative(value: object, element: str) -> float:
    """A finite number >= 0."""
    try:
        s = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        s = math.nan
    if not math.isfinite(s) or s < 0.0:
        raise LuxelError("must be a finite non-negative number", element=element)
    return s


def unit_vector(value: object, element: str) -> tuple[float, float, float]:
    """A non-zero direction, normalised."""
    d = np.array(vec3(value, element, nonneg=False))
    norm = float(np.linalg.norm(d))
    if not norm > 0.0 or not math.isfinite(norm):
        raise LuxelError("must be a non-zero direction", element=element)
    d /= norm
    return (float(d[0]), float(d[1]), float(d[2]))
