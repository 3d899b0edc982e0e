"""Perfect mirror material (``mirror``): specular reflection, no Fresnel.

wi is wo mirrored about the normal, and the reflected radiance is scaled by the constant
``reflectance`` at every angle (an idealisation; use ``conductor`` for a real metal).
Two-sided. The BRDF is a delta: ``bsdf_eval`` and ``bsdf_pdf`` are 0 and the integrator
skips light sampling.

Parameters
----------
reflectance : rgb or float, default (1.0, 1.0, 1.0)
    Reflectance per channel, in [0, 1]. Texturable: this is the base colour.

Row layout (``mat_params[m]``)
    ``[0:3]`` reflectance (replaced by the texture when there is one); the rest unused.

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

from luxel.kernel.scene_data import MAT_PARAMS
from luxel.materials.validation import rgb
from luxel.util.jit import device

__all__ = ["MAT_MIRROR", "Mirror", "mirror_eval", "mirror_pdf", "mirror_sample"]

MAT_MIRROR = 2


@dataclass(frozen=True)
class Mirror:
    """Ideal mirror; ``reflectance`` may be given as one float (grey)."""

    reflectance: tuple[float, float, float] = (1.0, 1.0, 1.0)

    tag: ClassVar[int] = MAT_MIRROR

    def __post_init__(self) -> None:

        object.__setattr__(
            self, "reflectance", rgb("reflectance", self.reflectance, hi=1.0)
        )

    def params(self) -> np.ndarray:
        """The kernel row, ``(MAT_PARAMS,) float64``, laid out as the module documents."""
        row = np.zeros(MAT_PARAMS)
        row[0:3] = self.reflectance
        return row


@device
def mirror_eval(params, base, wo, wi):
    return (0.0, 0.0, 0.0)


@device
def mirror_pdf(params, base, wo, wi):
    return 0.0


@device
def mirror_sample(params, base, wo, uc, u1, u2):
    if wo[2] == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False
    inv_cos = 1.0 / abs(wo[2])
    f = (base[0] * inv_cos, base[1] * inv_cos, base[2] * inv_cos)
    return (-wo[0], -wo[1], wo[2]), f, 1.0, True
