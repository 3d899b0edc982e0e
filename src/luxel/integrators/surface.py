"""The surface step: what every integrator does at a hit before it shades.

pbrt-v4's ``GetBSDF`` in one place: fetch the shape's material, evaluate its textured
parameters at the hit's (u, v), apply its bump, normal or derivative map, build the
shading frame and take ``wo`` into it. Every integrator that shades a surface calls
:func:`surface_step` (or :func:`camera_surface_step` at a camera ray's hit, where the
screen-space bump methods are defined), so a feature added here reaches all of them.

Resolved parameters
    A material's row is copied into a tuple of ``MAT_PARAMS`` floats and each of its
    texture bindings (``SceneData.mat_tex`` / ``tex_bind``) overwrites its parameter's
    cells with the texel at (u, v): three cells take its RGB, one cell the mean of its
    channels. The BSDF functions then read every parameter from one place, textured or
    not.
"""

from __future__ import annotations

from typing import NamedTuple

import numba

from luxel.cameras.differentials import hit_differentials
from luxel.cameras.perspective import WIDTH
from luxel.integrators.common import shading_frame
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials import BSDF
from luxel.materials.mix import AMOUNT, FIRST, MAT_MIX, SECOND
from luxel.textures import bump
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
from luxel.textures.texture import texture_eval
from luxel.util.jit import device
from luxel.util.rng import hash4, hash_combine, hash_to_float
from luxel.util.vecmath import cross, dot, neg, normalize, to_local

__all__ = [
    "Shading",
    "bumped_normal",
    "bumped_normal_at_camera_hit",
    "camera_surface_step",
    "choose_material",
    "material_bsdf",
    "surface_step",
]

if MAT_PARAMS != 16:  # _row_tuple spells the cells out
    raise ImportError("material_bsdf assumes rows of 16 cells")

if numba.config.DISABLE_JIT:

    def _set(params, k, x):
        return params[:k] + (x,) + params[k + 1 :]

else:
    from numba.cpython.unsafe.tuple import tuple_setitem as _set


class Shading(NamedTuple):
    """What the surface step gives an integrator."""

    bsdf: BSDF  # the material at the hit, parameters resolved
    ns: tuple  # shading normal after the bump
    s: tuple  # shading frame tangent (follows dp/du)
    t: tuple  # shading frame bitangent
    wo: tuple  # direction to the viewer, in the frame


@device
def _row_tuple(row):
    return (row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7],
            row[8], row[9], row[10], row[11], row[12], row[13], row[14],
            row[15])  # fmt: skip


@device
def material_bsdf(scene, mat, u, v):
    """Material ``mat`` at (u, v): its tag and row with every texture applied."""
    params = _row_tuple(scene.mat_params[mat])
    for k in range(scene.mat_tex[mat], scene.mat_tex[mat + 1]):
        tex = scene.tex_bind[k, 0]
        off = scene.tex_bind[k, 1]
        c = texture_eval(scene, tex, u, v)
        if scene.tex_bind[k, 2] == 3:
            params = _set(params, off, c[0])
            params = _set(params, off + 1, c[1])
            params = _set(params, off + 2, c[2])
        else:
            params = _set(params, off, (c[0] + c[1] + c[2]) / 3.0)
    return BSDF(scene.plugins, scene.mat_tag[mat], params)


#: Nested mixes followed before giving up (a cycle is refused when the scene compiles).
MAX_MIX_DEPTH = 16


@device
def choose_material(scene, mat, u, v, prim, b1, b2, d):
    """The material that shades this hit: ``mat``, or, for a ``mix``, one of its two
    materials (again and again for nested mixes), the second with probability
    ``amount``, by a hash of the hit (primitive and barycentrics) and the ray's
    direction, as pbrt-v4's ``MixMaterial::ChooseMaterial`` hashes the point and wo:
    the same choice for the same ray, whichever integrator asks."""
    for _ in range(MAX_MIX_DEPTH):
        if scene.mat_tag[mat] != MAT_MIX:
            return mat
        row = material_bsdf(scene, mat, u, v).params
        amount = row[AMOUNT]
        if amount <= 0.0:
            mat = int(row[FIRST])
        elif amount >= 1.0:
            mat = int(row[SECOND])
        else:
            h = hash4(prim, int(b1 * 16777216.0), int(b2 * 16777216.0), mat)
            h = hash_combine(hash_combine(h, int((d[0] + 2.0) * 4194304.0)),
                             int((d[1] + 2.0) * 4194304.0))  # fmt: skip
            h = hash_combine(h, int((d[2] + 2.0) * 4194304.0))
            mat = int(row[SECOND]) if hash_to_float(h) < amount else int(row[FIRST])
    return mat


@device
def surface_step(scene, shape, d, ns, dpdu, dpdv, u, v, prim, b1, b2):
    """The surface step at a hit of ray direction ``d`` on ``shape``: a
    :class:`Shading`. Bump maps use the surface method (exact derivatives along the
    surface's parameters), defined at every vertex of a path."""
    mat = choose_material(scene, scene.shape_material[shape], u, v, prim, b1, b2, d)
    bsdf = material_bsdf(scene, mat, u, v)
    ns = bumped_normal(scene, mat, ns, dpdu, dpdv, u, v, prim, b1, b2)
    s, t = shading_frame(ns, dpdu)
    return Shading(bsdf, ns, s, t, to_local(neg(d), s, t, ns))


@device
def camera_surface_step(scene, shape, p, d, ns, dpdu, dpdv, u, v, prim, b1, b2, rx_o,
                        rx_d, ry_o, ry_d, pixel):  # fmt: skip
    """:func:`surface_step` at a camera ray's hit, where a height map's screen-space
    bump method (``bump_method``) applies, through the ray differentials."""
    mat = choose_material(scene, scene.shape_material[shape], u, v, prim, b1, b2, d)
    bsdf = material_bsdf(scene, mat, u, v)
    ns = bumped_normal_at_camera_hit(scene, mat, p, ns, dpdu, dpdv, u, v, prim, b1, b2,
                                     d, rx_o, rx_d, ry_o, ry_d, pixel)  # fmt: skip
    s, t = shading_frame(ns, dpdu)
    return Shading(bsdf, ns, s, t, to_local(neg(d), s, t, ns))


# ---- Bump, normal and derivative maps ------------------------------------------------


@device
def _bump_map(info, b, u, v):
    """Row ``b`` of ``bump_info``: offset, size, filter, uv scale and the mapped uv."""
    su = info[b, bump.UV_SCALE]
    sv = info[b, bump.UV_SCALE + 1]
    return (int(info[b, bump.OFFSET]), int(info[b, bump.WIDTH]),
            int(info[b, bump.HEIGHT]), int(info[b, bump.FILTER]), su, sv,
            su * u + info[b, bump.UV_OFFSET],
            sv * v + info[b, bump.UV_OFFSET + 1])  # fmt: skip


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
    if info[b, bump.SOURCE] == BUMP_NORMAL:
        x, y, z = normal_texels_uv(texels, off, wid, hgt, tu, tv)
        t, sign = _hit_tangent(tangents, prim, b1, b2, ns, dpdu, dpdv)
        # The map's scale on x and y (glTF normalTexture.scale); a mirroring uv
        # mapping mirrors them too.
        k = info[b, bump.SCALE]
        x *= k if su >= 0.0 else -k
        y *= k if sv >= 0.0 else -k
        return perturb_normal(ns, normal_map_gradient(ns, t, sign, x, y, z))
    if info[b, bump.SOURCE] == BUMP_HEIGHT:
        _, dhdu, dhdv = height_texels_uv(texels, off, wid, hgt, tu, tv, filt)
    else:
        dhdu, dhdv = derivative_texels_uv(texels, off, wid, hgt, tu, tv)
    # The uv mapping scales the derivatives: d/du = su d/dtu (chain rule).
    k = info[b, bump.SCALE]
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
    method = int(info[b, bump.METHOD])
    if method == bump.METHOD_SURFACE or info[b, bump.SOURCE] != BUMP_HEIGHT:
        return _bump_surface(texels, info, tangents, b, ns, dpdu, dpdv, u, v, prim, b1,
                             b2)  # fmt: skip
    dpdx, dpdy, dudx, dudy, dvdx, dvdy = hit_differentials(
        p, ns, d, rx_o, rx_d, ry_o, ry_d, dpdu, dpdv
    )
    if dudx == 0.0 and dudy == 0.0 and dvdx == 0.0 and dvdy == 0.0:
        return _bump_surface(texels, info, tangents, b, ns, dpdu, dpdv, u, v, prim, b1,
                             b2)  # fmt: skip
    off, wid, hgt, filt, su, sv, tu, tv = _bump_map(info, b, u, v)
    if method == bump.METHOD_SAMPLES:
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
        mode = QUAD_FINE if method == bump.METHOD_QUAD_FINE else QUAD_COARSE
        beta_s, beta_t = quad_derivatives(h00, h10, h01, h11, q[8], q[9], mode)
    k = info[b, bump.SCALE]
    return perturb_normal(ns, surface_gradient(ns, dpdx, dpdy, k * beta_s, k * beta_t))
