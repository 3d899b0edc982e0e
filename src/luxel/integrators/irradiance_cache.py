"""``irradiance_cache``: Ward's irradiance caching with irradiance gradients.

Indirect diffuse light varies slowly over a surface (Ward, Rubinstein & Clear 1988), so it
is computed accurately at a sparse set of *records* and interpolated in between. A record
is a stratified, cosine-weighted gather of ``M x N`` rays; from the same rays come its
rotational and translational gradients (Ward & Heckbert 1992, with the corrected
translational coefficient of Krivanek et al. 2005 / Krivanek & Gautron 2009), which make
the interpolation first-order accurate. The records live in
:mod:`luxel.integrators.irradiance_records` (record arrays and their octree).

What the final render computes (``li``)
    Direct light by light sampling with MIS as in ``path`` (the BSDF half is one extra
    ray that only collects emission). At a diffuse (``diffuse`` material) vertex the
    indirect term is ``albedo / pi * E_cache``; mirror, glass and glossy surfaces
    continue the path and look the cache up at the next diffuse vertex. A lookup that
    finds no record (a *miss*) continues the path by BSDF sampling as ``path`` does,
    so the image stays unbiased-looking and, above all, deterministic: the final render
    never adds records, the cache is frozen before it starts.

How the cache is built (``prepare``), deterministically
    1. Pre-pass: the centre ray of every ``prepass``-th pixel (following mirrors and
       glass) finds its first diffuse point; all of them become records, computed in
       parallel (one kernel launch), and are inserted in pixel order.
    2. Refinement: the same at half the spacing, down to every pixel, but only where
       the cache built so far has no record (a miss).
    3. Bounces. With ``max_bounces = 0`` (the default) every gather ray is the start of
       a path traced on (``path.trace``: NEE, MIS, Russian roulette), so a record holds
       the light of all bounces in one gather, unbiased (Mitsuba 0.6's ``irrcache``
       gathers through its nested path tracer the same way). Then, ``regathers``
       (default 0) times, every record is gathered again with the cache looked up at
       its rays' diffuse hits (a hit the cache misses is traced on as a path): each
       regathered record averages the noise of the many records its rays reach, which
       smooths the cache for far less than more path-traced rays would cost (it is
       Radiance's ``-ab 2`` with an unbiased first level). With ``max_bounces > 1``,
       generations instead: every record is gathered again with the previous
       generation's cache looked up at the gather rays' diffuse hits (the ``-ab``
       bounces of Radiance); gather hits that missed become new records (deduplicated
       on a coarse grid in a fixed order). Each generation is a full regather, and a
       scene lit through many bounces (veach-ajar) stays dark at any affordable count.
    Every record's random numbers come from (seed, its pixel or candidate number, its
    pass), and records are inserted between launches in a fixed order, so the cache,
    and hence the image, is the same for any thread count.

Radii (Krivanek & Gautron 2009, section 2.3; Tabellion & Lamorlette 2004)
    ``R0 = harmonic mean distance``, limited by the gradient ``R0 <= E / |grad_t|``
    (per channel, ``gradient_limit``); neighbour clamping ``R_i <= R_j + |p_i - p_j|``
    over all records (``neighbour_clamp``); the influence radius ``a R`` is then clamped
    to ``[min_px, max_px]`` pixel footprints (from the camera ray differentials) and to
    ``[min_radius, max_radius]`` times the scene's diagonal.

Options
-------
a : float, default 0.15
    Accuracy (Ward's ``a``; Radiance's ``-aa``): smaller is more records and accuracy.
m : int, default 16
    Gather elevation strata (M); ``n`` (default 32) azimuth strata (N): M x N rays.
min_px, max_px : float, default 3, 20
    Influence radius bounds in pixel footprints (0 and inf switch the clamp off).
min_radius, max_radius : float, default 0, 0.25
    Influence radius bounds as fractions of the scene's bounding-box diagonal.
gradients : bool, default True
    Extrapolate with the rotational and translational gradients.
gradient_limit : bool, default True
    Limit radii by ``E / |grad_t|`` (Krivanek et al. 2005).
neighbour_clamp : bool, default True
    Triangle-inequality clamping of radii (Krivanek et al. 2006).
prepass : int, default 16
    Pixel spacing of the first pre-pass grid (a power of two).
max_bounces : int, default 0
    Bounces in the cache's gathers: 0 = all, each gather ray continued as a path
    (``max_depth``, ``rr_depth``); 1 = the gathered radiance is the direct light at the
    hit (single bounce); more adds recursive cache lookups at the hits (generations).
min_depth : int, default 1
    Shortest path counted in the final render, in segments, as in ``path``: 3 leaves
    out direct light and emission seen directly (an indirect-only image).
regathers : int, default 0
    With ``max_bounces = 0``: regathers with cache lookups at the hits (step 3 below);
    0 keeps the path-traced gathers as they are.
gather_error : float, default 0.05
    Adaptive gathers: a record whose estimated relative standard error (luminance,
    from neighbouring cells) exceeds this gets another round of ``M x N`` rays, up to
    ``gather_rounds`` (default 8) rounds; 0 = always one round. Scenes lit through many
    noisy bounces (veach-ajar) need several rounds to be free of blotches.
weight : str, default "ward"
    ``"ward"`` (Ward 1988 with the K&G offset) or ``"tabellion"`` (T&L 2004).
max_depth : int, default -1
    Longest path of the final render (Mitsuba convention, -1 = no limit).
rr_depth : int, default 5
    Segments before Russian roulette in the final render's fallback paths.

Persistence and diagnostics
    ``luxel render --cache-file F`` (``render(cache_file=F)``) saves the records to
    ``F`` (npz, with a JSON header holding a hash of the scene and the parameters) and
    reuses them when a later render's scene and parameters match; a mismatched or
    unreadable file is refused with a one-line :class:`LuxelError`. Statistics land in
    ``image.metadata["prepare"]``; :func:`diagnostic_image` draws record positions and a
    heat map of radii over an image (see ``docs/irradiance-cache.md``).

Sample dimensions: the final render uses ``bounce_dim(k)`` like ``path``; the cache's
gathers use the independent sampler with their own seed, 8 dimensions per gather ray.
"""

from __future__ import annotations

import hashlib
import json
import math
import time
from pathlib import Path
from typing import Any

import numba
import numpy as np

from luxel.accel.traverse import intersect_closest
from luxel.cameras.differentials import hit_differentials
from luxel.cameras.perspective import camera_resolution, generate_ray
from luxel.errors import LuxelError
from luxel.integrators.bounce import bsdf_bounce, roulette
from luxel.integrators.common import (
    bounce_dim,
    is_black,
    spawn_origin,
)
from luxel.integrators.irradiance_records import (
    WEIGHT_TABELLION,
    WEIGHT_WARD,
    Records,
    cell_range,
    interpolate,
    octree_arrays,
    record_weight,
)
from luxel.integrators.nee import (
    emitter_mis_weight,
    env_mis_weight,
    light_sample,
    sample_direct,
)
from luxel.integrators.options import (
    Choice,
    Option,
    Options,
    at_least,
    depth_limit,
    ordered,
    power_of_two,
    within,
)
from luxel.integrators.path import trace
from luxel.integrators.prepare import PrepareContext
from luxel.integrators.surface import surface_step
from luxel.kernel.borrow import borrow
from luxel.kernel.scene_data import SceneData, content_fields
from luxel.lights import area_Le, env_Le
from luxel.materials import bsdf_base, bsdf_is_delta, bsdf_is_lambertian, bsdf_sample
from luxel.samplers import sample_1d, sample_2d
from luxel.shapes.interaction import surface_interaction
from luxel.util.atomic import atomic_path
from luxel.util.jit import device, kernel
from luxel.util.vecmath import (
    coordinate_system,
    cross,
    face_forward,
    length,
    neg,
    to_world,
)

__all__ = [
    "TAG",
    "OPTIONS",
    "li",
    "prepare",
    "build_cache",
    "compute_records",
    "probe_pixels",
    "diagnostic_image",
    "FORMAT_VERSION",
]

TAG = 7
FORMAT_VERSION = 1

OPTIONS = Options(
    Option("a", float, 0.15, "accuracy (Ward's a): smaller = more records",
           check=within(0.0, 2.0, open_lo=True)),
    Option("m", int, 16, "gather elevation strata M", check=at_least(2)),
    Option("n", int, 32, "gather azimuth strata N", check=at_least(3)),
    Option("min_px", float, 3.0, "smallest influence radius in pixel footprints",
           check=at_least(0.0)),
    Option("max_px", float, 20.0, "largest influence radius in pixel footprints",
           check=at_least(0.0)),
    Option("min_radius", float, 0.0, "smallest influence radius / scene diagonal",
           check=at_least(0.0)),
    Option("max_radius", float, 0.25, "largest influence radius / scene diagonal",
           check=at_least(0.0)),
    Option("gradients", bool, True,
           "extrapolate with rotational + translational gradients"),
    Option("gradient_limit", bool, True, "limit radii by E / |grad_t|"),
    Option("neighbour_clamp", bool, True, "triangle-inequality clamping of radii"),
    Option("prepass", int, 16, "pixel spacing of the first pre-pass grid",
           check=power_of_two()),
    Option("max_bounces", int, 0,
           "bounces in the gathers: 0 = all (path-traced), 1 = single, >1 = cached",
           check=at_least(0, "0 = all bounces")),
    Option("weight", Choice(ward=WEIGHT_WARD, tabellion=WEIGHT_TABELLION), "ward",
           "interpolation weight: Ward 1988 or Tabellion & Lamorlette 2004"),
    depth_limit("max_depth", "longest path of the final render in segments"),
    Option("rr_depth", int, 5, "segments before Russian roulette (fallback paths)",
           check=at_least(1)),
    Option("min_depth", int, 1, "shortest path counted in segments (3 = indirect only)",
           check=at_least(1)),
    Option("gather_error", float, 0.05, "relative std error a record's gather aims for",
           check=at_least(0.0, "0 = one round of M x N rays")),
    Option("gather_rounds", int, 8, "most rounds of M x N rays per record (adaptive)",
           check=at_least(1)),
    Option("regathers", int, 0,
           "max_bounces=0: regathers with lookups at the gather hits",
           check=at_least(0)),
    integrator="irradiance_cache",
    constraints=(ordered("min_px", "max_px"), ordered("min_radius", "max_radius")),
)  # fmt: skip

# Row offsets of the options, under the short names the builder and ``li`` use.
_A, _M, _N = OPTIONS.offset("a"), OPTIONS.offset("m"), OPTIONS.offset("n")
_MIN_PX, _MAX_PX = OPTIONS.offset("min_px"), OPTIONS.offset("max_px")
_MIN_R, _MAX_R = OPTIONS.offset("min_radius"), OPTIONS.offset("max_radius")
_GRAD, _GLIMIT = OPTIONS.offset("gradients"), OPTIONS.offset("gradient_limit")
_NCLAMP, _PREPASS = OPTIONS.offset("neighbour_clamp"), OPTIONS.offset("prepass")
_BOUNCES, _WEIGHT = OPTIONS.offset("max_bounces"), OPTIONS.offset("weight")
_MAX_DEPTH, _RR_DEPTH = OPTIONS.offset("max_depth"), OPTIONS.offset("rr_depth")
_MIN_DEPTH, _GATHER_ERROR = OPTIONS.offset("min_depth"), OPTIONS.offset("gather_error")
_GATHER_ROUNDS, _REGATHERS = OPTIONS.offset("gather_rounds"), OPTIONS.offset("regathers")

#: Seed offset of the cache's own random numbers (distinct from the render's streams).
_CACHE_SEED = 0x1CAC4E
#: Sampler of the gathers: independent (the M x N strata do the stratifying).
_GATHER_SAMPLER = 0
#: Stream offset between adaptive gather rounds (pass ids stay far below it).
_ROUND_STRIDE = 1 << 20
#: Seed offset of the paths traced on from gather rays (``max_bounces = 0``).
_TAIL_SEED = 0x7A11
#: Gather hits that missed the cache kept per record (candidates for new records).
MISSES_KEPT = 16
#: How much farther than in the final render the gathers' own lookups reach.
_SECONDARY_REACH = 2.0
#: Sample dimensions per gather ray: 0-1 jitter in the stratum, 2 light choice, 3-4
#: point on the light.
_DIMS_PER_RAY = 8


# ---- Gather: one record ---------------------------------------------------------------


@device
def _gather_ray(scene, cache, o_p, o_ng, w, emitted, lookups, a, mode, gradients, uc, ul):
    """Radiance arriving at ``o_p`` from direction ``w`` and the hit distance.

    Emission (only when ``emitted``), plus direct light at the hit, plus, when
    ``lookups``, the cache's indirect irradiance times albedo / pi at a diffuse hit.
    Returns ``(L, dist, miss, hit_p, hit_ng, hit_n)``; with ``lookups``, ``miss`` is 1
    when a diffuse hit's lookup found no record and 2 at a hit of another material
    (neither gets an indirect term), else 0.
    """
    zero = (0.0, 0.0, 0.0)
    origin = spawn_origin(o_p, o_ng, w)
    t, prim, b1, b2 = intersect_closest(scene, origin, w, 0.0, np.inf)
    if prim < 0:
        if emitted:
            return env_Le(scene, w), np.inf, 0, zero, zero, zero
        return zero, np.inf, 0, zero, zero, zero
    p, ng, ns, u, v, dpdu, dpdv, shape = surface_interaction(
        scene, scene.shape_flags, origin, w, t, prim, b1, b2
    )
    wo = neg(w)
    L = zero
    light = scene.shape_light[shape]
    if emitted and light >= 0:
        L = area_Le(scene, light, ng, wo)
    bsdf, ns, s, tt, wo_local = surface_step(scene, shape, w, ns, dpdu, dpdv, u, v, prim,
                                             b1, b2)  # fmt: skip
    lambertian = bsdf_is_lambertian(bsdf)
    miss = 2 if lookups and not lambertian else 0
    n_face = face_forward(ns, wo)
    if not bsdf_is_delta(bsdf):
        # Light sampling alone (no MIS): the gather never counts the emission its
        # BSDF would find, the final render's light sampling does.
        Ld = light_sample(scene, p, ng, wo_local, s, tt, ns, bsdf, uc, ul[0], ul[1],
                          False)  # fmt: skip
        L = (L[0] + Ld[0], L[1] + Ld[1], L[2] + Ld[2])
        if lookups and lambertian:
            E, wsum, used = interpolate(cache, p, n_face, a, mode, gradients)
            if wsum > 0.0:
                base = bsdf_base(bsdf)
                k = 1.0 / math.pi
                L = (L[0] + base[0] * k * E[0], L[1] + base[1] * k * E[1],
                     L[2] + base[2] * k * E[2])  # fmt: skip
            else:
                miss = 1
    return L, t, miss, p, face_forward(ng, wo), n_face


@device
def _gather(scene, cache, p, ng, n, M, N, seed, pixel, index, emitted, lookups, a,
            mode, gradients, tail, max_depth, rr_depth, Lbuf, rbuf, out_E, out_gr,
            out_gt, out_var, miss_p, miss_ng, miss_n):  # fmt: skip
    """Compute one record at ``p`` (normal ``n``, geometric normal ``ng``).

    With ``tail`` each gather ray is continued as a path (``path.trace``, at most
    ``max_depth`` segments from ``p``, roulette after ``rr_depth``): all bounces at once;
    with ``tail`` and ``lookups``, only the rays whose hit the cache misses are.

    Writes ``out_E (3,)``, ``out_gr (3, 3)``, ``out_gt (3, 3)``, the estimated variance
    of ``E`` to ``out_var (3,)`` and returns
    ``(r_harmonic, r_min, misses)``; the hits of the first ``misses`` gather rays (in
    ray order, at most ``miss_p.shape[0]``) whose lookup missed the cache are written to
    ``miss_p``, ``miss_ng``, ``miss_n (K, 3)``.
    """
    s, t = coordinate_system(n)
    # ---- Stratified cosine-weighted gather (Ward & Heckbert 1992, section 3) --------
    # Cell (j, k): sin^2 theta uniform in [j/M, (j+1)/M), phi in [2 pi k/N, 2 pi (k+1)/N)
    # so every cell has projected solid angle pi / (M N) and E = pi/(MN) sum L_jk.
    inv_sum = 0.0
    r_min = np.inf
    misses = 0
    for c in range(3):
        out_E[c] = 0.0
        for x in range(3):
            out_gr[c, x] = 0.0
            out_gt[c, x] = 0.0
    for j in range(M):
        for k in range(N):
            ray = j * N + k
            dim = _DIMS_PER_RAY * ray
            u1, u2 = sample_2d(_GATHER_SAMPLER, seed, pixel, index, dim, 1)
            uc = sample_1d(_GATHER_SAMPLER, seed, pixel, index, dim + 2, 1)
            ul = sample_2d(_GATHER_SAMPLER, seed, pixel, index, dim + 3, 1)
            sin2 = (j + u1) / M
            sin_theta = math.sqrt(sin2)
            cos_theta = math.sqrt(max(0.0, 1.0 - sin2))
            phi = 2.0 * math.pi * (k + u2) / N
            cp = math.cos(phi)
            sp = math.sin(phi)
            wl = (sin_theta * cp, sin_theta * sp, cos_theta)
            w = to_world(wl, s, t, n)
            miss = 0
            if lookups or not tail:
                L, dist, miss, hp, hng, hn = _gather_ray(
                    scene, cache, p, ng, w, emitted, lookups, a, mode, gradients, uc, ul
                )
            if tail and (miss != 0 or not lookups):
                # The ray's own stream: (tail seed, record stream, ray) (sample
                # dimensions as in `path`). min_depth 2 leaves the hit's emission to
                # the final render's light sampling unless total irradiance is asked.
                # With lookups, only a hit the cache misses is traced on this way.
                L, dist = trace(
                    scene, max_depth, rr_depth, 1 if emitted else 2,
                    spawn_origin(p, ng, w), w, _GATHER_SAMPLER, seed ^ _TAIL_SEED,
                    pixel, index * (M * N) + ray, 1,
                )  # fmt: skip
            if miss == 1 and misses < miss_p.shape[0]:
                for x in range(3):
                    miss_p[misses, x] = hp[x]
                    miss_ng[misses, x] = hng[x]
                    miss_n[misses, x] = hn[x]
                misses += 1
            Lbuf[ray, 0] = L[0]
            Lbuf[ray, 1] = L[1]
            Lbuf[ray, 2] = L[2]
            rbuf[ray] = dist
            if dist < np.inf:
                inv_sum += 1.0 / dist
                r_min = min(r_min, dist)
            out_E[0] += L[0]
            out_E[1] += L[1]
            out_E[2] += L[2]
            # ---- Rotational gradient (Ward & Heckbert 1992, section 4.1) --------------
            # grad_r = pi/(MN) sum_k v_k sum_j tan(theta_j) L_jk, v_k the tangent
            # direction at azimuth phi_k + pi/2: rotating n by a small angle about axis
            # q changes E by q . grad_r times the angle. tan(theta_j) v_k is replaced
            # by its average over the cell (L taken constant over it): with
            # s = sin^2(theta) uniform in the cell, the integral of tan over s is
            # theta - sin(theta) cos(theta), finite even in the last stratum, where
            # tan at the cell centre under-weights the grazing directions (11 % low on
            # the corner test with M = 16) and the sample's own tan has unbounded
            # variance.
            th0 = math.asin(math.sqrt(j / M))
            th1 = math.asin(math.sqrt((j + 1) / M))
            tan_avg = M * ((th1 - math.sin(th1) * math.cos(th1))
                           - (th0 - math.sin(th0) * math.cos(th0)))  # fmt: skip
            ph0 = 2.0 * math.pi * k / N
            ph1 = 2.0 * math.pi * (k + 1) / N
            v_avg = (N / (2.0 * math.pi)) * (math.cos(ph1) - math.cos(ph0))
            w_avg = (N / (2.0 * math.pi)) * (math.sin(ph1) - math.sin(ph0))
            vk = to_world((v_avg, w_avg, 0.0), s, t, n)
            for c in range(3):
                for x in range(3):
                    out_gr[c, x] += tan_avg * L[c] * vk[x]
    scale = math.pi / (M * N)
    for c in range(3):
        out_E[c] *= scale
        for x in range(3):
            out_gr[c, x] *= scale
    # ---- Translational gradient (Ward & Heckbert 1992, section 4.2, with the cos^2 ---
    # coefficient of Krivanek et al. 2005 / Krivanek & Gautron 2009, section 2.3):
    #   grad_t = sum_k [ u_k 2pi/N sum_{j>=1} sin(th_j-) cos^2(th_j-)
    #                        (L_jk - L_{j-1,k}) / min(r_jk, r_{j-1,k})
    #                  + v_k- sum_j (sin th_j+ - sin th_j-)
    #                        (L_jk - L_{j,k-1}) / min(r_jk, r_{j,k-1}) ]
    # u_k: tangent direction at the cell's central azimuth; v_k-: perpendicular to the
    # boundary phi = 2 pi k / N between cells k-1 and k (phi + pi/2). Each term is the
    # rate at which moving p shifts a cell boundary (the hit seen across it moves by
    # cos(theta) / r in elevation and 1 / (r sin theta) in azimuth) times the
    # projected solid angle it sweeps. Boundaries to escaped rays (r = inf on both
    # sides) do not move.
    for k in range(N):
        phi_c = 2.0 * math.pi * (k + 0.5) / N
        uk = to_world((math.cos(phi_c), math.sin(phi_c), 0.0), s, t, n)
        phi_b = 2.0 * math.pi * k / N
        vkm = to_world((-math.sin(phi_b), math.cos(phi_b), 0.0), s, t, n)
        kp = (k - 1) % N
        for j in range(M):
            sin_minus = math.sqrt(j / M)
            sin_plus = math.sqrt((j + 1) / M)
            here = j * N + k
            if j >= 1:
                below = (j - 1) * N + k
                rmin = min(rbuf[here], rbuf[below])
                if rmin < np.inf:
                    f = 2.0 * math.pi / N * sin_minus * (1.0 - j / M) / rmin
                    for c in range(3):
                        dL = (Lbuf[here, c] - Lbuf[below, c]) * f
                        for x in range(3):
                            out_gt[c, x] += dL * uk[x]
            prev = j * N + kp
            rmin = min(rbuf[here], rbuf[prev])
            if rmin < np.inf:
                f = (sin_plus - sin_minus) / rmin
                for c in range(3):
                    dL = (Lbuf[here, c] - Lbuf[prev, c]) * f
                    for x in range(3):
                        out_gt[c, x] += dL * vkm[x]
    # ---- Variance of E: neighbouring azimuth cells (k, k+1) taken as one stratum ----
    # of two samples, whose variance (L_a - L_b)^2 / 2 stands for both (the estimate
    # Radiance's ambient super-sampling ranks its divisions by): Var(E) ~ scale^2
    # sum over pairs (L_a - L_b)^2. Smooth variation across the pair inflates it a
    # little, so it errs toward more rays. An odd last cell goes unpaired.
    for c in range(3):
        out_var[c] = 0.0
    for j in range(M):
        for k in range(0, N - 1, 2):
            here = j * N + k
            for c in range(3):
                dL = Lbuf[here, c] - Lbuf[here + 1, c]
                out_var[c] += dL * dL
    for c in range(3):
        out_var[c] *= scale * scale
    # Harmonic mean distance (Ward et al. 1988): escaped rays count as infinitely far.
    r_harm = (M * N) / inv_sum if inv_sum > 0.0 else np.inf
    return r_harm, r_min, misses


@kernel
def compute_records(scene, cache, points, gnormals, normals, pixels, indices, seed, M,
                    N, emitted, lookups, a, mode, gradients, tail=False, max_depth=-1,
                    rr_depth=5):  # fmt: skip
    """Gather a record at each of ``points (n, 3)`` (normals ``(n, 3)``), in parallel.

    ``pixels``/``indices (n,) int64`` name each record's random stream. With
    ``emitted`` the gathered radiance includes emission (total irradiance, for tests);
    the integrator caches indirect light only. ``lookups`` adds ``cache`` lookups at
    the gather hits (multi-bounce by generations); ``tail`` instead continues every
    gather ray as a path of at most ``max_depth`` segments (-1: no limit; all bounces).

    Returns ``E (n, 3)``, ``grad_r (n, 3, 3)``, ``grad_t (n, 3, 3)``, ``r_harmonic``,
    ``r_min (n,)``, and per record the first gather hit that missed the cache:
    ``misses (n,) int64`` and their hits ``miss_p``, ``miss_ng``, ``miss_n``
    ``(n, MISSES_KEPT, 3)`` (see ``_gather``), and ``var (n, 3)``, the estimated
    variance of each ``E``.
    """
    n = points.shape[0]
    depth_limit = max_depth if max_depth > 0 else 2**31 - 1
    E = np.zeros((n, 3))
    gr = np.zeros((n, 3, 3))
    gt = np.zeros((n, 3, 3))
    rh = np.zeros(n)
    rm = np.zeros(n)
    miss = np.zeros(n, np.int64)
    miss_p = np.zeros((n, MISSES_KEPT, 3))
    miss_ng = np.zeros((n, MISSES_KEPT, 3))
    miss_n = np.zeros((n, MISSES_KEPT, 3))
    var = np.zeros((n, 3))
    for i in numba.prange(n):
        Lbuf = np.empty((M * N, 3))
        rbuf = np.empty(M * N)
        p = (points[i, 0], points[i, 1], points[i, 2])
        ng = (gnormals[i, 0], gnormals[i, 1], gnormals[i, 2])
        nn = (normals[i, 0], normals[i, 1], normals[i, 2])
        # The scene and cache without reference counting (util.borrow), as in the
        # render kernel: the gathers' paths make the same device calls.
        r_harm, r_min, m = _gather(
            borrow(scene), borrow(cache), p, ng, nn, M, N, seed, pixels[i], indices[i],
            emitted,
            lookups, a, mode, gradients, tail, depth_limit, rr_depth,
            Lbuf, rbuf, E[i], gr[i], gt[i], var[i], miss_p[i], miss_ng[i], miss_n[i],
        )  # fmt: skip
        rh[i] = r_harm
        rm[i] = r_min
        miss[i] = m
    return E, gr, gt, rh, rm, miss, miss_p, miss_ng, miss_n, var


# ---- Pixel probes: where the pre-pass needs records ------------------------------------


@kernel
def probe_pixels(scene_in, cache_in, xs, ys, a, mode, gradients, seed, max_depth):
    """Follow the centre ray of each pixel ``(xs[i], ys[i])`` to its first diffuse point
    (through mirrors and glass) and look the cache up there.

    Returns ``status (n,) int64`` (0: no diffuse point, 1: covered, 2: miss),
    ``p``, ``ng``, ``n (n, 3)``, ``footprint (n,)`` (world size of a pixel there, 0
    after a specular bounce), ``used (n,)`` records in the lookup and
    ``mean_radius (n,)`` (weighted mean influence radius of the records used).
    """
    count = xs.shape[0]
    status = np.zeros(count, np.int64)
    P = np.zeros((count, 3))
    NG = np.zeros((count, 3))
    NS = np.zeros((count, 3))
    fp = np.zeros(count)
    used_out = np.zeros(count, np.int64)
    radius_out = np.zeros(count)
    rec_r = cache_in[5]
    for q in numba.prange(count):
        scene = borrow(scene_in)  # no reference counting (util.borrow)
        cache = borrow(cache_in)
        o, d, rx_o, rx_d, ry_o, ry_d = generate_ray(
            scene.camera, xs[q] + 0.5, ys[q] + 0.5, 0.5, 0.5
        )
        primary = True
        for depth in range(max_depth):
            t, prim, b1, b2 = intersect_closest(scene, o, d, 0.0, np.inf)
            if prim < 0:
                break
            p, ng, ns, u, v, dpdu, dpdv, shape = surface_interaction(
                scene, scene.shape_flags, o, d, t, prim, b1, b2
            )
            bsdf, ns, s, tt, wo = surface_step(scene, shape, d, ns, dpdu, dpdv, u, v,
                                               prim, b1, b2)  # fmt: skip
            if bsdf_is_delta(bsdf):
                pixel = ys[q] * 65536 + xs[q]
                uc = sample_1d(_GATHER_SAMPLER, seed, pixel, 0, 2 * depth, 1)
                wi_local, f, pdf, is_delta = bsdf_sample(bsdf, wo, uc, 0.5, 0.5)
                if pdf == 0.0:
                    break
                wi = to_world(wi_local, s, tt, ns)
                o = spawn_origin(p, ng, wi)
                d = wi
                primary = False
                continue
            if not bsdf_is_lambertian(bsdf):
                break
            n = face_forward(ns, neg(d))
            E, wsum, used = interpolate(cache, p, n, a, mode, gradients)
            if wsum > 0.0:
                status[q] = 1
                used_out[q] = used
            else:
                status[q] = 2
            ngf = face_forward(ng, neg(d))
            for x in range(3):
                P[q, x] = p[x]
                NG[q, x] = ngf[x]
                NS[q, x] = n[x]
            if primary:
                dpdx, dpdy, _, _, _, _ = hit_differentials(
                    p, n, d, rx_o, rx_d, ry_o, ry_d, dpdu, dpdv
                )
                fp[q] = math.sqrt(length(cross(dpdx, dpdy)))
            if used > 0:
                radius_out[q] = _mean_radius(cache, p, n, a, mode, rec_r)
            break
    return status, P, NG, NS, fp, used_out, radius_out


@device
def _mean_radius(cache, x, n, a, mode, rec_r):
    """Weighted mean influence radius of the records used at ``x`` (diagnostics)."""
    rec_p, rec_n = cache[0], cache[1]
    info, level_start, keys, cs, items = cache[6], cache[7], cache[8], cache[9], cache[10]
    wsum = 0.0
    rsum = 0.0
    for level in range(int(info[4]) + 1):
        first, last = cell_range(info, level_start, keys, cs, level, x)
        for m in range(first, last):
            i = items[m]
            w = record_weight(
                (rec_p[i, 0], rec_p[i, 1], rec_p[i, 2]),
                (rec_n[i, 0], rec_n[i, 1], rec_n[i, 2]),
                rec_r[i], x, n, a, mode,
            )  # fmt: skip
            if w > 0.0:
                wsum += w
                rsum += w * rec_r[i]
    return rsum / wsum if wsum > 0.0 else 0.0


@kernel
def _neighbour_clamp(points, R0):
    """``R_i = min(R0_i, min_j R0_j + |p_i - p_j|)`` (Krivanek et al. 2006): one sweep is
    the fixed point, as the distances obey the triangle inequality."""
    n = points.shape[0]
    out = np.empty(n)
    for i in numba.prange(n):
        best = R0[i]
        for j in range(n):
            dx = points[i, 0] - points[j, 0]
            dy = points[i, 1] - points[j, 1]
            dz = points[i, 2] - points[j, 2]
            best = min(best, R0[j] + math.sqrt(dx * dx + dy * dy + dz * dz))
        out[i] = best
    return out


# ---- Final render ----------------------------------------------------------------------


@device(inline="always")
def li(scene, opts, aux, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp):
    a = opts[_A]
    gradients = opts[_GRAD] != 0.0
    mode = int(opts[_WEIGHT])
    max_depth = int(opts[_MAX_DEPTH])
    rr_depth = int(opts[_RR_DEPTH])
    min_depth = int(opts[_MIN_DEPTH])
    # ---- Path state carried from bounce to bounce ------------------------------------
    L = (0.0, 0.0, 0.0)  # radiance gathered so far
    beta = (1.0, 1.0, 1.0)  # path throughput weight f cos / pdf
    eta_scale = 1.0  # product of eta'^2 over the refractions so far, for roulette
    specular = True  # last scattering was a delta lobe (or the camera)
    prev_pdf = 0.0  # BSDF pdf of the last direction, for MIS
    prev_p = o  # the vertex the current ray left from
    prev_n = (0.0, 0.0, 0.0)  # its geometric normal (light selection at prev_p)
    depth = 0  # segments traced so far
    cached = False  # the cache gave the last vertex's indirect light: emission only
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
                L = (L[0] + beta[0] * Le[0] * w, L[1] + beta[1] * Le[1] * w,
                     L[2] + beta[2] * Le[2] * w)  # fmt: skip
            break
        p, ng, ns, u, v, dpdu, dpdv, shape = surface_interaction(
            scene, scene.shape_flags, o, d, t, prim, b1, b2
        )
        depth += 1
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
                L = (L[0] + beta[0] * Le[0] * w, L[1] + beta[1] * Le[1] * w,
                     L[2] + beta[2] * Le[2] * w)  # fmt: skip
        if cached or depth >= max_depth:
            break
        bsdf, ns, s, tt, wo = surface_step(scene, shape, d, ns, dpdu, dpdv, u, v, prim,
                                           b1, b2)  # fmt: skip
        dim = bounce_dim(depth - 1)
        # ---- Light sampling ---------------------------------------------------------
        if depth + 1 >= min_depth and not bsdf_is_delta(bsdf):
            Ld = sample_direct(scene, p, ng, wo, s, tt, ns, bsdf, skind, seed, pixel,
                               index, spp, dim)  # fmt: skip
            L = (L[0] + beta[0] * Ld[0], L[1] + beta[1] * Ld[1], L[2] + beta[2] * Ld[2])
        # ---- Indirect diffuse light from the cache ----------------------------------
        # Cached light reached the vertex over >= 2 more segments; where min_depth asks
        # for longer paths only, the path goes on and looks the cache up farther on.
        if depth + 2 >= min_depth and bsdf_is_lambertian(bsdf):
            n = face_forward(ns, neg(d))
            E, wsum, used = interpolate(aux, p, n, a, mode, gradients)
            if wsum > 0.0:
                base = bsdf_base(bsdf)
                k = 1.0 / math.pi
                L = (L[0] + beta[0] * base[0] * k * E[0],
                     L[1] + beta[1] * base[1] * k * E[1],
                     L[2] + beta[2] * base[2] * k * E[2])  # fmt: skip
                # The BSDF sample below still runs, for the MIS half of direct light.
                cached = True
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
        # ---- Russian roulette (fallback paths only) ---------------------------------
        if depth >= rr_depth and not cached:
            u = sample_1d(skind, seed, pixel, index, dim + 6, spp)
            survives, beta = roulette(beta, eta_scale, u)
            if not survives:
                break
        o = spawn_origin(p, ng, wi)
        d = wi
    return L


def furnace(albedo: float, Le: float, radius: float) -> float:
    """This integrator's value at every pixel of the furnace, a closed sphere of
    ``radius`` with Lambertian walls of ``albedo`` that emit ``Le``, seen from its
    centre (``None``: not one number). Here: L = Le + a L, the bounces through the
    cache."""
    del radius
    return Le / (1.0 - albedo)


# ---- Building the cache (Python orchestrates, kernels compute) -------------------------


class _Builder:
    """Records and the passes that add them; every step in a fixed order."""

    def __init__(self, data, opts: np.ndarray, seed: int, resolution, window) -> None:
        self.data = data
        self.opts = opts
        self.seed = (int(seed) + _CACHE_SEED) & 0xFFFFFFFF
        self.resolution = resolution
        self.window = window
        self.records = Records.empty()
        bounds = np.asarray(data.node_data[0, :6], np.float64)
        lo, hi = bounds[:3], bounds[3:]
        if not np.all(np.isfinite(bounds)) or np.any(hi < lo):
            lo, hi = np.zeros(3), np.ones(3)
        self.diagonal = float(np.linalg.norm(hi - lo)) or 1.0
        # Root cube: the bounds grown a little so points on the boundary fall inside.
        self.side = float(np.max(hi - lo)) * 1.01 + 1e-6
        self.lo = (lo + hi) / 2 - self.side / 2
        self.cache = octree_arrays(self.records, self.lo, self.side)
        self.ng = np.zeros((0, 3))
        self.stream_pixel = np.zeros(0, np.int64)
        self.stream_index = np.zeros(0, np.int64)
        self.next_candidate = 0
        self.stats: dict[str, Any] = {"passes": [], "phase_seconds": {}}

    # -- parameters --
    @property
    def a(self) -> float:
        return float(self.opts[_A])

    @property
    def M(self) -> int:
        return int(self.opts[_M])

    @property
    def N(self) -> int:
        return int(self.opts[_N])

    @property
    def mode(self) -> int:
        return int(self.opts[_WEIGHT])

    @property
    def gradients(self) -> bool:
        return bool(self.opts[_GRAD])

    @property
    def tail(self) -> bool:
        """Gather rays continue as paths (all bounces in one gather)."""
        return int(self.opts[_BOUNCES]) == 0

    def _timed(self, phase: str, t0: float) -> None:
        sec = self.stats["phase_seconds"]
        sec[phase] = sec.get(phase, 0.0) + time.perf_counter() - t0

    # -- kernels --
    @property
    def generations(self) -> int:
        """Gathers per record: path-traced then ``regathers`` more with lookups (tail
        mode), or ``max_bounces`` generations."""
        if self.tail:
            return 1 + int(self.opts[_REGATHERS])
        return int(self.opts[_BOUNCES])

    def gather(self, points, gnormals, normals, pixels, indices, lookups: bool,
               adaptive: bool = True):  # fmt: skip
        t0 = time.perf_counter()
        cache, a = self.cache, self.a
        if lookups:
            # Lookups at gather hits accept records twice as far (radius and normal
            # term): their light is attenuated by a bounce, so Ward et al. 1988 (and
            # Radiance at higher ambient levels) relax the accuracy there; a miss would
            # otherwise drop that hit's indirect light altogether.
            rec = self.records
            wide = Records(**{**rec.arrays(), "radius": _SECONDARY_REACH * rec.radius})
            cache = octree_arrays(wide, self.lo, self.side)
            a = min(2.0, _SECONDARY_REACH * a)
        pixels = np.ascontiguousarray(pixels, np.int64)
        indices = np.ascontiguousarray(indices, np.int64)

        def run(sel, rnd):
            return compute_records(
                self.data, cache, points[sel], gnormals[sel], normals[sel], pixels[sel],
                indices[sel] + rnd * _ROUND_STRIDE, self.seed, self.M, self.N, False,
                lookups, a, self.mode, self.gradients, self.tail,
                int(self.opts[_MAX_DEPTH]), int(self.opts[_RR_DEPTH]),
            )  # fmt: skip

        out = list(run(np.arange(len(points)), 0))
        if adaptive:
            out = self._refine(out, run)
        self._timed("gather", t0)
        return out

    def _refine(self, out, run):
        """Adaptive gathers: records whose estimated relative standard error exceeds
        ``gather_error`` get further rounds of ``M x N`` rays (new random streams),
        averaged in, up to ``gather_rounds`` in all (Radiance's ambient super-sampling
        spends extra rays where a gather's variance is high in the same spirit).

        The error is measured on luminance against ``E + 0.1 median(E)``, so records
        in near-darkness do not take every round. Each round's random numbers come
        from the record's stream and the round number: deterministic.
        """
        target = float(self.opts[_GATHER_ERROR])
        rounds_max = int(self.opts[_GATHER_ROUNDS])
        E, gr, gt, rh, rm = out[0], out[1], out[2], out[3], out[4]
        var = out[9]
        n = E.shape[0]
        if n == 0 or rounds_max <= 1 or target <= 0.0:
            return out
        lum = np.array([0.2126, 0.7152, 0.0722])
        rounds = np.ones(n)
        E_sum, gr_sum, gt_sum, var_sum = E.copy(), gr.copy(), gt.copy(), var.copy()
        with np.errstate(divide="ignore"):
            inv_sum = np.where(np.isfinite(rh), 1.0 / rh, 0.0)
        r_min = rm.copy()
        floor = 0.1 * float(np.median(E @ lum))
        for rnd in range(1, rounds_max):
            mean_lum = (E_sum @ lum) / rounds
            err = np.sqrt(np.maximum(var_sum @ (lum * lum), 0.0)) / rounds
            sel = np.flatnonzero(err > target * (mean_lum + floor))
            if sel.size == 0:
                break
            more = run(sel, rnd)
            E_sum[sel] += more[0]
            gr_sum[sel] += more[1]
            gt_sum[sel] += more[2]
            var_sum[sel] += more[9]
            with np.errstate(divide="ignore"):
                inv_sum[sel] += np.where(np.isfinite(more[3]), 1.0 / more[3], 0.0)
            r_min[sel] = np.minimum(r_min[sel], more[4])
            rounds[sel] += 1
        self.stats.setdefault("gather_rounds", []).append(
            {"records": n, "rays_per_record": float(rounds.mean()) * self.M * self.N,
             "max_rounds_used": int(rounds.max())}
        )  # fmt: skip
        with np.errstate(divide="ignore"):
            rh_all = np.where(inv_sum > 0.0, rounds / inv_sum, np.inf)
        out[0] = E_sum / rounds[:, None]
        out[1] = gr_sum / rounds[:, None, None]
        out[2] = gt_sum / rounds[:, None, None]
        out[3] = rh_all
        out[4] = r_min
        out[9] = var_sum / (rounds * rounds)[:, None]
        return out

    def probe(self, xs, ys):
        t0 = time.perf_counter()
        out = probe_pixels(
            self.data, self.cache, np.ascontiguousarray(xs, np.int64),
            np.ascontiguousarray(ys, np.int64), self.a, self.mode, self.gradients,
            self.seed, 16,
        )  # fmt: skip
        self._timed("probe", t0)
        return out

    # -- records --
    def make_records(self, points, normals, footprint, pixel, out) -> Records:
        E, gr, gt, rh, rm = out[:5]
        R0 = rh.copy()
        if self.opts[_GLIMIT]:
            # R <= E / |grad_t| per channel (Krivanek et al. 2005): extrapolation over
            # the record's reach then changes E by at most about a E.
            g = np.linalg.norm(gt, axis=2)
            with np.errstate(divide="ignore", invalid="ignore"):
                limit = np.where(g > 1e-12, E / g, np.inf).min(axis=1)
            R0 = np.minimum(R0, limit)
        R0 = np.where(np.isfinite(R0), R0, self.diagonal)
        return Records(
            p=points, n=normals, E=E, grad_r=gr, grad_t=gt, r_harmonic=rh, r_min=rm,
            R0=R0, footprint=footprint, radius=np.zeros(len(R0)), pixel=pixel,
            t_scale=np.ones(len(R0)),
        )  # fmt: skip

    def update_radii(self) -> None:
        """Neighbour clamping, then the accuracy scaling and the clamps; rebuild."""
        t0 = time.perf_counter()
        rec = self.records
        R = rec.R0
        if self.opts[_NCLAMP] and len(rec) > 1:
            R = _neighbour_clamp(np.ascontiguousarray(rec.p), np.ascontiguousarray(R))
        r = self.a * R
        lo = np.full(len(rec), self.opts[_MIN_R] * self.diagonal)
        hi = np.full(len(rec), self.opts[_MAX_R] * self.diagonal)
        screen = rec.footprint > 0.0
        lo = np.where(screen, np.maximum(lo, self.opts[_MIN_PX] * rec.footprint), lo)
        hi = np.where(screen, np.minimum(hi, self.opts[_MAX_PX] * rec.footprint), hi)
        hi = np.maximum(hi, lo)
        clamped = np.maximum(np.clip(r, lo, hi), 1e-9 * self.diagonal)
        # A radius clamped up beyond a R would extrapolate the gradient farther than
        # it was trusted: scale grad_t by a R / r (Krivanek & Gautron 2009, 2.3;
        # Mitsuba 0.6 scales it the same way), so |grad_t| r stays <= a E.
        rec.t_scale = np.minimum(1.0, r / clamped)
        rec.radius = clamped
        self.cache = octree_arrays(rec, self.lo, self.side)
        self._timed("octree", t0)

    # -- passes --
    def add(self, new: Records, ng: np.ndarray, pixels, index) -> None:
        """Append records (with their geometric normals and random streams)."""
        self.records = self.records.concat(new)
        self.ng = np.concatenate([self.ng, ng])
        self.stream_pixel = np.concatenate([self.stream_pixel, pixels])
        self.stream_index = np.concatenate([self.stream_index, index])

    def pixel_passes(self) -> None:
        """Pre-pass on the coarse grid, then refinement passes where lookups miss.

        A pass keeps one miss per screen cell of ``max(spacing, min_px)`` pixels (the
        first in raster order): a record's radius is at least ``min_px`` footprints, so
        neighbouring misses would mostly make redundant records. The pass repeats at the
        same spacing until no miss is left (at most 4 times), then the spacing halves.
        """
        x0, y0, x1, y1 = self.window
        width = self.resolution[0]
        spacing = int(self.opts[_PREPASS])
        pass_id = 0
        while spacing >= 1:
            gx = np.arange(x0 + spacing // 2, x1, spacing)
            gy = np.arange(y0 + spacing // 2, y1, spacing)
            ys, xs = np.meshgrid(gy, gx, indexing="ij")
            xs = xs.ravel()
            ys = ys.ravel()
            cell = max(spacing, int(math.ceil(self.opts[_MIN_PX])), 1)
            for _ in range(4):
                status, P, NG, NS, fp, used, _ = self.probe(xs, ys)
                miss = np.flatnonzero(status == 2)
                hit = status == 1
                if miss.size:
                    keys = (ys[miss] // cell) * (width // cell + 1) + xs[miss] // cell
                    _, first = np.unique(keys, return_index=True)
                    miss = miss[np.sort(first)]
                self.stats["passes"].append(
                    {
                        "spacing": spacing,
                        "probes": int(xs.size),
                        "new_records": int(miss.size),
                        "records_per_lookup": float(used[hit].mean())
                        if hit.any()
                        else 0.0,
                    }
                )
                if miss.size == 0:
                    break
                pixels = (ys[miss] * width + xs[miss]).astype(np.int64)
                index = np.full(miss.size, pass_id, np.int64)
                # Adaptive rounds only where no regather follows (it averages the
                # noise of many records at its hits, which is far cheaper).
                out = self.gather(P[miss], NG[miss], NS[miss], pixels, index, False,
                                  adaptive=self.generations == 1)  # fmt: skip
                new = self.make_records(P[miss], NS[miss], fp[miss], pixels, out)
                self.add(new, NG[miss], pixels, index)
                self.update_radii()
                pass_id += 1
            spacing //= 2

    def bounce_generations(self) -> None:
        """Multi-bounce: regather every record with the last generation's cache."""
        n_pixels = self.resolution[0] * self.resolution[1]
        last = self.generations
        for g in range(2, last + 1):
            rec = self.records
            if len(rec) == 0:
                return
            # Each record's own stream: the same rays as its first gather, one more
            # bounce at their hits.
            out = self.gather(rec.p, self.ng, rec.n, self.stream_pixel,
                              self.stream_index, True, adaptive=g == last)  # fmt: skip
            regathered = self.make_records(rec.p, rec.n, rec.footprint, rec.pixel, out)
            self.records = regathered
            # Gather hits that found no record become records of their own: the first
            # per coarse grid cell and normal octant, in record order.
            count, mp, mng, mn = out[5:9]
            valid = np.arange(MISSES_KEPT)[None, :] < count[:, None]
            mp, mng, mn = mp[valid], mng[valid], mn[valid]  # (record, slot) order
            cand = self._dedupe(mp, mn)
            if cand.size:
                pixels = n_pixels + self.next_candidate + np.arange(cand.size)
                self.next_candidate += cand.size
                index = np.full(cand.size, 1000 + g, np.int64)
                extra_out = self.gather(mp[cand], mng[cand], mn[cand], pixels, index,
                                        True, adaptive=g == last)  # fmt: skip
                extra = self.make_records(mp[cand], mn[cand], np.zeros(cand.size),
                                          np.full(cand.size, -1), extra_out)  # fmt: skip
                self.add(extra, mng[cand], pixels, index)
            self.stats["passes"].append(
                {"bounce": g, "regathered": len(rec), "added": int(cand.size)}
            )
            self.update_radii()

    def _dedupe(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """Indices of the first point per grid cell (2 % of the diagonal) and normal
        octant, in increasing order."""
        if points.shape[0] == 0:
            return np.zeros(0, np.int64)
        cell = 0.02 * self.diagonal
        q = np.floor(points / cell).astype(np.int64)
        octant = (normals > 0).astype(np.int64) @ np.array([1, 2, 4])
        keys = np.column_stack([q, octant])
        _, first = np.unique(keys, axis=0, return_index=True)
        return np.sort(first)


def build_cache(ctx: PrepareContext) -> tuple[Records, dict[str, Any]]:
    """Build the records for a render (the pre-pass, refinement and bounce passes)."""
    builder = _Builder(ctx.data, ctx.opts, ctx.seed, ctx.resolution, ctx.window)
    t0 = time.perf_counter()
    builder.pixel_passes()
    builder.bounce_generations()
    stats = builder.stats
    stats["seconds_build"] = time.perf_counter() - t0
    return builder.records, stats


# ---- prepare: build or load, then statistics -------------------------------------------


def _scene_hash(data) -> str:
    """SHA-1 of the compiled scene's arrays (geometry, materials, lights, camera)."""
    h = hashlib.sha1()
    for name, value in content_fields(data):
        h.update(name.encode())
        if isinstance(value, np.ndarray):
            h.update(str(value.dtype).encode() + str(value.shape).encode())
            h.update(np.ascontiguousarray(value).tobytes())
        else:
            h.update(repr(value).encode())
    return h.hexdigest()


def _header(ctx: PrepareContext) -> dict[str, Any]:
    return {
        "format": "luxel-irradiance-cache",
        "version": FORMAT_VERSION,
        "scene": _scene_hash(ctx.data),
        "parameters": {
            "options": [float(x) for x in ctx.opts],
            "seed": int(ctx.seed),
            "resolution": list(ctx.resolution),
            "window": list(ctx.window),
        },
    }


def save_records(path: Path, records: Records, header: dict[str, Any]) -> None:
    """Write ``records`` and ``header`` to ``path`` atomically (``util.atomic``)."""
    with atomic_path(path, "the irradiance cache") as tmp, open(tmp, "wb") as fh:
        np.savez(fh, header=np.array(json.dumps(header)), **records.arrays())


def load_records(path: Path, header: dict[str, Any]) -> Records:
    """Records from ``path``, refused with a :class:`LuxelError` unless its header
    matches ``header`` (scene hash and parameters)."""
    path = Path(path)
    try:
        # Our own handle, so that a corrupt file is closed however np.load fails.
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            stored = json.loads(str(z["header"]))
            arrays = {name: np.array(z[name]) for name in Records.FIELDS}
    except OSError as err:
        raise LuxelError(
            f"cannot read the irradiance cache: {err.strerror or err}", file=path
        ) from None
    except Exception as err:  # BadZipFile, ValueError, KeyError, JSON: a corrupt file
        raise LuxelError(
            f"not a readable irradiance cache ({type(err).__name__})", file=path
        ) from None
    if not isinstance(stored, dict) or stored.get("format") != header["format"]:
        raise LuxelError("not an irradiance cache file", file=path)
    if stored.get("version") != header["version"]:
        raise LuxelError(
            f"irradiance cache format {stored.get('version')}, expected "
            f"{header['version']}", file=path,
        )  # fmt: skip
    if stored.get("scene") != header["scene"]:
        raise LuxelError(
            "irradiance cache was made for a different scene or camera "
            "(delete it or use another --cache-file)", file=path,
        )  # fmt: skip
    if stored.get("parameters") != header["parameters"]:
        raise LuxelError(
            "irradiance cache was made with other settings (options, seed, "
            "resolution or crop; delete it or use another --cache-file)", file=path,
        )  # fmt: skip
    try:
        records = Records(**arrays)
        n = len(records)
        shapes_ok = all(getattr(records, f).shape[0] == n for f in Records.FIELDS)
    except (TypeError, IndexError):
        shapes_ok = False
    if not shapes_ok:
        raise LuxelError("irradiance cache arrays are inconsistent", file=path)
    return records


def prepare(ctx: PrepareContext) -> tuple[tuple, dict[str, Any]]:
    """Build (or load from ``ctx.cache_file``) the records; return the lookup arrays."""
    header = _header(ctx)
    t0 = time.perf_counter()
    loaded = ctx.cache_file is not None and Path(ctx.cache_file).exists()
    if loaded:
        records = load_records(ctx.cache_file, header)
        stats: dict[str, Any] = {"passes": [], "phase_seconds": {}}
    else:
        records, stats = build_cache(ctx)
        if ctx.cache_file is not None:
            save_records(ctx.cache_file, records, header)
    builder = _Builder(ctx.data, ctx.opts, ctx.seed, ctx.resolution, ctx.window)
    aux = octree_arrays(records, builder.lo, builder.side)
    # ---- Statistics: one lookup at every pixel centre of the window ------------------
    builder.cache = aux
    x0, y0, x1, y1 = ctx.window
    ys, xs = np.meshgrid(np.arange(y0, y1), np.arange(x0, x1), indexing="ij")
    status, *_, used, _ = builder.probe(xs.ravel(), ys.ravel())
    lookups = int(np.count_nonzero(status))
    hits = int(np.count_nonzero(status == 1))
    info = {
        "records": len(records),
        "loaded": bool(loaded),
        "lookups": lookups,
        "lookup_misses": lookups - hits,
        "mean_records_per_lookup": float(used[status == 1].mean()) if hits else 0.0,
        "mean_radius": float(records.radius.mean()) if len(records) else 0.0,
        "passes": stats["passes"],
        "gather_rounds": stats.get("gather_rounds", []),
        "phase_seconds": {**stats["phase_seconds"], "total": time.perf_counter() - t0},
    }
    return aux, info


# ---- Diagnostics -----------------------------------------------------------------------


def diagnostic_image(
    image: np.ndarray,
    data: SceneData,
    *,
    records: Records | None = None,
    options: dict[str, Any] | None = None,
    seed: int = 0,
    cache_file: str | Path | None = None,
) -> np.ndarray:
    """The image with record positions (white dots) and a heat map of radii.

    Parameters
    ----------
    image : (h, w, 3) float
        A render of ``scene`` at its camera's resolution (linear; tone mapped here).
    data : SceneData
        The compiled scene the image was rendered from (its camera sets the size).
    records : Records, optional
        Records to show; by default they are built (or loaded from ``cache_file``)
        with ``options`` and ``seed``, exactly as a render would.

    Returns
    -------
    (h, w, 3) float32 in [0, 1]: half the tone-mapped image, half a blue (small) to red
    (large) map of the weighted mean influence radius at each pixel's first diffuse
    point (black where no record covers it), with dots at the records' pixels.
    """
    opts = OPTIONS.row(options)
    width, height = camera_resolution(data.camera)
    ctx = PrepareContext(
        data=data, opts=opts, options=dict(options or {}), sampler=0,
        seed=seed, spp=1, resolution=(width, height), window=(0, 0, width, height),
        cache_file=None if cache_file is None else Path(cache_file),
    )  # fmt: skip
    if records is None:
        if cache_file is not None and Path(cache_file).exists():
            records = load_records(Path(cache_file), _header(ctx))
        else:
            records, _ = build_cache(ctx)
    builder = _Builder(data, opts, seed, (width, height), (0, 0, width, height))
    builder.cache = octree_arrays(records, builder.lo, builder.side)
    ys, xs = np.meshgrid(np.arange(height), np.arange(width), indexing="ij")
    status, _, _, _, _, _, radius = builder.probe(xs.ravel(), ys.ravel())
    radius = radius.reshape(height, width)
    covered = radius > 0
    heat = np.zeros((height, width, 3))
    if np.any(covered):
        logr = np.log(radius[covered])
        t = (logr - logr.min()) / max(float(np.ptp(logr)), 1e-12)
        heat[covered] = np.column_stack([t, 1.0 - np.abs(2.0 * t - 1.0), 1.0 - t])
    shown = np.clip(np.asarray(image, np.float64), 0.0, None)
    shown = (shown / (1.0 + shown)) ** (1 / 2.2)
    out = 0.5 * shown + 0.5 * heat
    pix = records.pixel[records.pixel >= 0]
    px, py = pix % width, pix // width
    inside = (px < width) & (py < height)
    out[py[inside], px[inside]] = 1.0
    return out.astype(np.float32)
