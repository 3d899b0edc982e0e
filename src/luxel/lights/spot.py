"""Spot light: a point emitter restricted to a cone with a smooth edge (pbrt-v4 12.2.1).

Parameters
=============  ======================  ===========  ======================================
name           type                    default      meaning
=============  ======================  ===========  ======================================
position       (float, float, float)   (required)   world-space position
direction      (float, float, float)   (required)   axis of the cone, where the light
                                                    points (need not be unit)
intensity      (float, float, float)   (1, 1, 1)    intensity ``I`` (W/sr) on the axis,
                                                    linear RGB
cone_angle     float (degrees)         30.0         half-angle where the light ends,
                                                    in (0, 180]
falloff_start  float (degrees)         25.0         half-angle where the falloff begins,
                                                    in [0, cone_angle]
scale          float                   1.0          multiplies ``intensity``
=============  ======================  ===========  ======================================

The intensity toward a direction at angle ``theta`` from the axis is (pbrt-v4
``SpotLight::I``)

    ``I(theta) = I * smoothstep(cos cone_angle, cos falloff_start, cos theta)``

with ``smoothstep(a, b, x) = t^2 (3 - 2 t)``, ``t = clamp((x - a) / (b - a), 0, 1)``
(a hard edge when ``falloff_start == cone_angle``). pbrt-v4 files give ``coneangle`` and
``conedelta``: ``falloff_start = coneangle - conedelta``. Mitsuba 3's ``spot`` uses a
different falloff (linear in angle, ``spot.cpp``); importers approximate it with
this one.

A delta light: ``sample_li`` returns ``I(theta) / dist^2``, pdf 1, the distance to the
light and ``is_delta`` True, exactly like :mod:`.point`.

Example: ``SpotLight((0, 4, 0), (0, -1, 0), (50, 50, 50), cone_angle=20,
falloff_start=15)``.

Power (for light selection): ``2 pi luminance(I) ((1 - cos_start) + (cos_start -
cos_end) / 2)`` (pbrt-v4 ``SpotLight::Phi``). This is the exact integral of ``I(theta)``
over the sphere: ``d omega = d(cos theta) d phi``, and the smoothstep integrates to half
its band because ``t^2 (3 - 2 t)`` is point-symmetric about ``t = 1/2``.

Row layout (``LAYOUT``)
    ``light_params``: a point light's (``point.POSITION``, ``point.INTENSITY``,
    ``point.POWER``), then ``AXIS`` the unit axis (3), ``COS_END`` ``cos cone_angle``,
    ``COS_START`` ``cos falloff_start``. ``light_iparams`` unused (-1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import LIGHT_PARAMS
from luxel.lights import point
from luxel.lights.light import CompiledLight, LightContext, register_light
from luxel.lights.light_bvh import LightBounds
from luxel.lights.point import point_light_sample_li
from luxel.lights.validation import nonnegative, unit_vector, vec3
from luxel.util.color import luminance
from luxel.util.jit import device

__all__ = [
    "LAYOUT",
    "LIGHT_SPOT",
    "SpotLight",
    "compile_spot",
    "spot_bounds",
    "spot_light_sample_li",
    "smoothstep",
]

AXIS = 7
COS_END = 10
COS_START = 11
LAYOUT = Layout(
    LIGHT_PARAMS,
    [
        Param("position", point.POSITION, 3),
        Param("intensity", point.INTENSITY, 3),
        Param("power", point.POWER),
        Param("axis", AXIS, 3),
        Param("cos_end", COS_END),
        Param("cos_start", COS_START),
    ],
)


@dataclass(frozen=True)
class SpotLight:
    """A cone of light from ``position`` along ``direction`` (module docstring).

    ``direction`` is stored normalised; angles are in degrees.
    """

    position: tuple[float, float, float]
    direction: tuple[float, float, float]
    intensity: tuple[float, float, float] = (1.0, 1.0, 1.0)
    cone_angle: float = 30.0
    falloff_start: float = 25.0
    scale: float = 1.0

    def __post_init__(self) -> None:
        pos = vec3(self.position, "spot light.position", nonneg=False)
        object.__setattr__(self, "position", pos)
        object.__setattr__(
            self, "direction", unit_vector(self.direction, "spot light.direction")
        )
        intensity = vec3(self.intensity, "spot light.intensity", nonneg=True)
        object.__setattr__(self, "intensity", intensity)
        object.__setattr__(self, "scale", nonnegative(self.scale, "spot light.scale"))
        total = nonnegative(self.cone_angle, "spot light.cone_angle")
        if not 0.0 < total <= 180.0:
            raise LuxelError(
                f"must be in (0, 180] degrees, got {total:g}",
                element="spot light.cone_angle",
            )
        start = nonnegative(self.falloff_start, "spot light.falloff_start")
        if start > total:
            raise LuxelError(
                f"must not exceed cone_angle ({total:g} degrees), got {start:g}",
                element="spot light.falloff_start",
            )
        object.__setattr__(self, "cone_angle", total)
        object.__setattr__(self, "falloff_start", start)


def compile_spot(light: SpotLight) -> tuple[np.ndarray, np.ndarray, float]:
    """Rows of one spot light.

    Returns
    -------
    params : (LIGHT_PARAMS,) float64
    iparams : (4,) int32
    power : float
    """
    intensity = np.array(light.intensity) * light.scale
    lum = float(luminance(intensity))
    cos_end = math.cos(math.radians(light.cone_angle))
    cos_start = math.cos(math.radians(light.falloff_start))
    power = float(lum * 2.0 * math.pi * ((1.0 - cos_start) + (cos_start - cos_end) / 2.0))
    params = np.zeros(LIGHT_PARAMS)
    params[point.POSITION : point.POSITION + 3] = light.position
    params[point.INTENSITY : point.INTENSITY + 3] = intensity
    params[point.POWER] = power
    params[AXIS : AXIS + 3] = light.direction
    params[COS_END] = cos_end
    params[COS_START] = cos_start
    return params, np.full(4, -1, np.int32), power


# ---- Kernel side ---------------------------------------------------------------------


@device
def smoothstep(a, b, x):
    """Hermite step from 0 at ``x = a`` to 1 at ``x = b``; a hard step if ``a == b``."""
    if a == b:
        return 0.0 if x < a else 1.0
    t = min(max((x - a) / (b - a), 0.0), 1.0)
    return t * t * (3.0 - 2.0 * t)


@device
def spot_light_sample_li(scene, light, p, u1, u2):
    """Direction, radiance ``I(theta) / dist^2``, pdf 1, distance, True, ``NO_NORMAL``.

    ``p`` at the light's position gives pdf 0 (no usable sample).
    """
    # The row starts like a point light's (position, intensity): sample it as one and
    # apply the cone's falloff.
    wi, Li, pdf, dist, is_delta, n_light = point_light_sample_li(scene, light, p, u1, u2)
    if pdf == 0.0:
        return wi, Li, pdf, dist, is_delta, n_light
    row = scene.light_params[light]
    # The light leaves along -wi; theta is measured from the cone's axis.
    cos_theta = -(wi[0] * row[AXIS] + wi[1] * row[AXIS + 1] + wi[2] * row[AXIS + 2])
    k = smoothstep(row[COS_END], row[COS_START], cos_theta)
    return wi, (Li[0] * k, Li[1] * k, Li[2] * k), pdf, dist, is_delta, n_light


def spot_bounds(light: SpotLight) -> LightBounds:
    """The point and the cone (:mod:`.light_bvh`): normals within ``falloff_start`` of
    the axis, emission ``cone_angle - falloff_start`` past them; ``phi`` is a point
    light's ``4 pi luminance(I)``, the cone doing the rest (pbrt-v4 12.6.3)."""
    lum = float(luminance(np.array(light.intensity) * light.scale))
    start = math.radians(light.falloff_start)
    end = math.radians(light.cone_angle)
    return LightBounds(
        lo=light.position, hi=light.position, phi=4.0 * math.pi * lum,
        w=light.direction, theta_o=start, theta_e=end - start + 1e-6,
    )  # fmt: skip


def _compile(light: SpotLight, ctx: LightContext) -> CompiledLight:
    return CompiledLight(*compile_spot(light), bounds=spot_bounds(light))


LIGHT_SPOT = register_light(
    "spot", SpotLight, layout=LAYOUT, role="delta", compile=_compile, tag=5,
    sample_li=spot_light_sample_li,
)  # fmt: skip
