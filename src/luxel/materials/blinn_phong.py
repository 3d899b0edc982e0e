"""Normalised Blinn-Phong material (``blinn_phong``): Lambert plus a glossy lobe.

f(wo, wi) = kd / pi + ks (n + 8) / (8 pi) cos^n theta_h, with theta_h the angle between
the half vector h = normalize(wo + wi) and the normal. The factor (n + 8) / (8 pi) is the
approximate energy normalisation of the specular lobe derived in R. Driscoll, "Energy
Conservation In Games" (2009), so that ``specular`` reads as a reflectance whatever the
exponent. Two-sided; reciprocal (h is symmetric in wo and wi).

Parameters
----------
diffuse : rgb or float, default (0.5, 0.5, 0.5)
    Diffuse reflectance kd, in [0, 1]. Texturable: this is the base colour.
specular : rgb or float, default (0.2, 0.2, 0.2)
    Specular reflectance ks, in [0, 1].
exponent : float, default 32.0
    Blinn exponent n >= 0; larger is shinier (n = 0 is a second Lambertian lobe).
normalization : {"driscoll", "exact"}, default "driscoll"
    ``driscoll`` is the seed's (n + 8) / (8 pi). ``exact`` divides it by A(0) below, the
    lobe's albedo at normal incidence, so that ``diffuse + specular <= 1`` really bounds
    the albedo at every angle (white furnace <= 1, with equality at normal incidence
    for ks = 1).

Energy conservation
    ``diffuse + specular <= 1`` per channel is required: the constructor raises
    :class:`LuxelError` otherwise. A texture cannot be checked in advance, so the kernel
    clamps the textured kd to ``1 - ks`` per channel.

    The normalisation is approximate. With ks = 1 the exact directional albedo
    A(theta_o) = int f |cos theta_i| dwi is largest at normal incidence (measured, table
    below), where it has a closed form (substitute h.z = c, cos theta_i = 2 c^2 - 1,
    dwi = 4 c dh and integrate c from 1/sqrt(2) to 1):

        A(0) = (n + 8) [2 (1 - 2^(-(n+4)/2)) / (n + 4) - (1 - 2^(-(n+2)/2)) / (n + 2)].

    A(0) = 1 for n = 0 and exceeds 1 for every n > 0; the excess A(0) - 1 peaks at 7.52 %
    near n = 8.76 and tends to (2n - 8) / (n^2 + 6n + 8) ~ 2 / n. With a diffuse part the
    albedo is kd + ks A(theta_o) <= 1 + 0.0752 ks. Measured with ks = 1, kd = 0:

    ===== ====== ====== ====== ====== ====== ====== ====== ======
    n      0 deg 10 deg 20 deg 30 deg 45 deg 60 deg 75 deg 85 deg
    ===== ====== ====== ====== ====== ====== ====== ====== ======
    1     1.0243 1.0191 1.0037 0.9780 0.9201 0.8388 0.7332 0.6479
    2     1.0417 1.0322 1.0040 0.9579 0.8586 0.7292 0.5784 0.4711
    8     1.0750 1.0516 0.9841 0.8799 0.6795 0.4651 0.2752 0.1746
    32    1.0458 1.0162 0.9311 0.8007 0.5561 0.3122 0.1293 0.0558
    128   1.0145 0.9843 0.8976 0.7648 0.5152 0.2655 0.0831 0.0217
    1024  1.0019 0.9718 0.8849 0.7519 0.5019 0.2519 0.0689 0.0096
    ===== ====== ====== ====== ====== ====== ====== ====== ======

    (scipy ``dblquad``; the n = 1024 row by 10^6 samples, standard error < 1e-4.)

    So the lobe gains at most 7.52 % of energy, near normal incidence only, and loses
    energy at grazing angles (as cos^2 theta_o for large n). ``max_albedo(n)`` returns
    the bound A(0); the tests check the measured albedo against it. Choose
    ``normalization = "exact"`` for a lobe that never gains energy.

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``DIFFUSE`` kd (3 cells, texturable, the base colour), ``SPECULAR`` ks (3 cells),
    ``EXPONENT`` n, ``NORM_FACTOR`` the factor on the (n + 8) / (8 pi) normalisation
    (1, or 1 / A(0) for "exact"). A textured kd is clamped to ``1 - ks`` per channel
    (see above).

Sampling
    A mixture of the cosine hemisphere and the Blinn half-vector density
    p_h(h) = (n + 1) / (2 pi) cos^n theta_h (cos theta_h = u^(1 / (n + 1))), reflected
    about h with the Jacobian 1 / (4 wo.h) (Walter et al. 2007, eq. 14). The specular
    lobe is chosen with probability lum(ks) / (lum(kd) + lum(ks)), the ratio of the two
    lobes' albedos. Half vectors that reflect below the horizon are failed samples.

Example
    ``{"type": "blinn_phong", "diffuse": 0.4, "specular": 0.1, "exponent": 200}``
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.bsdf import register_material
from luxel.materials.validation import real, rgb
from luxel.util.jit import device
from luxel.util.sampling import INV_PI, sample_cosine_hemisphere
from luxel.util.vecmath import luminance, normalize, reflect

__all__ = [
    "MAT_BLINN_PHONG",
    "BlinnPhong",
    "max_albedo",
    "blinn_phong_eval",
    "blinn_phong_pdf",
    "blinn_phong_sample",
]

DIFFUSE = 0
SPECULAR = 3
EXPONENT = 6
NORM_FACTOR = 7
LAYOUT = Layout(
    MAT_PARAMS,
    [
        Param("diffuse", DIFFUSE, 3, texturable=True),
        Param("specular", SPECULAR, 3),
        Param("exponent", EXPONENT),
        Param("norm_factor", NORM_FACTOR),
    ],
)
#: Choices of the specular lobe's normalisation (see the module docstring).
NORMALIZATIONS = ("driscoll", "exact")


def max_albedo(exponent: float) -> float:
    """Albedo of the ks = 1 lobe at normal incidence, its maximum over angles.

    Parameters
    ----------
    exponent : float
        Blinn exponent n >= 0.

    Returns
    -------
    float
        A(0) of the module docstring; 1 for n = 0, at most 1.0752.
    """
    n = float(exponent)
    return (n + 8.0) * (
        2.0 * (1.0 - 2.0 ** (-(n + 4.0) / 2.0)) / (n + 4.0)
        - (1.0 - 2.0 ** (-(n + 2.0) / 2.0)) / (n + 2.0)
    )


@dataclass(frozen=True)
class BlinnPhong:
    """Normalised Blinn-Phong; colours may be given as one float (grey)."""

    diffuse: tuple[float, float, float] = (0.5, 0.5, 0.5)
    specular: tuple[float, float, float] = (0.2, 0.2, 0.2)
    exponent: float = 32.0
    normalization: str = "driscoll"

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:

        kd = rgb("diffuse", self.diffuse, hi=1.0)
        ks = rgb("specular", self.specular, hi=1.0)
        if any(d + s > 1.0 for d, s in zip(kd, ks, strict=True)):
            raise LuxelError(
                f"'diffuse' + 'specular' must be <= 1 per channel to conserve energy "
                f"(got {kd} + {ks})"
            )
        object.__setattr__(self, "diffuse", kd)
        object.__setattr__(self, "specular", ks)
        object.__setattr__(self, "exponent", real("exponent", self.exponent, lo=0.0))
        if self.normalization not in NORMALIZATIONS:
            raise LuxelError(
                f"'normalization' must be one of {', '.join(NORMALIZATIONS)} "
                f"(got {self.normalization!r})"
            )

    @classmethod
    def white(cls) -> BlinnPhong:
        """Its most reflective energy-conserving configuration: what the material
        registry's white-furnace test checks (``tests/luxel/materials``)."""
        return cls(diffuse=0.5, specular=0.5, normalization="exact")

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        exact = self.normalization != "driscoll"
        return LAYOUT.pack(
            diffuse=self.diffuse,
            specular=self.specular,
            exponent=self.exponent,
            norm_factor=1.0 / max_albedo(self.exponent) if exact else 1.0,
        )


@device
def _lobes(params):
    """(kd, ks, n, probability of sampling the specular lobe)."""
    ks = (params[SPECULAR], params[SPECULAR + 1], params[SPECULAR + 2])
    # A texture may break kd + ks <= 1; clamp kd rather than gain energy (with the
    # unscaled ks, so the bound holds for both normalisations).
    kd = (
        max(0.0, min(params[DIFFUSE], 1.0 - ks[0])),
        max(0.0, min(params[DIFFUSE + 1], 1.0 - ks[1])),
        max(0.0, min(params[DIFFUSE + 2], 1.0 - ks[2])),
    )
    ld = luminance(kd)
    ls = luminance(ks)
    p_spec = ls / (ld + ls) if ld + ls > 0.0 else 0.0
    k = params[NORM_FACTOR]
    return kd, (ks[0] * k, ks[1] * k, ks[2] * k), params[EXPONENT], p_spec


@device
def _eval_upper(kd, ks, n, wo, wi):
    """f for wo, wi both in the upper hemisphere."""
    h = normalize((wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]))
    spec = (n + 8.0) / (8.0 * math.pi) * h[2] ** n
    return (
        kd[0] * INV_PI + ks[0] * spec,
        kd[1] * INV_PI + ks[1] * spec,
        kd[2] * INV_PI + ks[2] * spec,
    )


@device
def _pdf_upper(n, p_spec, wo, wi):
    h = normalize((wo[0] + wi[0], wo[1] + wi[1], wo[2] + wi[2]))
    woh = wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2]
    pdf_spec = 0.0
    if woh > 0.0:
        pdf_spec = (n + 1.0) / (2.0 * math.pi) * h[2] ** n / (4.0 * woh)
    return (1.0 - p_spec) * wi[2] * INV_PI + p_spec * pdf_spec


@device
def blinn_phong_eval(params, wo, wi):
    if wo[2] * wi[2] <= 0.0:
        return (0.0, 0.0, 0.0)
    kd, ks, n, _ = _lobes(params)
    # Two-sided: mirror both directions to +z.
    return _eval_upper(kd, ks, n, (wo[0], wo[1], abs(wo[2])), (wi[0], wi[1], abs(wi[2])))


@device
def blinn_phong_pdf(params, wo, wi):
    if wo[2] * wi[2] <= 0.0:
        return 0.0
    _, _, n, p_spec = _lobes(params)
    return _pdf_upper(n, p_spec, (wo[0], wo[1], abs(wo[2])), (wi[0], wi[1], abs(wi[2])))


@device
def blinn_phong_sample(params, wo, uc, u1, u2):
    fail = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False)
    if wo[2] == 0.0:
        return fail
    kd, ks, n, p_spec = _lobes(params)
    flip = wo[2] < 0.0
    wo_up = (wo[0], wo[1], abs(wo[2]))
    if uc < p_spec:
        cos_h = u1 ** (1.0 / (n + 1.0))
        sin_h = math.sqrt(max(0.0, 1.0 - cos_h * cos_h))
        phi = 2.0 * math.pi * u2
        h = (sin_h * math.cos(phi), sin_h * math.sin(phi), cos_h)
        wi = reflect(wo_up, h)
    else:
        wi = sample_cosine_hemisphere(u1, u2)
    if wi[2] <= 0.0:
        return fail
    f = _eval_upper(kd, ks, n, wo_up, wi)
    pdf = _pdf_upper(n, p_spec, wo_up, wi)
    if flip:
        wi = (wi[0], wi[1], -wi[2])
    return wi, f, pdf, False


MAT_BLINN_PHONG = register_material(
    "blinn_phong", BlinnPhong, layout=LAYOUT, base="diffuse", tag=1,
    eval=blinn_phong_eval, pdf=blinn_phong_pdf, sample=blinn_phong_sample,
)  # fmt: skip
