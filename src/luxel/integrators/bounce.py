"""The BSDF-sampled continuation of a path, shared by ``path`` and ``irradiance_cache``.

After the surface step and light sampling at a vertex, a path tracer samples the BSDF
for the next direction and multiplies its throughput by ``f cos(theta) / pdf`` (the
Monte Carlo estimator of the rendering equation's integral, Kajiya 1986; pbrt-v4
13.1). The step ends the path when the sample carries nothing (pdf 0 or black ``f``) or
when the shading and geometric normals disagree about which side the new direction is
on (pbrt-v4 10.1.1: trusting the shading frame there leaks light through surfaces).

Russian roulette (:func:`roulette`) then ends paths that carry little, with the survival
probability of pbrt-v4 (13.4.1) and Mitsuba 3: the throughput's largest component with
the 1 / eta'^2 of each refraction undone (``eta_scale``), so that a path inside glass
is not ended for a scaling that its exit will undo.

Sample dimensions, from the vertex's ``bounce_dim``: +3 lobe choice, +4..5 direction.
"""

from __future__ import annotations

from luxel.integrators.common import is_black, sides_disagree
from luxel.materials import bsdf_eta, bsdf_sample
from luxel.samplers import sample_1d, sample_2d
from luxel.util.jit import device
from luxel.util.vecmath import max_component, neg, to_world

__all__ = ["bsdf_bounce", "roulette"]


@device
def bsdf_bounce(bsdf, wo, s, t, ns, ng, d, beta, skind, seed, pixel, index, dim, spp):
    """The next direction of a path and its throughput after this vertex.

    Parameters: the surface step's ``bsdf``, ``wo`` and frame ``(s, t, ns)``, the
    geometric normal ``ng``, the arriving direction ``d`` (world), the throughput so
    far ``beta`` and the vertex's first sample dimension ``dim``.

    Returns ``(wi, beta, pdf, is_delta, eta2)``: ``wi`` in world space, the
    throughput times ``f |cos(theta)| / pdf``, ``pdf`` (0 when the path ends here) and
    eta'^2 of the interface crossed (1 for a reflection), for :func:`roulette`.
    """
    uc = sample_1d(skind, seed, pixel, index, dim + 3, spp)
    u1, u2 = sample_2d(skind, seed, pixel, index, dim + 4, spp)
    wi_local, f, pdf, is_delta = bsdf_sample(bsdf, wo, uc, u1, u2)
    if pdf == 0.0 or is_black(f):
        return d, beta, 0.0, False, 1.0
    wi = to_world(wi_local, s, t, ns)
    if sides_disagree(wi, neg(d), ng, wi_local, wo):
        return d, beta, 0.0, False, 1.0
    k = abs(wi_local[2]) / pdf
    eta = bsdf_eta(bsdf, wo, wi_local)
    beta = (beta[0] * f[0] * k, beta[1] * f[1] * k, beta[2] * f[2] * k)
    return wi, beta, pdf, is_delta, eta * eta


@device
def roulette(beta, eta_scale, u):
    """Russian roulette with ``u`` uniform in [0, 1) (module docstring).

    Returns ``(survives, beta)``: whether the path goes on and, if so, its throughput
    divided by the survival probability ``min(0.95, max(beta) * eta_scale)``, which
    keeps the estimator unbiased (pbrt-v4 eq. 2.8); 5 % of even bright paths end, as
    in Mitsuba, so that light trapped between mirrors cannot run a path forever.
    """
    q = max(0.05, 1.0 - max_component(beta) * eta_scale)  # 1 - survival
    if u < q:
        return False, beta
    inv = 1.0 / (1.0 - q)
    return True, (beta[0] * inv, beta[1] * inv, beta[2] * inv)
