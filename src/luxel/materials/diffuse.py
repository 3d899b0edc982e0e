"""Smooth diffuse material (``diffuse``): the Lambertian BRDF.

Light is scattered equally in all directions of the hemisphere it arrives from:
f(wo, wi) = rho / pi, whose albedo is rho at every angle of incidence (pbrt-v4 section
9.2, ``DiffuseBxDF``). Two-sided: both faces of a surface reflect.

Parameters
----------
reflectance : rgb or float, default (0.5, 0.5, 0.5)
    Albedo rho per channel, in [0, 1]. Texturable: this is the base colour.

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``REFLECTANCE`` (3 cells, texturable, the base colour); the rest unused.

Sampling
    Cosine-weighted hemisphere (Malley's method), pdf = |cos theta_i| / pi, so every
    sample carries the weight rho exactly.

Example
    ``{"type": "diffuse", "reflectance": [0.8, 0.2, 0.2]}``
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
    "MAT_DIFFUSE",
    "REFLECTANCE",
    "Diffuse",
    "diffuse_eval",
    "diffuse_pdf",
    "diffuse_sample",
]

REFLECTANCE = 0
LAYOUT = Layout(MAT_PARAMS, [Param("reflectance", REFLECTANCE, 3, texturable=True)])


@dataclass(frozen=True)
class Diffuse:
    """Lambertian reflector; ``reflectance`` may be given as one float (grey)."""

    reflectance: tuple[float, float, float] = (0.5, 0.5, 0.5)

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "reflectance", rgb("reflectance", self.reflectance, hi=1.0)
        )

    @classmethod
    def white(cls) -> Diffuse:
        """Its most reflective energy-conserving configuration: what the material
        registry's white-furnace test checks (``tests/luxel/materials``)."""
        return cls(reflectance=1.0)

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        return LAYOUT.pack(reflectance=self.reflectance)


@device
def diffuse_eval(params, wo, wi):
    if wo[2] * wi[2] <= 0.0:
        return (0.0, 0.0, 0.0)
    return (
        params[REFLECTANCE] * INV_PI,
        params[REFLECTANCE + 1] * INV_PI,
        params[REFLECTANCE + 2] * INV_PI,
    )


@device
def diffuse_pdf(params, wo, wi):
    if wo[2] * wi[2] <= 0.0:
        return 0.0
    return abs(wi[2]) * INV_PI


@device
def diffuse_sample(params, wo, uc, u1, u2):
    wi = sample_cosine_hemisphere(u1, u2)
    if wo[2] < 0.0:
        wi = (wi[0], wi[1], -wi[2])
    if wo[2] * wi[2] <= 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False
    return (
        wi,
        diffuse_eval(params, wo, wi),
        diffuse_pdf(params, wo, wi),
        False,
    )


MAT_DIFFUSE = register_material(
    "diffuse", Diffuse, layout=LAYOUT, base="reflectance", lambertian=True, tag=0,
    eval=diffuse_eval, pdf=diffuse_pdf, sample=diffuse_sample,
)  # fmt: skip
