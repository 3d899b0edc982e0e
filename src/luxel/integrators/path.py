"""``path``: unidirectional path tracing with NEE, MIS and Russian roulette.

Solves the rendering equation (Kajiya 1986) by extending one path per camera sample. At
each non-delta vertex a light is sampled (``nee.sample_direct``) and the BSDF is sampled
to continue; emission found by the BSDF sample is MIS-weighted against the light-sampling
pdf, so each light path is counted once with the power heuristic (Veach 1997, 9.2.4;
pbrt-v4 13.4). After ``rr_depth`` segments, Russian roulette ends the path with
probability ``1 - min(0.95, max(beta) * eta_scale)``, ``eta_scale`` undoing the
1 / eta'^2 of refractions (``bounce.roulette``), dividing survivors by the survival
probability so the estimator stays unbiased.

Options
-------
max_depth : int, default -1
    Longest path, counted in segments from the camera as in Mitsuba 3: 1 shows emitters
    only, 2 direct light, -1 no limit. (pbrt's ``maxdepth`` is this minus one.)
rr_depth : int, default 5
    Segments before Russian roulette starts.
min_depth : int, default 1
    Shortest path counted, in segments: light carried by fewer segments is left out.
    3 drops emission seen directly and direct light (an *indirect-only* image, as the
    irradiance-cache measurements compare); 1 counts everything.

Sample dimensions per bounce (``bounce_dim(k)`` onward): +0 light choice, +1..2 point on
the light, +3 lobe choice, +4..5 BSDF direction, +6 roulette.
"""

from __future__ import annotations

import numpy as np

from luxel.accel.traverse import intersect_closest
from luxel.integrators.bounce import bsdf_bounce, roulette
from luxel.integrators.common import (
    bounce_dim,
    is_black,
    spawn_origin,
)
from luxel.integrators.nee import emitter_mis_weight, env_mis_weight, sample_direct
from luxel.integrators.options import Option, Options, at_least, depth_limit
from luxel.integrators.surface import surface_step
from luxel.lights import area_Le, env_Le
from luxel.materials import bsdf_is_delta
from luxel.samplers import sample_1d
from luxel.shapes.interaction import surface_interaction
from luxel.util.jit import device
from luxel.util.vecmath import neg

TAG = 5
OPTIONS = Options(
    depth_limit("max_depth", "longest path in segments (Mitsuba convention)"),
    Option("rr_depth", int, 5, "segments before Russian roulette starts",
           check=at_least(1), panel=(1, 32)),
    Option("min_depth", int, 1, "shortest path counted in segments (3 = indirect only)",
           check=at_least(1), panel=(1, 8)),
    integrator="path",
)  # fmt: skip
MAX_DEPTH = OPTIONS.offset("max_depth")
RR_DEPTH = OPTIONS.offset("rr_depth")
MIN_DEPTH = OPTIONS.offset("min_depth")


def furnace(albedo: float, Le: float, radius: float) -> float:
    """This integrator's value at every pixel of the furnace, a closed sphere of
    ``radius`` with Lambertian walls of ``albedo`` that emit ``Le``, seen from its
    centre (``None``: not one number). Here: L = Le + a L."""
    del radius
    return Le / (1.0 - albedo)


@device(inline="always")
def li(scene, opts, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp):
    L, _ = trace(scene, int(opts[MAX_DEPTH]), int(opts[RR_DEPTH]), int(opts[MIN_DEPTH]),
                 o, d, skind, seed, pixel, index, spp)  # fmt: skip
    return L


@device(inline="always")
def trace(scene, max_depth, rr_depth, min_depth, o, d, skind, seed, pixel, index, spp):
    """Radiance arriving at ``o`` from direction ``d`` and the distance to the first hit
    (``inf`` if the ray escapes).

    Light carried by fewer than ``min_depth`` segments is left out: ``min_depth = 2``
    gives the light *reflected* at the first hit (its emission left out), which is what
    ``irradiance_cache``'s gathers need for all bounces at once.
    """
    # ---- Path state carried from bounce to bounce ------------------------------------
    L = (0.0, 0.0, 0.0)  # radiance gathered so far
    t_first = np.inf  # distance to the first hit
    beta = (1.0, 1.0, 1.0)  # path throughput weight f cos / pdf
    eta_scale = 1.0  # product of eta'^2 over the refractions so far, for roulette
    specular = True  # last scattering was a delta lobe (or the camera)
    prev_pdf = 0.0  # BSDF pdf of the last direction, for MIS
    prev_p = o  # the vertex the current ray left from
    prev_n = (0.0, 0.0, 0.0)  # its geometric normal (light selection at prev_p)
    depth = 0  # segments traced so far
    while True:
        t, prim, b1, b2 = intersect_closest(scene, o, d, 0.0, np.inf)
        # ---- Escaped: environment light ---------------------------------------------
        if prim < 0:
            Le = env_Le(scene, d)
            if depth + 1 >= min_depth and not is_black(Le):
                w = (
                    1.0
                    if specular
                    else env_mis_weight(scene, prev_p, prev_n, d, prev_pdf)
                )
                L = (
                    L[0] + beta[0] * Le[0] * w,
                    L[1] + beta[1] * Le[1] * w,
                    L[2] + beta[2] * Le[2] * w,
                )
            break
        p, ng, ns, u, v, dpdu, dpdv, shape = surface_interaction(
            scene, scene.shape_flags, o, d, t, prim, b1, b2
        )
        depth += 1
        if depth == 1:
            t_first = t
        # ---- Emission found by the camera or a BSDF sample --------------------------
        light = scene.shape_light[shape]
        if light >= 0 and depth >= min_depth:
            Le = area_Le(scene, light, ng, neg(d))
            if not is_black(Le):
                if specular:
                    w = 1.0
                else:
                    w = emitter_mis_weight(
                        scene, light, prev_p, prev_n, d, t, ng, prev_pdf
                    )
                L = (
                    L[0] + beta[0] * Le[0] * w,
                    L[1] + beta[1] * Le[1] * w,
                    L[2] + beta[2] * Le[2] * w,
                )
        if depth >= max_depth:
            break
        # Bumps by the surface method at every vertex; the screen-space methods (for
        # comparing them, `direct` and `normal`) stay out of this kernel, whose cold
        # compile they made ~10 s longer.
        bsdf, ns, s, tt, wo = surface_step(scene, shape, d, ns, dpdu, dpdv, u, v, prim,
                                           b1, b2)  # fmt: skip
        dim = bounce_dim(depth - 1)
        # ---- Light sampling ---------------------------------------------------------
        if depth + 1 >= min_depth and not bsdf_is_delta(bsdf):
            Ld = sample_direct(scene, p, ng, wo, s, tt, ns, bsdf, skind, seed, pixel,
                               index, spp, dim)  # fmt: skip
            L = (L[0] + beta[0] * Ld[0], L[1] + beta[1] * Ld[1], L[2] + beta[2] * Ld[2])
        # ---- BSDF sampling ----------------------------------------------------------
        wi, beta, pdf, specular, eta2 = bsdf_bounce(bsdf, wo, s, tt, ns, ng, d, beta,
                                                    skind, seed, pixel, index, dim,
                                                    spp)  # fmt: skip
        eta_scale *= eta2
        if pdf == 0.0:
            break
        prev_pdf = pdf
        prev_p = p
        prev_n = ng
        # ---- Russian roulette -------------------------------------------------------
        if depth >= rr_depth:
            u = sample_1d(skind, seed, pixel, index, dim + 6, spp)
            survives, beta = roulette(beta, eta_scale, u)
            if not survives:
                break
        o = spawn_origin(p, ng, wi)
        d = wi
    return L, t_first
