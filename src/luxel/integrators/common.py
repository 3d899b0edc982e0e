"""Small pieces every integrator shares: ray spawning, base colours, sample dimensions.

Sample dimensions
    A camera sample uses dimensions 0-1 (film offset) and 2-3 (lens). Integrators draw
    the rest from ``DIM_FIRST`` on; bounce ``k`` of a path owns the ``DIMS_PER_BOUNCE``
    dimensions starting at ``bounce_dim(k)`` (see each integrator for their use). Fixed
    assignments keep every sample a function of (pixel, index, dimension, seed) only.
"""

from __future__ import annotations

import numpy as np

from luxel.cameras.differentials import hit_differentials
from luxel.cameras.perspective import WIDTH
from luxel.textures.bump import (
    BUMP_HEIGHT,
    BUMP_NORMAL,
    QUAD_COARSE,
    QUAD_FINE,
    derivative_texels_uv,
    height_texels_uv,
    normal_map_gradient,
    normal_texels_uv,
    perturb_normal,
    quad_derivatives,
    quad_uv,
    surface_gradient,
)
from luxel.textures.image import texture_lookup
from luxel.util.jit import device
from luxel.util.vecmath import coordinate_system, cross, dot, normalize

__all__ = [
    "DIM_FILM",
    "DIM_LENS",
    "DIM_FIRST",
    "DIMS_PER_BOUNCE",
    "bounce_dim",
    "spawn_origin",
    "base_color",
    "shading_frame",
    "sides_disagree",
    "max_depth_option",
    "no_options",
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
def base_color(scene, mat, u, v):
    """The material's base colour at (u, v): its texture where it has one."""
    tex = scene.mat_tex[mat]
    if tex >= 0:
        return texture_lookup(scene.tex_texels, scene.tex_info, tex, u, v)
    row = scene.mat_params[mat]
    return (row[0], row[1], row[2])


@device
def _bump_map(info, b, u, v):
    """Row ``b`` of ``bump_info``: offset, size, filter, uv scale and the mapped uv."""
    su = info[b, 6]
    sv = info[b, 7]
    return (int(info[b, 0]), int(info[b, 1]), int(info[b, 2]), int(info[b, 4]), su, sv,
            su * u + info[b, 8], sv * v + info[b, 9])  # fmt: skip


@device
def bumped_normal(scene, mat, ns, dpdu, dpdv, u, v, prim, b1, b2):
    """The shading normal after the material's bump map, ``ns`` when it has none.

    The surface gradient (``luxel.textures.bump``) is taken along the surface's own
    parameter directions: ``sigma = (dp/du, dp/dv)`` with ``beta = scale (dh/du,
    dh/dv)``, which is what the screen-space form gives through the chain rule, and
    needs no ray differentials, so every bounce of a path is bumped alike. A normal
    map reads the MikkTSpace tangent of triangle ``prim`` at barycentrics ``(b1,
    b2)`` (``SceneData.tri_tangent``).
    """
    b = scene.mat_bump[mat]
    if b < 0:
        return ns
    return _bump_surface(scene.bump_texels, scene.bump_info, scene.tri_tangent, b, ns,
                         dpdu, dpdv, u, v, prim, b1, b2)  # fmt: skip


@device
def _hit_tangent(tangents, prim, b1, b2, ns, dpdu, dpdv):
    """The tangent and bitangent sign at a hit: the triangle's interpolated
    MikkTSpace tangent (not renormalised, as MikkTSpace asks), or for primitives
    without (spheres) ``dp/du`` and the sign of the ``(dp/du, dp/dv, n)`` frame."""
    if prim < tangents.shape[0]:
        tv = tangents[prim]
        b0 = 1.0 - b1 - b2
        t = (
            b0 * tv[0, 0] + b1 * tv[1, 0] + b2 * tv[2, 0],
            b0 * tv[0, 1] + b1 * tv[1, 1] + b2 * tv[2, 1],
            b0 * tv[0, 2] + b1 * tv[1, 2] + b2 * tv[2, 2],
        )
        w = b0 * tv[0, 3] + b1 * tv[1, 3] + b2 * tv[2, 3]
        return t, (1.0 if w >= 0.0 else -1.0)
    sign = 1.0 if dot(cross(ns, dpdu), dpdv) >= 0.0 else -1.0
    return normalize(dpdu), sign


# The bump work itself is a real call (not inlined into every integrator's every call
# site): it runs only on bumped materials, takes arrays rather than the scene, and
# inlined it made the cold compile of the path kernel ~25 % longer (60.8 s).
@device(forceinline=False)
def _bump_surface(texels, info, tangents, b, ns, dpdu, dpdv, u, v, prim, b1, b2):
    off, wid, hgt, filt, su, sv, tu, tv = _bump_map(info, b, u, v)
    if info[b, 3] == BUMP_NORMAL:
        x, y, z = normal_texels_uv(texels, off, wid, hgt, tu, tv)
        t, sign = _hit_tangent(tangents, prim, b1, b2, ns, dpdu, dpdv)
        # The map's scale on x and y (glTF normalTexture.scale); a mirroring uv
        # mapping mirrors them too.
        k = info[b, 5]
        x *= k if su >= 0.0 else -k
        y *= k if sv >= 0.0 else -k
        return perturb_normal(ns, normal_map_gradient(ns, t, sign, x, y, z))
    if info[b, 3] == BUMP_HEIGHT:
        _, dhdu, dhdv = height_texels_uv(texels, off, wid, hgt, tu, tv, filt)
    else:
        dhdu, dhdv = derivative_texels_uv(texels, off, wid, hgt, tu, tv)
    # The uv mapping scales the derivatives: d/du = su d/dtu (chain rule).
    k = info[b, 5]
    grad = surface_gradient(ns, dpdu, dpdv, k * su * dhdu, k * sv * dhdv)
    return perturb_normal(ns, grad)


@device
def bumped_normal_at_camera_hit(
    scene, mat, p, ns, dpdu, dpdv, u, v, prim, b1, b2, d, rx_o, rx_d, ry_o, ry_d, pixel
):
    """:func:`bumped_normal` at a camera ray's hit, where screen space is defined.

    Height maps with a screen-space method (``luxel.textures.bump.BUMP_METHODS``) take
    ``dh/dx, dh/dy`` from heights one pixel away, found through the ray differentials
    (``hit_differentials``): by two extra samples, or over the pixel's emulated 2x2
    quad (fine or coarse, ``quad_derivatives``), with ``sigma = (dp/dx, dp/dy)``.
    Everything else, and degenerate differentials, is :func:`bumped_normal`.
    """
    b = scene.mat_bump[mat]
    if b < 0:
        return ns
    width = int(scene.camera[WIDTH])
    return _bump_camera(scene.bump_texels, scene.bump_info, scene.tri_tangent, width, b,
                        p, ns, dpdu, dpdv, u, v, prim, b1, b2, d, rx_o, rx_d, ry_o,
                        ry_d, pixel)  # fmt: skip


@device(forceinline=False)
def _bump_camera(texels, info, tangents, width, b, p, ns, dpdu, dpdv, u, v, prim, b1,
                 b2, d, rx_o, rx_d, ry_o, ry_d, pixel):  # fmt: skip
    method = int(info[b, 10])
    if method == 0 or info[b, 3] != BUMP_HEIGHT:
        return _bump_surface(texels, info, tangents, b, ns, dpdu, dpdv, u, v, prim, b1,
                             b2)  # fmt: skip
    dpdx, dpdy, dudx, dudy, dvdx, dvdy = hit_differentials(
        p, ns, d, rx_o, rx_d, ry_o, ry_d, dpdu, dpdv
    )
    if dudx == 0.0 and dudy == 0.0 and dvdx == 0.0 and dvdy == 0.0:
        return _bump_surface(texels, info, tangents, b, ns, dpdu, dpdv, u, v, prim, b1,
                             b2)  # fmt: skip
    off, wid, hgt, filt, su, sv, tu, tv = _bump_map(info, b, u, v)
    if method == 1:
        h0, _, _ = height_texels_uv(texels, off, wid, hgt, tu, tv, filt)
        hx, _, _ = height_texels_uv(
            texels, off, wid, hgt, tu + su * dudx, tv + sv * dvdx, filt
        )
        hy, _, _ = height_texels_uv(
            texels, off, wid, hgt, tu + su * dudy, tv + sv * dvdy, filt
        )
        beta_s = hx - h0
        beta_t = hy - h0
    else:
        q = quad_uv(tu, tv, su * dudx, sv * dvdx, su * dudy, sv * dvdy,
                    pixel % width, pixel // width)  # fmt: skip
        h00, _, _ = height_texels_uv(texels, off, wid, hgt, q[0], q[1], filt)
        h10, _, _ = height_texels_uv(texels, off, wid, hgt, q[2], q[3], filt)
        h01, _, _ = height_texels_uv(texels, off, wid, hgt, q[4], q[5], filt)
        h11, _, _ = height_texels_uv(texels, off, wid, hgt, q[6], q[7], filt)
        mode = QUAD_FINE if method == 2 else QUAD_COARSE
        beta_s, beta_t = quad_derivatives(h00, h10, h01, h11, q[8], q[9], mode)
    k = info[b, 5]
    return perturb_normal(ns, surface_gradient(ns, dpdx, dpdy, k * beta_s, k * beta_t))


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


def max_depth_option(max_depth: int) -> float:
    """``max_depth`` (Mitsuba convention, -1 = no limit) as the kernel reads it."""
    if max_depth == 0 or max_depth < -1:
        raise ValueError("max_depth must be -1 (no limit) or >= 1")
    return float(max_depth if max_depth > 0 else 2**31 - 1)


def no_options(**_: object) -> np.ndarray:
    """The options row of an integrator that has none."""
    return np.zeros(8)
