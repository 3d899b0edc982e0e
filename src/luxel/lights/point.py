"""Point light: an isotropic emitter at a point (pbrt-v4 12.1).

Parameters
==========  ======================  ===========  ===============================
name        type                    default      meaning
==========  ======================  ===========  ===============================
position    (float, float, float)   (required)   world-space position
intensity   (float, float, float)   (1, 1, 1)    intensity ``I`` (W/sr), linear RGB
scale       float                   1.0          multiplies ``intensity``
==========  ======================  ===========  ===============================

A delta light: it cannot be hit by rays, so only light sampling finds it. The radiance
arriving at ``p`` is ``I / dist^2`` (pbrt-v4 eq. 12.1) and ``sample_li`` reports pdf 1
with ``is_delta`` True (the caller does not apply MIS to it).

Example: ``PointLight(position=(0, 4, 0), intensity=(10, 10, 10))``.

Power (for light selection): ``4 pi luminance(I)`` (pbrt-v4 12.1).

Row layout
    ``light_params``: ``[0:3]`` position, ``[3:6]`` intensity times scale, ``[6]``
    power. ``light_iparams`` unused (-1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from luxel.kernel.scene_data import LIGHT_PARAMS, NO_NORMAL
from luxel.lights.validation import nonnegative, vec3
from luxel.util.color import luminance
from luxel.util.jit import device

__all__ = ["PointLight", "compile_point", "point_light_sample_li"]


@dataclass(frozen=True)
class PointLight:
    """An isotropic emitter of intensity ``intensity * scale`` (module docstring)."""

    position: tuple[float, float, float]
    intensity: tuple[float, float, float] = (1.0, 1.0, 1.0)
    scale: float = 1.0

    def __post_init__(self) -> None:
        pos = vec3(self.position, "point light.position", nonneg=False)
        object.__setattr__(self, "position", pos)
        intensity = vec3(self.intensity, "point light.intensity", nonneg=True)
        object.__setattr__(self, "intensity", intensity)
        object.__setattr__(self, "scale", nonnegative(self.scale, "point light.scale"))


def compile_point(light: PointLight) -> tuple[np.ndarray, np.ndarray, float]:
    """Rows of one point light.

    Returns
    -------
    params : (LIGHT_PARAMS,) float64
    iparams : (4,) int32
    power : float
    """
    intensity = np.array(light.intensity) * light.scale
    lum = float(luminance(intensity))
    power = float(4.0 * math.pi * lum)
    params = np.zeros(LIGHT_PARAMS)
    params[0:3] = light.position
    params[3:6] = intensity
    params[6] = power
    return params, np.full(4, -1, np.int32), power


# ---- Kernel side ---------------------------------------------------------------------


@device
def point_light_sample_li(scene, light, p):
    """Direction, radiance ``I / dist^2``, pdf 1, distance, True (a delta light) and
    ``NO_NORMAL`` (a point has no surface).

    ``p`` at the light's position gives pdf 0 (no usable sample).
    """
    row = scene.light_params[light]
    d = (row[0] - p[0], row[1] - p[1], row[2] - p[2])
    dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    if dist2 == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, 0.0, True, NO_NORMAL
    dist = math.sqrt(dist2)
    inv = 1.0 / dist
    wi = (d[0] * inv, d[1] * inv, d[2] * inv)
    inv2 = 1.0 / dist2
    return wi, (row[3] * inv2, row[4] * inv2, row[5] * inv2), 1.0, dist, True, NO_NORMAL
