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

Row layout
    ``light_params``: ``[0:3]`` ``wi`` (unit, toward the light), ``[3:6]`` irradiance
    times scale, ``[6]`` power. ``light_iparams`` unused (-1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from luxel.kernel.scene_data import LIGHT_PARAMS, NO_NORMAL
from luxel.lights.validation import nonnegative, unit_vector, vec3
from luxel.util.color import luminance
from luxel.util.jit import device

__all__ = ["DirectionalLight", "compile_directional", "directional_light_sample_li"]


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
    params[0:3] = -np.array(light.direction)
    params[3:6] = E
    params[6] = power
    return params, np.full(4, -1, np.int32), power


# ---- Kernel side ---------------------------------------------------------------------


@device
def directional_light_sample_li(scene, light):
    """``(wi, E, 1.0, inf, True, NO_NORMAL)``: the fixed direction and irradiance."""
    row = scene.light_params[light]
    return (
        (row[0], row[1], row[2]),
        (row[3], row[4], row[5]),
        1.0,
        math.inf,
        True,
        NO_NORMAL,
    )
