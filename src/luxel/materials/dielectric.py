"""Smooth dielectric material (``dielectric``): glass, water, a perfectly flat interface.

Light is reflected with the exact unpolarised Fresnel reflectance F and refracted by
Snell's law with probability 1 - F, including total internal reflection (pbrt-v4 section
9.5, ``DielectricBxDF`` in its smooth case). The front side (+z of the shading frame) is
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

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``TRANSMITTANCE`` specular_transmittance (3 cells, texturable, the base colour),
    ``REFLECTANCE`` specular_reflectance (3 cells, texturable), ``INT_IOR``,
    ``EXT_IOR``, ``ETA`` = int_ior / ext_ior.

Sampling
    Delta lobes only. Reflection is chosen with probability F (returned as ``pdf``),
    with f = R F / |cos theta_i|; refraction with probability 1 - F, with
    f = T (1 - F) / (|cos theta_i| eta'^2). The path weight f |cos theta_i| / pdf is
    therefore R, or T / eta'^2.

Example
    ``{"type": "dielectric", "int_ior": "bk7", "ext_ior": "air"}``
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.bsdf import register_material
from luxel.materials.fresnel import fresnel_dielectric, refract
from luxel.materials.validation import real, rgb
from luxel.util.jit import device

__all__ = [
    "MAT_DIELECTRIC",
    "IOR_TABLE",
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
LAYOUT = Layout(
    MAT_PARAMS,
    [
        Param("specular_transmittance", TRANSMITTANCE, 3, texturable=True),
        Param("specular_reflectance", REFLECTANCE, 3, texturable=True),
        Param("int_ior", INT_IOR),
        Param("ext_ior", EXT_IOR),
        Param("eta", ETA),
    ],
)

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


def _ior(name: str, value: float | str) -> float:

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
    """Smooth interface between two dielectrics; IORs may be names (``"bk7"``)."""

    int_ior: float | str = 1.5
    ext_ior: float | str = 1.0
    specular_reflectance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    specular_transmittance: tuple[float, float, float] = (1.0, 1.0, 1.0)

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:

        object.__setattr__(self, "int_ior", _ior("int_ior", self.int_ior))
        object.__setattr__(self, "ext_ior", _ior("ext_ior", self.ext_ior))
        for name in ("specular_reflectance", "specular_transmittance"):
            object.__setattr__(self, name, rgb(name, getattr(self, name), hi=1.0))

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
        return LAYOUT.pack(
            specular_transmittance=self.specular_transmittance,
            specular_reflectance=self.specular_reflectance,
            int_ior=self.int_ior,
            ext_ior=self.ext_ior,
            eta=self.eta,
        )


@device
def dielectric_eval(params, wo, wi):
    return (0.0, 0.0, 0.0)


@device
def dielectric_pdf(params, wo, wi):
    return 0.0


@device
def dielectric_sample(params, wo, uc, u1, u2):
    fail = ((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False)
    if wo[2] == 0.0:
        return fail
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
    return True


MAT_DIELECTRIC = register_material(
    "dielectric", Dielectric, layout=LAYOUT, base="specular_transmittance", tag=3,
    eval=dielectric_eval, pdf=dielectric_pdf, sample=dielectric_sample,
    is_delta=dielectric_is_delta,
)  # fmt: skip
