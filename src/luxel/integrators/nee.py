"""Next-event estimation: the light-sampling half of direct lighting with MIS.

Shared by ``direct`` and ``path``. One light is chosen by the scene's light sampler
(:func:`luxel.lights.select_light`: by what it may give the shading point, or by
power), one point or direction on it is sampled, and the contribution is weighted
with Veach's power heuristic against the BSDF-sampling strategy that the caller also
uses (Veach 1997, ch. 9; pbrt-v4 13.4, ``SampleLd``). The BSDF half is evaluated where
a BSDF-sampled ray hits an emitter (:func:`emitter_mis_weight`), with the selection
probability the light sampler gives at the vertex the ray left.

Shadow rays run between two offset points, as pbrt-v4's ``SpawnRayTo``: from the shading
point pushed off its surface to the sampled point pushed off the light's surface, both
toward each other. Testing the segment from the offset origin along the sampled
direction up to the sampled distance instead is wrong near a curved light's
silhouette: the offset moves the ray sideways, and a ray that grazes the sphere then
meets it up to sqrt(2 r eps) before the sampled point. That dimmed a wall lit by sphere
lights by 0.5 % (veach-mis; ``tests/luxel/integrators/test_lights_in_scenes.py``).
"""

from __future__ import annotations

import math

from luxel.accel.traverse import intersect_any
from luxel.integrators.common import is_black, sides_disagree, spawn_origin
from luxel.lights import area_pdf, env_pdf, light_pmf, sample_li, select_light
from luxel.materials import bsdf_eval, bsdf_pdf
from luxel.samplers import sample_1d, sample_2d
from luxel.util.jit import device
from luxel.util.sampling import power_heuristic
from luxel.util.vecmath import to_local, to_world

__all__ = ["sample_direct", "light_sample", "emitter_mis_weight", "env_mis_weight"]


@device
def sample_direct(
    scene,
    p,
    ng,
    wo_local,
    s,
    t,
    n,
    bsdf,
    skind,
    seed,
    pixel,
    index,
    spp,
    dim,
):
    """MIS-weighted light-sampling estimate of reflected direct light at ``p``.

    ``(s, t, n)`` is the shading frame, ``bsdf`` the material there (the surface
    step's, :mod:`luxel.integrators.surface`); ``dim`` the first of the three sample
    dimensions this estimate consumes (1 for the light choice, 2 for the point on it).
    """
    uc = sample_1d(skind, seed, pixel, index, dim, spp)
    u1, u2 = sample_2d(skind, seed, pixel, index, dim + 1, spp)
    return light_sample(scene, p, ng, wo_local, s, t, n, bsdf, uc, u1, u2,
                        True)  # fmt: skip


@device
def light_sample(scene, p, ng, wo_local, s, t, n, bsdf, uc, u1, u2, mis):
    """Light-sampling estimate of reflected direct light at ``p`` from the uniform
    numbers ``uc`` (light choice) and ``u1, u2`` (point on it).

    With ``mis`` it is weighted by the power heuristic against BSDF sampling (the
    caller counts the other half); without, it stands alone (``irradiance_cache``'s
    gathers, which never count emission their BSDF would find).
    """
    light, pmf = select_light(scene, p, ng, uc)
    if light < 0 or pmf == 0.0:
        return (0.0, 0.0, 0.0)
    wi, Li, pdf, dist, is_delta, n_light = sample_li(scene, light, p, u1, u2)
    if pdf == 0.0 or is_black(Li):
        return (0.0, 0.0, 0.0)
    wi_local = to_local(wi, s, t, n)
    f = bsdf_eval(bsdf, wo_local, wi_local)
    if is_black(f):
        return (0.0, 0.0, 0.0)
    if sides_disagree(wi, to_world(wo_local, s, t, n), ng, wi_local, wo_local):
        return (0.0, 0.0, 0.0)
    if _occluded(scene, p, ng, wi, dist, n_light):
        return (0.0, 0.0, 0.0)
    light_pdf = pmf * pdf
    cos_i = abs(wi_local[2])
    if is_delta or not mis:
        w = 1.0
    else:
        w = power_heuristic(light_pdf, bsdf_pdf(bsdf, wo_local, wi_local))
    k = cos_i * w / light_pdf
    return (f[0] * Li[0] * k, f[1] * Li[1] * k, f[2] * Li[2] * k)


#: Fraction of the offset segment left untested at its far end (pbrt-v4's ShadowEpsilon).
SHADOW_EPSILON = 1e-4


@device
def _occluded(scene, p, ng, wi, dist, n_light):
    """Whether anything blocks the light sampled along ``wi`` at ``dist`` from ``p``."""
    origin = spawn_origin(p, ng, wi)
    if math.isinf(dist):
        return intersect_any(scene, origin, wi, 0.0, math.inf)
    target = (p[0] + dist * wi[0], p[1] + dist * wi[1], p[2] + dist * wi[2])
    if n_light[0] != 0.0 or n_light[1] != 0.0 or n_light[2] != 0.0:
        target = spawn_origin(target, n_light, (-wi[0], -wi[1], -wi[2]))
    # The unnormalised direction puts the target at t = 1.
    d = (target[0] - origin[0], target[1] - origin[1], target[2] - origin[2])
    return intersect_any(scene, origin, d, 0.0, 1.0 - SHADOW_EPSILON)


@device
def emitter_mis_weight(scene, light, prev_p, prev_n, d, t, n_light, prev_pdf):
    """Weight of emission found by a BSDF-sampled ray leaving ``prev_p`` (geometric
    normal ``prev_n``, as :func:`light_sample` was given there) along ``d``."""
    pmf = light_pmf(scene, prev_p, prev_n, light)
    light_pdf = pmf * area_pdf(scene, light, prev_p, d, t, n_light)
    return power_heuristic(prev_pdf, light_pdf)


@device
def env_mis_weight(scene, prev_p, prev_n, d, prev_pdf):
    """Weight of environment light found by a BSDF-sampled ray leaving ``prev_p``
    (geometric normal ``prev_n``) and escaping along ``d``."""
    if scene.env_light < 0:
        return 1.0
    light_pdf = light_pmf(scene, prev_p, prev_n, scene.env_light) * env_pdf(scene, d)
    return power_heuristic(prev_pdf, light_pdf)
