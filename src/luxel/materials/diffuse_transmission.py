"""Diffuse transmission material (``diffuse_transmission``): paper, leaves, lamp shades.

Lambertian reflection on the side light arrives from and Lambertian transmission to the
other side: f = R / pi for wo and wi on the same side, T / pi across (pbrt-v4's
``DiffuseTransmissionBxDF``, section 9.3 of its online edition). Both faces are alike.
Nothing is refracted (eta' = 1): the transmitted lobe is a cosine lobe about -n.

Parameters
----------
reflectance : rgb or float, default (0.25, 0.25, 0.25)
    Albedo of the reflection, in [0, 1]. Texturable: this is the base colour.
transmittance : rgb or float, default (0.25, 0.25, 0.25)
    Albedo of the transmission, in [0, 1]. Texturable. The material conserves energy
    when ``reflectance + transmittance`` <= 1 per channel; pbrt-v4 clamps each to
    [0, 1] but not their sum, and so does luxel, so that its scenes render as there.

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``REFLECTANCE`` (3, texturable, the base colour), ``TRANSMITTANCE`` (3, texturable).

Sampling
    The side is chosen with probability proportional to the largest channel of R and of
    T (pbrt-v4's choice), then a cosine-weighted direction on that side:
    pdf = P(side) |cos theta_i| / pi.

Example
    ``{"type": "diffuse_transmission", "reflectance": 0.4, "transmittance": 0.5}``
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.bsdf import register_material
from luxel.materials.validation import rgb
from luxel.util.jit import device
from luxel.util.sampling import INV_PI, sample_cosine_hemisphere

__all__ = [
    "LAYOUT",
    "MAT_DIFFUSE_TRANSMISSION",
    "DiffuseTransmission",
    "diffuse_transmission_eval",
    "diffuse_transmission_pdf",
    "diffuse_transmission_sample",
]

REFLECTANCE = 0
TRANSMITTANCE = 3
LAYOUT = Layout(
    MAT_PARAMS,
    [
        Param("reflectance", REFLECTANCE, 3, texturable=True),
        Param("transmittance", TRANSMITTANCE, 3, texturable=True),
    ],
)


@dataclass(frozen=True)
class DiffuseTransmission:
    """Lambertian reflection and transmission; colours may be one float (grey)."""

    reflectance: tuple[float, float, float] = (0.25, 0.25, 0.25)
    transmittance: tuple[float, float, float] = (0.25, 0.25, 0.25)

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:
        for name in ("reflectance", "transmittance"):
            object.__setattr__(self, name, rgb(name, getattr(self, name), hi=1.0))

    @classmethod
    def white(cls) -> DiffuseTransmission:
        """Its most reflective energy-conserving configuration (the registry's furnace
        test): R + T = 1."""
        return cls(reflectance=0.4, transmittance=0.6)

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        return LAYOUT.pack(reflectance=self.reflectance, transmittance=self.transmittance)


@device
def _side_probability(params):
    """Probability of sampling the reflected side."""
    pr = max(params[REFLECTANCE], params[REFLECTANCE + 1], params[REFLECTANCE + 2])
    pt = max(params[TRANSMITTANCE], params[TRANSMITTANCE + 1], params[TRANSMITTANCE + 2])
    if pr + pt == 0.0:
        return 0.5
    return pr / (pr + pt)


@device
def diffuse_transmission_eval(params, wo, wi):
    if wo[2] == 0.0 or wi[2] == 0.0:
        return (0.0, 0.0, 0.0)
    k = REFLECTANCE if wo[2] * wi[2] > 0.0 else TRANSMITTANCE
    return (params[k] * INV_PI, params[k + 1] * INV_PI, params[k + 2] * INV_PI)


@device
def diffuse_transmission_pdf(params, wo, wi):
    if wo[2] == 0.0 or wi[2] == 0.0:
        return 0.0
    p = _side_probability(params)
    if wo[2] * wi[2] < 0.0:
        p = 1.0 - p
    return p * abs(wi[2]) * INV_PI


@device
def diffuse_transmission_sample(params, wo, uc, u1, u2):
    fail = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False)
    if wo[2] == 0.0:
        return fail
    wi = sample_cosine_hemisphere(u1, u2)
    same_side = uc < _side_probability(params)
    if (wo[2] > 0.0) != same_side:
        wi = (wi[0], wi[1], -wi[2])
    pdf = diffuse_transmission_pdf(params, wo, wi)
    if pdf == 0.0:
        return fail
    return wi, diffuse_transmission_eval(params, wo, wi), pdf, False


MAT_DIFFUSE_TRANSMISSION = register_material(
    "diffuse_transmission", DiffuseTransmission, layout=LAYOUT, base="reflectance",
    eval=diffuse_transmission_eval, pdf=diffuse_transmission_pdf,
    sample=diffuse_transmission_sample,
)  # fmt: skip
