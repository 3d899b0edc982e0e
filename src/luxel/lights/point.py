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

Power (for light selection): ``4 pi luminance(I)`` (pbrt-v4 12.1); its bounds for the
BVH light sampler are the point, ``phi`` that power and every direction.

Row layout (``LAYOUT``)
    ``light_params``: ``POSITION`` (3), ``INTENSITY`` intensity times scale (3),
    ``POWER``. ``light_iparams`` unused (-1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import LIGHT_PARAMS, NO_NORMAL
from luxel.lights.light import CompiledLight, LightContext, register_light
from luxel.lights.light_bvh import LightBounds
from luxel.lights.validation import nonnegative, vec3
from luxel.util.color import luminance
from luxel.util.jit import device

__all__ = [
    "LAYOUT",
    "LIGHT_POINT",
    "PointLight",
    "compile_point",
    "point_bounds",
    "point_light_sample_li",
]

POSITION = 0
INTENSITY = 3
POWER = 6
LAYOUT = Layout(
    LIGHT_PARAMS,
    [Param("position", POSITION, 3), Param("intensity", INTENSITY, 3),
     Param("power", POWER)],
)  # fmt: skip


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
    params[POSITION : POSITION + 3] = light.position
    params[INTENSITY : INTENSITY + 3] = intensity
    params[POWER] = power
    return params, np.full(4, -1, np.int32), power


# ---- Kernel side ---------------------------------------------------------------------


@device
def point_light_sample_li(scene, light, p, u1, u2):
    """Direction, radiance ``I / dist^2``, pdf 1, distance, True (a delta light) and
    ``NO_NORMAL`` (a point has no surface).

    ``p`` at the light's position gives pdf 0 (no usable sample).
    """
    row = scene.light_params[light]
    k = POSITION
    d = (row[k] - p[0], row[k + 1] - p[1], row[k + 2] - p[2])
    dist2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
    if dist2 == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, 0.0, True, NO_NORMAL
    dist = math.sqrt(dist2)
    inv = 1.0 / dist
    wi = (d[0] * inv, d[1] * inv, d[2] * inv)
    inv2 = 1.0 / dist2
    i = INTENSITY
    return (
        wi,
        (row[i] * inv2, row[i + 1] * inv2, row[i + 2] * inv2),
        1.0,
        dist,
        True,
        NO_NORMAL,
    )


def point_bounds(light: PointLight) -> LightBounds:
    """The point, ``4 pi luminance(I)``, every direction (:mod:`.light_bvh`)."""
    lum = float(luminance(np.array(light.intensity) * light.scale))
    return LightBounds(lo=light.position, hi=light.position, phi=4.0 * math.pi * lum)


def _compile(light: PointLight, ctx: LightContext) -> CompiledLight:
    return CompiledLight(*compile_point(light), bounds=point_bounds(light))


LIGHT_POINT = register_light(
    "point", PointLight, layout=LAYOUT, role="delta", compile=_compile, tag=1,
    sample_li=point_light_sample_li,
)  # fmt: skip
