"""``direct``: direct illumination by next-event estimation and BSDF sampling, with MIS.

At the first visible surface, one light sample and one BSDF sample are combined with the
power heuristic (Veach 1997, eq. 9.13); emission seen directly by the camera is added.
Specular (delta) surfaces are not followed: they show only what their one BSDF sample
hits, if it is an emitter.

Options: none.
"""

from __future__ import annotations

import numpy as np

from luxel.accel.traverse import intersect_closest
from luxel.integrators.common import bounce_dim, is_black, spawn_origin
from luxel.integrators.nee import emitter_mis_weight, env_mis_weight, sample_direct
from luxel.integrators.options import Options
from luxel.integrators.surface import camera_surface_step
from luxel.lights import area_Le, env_Le
from luxel.materials import bsdf_is_delta, bsdf_sample
from luxel.samplers import sample_1d, sample_2d
from luxel.shapes.interaction import surface_interaction
from luxel.util.jit import device
from luxel.util.vecmath import neg, to_world

TAG = 4
OPTIONS = Options(integrator="direct")


def furnace(albedo: float, Le: float, radius: float) -> float:
    """This integrator's value at every pixel of the furnace, a closed sphere of
    ``radius`` with Lambertian walls of ``albedo`` that emit ``Le``, seen from its
    centre (``None``: not one number). Here: emission plus one bounce of it."""
    del radius
    return Le * (1.0 + albedo)


@device(inline="always")
def li(scene, opts, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp):
    t, prim, b1, b2 = intersect_closest(scene, o, d, 0.0, np.inf)
    if prim < 0:
        return env_Le(scene, d)
    p, ng, ns, u, v, dpdu, dpdv, shape = surface_interaction(
        scene, scene.shape_flags, o, d, t, prim, b1, b2
    )
    L = (0.0, 0.0, 0.0)
    light = scene.shape_light[shape]
    if light >= 0:
        L = area_Le(scene, light, ng, neg(d))
    bsdf, ns, s, tt, wo = camera_surface_step(scene, shape, p, d, ns, dpdu, dpdv, u, v,
                                              prim, b1, b2, rx_o, rx_d, ry_o, ry_d,
                                              pixel)  # fmt: skip
    dim = bounce_dim(0)
    # ---- Light sampling ------------------------------------------------------------
    if not bsdf_is_delta(bsdf):
        Ld = sample_direct(scene, p, ng, wo, s, tt, ns, bsdf, skind, seed, pixel, index,
                           spp, dim)  # fmt: skip
        L = (L[0] + Ld[0], L[1] + Ld[1], L[2] + Ld[2])
    # ---- BSDF sampling -------------------------------------------------------------
    uc = sample_1d(skind, seed, pixel, index, dim + 3, spp)
    u1, u2 = sample_2d(skind, seed, pixel, index, dim + 4, spp)
    wi_local, f, pdf, is_delta = bsdf_sample(bsdf, wo, uc, u1, u2)
    if pdf == 0.0 or is_black(f):
        return L
    wi = to_world(wi_local, s, tt, ns)
    k = abs(wi_local[2]) / pdf
    beta = (f[0] * k, f[1] * k, f[2] * k)
    origin = spawn_origin(p, ng, wi)
    t2, prim2, c1, c2 = intersect_closest(scene, origin, wi, 0.0, np.inf)
    if prim2 < 0:
        Le = env_Le(scene, wi)
        w = 1.0 if is_delta else env_mis_weight(scene, p, ng, wi, pdf)
    else:
        p2, ng2, ns2, u2_, v2_, dpdu2, dpdv2, shape2 = surface_interaction(
            scene, scene.shape_flags, origin, wi, t2, prim2, c1, c2
        )
        light2 = scene.shape_light[shape2]
        if light2 < 0:
            return L
        Le = area_Le(scene, light2, ng2, neg(wi))
        w = (
            1.0
            if is_delta
            else emitter_mis_weight(scene, light2, p, ng, wi, t2, ng2, pdf)
        )
    return (
        L[0] + beta[0] * Le[0] * w,
        L[1] + beta[1] * Le[1] * w,
        L[2] + beta[2] * Le[2] * w,
    )
