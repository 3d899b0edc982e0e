"""Microfacet distributions (GGX / Trowbridge-Reitz and Beckmann) for the rough materials.

All functions work in the local shading frame (macro-normal = +z) on directions in the
upper hemisphere; callers mirror their directions to +z first. ``alpha_x`` and ``alpha_y``
are the GGX widths along the local x and y axes (alpha, *not* a perceptual roughness: the
Disney/Unreal "roughness" r corresponds to alpha = r^2).

Functions
---------
``ggx_d(h, alpha_x, alpha_y)``
    Normal distribution D(h), normalised so that the projected microfacet area is one:
    int D(h) h.z dh = 1 (Walter et al. 2007, eq. 33, in the form of Heitz 2018).
``ggx_lambda(w, alpha_x, alpha_y)``
    Smith's Lambda for GGX, with the projected alpha of the direction's azimuth for
    anisotropic widths (Heitz 2014).
``ggx_g1(w, ...)`` / ``ggx_g2(wo, wi, ...)``
    Smith masking, and the height-correlated masking-shadowing
    G2 = 1 / (1 + Lambda(wo) + Lambda(wi)) (Heitz 2014, height-correlated form).
``ggx_sample_visible(wo, alpha_x, alpha_y, u1, u2)`` / ``ggx_visible_pdf(wo, h, ...)``
    Sampling of the distribution of normals visible from ``wo``,
    D_wo(h) = G1(wo) max(0, wo.h) D(h) / wo.z (Heitz 2018, listing 1).
``ggx_is_smooth(alpha_x, alpha_y)``
    True when the lobe is so narrow that it is treated as a delta (mirror); the same
    threshold serves both distributions.
``beckmann_d`` / ``beckmann_lambda`` / ``beckmann_sample`` / ``beckmann_pdf``
    The Beckmann distribution D(h) = exp(-tan^2 theta_h (cos^2 phi / ax^2 + sin^2 phi /
    ay^2)) / (pi ax ay cos^4 theta_h) (Walter et al. 2007, eq. 25), its exact Smith
    Lambda (eq. 27 with the erf, not the rational fit), and sampling of D(h) cos theta_h
    (eq. 28, anisotropic form), which is exact but, unlike visible-normal sampling,
    wastes the samples whose microfacet faces away from ``wo``.
``mf_d`` / ``mf_g2`` / ``mf_g`` / ``mf_sample`` / ``mf_pdf``
    Dispatch on the distribution id ``GGX`` / ``BECKMANN`` stored in a material's row.
    ``mf_g`` is the masking-shadowing a material's row asks for: height-correlated
    (``CORRELATED``, pbrt-v4's choice: G2 above) or separable, G1(wo) G1(wi)
    (``SEPARABLE``, Mitsuba 3's choice), which ignores that a microfacet masked from
    one direction tends to be shadowed from the other and so darkens rough surfaces a
    little more toward grazing angles (Heitz 2014, section 6).
    ``mf_sample`` draws visible normals for GGX and D cos theta_h for Beckmann;
    ``mf_pdf`` is the matching density of ``h`` in solid angle.

References
----------
E. Heitz, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs",
JCGT 3(2), 2014. E. Heitz, "Sampling the GGX Distribution of Visible Normals", JCGT 7(4),
2018. B. Walter et al., "Microfacet Models for Refraction through Rough Surfaces", EGSR
2007. P. Beckmann and A. Spizzichino, "The Scattering of Electromagnetic Waves from Rough
Surfaces", 1963.
"""

from __future__ import annotations

import math

from luxel.errors import LuxelError
from luxel.materials.validation import real
from luxel.util.jit import device
from luxel.util.vecmath import cross, normalize

__all__ = [
    "SMOOTH_ALPHA",
    "CORRELATED",
    "SEPARABLE",
    "MASKINGS",
    "mf_g",
    "lobe_widths",
    "GGX",
    "BECKMANN",
    "DISTRIBUTIONS",
    "beckmann_d",
    "beckmann_lambda",
    "beckmann_sample",
    "beckmann_pdf",
    "mf_d",
    "mf_g2",
    "mf_sample",
    "mf_pdf",
    "ggx_d",
    "ggx_lambda",
    "ggx_g1",
    "ggx_g2",
    "ggx_sample_visible",
    "ggx_visible_pdf",
    "ggx_is_smooth",
]

#: Below this alpha (both axes) a GGX lobe is a delta: pbrt-v4's
#: ``TrowbridgeReitzDistribution::EffectivelySmooth`` threshold. Narrower lobes overflow
#: D in float64 and cannot be hit by light sampling anyway.
SMOOTH_ALPHA = 1e-3

#: Distribution ids, as stored in material rows.
GGX = 0
BECKMANN = 1
#: Scene-file names of the distributions.
DISTRIBUTIONS = {"ggx": GGX, "beckmann": BECKMANN}

CORRELATED = 0
SEPARABLE = 1
#: Masking-shadowing forms by the name materials take (module docstring).
MASKINGS = {"correlated": CORRELATED, "separable": SEPARABLE}


def lobe_widths(
    distribution: str,
    masking: str,
    alpha: float,
    alpha_x: float | None,
    alpha_y: float | None,
) -> tuple[float, float, float]:
    """A rough material's lobe parameters checked: ``(alpha, alpha_x, alpha_y)``, the
    axes defaulting to ``alpha``; an unknown distribution or masking name, or a
    negative width, is a :class:`LuxelError` naming the parameter."""
    if masking not in MASKINGS:
        raise LuxelError(f"unknown 'masking' {masking!r}; known: " + ", ".join(MASKINGS))
    if distribution not in DISTRIBUTIONS:
        raise LuxelError(
            f"unknown 'distribution' {distribution!r}; known: " + ", ".join(DISTRIBUTIONS)
        )
    alpha = real("alpha", alpha, lo=0.0)
    ax = alpha if alpha_x is None else real("alpha_x", alpha_x, lo=0.0)
    ay = alpha if alpha_y is None else real("alpha_y", alpha_y, lo=0.0)
    return alpha, ax, ay


@device
def ggx_is_smooth(alpha_x, alpha_y):
    return max(alpha_x, alpha_y) < SMOOTH_ALPHA


@device
def ggx_d(h, alpha_x, alpha_y):
    """D(h) = 1 / (pi ax ay (hx^2/ax^2 + hy^2/ay^2 + hz^2)^2) for h.z > 0, else 0."""
    if h[2] <= 0.0:
        return 0.0
    x = h[0] / alpha_x
    y = h[1] / alpha_y
    s = x * x + y * y + h[2] * h[2]
    return 1.0 / (math.pi * alpha_x * alpha_y * s * s)


@device
def ggx_lambda(w, alpha_x, alpha_y):
    """Lambda(w) = (sqrt(1 + (ax^2 wx^2 + ay^2 wy^2) / wz^2) - 1) / 2."""
    z2 = w[2] * w[2]
    if z2 == 0.0:
        return math.inf
    t = (alpha_x * alpha_x * w[0] * w[0] + alpha_y * alpha_y * w[1] * w[1]) / z2
    return 0.5 * (math.sqrt(1.0 + t) - 1.0)


@device
def ggx_g1(w, alpha_x, alpha_y):
    return 1.0 / (1.0 + ggx_lambda(w, alpha_x, alpha_y))


@device
def ggx_g2(wo, wi, alpha_x, alpha_y):
    """Height-correlated Smith masking-shadowing (Heitz 2014)."""
    return 1.0 / (
        1.0 + ggx_lambda(wo, alpha_x, alpha_y) + ggx_lambda(wi, alpha_x, alpha_y)
    )


@device
def ggx_visible_pdf(wo, h, alpha_x, alpha_y):
    """Density of ``ggx_sample_visible`` in solid angle of ``h``; ``wo.z > 0``."""
    woh = wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2]
    if woh <= 0.0 or wo[2] <= 0.0:
        return 0.0
    return ggx_g1(wo, alpha_x, alpha_y) * woh * ggx_d(h, alpha_x, alpha_y) / wo[2]


@device
def ggx_sample_visible(wo, alpha_x, alpha_y, u1, u2):
    """A microfacet normal drawn from D_wo; ``wo.z > 0``. Heitz 2018, listing 1."""
    # Stretch wo to the configuration where the distribution is the unit hemisphere.
    vh = normalize((alpha_x * wo[0], alpha_y * wo[1], wo[2]))
    # Orthonormal basis around vh (the listing's T1, T2; T1 = x when vh is the pole).
    lensq = vh[0] * vh[0] + vh[1] * vh[1]
    if lensq > 0.0:
        inv = 1.0 / math.sqrt(lensq)
        t1 = (-vh[1] * inv, vh[0] * inv, 0.0)
    else:
        t1 = (1.0, 0.0, 0.0)
    t2 = cross(vh, t1)
    # Uniform disk sample, warped onto the projected visible half-disk.
    r = math.sqrt(u1)
    phi = 2.0 * math.pi * u2
    p1 = r * math.cos(phi)
    p2 = r * math.sin(phi)
    s = 0.5 * (1.0 + vh[2])
    p2 = (1.0 - s) * math.sqrt(max(0.0, 1.0 - p1 * p1)) + s * p2
    p3 = math.sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2))
    nh = (
        p1 * t1[0] + p2 * t2[0] + p3 * vh[0],
        p1 * t1[1] + p2 * t2[1] + p3 * vh[1],
        p1 * t1[2] + p2 * t2[2] + p3 * vh[2],
    )
    # Unstretch back to the ellipsoid configuration.
    return normalize((alpha_x * nh[0], alpha_y * nh[1], max(0.0, nh[2])))


@device
def beckmann_d(h, alpha_x, alpha_y):
    """D(h) = exp(-(hx^2/ax^2 + hy^2/ay^2) / hz^2) / (pi ax ay hz^4) for h.z > 0."""
    if h[2] <= 0.0:
        return 0.0
    z2 = h[2] * h[2]
    x = h[0] / alpha_x
    y = h[1] / alpha_y
    return math.exp(-(x * x + y * y) / z2) / (math.pi * alpha_x * alpha_y * z2 * z2)


@device
def beckmann_lambda(w, alpha_x, alpha_y):
    """Lambda(w) = (exp(-a^2) / (a sqrt(pi)) - erfc(a)) / 2, a = 1 / (alpha tan theta).

    Walter et al. 2007, eq. 27 (G1 = 1 / (1 + Lambda)), written with erfc so that it
    does not cancel to noise for directions near the normal; alpha is the width
    projected on the direction's azimuth, as for GGX.
    """
    t = math.sqrt(alpha_x * alpha_x * w[0] * w[0] + alpha_y * alpha_y * w[1] * w[1])
    if t == 0.0:
        return 0.0
    if w[2] == 0.0:
        return math.inf
    a = abs(w[2]) / t
    return 0.5 * (math.exp(-a * a) / (a * math.sqrt(math.pi)) - math.erfc(a))


@device
def beckmann_sample(alpha_x, alpha_y, u1, u2):
    """A normal h with density D(h) h.z (Walter et al. 2007, eq. 28, anisotropic).

    The azimuth follows its marginal 1 / (2 pi ax ay (cos^2/ax^2 + sin^2/ay^2)) through
    tan phi = (ay / ax) tan(2 pi u2); given phi, tan^2 theta / A is exponential with
    A = 1 / (cos^2 phi / ax^2 + sin^2 phi / ay^2).
    """
    t = 2.0 * math.pi * u2
    phi = math.atan2(alpha_y * math.sin(t), alpha_x * math.cos(t))
    c = math.cos(phi)
    s = math.sin(phi)
    inv_a = c * c / (alpha_x * alpha_x) + s * s / (alpha_y * alpha_y)
    tan2 = -math.log1p(-u1) / inv_a
    cos_t = 1.0 / math.sqrt(1.0 + tan2)
    sin_t = math.sqrt(max(0.0, 1.0 - cos_t * cos_t))
    return (sin_t * c, sin_t * s, cos_t)


@device
def beckmann_pdf(h, alpha_x, alpha_y):
    """Density of ``beckmann_sample`` in solid angle of ``h``."""
    return beckmann_d(h, alpha_x, alpha_y) * max(h[2], 0.0)


@device
def mf_d(dist, h, alpha_x, alpha_y):
    if dist == BECKMANN:
        return beckmann_d(h, alpha_x, alpha_y)
    return ggx_d(h, alpha_x, alpha_y)


@device
def mf_g2(dist, wo, wi, alpha_x, alpha_y):
    """Height-correlated Smith G2 = 1 / (1 + Lambda(wo) + Lambda(wi)) of either D."""
    if dist == BECKMANN:
        lam = beckmann_lambda(wo, alpha_x, alpha_y) + beckmann_lambda(
            wi, alpha_x, alpha_y
        )
        return 1.0 / (1.0 + lam)
    return ggx_g2(wo, wi, alpha_x, alpha_y)


@device
def mf_g(dist, masking, wo, wi, alpha_x, alpha_y):
    """The masking-shadowing ``masking`` (``CORRELATED`` or ``SEPARABLE``) of either D."""
    if masking != SEPARABLE:
        return mf_g2(dist, wo, wi, alpha_x, alpha_y)
    if dist == BECKMANN:
        lo = beckmann_lambda(wo, alpha_x, alpha_y)
        li = beckmann_lambda(wi, alpha_x, alpha_y)
    else:
        lo = ggx_lambda(wo, alpha_x, alpha_y)
        li = ggx_lambda(wi, alpha_x, alpha_y)
    return 1.0 / ((1.0 + lo) * (1.0 + li))


@device
def mf_sample(dist, wo, alpha_x, alpha_y, u1, u2):
    """A microfacet normal for ``wo`` (``wo.z > 0``); its density is ``mf_pdf``."""
    if dist == BECKMANN:
        return beckmann_sample(alpha_x, alpha_y, u1, u2)
    return ggx_sample_visible(wo, alpha_x, alpha_y, u1, u2)


@device
def mf_pdf(dist, wo, h, alpha_x, alpha_y):
    """Density of ``mf_sample(dist, wo, ...)`` at ``h``, zero where ``wo.h <= 0``."""
    if dist == BECKMANN:
        if wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2] <= 0.0:
            return 0.0
        return beckmann_pdf(h, alpha_x, alpha_y)
    return ggx_visible_pdf(wo, h, alpha_x, alpha_y)
