"""Rough conductor material (``conductor``): metals, microfacets, complex-IOR Fresnel.

f(wo, wi) = R F(wo.h) D(h) G2(wo, wi) / (4 |cos theta_o| |cos theta_i|), the microfacet
BRDF of Walter et al. 2007 (eq. 20) with the GGX (Trowbridge-Reitz) or Beckmann
distribution D, Smith height-correlated masking-shadowing G2 (see
:mod:`luxel.materials.microfacet`) and the
exact unpolarised Fresnel reflectance F of a conductor with complex IOR eta + i k per RGB
channel (pbrt-v4 chapter 9, ``FrComplex``). Two-sided. Only single scattering is
modelled, so rough metals lose a little energy (the albedo is below 1, increasingly so as
alpha grows).

Parameters
----------
material : str, default "Cu"
    Preset for ``eta`` and ``k``, a key of ``METALS`` (case-insensitive).
eta : rgb or float, default from ``material``
    Real part of the IOR relative to the outside, > 0.
k : rgb or float, default from ``material``
    Imaginary part (extinction coefficient), >= 0.
distribution : {"ggx", "beckmann"}, default "ggx"
    Microfacet normal distribution. GGX (pbrt-v4's only choice) has long tails around
    highlights; Beckmann (Mitsuba 3's default for ``roughconductor``) falls off like a
    Gaussian, so the same alpha gives a tighter halo.
masking : {"correlated", "separable"}, default "correlated"
    Smith masking-shadowing: height-correlated (pbrt-v4) or G1 G1 (Mitsuba 3), see
    :mod:`luxel.materials.microfacet`.
alpha : float, default 0.1
    Width alpha >= 0 (not squared: a Disney/Unreal "roughness" r is alpha = r^2).
    Below ``SMOOTH_ALPHA`` = 1e-3 the conductor is a smooth, delta (mirror-like) surface.
alpha_x, alpha_y : float, default ``alpha``
    Anisotropic widths along the local x (first tangent of the shading frame) and y axes.
    When the lobe is rough, an axis narrower than ``MIN_ALPHA`` = 1e-4 is widened to it.
specular_reflectance : rgb or float, default (1.0, 1.0, 1.0)
    Tint R of the reflection, in [0, 1]. Texturable: this is the base colour. Leave at 1
    for physical realism.

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``TINT`` specular_reflectance (3 cells, texturable, the base colour), ``ETA`` (3),
    ``K`` (3), ``ALPHA_X``, ``ALPHA_Y``, ``DISTRIBUTION`` (``microfacet.GGX`` /
    ``microfacet.BECKMANN``), ``MASKING`` (``microfacet.CORRELATED`` /
    ``SEPARABLE``). The widths are not texturable yet: the kernel relies on
    ``params()`` widening a rough lobe's narrow axis.

Sampling
    GGX: microfacet normals from the distribution of visible normals (Heitz, "Sampling
    the GGX Distribution of Visible Normals", JCGT 7(4), 2018), reflected: pdf =
    D_wo(h) / (4 wo.h) = G1(wo) D(h) / (4 cos theta_o). Beckmann: normals from
    D(h) cos theta_h (Walter et al. 2007, eq. 28), pdf = D(h) cos theta_h / (4 wo.h).
    Reflections below the horizon are failed samples. In the smooth case, wi is the
    mirror direction with probability 1 and f = R F(cos theta_o) / |cos theta_i|.

Example
    ``{"type": "conductor", "material": "Au", "alpha": 0.05}``
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.bsdf import register_material
from luxel.materials.fresnel import fresnel_conductor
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
from luxel.materials.validation import rgb
from luxel.util.jit import device
from luxel.util.vecmath import normalize, reflect

__all__ = [
    "MAT_CONDUCTOR",
    "METALS",
    "Conductor",
    "conductor_eval",
    "conductor_pdf",
    "conductor_sample",
]

TINT = 0
ETA = 3
K = 6
ALPHA_X = 9
ALPHA_Y = 10
DISTRIBUTION = 11
MASKING = 12
LAYOUT = Layout(
    MAT_PARAMS,
    [
        Param("specular_reflectance", TINT, 3, texturable=True),
        Param("eta", ETA, 3),
        Param("k", K, 3),
        Param("alpha_x", ALPHA_X),
        Param("alpha_y", ALPHA_Y),
        Param("distribution", DISTRIBUTION),
        Param("masking", MASKING),
    ],
)

RGB = tuple[float, float, float]

#: Smallest width stored for either axis of a rough (non-delta) lobe.
MIN_ALPHA = 1e-4

#: (eta, k) at 650 / 550 / 450 nm (R / G / B), from RefractiveIndex.INFO's "3D" data set
#: as tabulated by C. Hindefjord, "RGB IOR values for common metals",
#: https://chris.hindefjord.se/resources/rgb-ior-metals/ (accessed 2026).
METALS: dict[str, tuple[RGB, RGB]] = {
    "Ag": ((0.15943, 0.14512, 0.13547), (3.92910, 3.19000, 2.38080)),
    "Al": ((1.34560, 0.96521, 0.61722), (7.47460, 6.39950, 5.30310)),
    "Au": ((0.18299, 0.42108, 1.37340), (3.42420, 2.34590, 1.77040)),
    "Cu": ((0.27105, 0.67693, 1.31640), (3.60920, 2.62480, 2.29210)),
    "CuZn": ((0.44400, 0.52700, 1.09400), (3.69500, 2.76500, 1.82900)),
    "Fe": ((2.91140, 2.94970, 2.58450), (3.08930, 2.93180, 2.76700)),
    "Pt": ((2.37570, 2.08470, 1.84530), (4.26550, 3.71530, 3.13650)),
    "Ti": ((2.74070, 2.54180, 2.26700), (3.81430, 3.43450, 3.03850)),
}


@dataclass(frozen=True)
class Conductor:
    """Microfacet conductor; ``eta``/``k`` default to the ``material`` preset's values."""

    material: str = "Cu"
    eta: RGB | None = None
    k: RGB | None = None
    alpha: float = 0.1
    alpha_x: float | None = None
    alpha_y: float | None = None
    specular_reflectance: RGB = (1.0, 1.0, 1.0)
    distribution: str = "ggx"
    masking: str = "correlated"

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:

        if not isinstance(self.material, str):
            raise LuxelError(f"'material' must be a metal name, got {self.material!r}")
        presets = {name.lower(): name for name in METALS}
        key = presets.get(self.material.lower())
        if key is None:
            raise LuxelError(
                f"unknown metal {self.material!r} for 'material'; "
                f"known: {', '.join(METALS)}"
            )
        eta, k = METALS[key]
        if self.eta is not None:
            eta = rgb("eta", self.eta, lo=0.0, lo_open=True)
        if self.k is not None:
            k = rgb("k", self.k)
        alpha, ax, ay = lobe_widths(self.distribution, self.masking, self.alpha,
                                    self.alpha_x, self.alpha_y)  # fmt: skip
        for name, value in (
            ("material", key),
            ("eta", eta),
            ("k", k),
            ("alpha", alpha),
            ("alpha_x", ax),
            ("alpha_y", ay),
            (
                "specular_reflectance",
                rgb("specular_reflectance", self.specular_reflectance, hi=1.0),
            ),
        ):
            object.__setattr__(self, name, value)

    @classmethod
    def white(cls) -> Conductor:
        """Its most reflective energy-conserving configuration: what the material
        registry's white-furnace test checks (``tests/luxel/materials``)."""
        return cls(specular_reflectance=1.0)

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        ax, ay = float(self.alpha_x or 0.0), float(self.alpha_y or 0.0)
        if max(ax, ay) >= SMOOTH_ALPHA:
            # A rough lobe with one zero axis would divide by zero in D (pbrt-v4 clamps
            # the same way in TrowbridgeReitzDistribution).
            ax, ay = max(ax, MIN_ALPHA), max(ay, MIN_ALPHA)
        return LAYOUT.pack(
            specular_reflectance=self.specular_reflectance,
            eta=self.eta,
            k=self.k,
            alpha_x=ax,
            alpha_y=ay,
            distribution=DISTRIBUTIONS[self.distribution],
            masking=MASKINGS[self.masking],
        )


@device
def _fresnel_rgb(params, cos_theta):
    return (
        fresnel_conductor(cos_theta, params[ETA], params[K]),
        fresnel_conductor(cos_theta, params[ETA + 1], params[K + 1]),
        fresnel_conductor(cos_theta, params[ETA + 2], params[K + 2]),
    )


@device
def _eval_upper(params, wo, wi):
    """f for wo, wi both in the upper hemisphere, rough case."""
    ax = params[ALPHA_X]
    ay = params[ALPHA_Y]
    dist = int(params[DISTRIBUTION])
    h = normalize((wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]))
    woh = wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2]
    F = _fresnel_rgb(params, woh)
    G = mf_g(dist, params[MASKING], wo, wi, ax, ay)
    s = mf_d(dist, h, ax, ay) * G / (4.0 * wo[2] * wi[2])
    return (params[TINT] * F[0] * s, params[TINT + 1] * F[1] * s,
            params[TINT + 2] * F[2] * s)  # fmt: skip


@device
def _pdf_upper(params, wo, wi):
    h = normalize((wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]))
    woh = wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2]
    if woh <= 0.0:
        return 0.0
    return mf_pdf(int(params[DISTRIBUTION]), wo, h, params[ALPHA_X],
                  params[ALPHA_Y]) / (4.0 * woh)  # fmt: skip


@device
def conductor_eval(params, wo, wi):
    if wo[2] * wi[2] <= 0.0 or ggx_is_smooth(params[ALPHA_X], params[ALPHA_Y]):
        return (0.0, 0.0, 0.0)
    # Two-sided: mirror both directions to +z.
    return _eval_upper(params, (wo[0], wo[1], abs(wo[2])), (wi[0], wi[1], abs(wi[2])))


@device
def conductor_pdf(params, wo, wi):
    if wo[2] * wi[2] <= 0.0 or ggx_is_smooth(params[ALPHA_X], params[ALPHA_Y]):
        return 0.0
    return _pdf_upper(params, (wo[0], wo[1], abs(wo[2])), (wi[0], wi[1], abs(wi[2])))


@device
def conductor_sample(params, wo, uc, u1, u2):
    fail = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False)
    if wo[2] == 0.0:
        return fail
    sign = 1.0 if wo[2] > 0.0 else -1.0
    if ggx_is_smooth(params[ALPHA_X], params[ALPHA_Y]):
        F = _fresnel_rgb(params, wo[2])
        s = 1.0 / abs(wo[2])
        f = (params[TINT] * F[0] * s, params[TINT + 1] * F[1] * s,
             params[TINT + 2] * F[2] * s)  # fmt: skip
        return (-wo[0], -wo[1], wo[2]), f, 1.0, True
    wo_up = (wo[0], wo[1], abs(wo[2]))
    h = mf_sample(int(params[DISTRIBUTION]), wo_up, params[ALPHA_X], params[ALPHA_Y],
                  u1, u2)  # fmt: skip
    wi = reflect(wo_up, h)
    # (A Beckmann normal facing away from wo reflects below the horizon too.)
    if wi[2] <= 0.0:
        return fail
    f = _eval_upper(params, wo_up, wi)
    pdf = _pdf_upper(params, wo_up, wi)
    return (wi[0], wi[1], sign * wi[2]), f, pdf, False


@device
def conductor_is_delta(params):
    return ggx_is_smooth(params[ALPHA_X], params[ALPHA_Y])


MAT_CONDUCTOR = register_material(
    "conductor", Conductor, layout=LAYOUT, base="specular_reflectance", tag=4,
    eval=conductor_eval, pdf=conductor_pdf, sample=conductor_sample,
    is_delta=conductor_is_delta,
)  # fmt: skip
