"""``randomwalk``: the plain reference path tracer that ``path`` is checked against.

Deliberately simple, after pbrt-v4's ``RandomWalkIntegrator``: no light sampling, no MIS,
no Russian roulette. At a non-delta surface the next direction is uniform on the sphere
(estimator f |cos| / (1 / 4 pi)), so it shares no sampling code with ``path`` and does not
depend on ``bsdf_sample``; only delta surfaces use the BSDF's own sample. Emission counts
when a path hits it. It converges to the same image as ``path`` much more slowly, and it
cannot see point lights (no path hits them).

Options
-------
max_depth : int, default -1
    Longest path in segments, as for ``path``.
"""

from __future__ import annotations

import math

import numpy as np

from luxel.accel.traverse import intersect_closest
from luxel.integrators.common import (
    bounce_dim,
    is_black,
    spawn_origin,
)
from luxel.integrators.options import Options, depth_limit
from luxel.integrators.surface import surface_step
from luxel.lights import area_Le, env_Le
from luxel.materials import bsdf_eval, bsdf_is_delta, bsdf_sample
from luxel.samplers import sample_1d, sample_2d
from luxel.shapes.interaction import surface_interaction
from luxel.util.jit import device
from luxel.util.sampling import sample_uniform_sphere
from luxel.util.vecmath import neg, to_world

TAG = 6
OPTIONS = Options(
    depth_limit("max_depth", "longest path in segments (Mitsuba convention)"),
    integrator="randomwalk",
)  # fmt: skip
MAX_DEPTH = OPTIONS.offset("max_depth")

FOUR_PI = 4.0 * math.pi


def furnace(albedo: float, Le: float, radius: float) -> float:
    """This integrator's value at every pixel of the furnace, a closed sphere of
    ``radius`` with Lambertian walls of ``albedo`` that emit ``Le``, seen from its
    centre (``None``: not one number). Here: L = Le + a L."""
    del radius
    return Le / (1.0 - albedo)


@device(inline="always")
def li(scene, opts, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp):
    max_depth = int(opts[MAX_DEPTH])
    L = (0.0, 0.0, 0.0)
    beta = (1.0, 1.0, 1.0)
    depth = 0
    while True:
        t, prim, b1, b2 = intersect_closest(scene, o, d, 0.0, np.inf)
        if prim < 0:
            Le = env_Le(scene, d)
            L = (L[0] + beta[0] * Le[0], L[1] + beta[1] * Le[1], L[2] + beta[2] * Le[2])
            break
        p, ng, ns, u, v, dpdu, dpdv, shape = surface_interaction(
            scene, scene.shape_flags, o, d, t, prim, b1, b2
        )
        depth += 1
        light = scene.shape_light[shape]
        if light >= 0:
            Le = area_Le(scene, light, ng, neg(d))
            L = (L[0] + beta[0] * Le[0], L[1] + beta[1] * Le[1], L[2] + beta[2] * Le[2])
        if depth >= max_depth:
            break
        bsdf, ns, s, tt, wo = surface_step(scene, shape, d, ns, dpdu, dpdv, u, v, prim,
                                           b1, b2)  # fmt: skip
        dim = bounce_dim(depth - 1)
        u1, u2 = sample_2d(skind, seed, pixel, index, dim + 4, spp)
        if bsdf_is_delta(bsdf):
            uc = sample_1d(skind, seed, pixel, index, dim + 3, spp)
            wi_local, f, pdf, is_delta = bsdf_sample(bsdf, wo, uc, u1, u2)
            if pdf == 0.0:
                break
            k = abs(wi_local[2]) / pdf
        else:
            wi_local = sample_uniform_sphere(u1, u2)
            f = bsdf_eval(bsdf, wo, wi_local)
            k = abs(wi_local[2]) * FOUR_PI
        if is_black(f):
            break
        beta = (beta[0] * f[0] * k, beta[1] * f[1] * k, beta[2] * f[2] * k)
        wi = to_world(wi_local, s, tt, ns)
        o = spawn_origin(p, ng, wi)
        d = wi
    return L
