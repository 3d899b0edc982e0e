"""Ray-triangle intersection on precomputed edges, and triangle bounding boxes.

A triangle is stored as its first vertex ``p0`` and the edges ``e1 = p1 - p0``,
``e2 = p2 - p0`` (float32, :class:`luxel.kernel.scene_data.Geometry`); precomputing the
edges makes the test 1.5x faster (docs/performance.md, "Facts"). A point of the triangle
is
``p0 + b1 e1 + b2 e2`` with barycentrics ``b1, b2 >= 0``, ``b1 + b2 <= 1``; ``b1`` and
``b2`` weight ``p1`` and ``p2``, and ``b0 = 1 - b1 - b2`` weights ``p0``.

Algorithm
    Moller & Trumbore, "Fast, Minimum Storage Ray/Triangle Intersection", JGT 2(1), 1997,
    written with the geometric normal ``n = e1 x e2`` (Cramer's rule on
    ``o + t d = p0 + b1 e1 + b2 e2``, with ``s = o - p0`` and ``q = s x d``)::

        den = d . n
        t   = -(s . n) / den,   b1 = -(e2 . q) / den,   b2 = (e1 . q) / den

    The arithmetic is float64 on float32 inputs (``np.float64(x)``: in Numba,
    ``float(x)`` of a float32 stays float32). A product of two float32 numbers is exact
    in float64, so ``n`` is *exactly* zero when the stored triangle has zero area: such a
    triangle gives ``den == 0`` and never reports a hit, whatever the ray. A ray in the
    plane of the triangle does not hit it either: rays within 1e-12 radians of the plane
    are rejected, as their ``t`` would be the quotient of two rounding errors.

    It is compiled without the ``reassoc`` fast-math flag: reassociation may turn
    ``(o - p0) . n`` into ``o . n - p0 . n``, which cancels catastrophically on slivers
    and far from the origin.

Conventions
    A hit needs ``tmin < t < tmax`` (both strict) and ``b1 >= 0, b2 >= 0, b1 + b2 <= 1``
    (edges and vertices included). No hit returns ``t = inf``. Both faces are hit (no
    back-face culling); orientation is the caller's business (``Geometry.tri_n``).
"""

from __future__ import annotations

import math

import numpy as np

from luxel.util.jit import FASTMATH, device

__all__ = ["intersect_triangle", "triangle_bounds", "DEFAULT_UV"]

#: The texture coordinates of a triangle without any: pbrt-v4's default
#: (0, 0), (1, 0), (1, 1) at its three vertices.
DEFAULT_UV = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]], np.float32)

#: Squared sine of the smallest angle between a ray and a triangle's plane that can hit:
#: rays closer to the plane than 1e-12 rad miss (their hit would be rounding noise).
_GRAZING2 = 1e-24


@device(fastmath=FASTMATH - {"reassoc"})
def intersect_triangle(o, d, p0, e1, e2, tmin, tmax):
    """Intersect a ray with one triangle (Moller-Trumbore, float64 arithmetic).

    Parameters
    ----------
    o, d : 3-tuples of float
        Ray origin and direction (``d`` need not be unit length; ``t`` is in units of it).
    p0, e1, e2 : 3-tuples of float
        First vertex and edges ``p1 - p0``, ``p2 - p0`` (typically float32 values).
    tmin, tmax : float
        Open interval of accepted ray parameters.

    Returns
    -------
    t : float
        Ray parameter of the hit, ``inf`` if there is none.
    b1, b2 : float
        Barycentric coordinates of ``p1`` and ``p2`` at the hit (0 when there is none).
    """
    # Geometric normal first: exactly zero for a zero-area triangle (module docstring).
    n0 = np.float64(e1[1]) * np.float64(e2[2]) - np.float64(e1[2]) * np.float64(e2[1])
    n1 = np.float64(e1[2]) * np.float64(e2[0]) - np.float64(e1[0]) * np.float64(e2[2])
    n2 = np.float64(e1[0]) * np.float64(e2[1]) - np.float64(e1[1]) * np.float64(e2[0])
    den = d[0] * n0 + d[1] * n1 + d[2] * n2
    if den == 0.0:
        return math.inf, 0.0, 0.0
    inv = 1.0 / den
    s0 = o[0] - np.float64(p0[0])
    s1 = o[1] - np.float64(p0[1])
    s2 = o[2] - np.float64(p0[2])
    t = -(s0 * n0 + s1 * n1 + s2 * n2) * inv
    # Not "not (tmin < t < tmax)": written so that a NaN t is also rejected.
    if not (t > tmin and t < tmax):
        return math.inf, 0.0, 0.0
    q0 = s1 * d[2] - s2 * d[1]
    q1 = s2 * d[0] - s0 * d[2]
    q2 = s0 * d[1] - s1 * d[0]
    b1 = -(np.float64(e2[0]) * q0 + np.float64(e2[1]) * q1 + np.float64(e2[2]) * q2) * inv
    if b1 < 0.0:
        return math.inf, 0.0, 0.0
    b2 = (np.float64(e1[0]) * q0 + np.float64(e1[1]) * q1 + np.float64(e1[2]) * q2) * inv
    if b2 < 0.0 or b1 + b2 > 1.0:
        return math.inf, 0.0, 0.0
    # A ray within ~1e-12 rad of the plane: t, b1, b2 are rounding noise (0 / 0), and a
    # "hit" there could lie anywhere along the ray. Tested last, as hits are rare.
    dd = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    nn = n0 * n0 + n1 * n1 + n2 * n2
    if den * den <= _GRAZING2 * dd * nn:
        return math.inf, 0.0, 0.0
    return t, b1, b2


def triangle_bounds(
    p0: np.ndarray, e1: np.ndarray, e2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounds of triangles, rounded outward to float32.

    The vertices ``p0``, ``p0 + e1``, ``p0 + e2`` are formed in float64, as
    :func:`intersect_triangle` sees them, and the box is rounded outward so that it
    contains them exactly (a BVH built on it never culls a hit).

    Parameters
    ----------
    p0, e1, e2 : (T, 3) float
        First vertices and edges.

    Returns
    -------
    bmin, bmax : (T, 3) float32
    """
    p0 = np.asarray(p0, np.float64)
    p1 = p0 + np.asarray(e1, np.float64)
    p2 = p0 + np.asarray(e2, np.float64)
    lo = np.minimum(np.minimum(p0, p1), p2)
    hi = np.maximum(np.maximum(p0, p1), p2)
    return round_down_f32(lo), round_up_f32(hi)


def round_down_f32(x: np.ndarray) -> np.ndarray:
    """Largest float32 values ``<= x`` (float64 input)."""
    f = x.astype(np.float32)
    over = f.astype(np.float64) > x
    f[over] = np.nextafter(f[over], np.float32(-np.inf))
    return f


def round_up_f32(x: np.ndarray) -> np.ndarray:
    """Smallest float32 values ``>= x`` (float64 input)."""
    f = x.astype(np.float32)
    under = f.astype(np.float64) < x
    f[under] = np.nextafter(f[under], np.float32(np.inf))
    return f
