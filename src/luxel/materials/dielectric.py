"""Dielectric material (``dielectric``): glass, water; a smooth or a rough interface.

Smooth (``alpha`` below ``SMOOTH_ALPHA``): light is reflected with the exact unpolarised
Fresnel reflectance F and refracted by Snell's law with probability 1 - F, including
total internal reflection (pbrt-v4 section 9.5, ``DielectricBxDF`` in its smooth case).

Rough: the microfacet BSDF of Walter et al. 2007 ("Microfacet Models for Refraction
through Rough Surfaces"), reflection and transmission through microfacets of normal m
with the GGX or Beckmann distribution D and the height-correlated Smith G2:

    f_r = R F(wo.m) D(m) G2 / (4 |cos theta_o cos theta_i|)                (eq. 20)
    f_t = T (1 - F) D(m) G2 |wi.m| |wo.m| / (|cos theta_o cos theta_i|
          (wi.m + wo.m / eta')^2) / eta'^2                              (eq. 21)

with m the generalised half vector, wo + eta' wi normalised toward +z (eq. 16), eta' the
relative IOR from wo's side to wi's, and microfacets whose side disagrees with the macro
surface for either direction discarded (pbrt-v4 9.7). Sampling draws m (GGX: visible
normals, Heitz 2018; Beckmann: D(m) cos theta_m), then reflects with probability F(wo.m)
or refracts, with the Jacobians dwi/dm of eq. 14 (reflection) and eq. 17 (refraction).
Single scattering only: a rough dielectric loses a little energy, more as alpha grows.

The front side (+z of the shading frame) is
the outside, with index ``ext_ior``; the back side is the inside, with ``int_ior``; the
sign of wo.z tells the kernel which side the ray is on.

Refracted radiance is scaled by 1 / eta'^2, eta' the relative IOR crossed toward the
viewer (pbrt-v4 section 9.5.2, "non-symmetric scattering and refraction"): radiance is
compressed into a smaller solid angle inside the denser medium. Without that scaling,
reflection plus transmission is exactly 1 (the white furnace property the tests check).

Parameters
----------
int_ior : float or str, default 1.5
    Index of refraction of the inside, > 0, or a name from ``IOR_TABLE``.
ext_ior : float or str, default 1.0
    Index of refraction of the outside, > 0, or a name from ``IOR_TABLE``.
specular_reflectance : rgb or float, default (1.0, 1.0, 1.0)
    Tint of the reflected light, in [0, 1]. Leave at 1 for physical realism.
specular_transmittance : rgb or float, default (1.0, 1.0, 1.0)
    Tint of the refracted light, in [0, 1]. Texturable: this is the base colour.
alpha : float, default 0.0
    Microfacet width (not squared: pbrt-v4's ``roughness`` r with ``remaproughness``
    gives alpha = sqrt(r)); below ``SMOOTH_ALPHA`` = 1e-3 the interface is smooth.
alpha_x, alpha_y : float, default ``alpha``
    Anisotropic widths along the shading frame's first tangent and the other.
distribution : {"ggx", "beckmann"}, default "ggx"
    pbrt-v4 has GGX (Trowbridge-Reitz) only; Mitsuba 3's ``roughdielectric`` defaults to
    Beckmann.
masking : {"correlated", "separable"}, default "correlated"
    Smith masking-shadowing: height-correlated (pbrt-v4) or G1 G1 (Mitsuba 3), see
    :mod:`luxel.materials.microfacet`.

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``TRANSMITTANCE`` specular_transmittance (3 cells, texturable, the base colour),
    ``REFLECTANCE`` specular_reflectance (3 cells, texturable), ``INT_IOR``,
    ``EXT_IOR``, ``ETA`` = int_ior / ext_ior, ``ALPHA_X``, ``ALPHA_Y``,
    ``DISTRIBUTION`` (``microfacet.GGX`` / ``microfacet.BECKMANN``), ``MASKING``
    (``microfacet.CORRELATED`` / ``microfacet.SEPARABLE``).

Sampling (smooth)
    Delta lobes only. Reflection is chosen with probability F (returned as ``pdf``),
    with f = R F / |cos theta_i|; refraction with probability 1 - F, with
    f = T (1 - F) / (|cos theta_i| eta'^2). The path weight f |cos theta_i| / pdf is
    therefore R, or T / eta'^2.

Examples
    ``{"type": "dielectric", "int_ior": "bk7", "ext_ior": "air"}``;
    frosted glass: ``{"type": "dielectric", "alpha": 0.2}``
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.bsdf import register_material
from luxel.materials.fresnel import fresnel_dielectric, refract, refract_about
from luxel.materials.microfacet import (
    DISTRIBUTIONS,
    MASKINGS,
    SMOOTH_ALPHA,
    ggx_is_smooth,
    lobe_widths,
    mf_d,
    mf_g,
    mf_pdf,
    mf_sample,
)
from luxel.materials.validation import real, rgb
from luxel.util.jit import device
from luxel.util.vecmath import dot, neg, normalize

__all__ = [
    "MAT_DIELECTRIC",
    "IOR_TABLE",
    "ior_value",
    "Dielectric",
    "dielectric_eval",
    "dielectric_pdf",
    "dielectric_sample",
]

TRANSMITTANCE = 0
REFLECTANCE = 3
INT_IOR = 6
EXT_IOR = 7
ETA = 8
ALPHA_X = 9
ALPHA_Y = 10
DISTRIBUTION = 11
MASKING = 12
LAYOUT = Layout(
    MAT_PARAMS,
    [
        Param("specular_transmittance", TRANSMITTANCE, 3, texturable=True),
        Param("specular_reflectance", REFLECTANCE, 3, texturable=True),
        Param("int_ior", INT_IOR),
        Param("ext_ior", EXT_IOR),
        Param("eta", ETA),
        Param("alpha_x", ALPHA_X),
        Param("alpha_y", ALPHA_Y),
        Param("distribution", DISTRIBUTION),
        Param("masking", MASKING),
    ],
)

#: Smallest width stored for either axis of a rough (non-delta) lobe, as the conductor.
MIN_ALPHA = 1e-4

#: Named indices of refraction, the values of Mitsuba 3's dielectric IOR list (plugin
#: reference, "dielectric"), at about 589 nm.
IOR_TABLE: dict[str, float] = {
    "vacuum": 1.0,
    "air": 1.00028,
    "water": 1.3330,
    "water ice": 1.31,
    "acetone": 1.36,
    "ethanol": 1.361,
    "fused quartz": 1.458,
    "pyrex": 1.470,
    "acrylic glass": 1.49,
    "polypropylene": 1.49,
    "bk7": 1.5046,
    "sodium chloride": 1.544,
    "amber": 1.55,
    "pet": 1.5750,
    "diamond": 2.419,
}


def ior_value(name: str, value: float | str) -> float:
    """An index of refraction given as a number (> 0) or a name of ``IOR_TABLE``."""
    if isinstance(value, str):
        try:
            return IOR_TABLE[value.lower()]
        except KeyError:
            raise LuxelError(
                f"unknown IOR name {value!r} for {name!r}; known: {', '.join(IOR_TABLE)}"
            ) from None
    return real(name, value, lo=0.0, lo_open=True)


@dataclass(frozen=True)
class Dielectric:
    """Smooth or rough interface of two dielectrics; IORs may be names (``"bk7"``)."""

    int_ior: float | str = 1.5
    ext_ior: float | str = 1.0
    specular_reflectance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    specular_transmittance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    alpha: float = 0.0
    alpha_x: float | None = None
    alpha_y: float | None = None
    distribution: str = "ggx"
    masking: str = "correlated"

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:

        object.__setattr__(self, "int_ior", ior_value("int_ior", self.int_ior))
        object.__setattr__(self, "ext_ior", ior_value("ext_ior", self.ext_ior))
        for name in ("specular_reflectance", "specular_transmittance"):
            object.__setattr__(self, name, rgb(name, getattr(self, name), hi=1.0))
        widths = lobe_widths(self.distribution, self.masking, self.alpha, self.alpha_x,
                             self.alpha_y)  # fmt: skip
        for name, value in zip(("alpha", "alpha_x", "alpha_y"), widths, strict=True):
            object.__setattr__(self, name, value)

    @property
    def smooth(self) -> bool:
        """Whether the interface is a delta (both widths below ``SMOOTH_ALPHA``)."""
        return max(self.alpha_x, self.alpha_y) < SMOOTH_ALPHA

    @property
    def eta(self) -> float:
        """Relative IOR int_ior / ext_ior."""
        return float(self.int_ior) / float(self.ext_ior)

    @classmethod
    def white(cls) -> Dielectric:
        """Its most reflective energy-conserving configuration: what the material
        registry's white-furnace test checks (``tests/luxel/materials``)."""
        return cls()

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        ax, ay = self.alpha_x, self.alpha_y
        if not self.smooth:  # a rough lobe with one delta-thin axis overflows D
            ax, ay = max(ax, MIN_ALPHA), max(ay, MIN_ALPHA)
        return LAYOUT.pack(
            specular_transmittance=self.specular_transmittance,
            specular_reflectance=self.specular_reflectance,
            int_ior=self.int_ior,
            ext_ior=self.ext_ior,
            eta=self.eta,
            alpha_x=ax,
            alpha_y=ay,
            distribution=DISTRIBUTIONS[self.distribution],
            masking=MASKINGS[self.masking],
        )


@device
def _half_vector(params, wo, wi):
    """``(ok, m, etap)``: the generalised half vector of ``wo`` and ``wi`` (Walter et al.
    2007, eq. 16) toward +z and the relative IOR crossed; ``ok`` False where the pair
    has no microfacet between them that faces both the same way as the macro surface
    (pbrt-v4 9.7.2, ``DielectricBxDF::f``)."""
    co = wo[2]
    ci = wi[2]
    none = (False, (0.0, 0.0, 1.0), 1.0)
    if co == 0.0 or ci == 0.0:
        return none
    etap = 1.0
    if co * ci < 0.0:
        etap = params[ETA] if co > 0.0 else 1.0 / params[ETA]
    m = (wo[0] + etap * wi[0], wo[1] + etap * wi[1], wo[2] + etap * wi[2])
    if m[0] * m[0] + m[1] * m[1] + m[2] * m[2] == 0.0:
        return none
    m = normalize(m)
    if m[2] < 0.0:
        m = neg(m)
    if dot(m, wi) * ci <= 0.0 or dot(m, wo) * co <= 0.0:
        return none
    return True, m, etap


@device
def _rough_eval_pdf(params, wo, wi):
    """``(f, pdf)`` of the rough interface (module docstring, eqs. 14, 17, 20, 21)."""
    black = (0.0, 0.0, 0.0)
    ok, m, etap = _half_vector(params, wo, wi)
    if not ok:
        return black, 0.0
    ax = params[ALPHA_X]
    ay = params[ALPHA_Y]
    dist = params[DISTRIBUTION]
    cos_om = dot(wo, m)
    cos_im = dot(wi, m)
    F = fresnel_dielectric(cos_om, params[ETA])
    D = mf_d(dist, m, ax, ay)
    G = mf_g(dist, params[MASKING], wo, wi, ax, ay)
    # Density of m: sampled as seen from wo's side (the distribution is symmetric).
    pdf_m = mf_pdf(dist, wo if wo[2] > 0.0 else neg(wo), m, ax, ay)
    cos_cos = abs(wo[2] * wi[2])
    if etap == 1.0:
        v = F * D * G / (4.0 * cos_cos)
        pdf = F * pdf_m / (4.0 * abs(cos_om))
        k = REFLECTANCE
    else:
        s = cos_im + cos_om / etap
        s2 = s * s
        v = (1.0 - F) * D * G * abs(cos_im * cos_om) / (cos_cos * s2) / (etap * etap)
        pdf = (1.0 - F) * pdf_m * abs(cos_im) / s2
        k = TRANSMITTANCE
    return (params[k] * v, params[k + 1] * v, params[k + 2] * v), pdf


@device
def dielectric_eval(params, wo, wi):
    if ggx_is_smooth(params[ALPHA_X], params[ALPHA_Y]):
        return (0.0, 0.0, 0.0)
    return _rough_eval_pdf(params, wo, wi)[0]


@device
def dielectric_pdf(params, wo, wi):
    if ggx_is_smooth(params[ALPHA_X], params[ALPHA_Y]):
        return 0.0
    return _rough_eval_pdf(params, wo, wi)[1]


@device
def _rough_sample(params, wo, uc, u1, u2):
    fail = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False)
    up = wo if wo[2] > 0.0 else neg(wo)
    m = mf_sample(params[DISTRIBUTION], up, params[ALPHA_X], params[ALPHA_Y], u1, u2)
    cos_om = dot(wo, m)
    if cos_om * wo[2] <= 0.0:  # a Beckmann normal facing away from wo
        return fail
    F = fresnel_dielectric(cos_om, params[ETA])
    if uc < F:
        wi = (2.0 * cos_om * m[0] - wo[0], 2.0 * cos_om * m[1] - wo[1],
              2.0 * cos_om * m[2] - wo[2])  # fmt: skip
        if wi[2] * wo[2] <= 0.0:
            return fail
    else:
        ok, wi, _ = refract_about(wo, m, params[ETA])
        if not ok or wi[2] * wo[2] >= 0.0:
            return fail
    # f and pdf from the pair itself, so that they equal dielectric_eval/pdf exactly.
    f, pdf = _rough_eval_pdf(params, wo, wi)
    if pdf == 0.0:
        return fail
    return wi, f, pdf, False


@device
def dielectric_sample(params, wo, uc, u1, u2):
    fail = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False)
    if wo[2] == 0.0:
        return fail
    if not ggx_is_smooth(params[ALPHA_X], params[ALPHA_Y]):
        return _rough_sample(params, wo, uc, u1, u2)
    eta = params[ETA]
    F = fresnel_dielectric(wo[2], eta)
    if uc < F:
        # Reflection (always, under total internal reflection where F = 1).
        s = F / abs(wo[2])
        return (
            (-wo[0], -wo[1], wo[2]),
            (
                params[REFLECTANCE] * s,
                params[REFLECTANCE + 1] * s,
                params[REFLECTANCE + 2] * s,
            ),  # fmt: skip
            F,
            True,
        )
    ok, wi, etap = refract(wo, eta)
    if not ok or wi[2] == 0.0:
        return fail
    T = 1.0 - F
    s = T / (abs(wi[2]) * etap * etap)
    k = TRANSMITTANCE
    return wi, (params[k] * s, params[k + 1] * s, params[k + 2] * s), T, True


@device
def dielectric_is_delta(params):
    return ggx_is_smooth(params[ALPHA_X], params[ALPHA_Y])


@device
def dielectric_eta(params, wo, wi):
    # eta' of a refraction: the IOR on wi's side over wo's (luxel.materials.bsdf).
    if wo[2] * wi[2] >= 0.0:
        return 1.0
    return params[ETA] if wo[2] > 0.0 else 1.0 / params[ETA]


MAT_DIELECTRIC = register_material(
    "dielectric", Dielectric, layout=LAYOUT, base="specular_transmittance", tag=3,
    eval=dielectric_eval, pdf=dielectric_pdf, sample=dielectric_sample,
    is_delta=dielectric_is_delta, eta=dielectric_eta,
)  # fmt: skip
