"""Small pieces every integrator shares: ray spawning, frames, sample dimensions.

The surface step (material, textures, bump, frame, ``wo``) is
:mod:`luxel.integrators.surface`.

Sample dimensions
    A camera sample uses dimensions 0-1 (film offset) and 2-3 (lens). Integrators draw
    the rest from ``DIM_FIRST`` on; bounce ``k`` of a path owns the ``DIMS_PER_BOUNCE``
    dimensions starting at ``bounce_dim(k)`` (see each integrator for their use). Fixed
    assignments keep every sample a function of (pixel, index, dimension, seed) only.
"""

from __future__ import annotations

from luxel.util.jit import device
from luxel.util.vecmath import coordinate_system, cross, dot, normalize

__all__ = [
    "DIM_FILM",
    "DIM_LENS",
    "DIM_FIRST",
    "DIMS_PER_BOUNCE",
    "bounce_dim",
    "spawn_origin",
    "shading_frame",
    "sides_disagree",
    "is_black",
    "is_finite_rgb",
]

DIM_FILM = 0
DIM_LENS = 2
DIM_FIRST = 4
DIMS_PER_BOUNCE = 8

#: Relative offset of spawned rays; float32 positions carry ~1e-7 relative error, so 16x
#: that keeps secondary rays off their own surface without visible light leaks.
RAY_EPSILON = 2e-6


@device
def bounce_dim(bounce):
    return DIM_FIRST + DIMS_PER_BOUNCE * bounce


@device
def spawn_origin(p, ng, w):
    """``p`` pushed off the surface along ``ng`` to the side ``w`` leaves from."""
    mag = max(abs(p[0]), max(abs(p[1]), abs(p[2])))
    eps = RAY_EPSILON * (1.0 + mag) * 8.0
    if ng[0] * w[0] + ng[1] * w[1] + ng[2] * w[2] < 0.0:
        eps = -eps
    return (p[0] + ng[0] * eps, p[1] + ng[1] * eps, p[2] + ng[2] * eps)


@device
def is_black(c):
    return c[0] == 0.0 and c[1] == 0.0 and c[2] == 0.0


@device
def is_finite_rgb(c):
    s = c[0] + c[1] + c[2]
    return s - s == 0.0


@device
def shading_frame(ns, dpdu):
    """Tangents ``(s, t)`` of the shading frame: ``s`` follows dp/du (Gram-Schmidt), so
    anisotropic materials align with the surface parameterisation."""
    d = dot(ns, dpdu)
    s = (dpdu[0] - ns[0] * d, dpdu[1] - ns[1] * d, dpdu[2] - ns[2] * d)
    if dot(s, s) < 1e-20:
        return coordinate_system(ns)
    s = normalize(s)
    return s, cross(ns, s)


@device
def sides_disagree(wi, wo, ng, wi_local, wo_local):
    """Whether geometry and shading normal disagree about wi's side of the surface.

    With interpolated shading normals a direction can be a reflection in the shading
    frame but pass through the geometric surface (or the reverse); trusting the
    shading frame there leaks light through surfaces (pbrt-v4 10.1.1).
    """
    same_g = (wi[0] * ng[0] + wi[1] * ng[1] + wi[2] * ng[2]) * (
        wo[0] * ng[0] + wo[1] * ng[1] + wo[2] * ng[2]
    ) > 0.0
    return same_g != (wi_local[2] * wo_local[2] > 0.0)
