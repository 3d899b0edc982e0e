"""The BSDF-sampled continuation of a path, shared by ``path`` and ``irradiance_cache``.

After the surface step and light sampling at a vertex, a path tracer samples the BSDF
for the next direction and multiplies its throughput by ``f cos(theta) / pdf`` (the
Monte Carlo estimator of the rendering equation's integral, Kajiya 1986; pbrt-v4
13.1). The step ends the path when the sample carries nothing (pdf 0 or black ``f``) or
when the shading and geometric normals disagree about which side the new direction is
on (pbrt-v4 10.1.1: trusting the shading frame there leaks light through surfaces).

Sample dimensions, from the vertex's ``bounce_dim``: +3 lobe choice, +4..5 direction.
"""

from __future__ import annotations

from luxel.integrators.common import is_black, sides_disagree
from luxel.materials import bsdf_sample
from luxel.samplers import sample_1d, sample_2d
from luxel.util.jit import device
from luxel.util.vecmath import neg, to_world

__all__ = ["bsdf_bounce"]


@device
def bsdf_bounce(bsdf, wo, s, t, ns, ng, d, beta, skind, seed, pixel, index, dim, spp):
    """The next direction of a path and its throughput after this vertex.

    Parameters: the surface step's ``bsdf``, ``wo`` and frame ``(s, t, ns)``, the
    geometric normal ``ng``, the arriving direction ``d`` (world), the throughput so
    far ``beta`` and the vertex's first sample dimension ``dim``.

    Returns ``(wi, beta, pdf, is_delta)``: ``wi`` in world space and the throughput
    times ``f |cos(theta)| / pdf``; ``pdf`` is 0 when the path ends here.
    """
    uc = sample_1d(skind, seed, pixel, index, dim + 3, spp)
    u1, u2 = sample_2d(skind, seed, pixel, index, dim + 4, spp)
    wi_local, f, pdf, is_delta = bsdf_sample(bsdf, wo, uc, u1, u2)
    if pdf == 0.0 or is_black(f):
        return d, beta, 0.0, False
    wi = to_world(wi_local, s, t, ns)
    if sides_disagree(wi, neg(d), ng, wi_local, wo):
        return d, beta, 0.0, False
    k = abs(wi_local[2]) / pdf
    return wi, (beta[0] * f[0] * k, beta[1] * f[1] * k, beta[2] * f[2] * k), pdf, is_delta
