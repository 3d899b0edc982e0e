"""Three-component vector helpers on plain tuples, for use inside kernels.

Vectors, normals and RGB colours are ``(float, float, float)`` tuples: Numba keeps them in
registers, which avoids the per-bounce array allocations that cost 1.5x
(docs/performance.md, "Facts").
"""

from __future__ import annotations

import math

from luxel.util.jit import device

__all__ = [
    "add",
    "sub",
    "mul",
    "scale",
    "madd",
    "dot",
    "absdot",
    "cross",
    "length",
    "normalize",
    "neg",
    "max_component",
    "luminance",
    "coordinate_system",
    "to_local",
    "to_world",
    "face_forward",
    "reflect",
]


@device
def add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@device
def sub(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@device
def mul(a, b):
    """Component-wise product (colour times colour)."""
    return (a[0] * b[0], a[1] * b[1], a[2] * b[2])


@device
def scale(a, s):
    return (a[0] * s, a[1] * s, a[2] * s)


@device
def madd(a, b, s):
    """a + b * s, the ray-point idiom ``o + d * t``."""
    return (a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s)


@device
def neg(a):
    return (-a[0], -a[1], -a[2])


@device
def dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@device
def absdot(a, b):
    return abs(a[0] * b[0] + a[1] * b[1] + a[2] * b[2])


@device
def cross(a, b):
    return (
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )


@device
def length(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@device
def normalize(a):
    inv = 1.0 / math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])
    return (a[0] * inv, a[1] * inv, a[2] * inv)


@device
def max_component(a):
    return max(a[0], max(a[1], a[2]))


@device
def luminance(c):
    """Rec. 709 / sRGB luminance of a linear RGB colour."""
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


@device
def coordinate_system(n):
    """Two unit tangents ``(s, t)`` with ``(s, t, n)`` right-handed orthonormal.

    Branchless construction of Duff et al., "Building an Orthonormal Basis, Revisited",
    JCGT 6(1), 2017, listing 3.
    """
    sign = math.copysign(1.0, n[2])
    a = -1.0 / (sign + n[2])
    b = n[0] * n[1] * a
    s = (1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0])
    t = (b, sign + n[1] * n[1] * a, -n[1])
    return s, t


@device
def to_local(v, s, t, n):
    """World vector -> shading frame where ``n`` is +z."""
    return (dot(v, s), dot(v, t), dot(v, n))


@device
def to_world(v, s, t, n):
    """Shading-frame vector -> world."""
    return (
        s[0] * v[0] + t[0] * v[1] + n[0] * v[2],
        s[1] * v[0] + t[1] * v[1] + n[1] * v[2],
        s[2] * v[0] + t[2] * v[1] + n[2] * v[2],
    )


@device
def face_forward(n, v):
    """``n`` flipped, if needed, into the hemisphere of ``v``."""
    if dot(n, v) < 0.0:
        return (-n[0], -n[1], -n[2])
    return n


@device
def reflect(wo, n):
    """Mirror ``wo`` about ``n`` (both pointing away from the surface)."""
    d = 2.0 * dot(wo, n)
    return (-wo[0] + d * n[0], -wo[1] + d * n[1], -wo[2] + d * n[2])
