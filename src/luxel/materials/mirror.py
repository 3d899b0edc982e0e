"""Perfect mirror material (``mirror``): specular reflection, no Fresnel.

wi is wo mirrored about the normal, and the reflected radiance is scaled by the constant
``reflectance`` at every angle (an idealisation; use ``conductor`` for a real metal).
Two-sided. The BRDF is a delta: ``bsdf_eval`` and ``bsdf_pdf`` are 0 and the integrator
skips light sampling.

Parameters
----------
reflectance : rgb or float, default (1.0, 1.0, 1.0)
    Reflectance per channel, in [0, 1]. Texturable: this is the base colour.

Row layout (``mat_params[m]``, ``LAYOUT``)
    ``REFLECTANCE`` (3 cells, texturable, the base colour); the rest unused.

Sampling
    Deterministic: wi = (-wo.x, -wo.y, wo.z), chosen with probability 1 and
    f = reflectance / |cos theta_i|, so the path weight f |cos theta_i| / pdf is the
    reflectance (pbrt-v4 section 9.3, ``ConductorBxDF`` in the smooth case, without F).

Example
    ``{"type": "mirror", "reflectance": 0.95}``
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

__all__ = [
    "LAYOUT",
    "MAT_MIRROR",
    "REFLECTANCE",
    "Mirror",
    "mirror_eval",
    "mirror_pdf",
    "mirror_sample",
]

REFLECTANCE = 0
LAYOUT = Layout(MAT_PARAMS, [Param("reflectance", REFLECTANCE, 3, texturable=True)])


@dataclass(frozen=True)
class Mirror:
    """Ideal mirror; ``reflectance`` may be given as one float (grey)."""

    reflectance: tuple[float, float, float] = (1.0, 1.0, 1.0)

    tag: ClassVar[int]  # set by the registration below

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "reflectance", rgb("reflectance", self.reflectance, hi=1.0)
        )

    @classmethod
    def white(cls) -> Mirror:
        """Its most reflective energy-conserving configuration: what the material
        registry's white-furnace test checks (``tests/luxel/materials``)."""
        return cls(reflectance=1.0)

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        return LAYOUT.pack(reflectance=self.reflectance)


@device
def mirror_eval(params, wo, wi):
    return (0.0, 0.0, 0.0)


@device
def mirror_pdf(params, wo, wi):
    return 0.0


@device
def mirror_sample(params, wo, uc, u1, u2):
    if wo[2] == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False
    inv_cos = 1.0 / abs(wo[2])
    f = (
        params[REFLECTANCE] * inv_cos,
        params[REFLECTANCE + 1] * inv_cos,
        params[REFLECTANCE + 2] * inv_cos,
    )
    return (-wo[0], -wo[1], wo[2]), f, 1.0, True


@device
def mirror_is_delta(params):
    return True


MAT_MIRROR = register_material(
    "mirror", Mirror, layout=LAYOUT, base="reflectance", tag=2,
    eval=mirror_eval, pdf=mirror_pdf, sample=mirror_sample, is_delta=mirror_is_delta,
)  # fmt: skip
