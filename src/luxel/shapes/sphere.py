"""Ray-sphere intersection, numerically robust.

A sphere is a centre and a radius (float64,
:class:`luxel.kernel.scene_data.Geometry`). The ray
``o + t d`` meets it where ``a t^2 - 2 b' t + c = 0`` with ``f = o - center``,
``a = d . d``, ``b' = -f . d`` and ``c = f . f - r^2``.

Algorithm
    Haines, Gunther & Akenine-Moller, "Precision Improvements for Ray/Sphere
    Intersection", *Ray Tracing Gems*, ch. 7, 2019:

    - the discriminant is formed as ``a (r^2 - |f + (b'/a) d|^2)``
      rather than ``b'^2 - a c``, which cancels catastrophically for a small sphere far
      from the ray origin;
    - the roots come from ``q = b' + sign(b') sqrt(discriminant)`` as ``t0 = c / q`` and
      ``t1 = q / a`` (after Press et al., *Numerical Recipes*, section 5.6),
      which avoids subtracting nearly equal numbers.

    Compiled without the ``reassoc`` fast-math flag, which would undo both forms.

Conventions
    The result is the nearest root with ``tmin < t < tmax``, ``inf`` if there is none. A
    ray starting inside the sphere hits the far side. A tangent ray hits once (the double
    root).
"""

from __future__ import annotations

import math

from luxel.util.jit import FASTMATH, device

__all__ = ["intersect_sphere"]


@device(fastmath=FASTMATH - {"reassoc"})
def intersect_sphere(o, d, center, radius, tmin, tmax):
    """Intersect a ray with one sphere.

    Parameters
    ----------
    o, d : 3-tuples of float
        Ray origin and direction (any non-zero length).
    center : 3-tuple of float
    radius : float
        Positive.
    tmin, tmax : float
        Open interval of accepted ray parameters.

    Returns
    -------
    t : float
        Nearest accepted root, ``inf`` if there is none.
    """
    f0 = o[0] - center[0]
    f1 = o[1] - center[1]
    f2 = o[2] - center[2]
    a = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    bp = -(f0 * d[0] + f1 * d[1] + f2 * d[2])
    c = f0 * f0 + f1 * f1 + f2 * f2 - radius * radius
    # l = f + (b'/a) d is the vector from the centre to the ray's closest point to it.
    k = bp / a
    l0 = f0 + k * d[0]
    l1 = f1 + k * d[1]
    l2 = f2 + k * d[2]
    disc = a * (radius * radius - (l0 * l0 + l1 * l1 + l2 * l2))
    if not disc >= 0.0:
        return math.inf
    q = bp + math.copysign(math.sqrt(disc), bp)
    if q == 0.0:
        # b' = 0 and a tangent ray: both roots are at t = 0.
        t0 = 0.0
        t1 = 0.0
    else:
        t0 = c / q
        t1 = q / a
    if t0 > t1:
        t0, t1 = t1, t0
    if t0 > tmin and t0 < tmax:
        return t0
    if t1 > tmin and t1 < tmax:
        return t1
    return math.inf
