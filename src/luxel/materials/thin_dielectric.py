"""Thin dielectric material (``thin_dielectric``): a window pane, a soap film, a bubble.

A slab of dielectric so thin that light leaves it where it entered: it is reflected in
the mirror direction or passes straight through, undeviated, after any number of
reflections inside. With F the Fresnel reflectance of one interface, the inner
reflections sum to a geometric series, R = F + (1 - F)^2 F / (1 - F^2) = 2F / (1 + F),
and T = 1 - R (pbrt-v4 section 9.5.3, ``ThinDielectricBxDF``; Mitsuba 3's
``thindielectric`` is the same model). Both sides are alike; nothing is refracted, so
radiance is not rescaled and the material does not change a path's ``eta_scale``.

Parameters
----------
int_ior : float or str, default 1.5
    Index of refraction of the slab, > 0, or a name from ``dielectric.IOR_TABLE``.
ext_ior : float or str, default 1.0
    Index of refraction around it.
specular_reflectance : rgb or float, default (1.0, 1.0, 1.0)
    Tint of the reflected light, in [0, 1].
specular_transmittance : rgb or float, default (1.0, 1.0, 1.0)
    Tint of the transmitted light, in [0, 1]. Texturable: this is the base colour.

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``TRANSMITTANCE`` (3, texturable, the base colour), ``REFLECTANCE`` (3,
    texturable), ``ETA`` = int_ior / ext_ior.

Sampling
    Delta lobes: reflection with probability R (the ``pdf``), f = tint R / |cos|;
    transmission to -wo with probability T, f = tint T / |cos|. The path weight is the
    tint.

Example
    ``{"type": "thin_dielectric", "int_ior": 1.5}``
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.bsdf import register_material
from luxel.materials.dielectric import ior_value
from luxel.materials.fresnel import fresnel_dielectric
from luxel.materials.validation import rgb
from luxel.util.jit import device

__all__ = [
    "LAYOUT",
    "MAT_THIN_DIELECTRIC",
    "ThinDielectric",
    "thin_dielectric_eval",
    "thin_dielectric_pdf",
    "thin_dielectric_sample",
]

TRANSMITTANCE = 0
REFLECTANCE = 3
ETA = 6
LAYOUT = Layout(
    MAT_PARAMS,
    [
        Param("specular_transmittance", TRANSMITTANCE, 3, texturable=True),
        Param("specular_reflectance", REFLECTANCE, 3, texturable=True),
        Param("eta", ETA),
    ],
)


@dataclass(frozen=True)
class ThinDielectric:
    """Thin slab of dielectric; IORs may be names (``"bk7"``)."""

    int_ior: float | str = 1.5
    ext_ior: float | str = 1.0
    specular_reflectance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    specular_transmittance: tuple[float, float, float] = (1.0, 1.0, 1.0)

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:
        object.__setattr__(self, "int_ior", ior_value("int_ior", self.int_ior))
        object.__setattr__(self, "ext_ior", ior_value("ext_ior", self.ext_ior))
        for name in ("specular_reflectance", "specular_transmittance"):
            object.__setattr__(self, name, rgb(name, getattr(self, name), hi=1.0))

    @property
    def eta(self) -> float:
        """Relative IOR int_ior / ext_ior."""
        return float(self.int_ior) / float(self.ext_ior)

    @classmethod
    def white(cls) -> ThinDielectric:
        """Its most reflective energy-conserving configuration (the registry's furnace
        test): R + T = 1 exactly."""
        return cls()

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        return LAYOUT.pack(
            specular_transmittance=self.specular_transmittance,
            specular_reflectance=self.specular_reflectance,
            eta=self.eta,
        )


@device
def thin_dielectric_eval(params, wo, wi):
    return (0.0, 0.0, 0.0)


@device
def thin_dielectric_pdf(params, wo, wi):
    return 0.0


@device
def thin_dielectric_sample(params, wo, uc, u1, u2):
    c = abs(wo[2])
    if c == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False
    F = fresnel_dielectric(c, params[ETA])
    R = 2.0 * F / (1.0 + F)  # every inner reflection summed (module docstring)
    if uc < R:
        k = REFLECTANCE
        wi = (-wo[0], -wo[1], wo[2])
        pdf = R
    else:
        k = TRANSMITTANCE
        wi = (-wo[0], -wo[1], -wo[2])
        pdf = 1.0 - R
    s = pdf / c
    return wi, (params[k] * s, params[k + 1] * s, params[k + 2] * s), pdf, True


@device
def thin_dielectric_is_delta(params):
    return True


MAT_THIN_DIELECTRIC = register_material(
    "thin_dielectric", ThinDielectric, layout=LAYOUT, base="specular_transmittance",
    eval=thin_dielectric_eval, pdf=thin_dielectric_pdf, sample=thin_dielectric_sample,
    is_delta=thin_dielectric_is_delta,
)  # fmt: skip
