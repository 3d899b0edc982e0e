"""Directional light: parallel light from one direction at infinity (pbrt-v4 12.4).

Parameters
==========  ======================  ===========  =========================================
name        type                    default      meaning
==========  ======================  ===========  =========================================
direction   (float, float, float)   (required)   where the light *travels* (need not be
                                                 unit; Mitsuba ``directional``, pbrt-v4
                                                 ``distant`` from ``from`` to ``to``)
irradiance  (float, float, float)   (1, 1, 1)    irradiance ``E`` (W/m^2) on a surface
                                                 facing the light, linear RGB
scale       float                   1.0          multiplies ``irradiance``
==========  ======================  ===========  =========================================

A delta light, like the sun seen from the ground: every point receives light from
``wi = -normalize(direction)``, and a surface whose normal makes angle ``theta`` with
``wi`` receives irradiance ``E cos(theta)``. ``sample_li`` reports ``Li = E`` (the
integrand's delta factor already integrated out, pbrt-v4 ``DistantLight::SampleLi``),
pdf 1, an infinite distance and ``is_delta`` True. Rays never hit it, so it is not an
environment: ``env_Le`` ignores it and a scene may hold one beside an environment.

Example: ``DirectionalLight(direction=(0, -1, -0.5), irradiance=(3, 3, 3))``.

Power (for light selection): ``pi r^2 luminance(E)`` for the scene's bounding sphere of
radius ``r``, the flux through the sphere's cross-section (pbrt-v4
``DistantLight::Phi``).

Row layout (``LAYOUT``)
    ``light_params``: ``WI`` (unit, toward the light; 3), ``IRRADIANCE`` irradiance
    times scale (3), ``POWER``. ``light_iparams`` unused (-1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import LIGHT_PARAMS, NO_NORMAL
from luxel.lights.light import CompiledLight, LightContext, register_light
from luxel.lights.validation import nonnegative, unit_vector, vec3
from luxel.util.color import luminance
from luxel.util.jit import device

__all__ = [
    "LAYOUT",
    "LIGHT_DIRECTIONAL",
    "DirectionalLight",
    "compile_directional",
    "directional_light_sample_li",
]

WI = 0
IRRADIANCE = 3
POWER = 6
LAYOUT = Layout(
    LIGHT_PARAMS,
    [Param("wi", WI, 3), Param("irradiance", IRRADIANCE, 3), Param("power", POWER)],
)


@dataclass(frozen=True)
class DirectionalLight:
    """Parallel light travelling along ``direction`` (module docstring).

    ``direction`` is stored normalised.
    """

    direction: tuple[float, float, float]
    irradiance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    scale: float = 1.0

    def __post_init__(self) -> None:
        d = unit_vector(self.direction, "directional light.direction")
        object.__setattr__(self, "direction", d)
        e = vec3(self.irradiance, "directional light.irradiance", nonneg=True)
        object.__setattr__(self, "irradiance", e)
        object.__setattr__(
            self, "scale", nonnegative(self.scale, "directional light.scale")
        )


def compile_directional(
    light: DirectionalLight, scene_radius: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Rows of one directional light.

    Returns
    -------
    params : (LIGHT_PARAMS,) float64
    iparams : (4,) int32
    power : float
    """
    E = np.array(light.irradiance) * light.scale
    lum = float(luminance(E))
    power = float(math.pi * scene_radius * scene_radius * lum)
    params = np.zeros(LIGHT_PARAMS)
    params[WI : WI + 3] = -np.array(light.direction)
    params[IRRADIANCE : IRRADIANCE + 3] = E
    params[POWER] = power
    return params, np.full(4, -1, np.int32), power


# ---- Kernel side ---------------------------------------------------------------------


@device
def directional_light_sample_li(scene, light, p, u1, u2):
    """``(wi, E, 1.0, inf, True, NO_NORMAL)``: the fixed direction and irradiance."""
    row = scene.light_params[light]
    return (
        (row[WI], row[WI + 1], row[WI + 2]),
        (row[IRRADIANCE], row[IRRADIANCE + 1], row[IRRADIANCE + 2]),
        1.0,
        math.inf,
        True,
        NO_NORMAL,
    )


def _compile(light: DirectionalLight, ctx: LightContext) -> CompiledLight:
    return CompiledLight(*compile_directional(light, ctx.scene_radius))


LIGHT_DIRECTIONAL = register_light(
    "directional", DirectionalLight, layout=LAYOUT, role="delta", compile=_compile,
    tag=4, sample_li=directional_light_sample_li,
)  # fmt: skip
