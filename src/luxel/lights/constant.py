"""Constant environment: equal radiance from every direction at infinity (pbrt-v4 12.5.1).

Parameters
==========  ======================  ===========  ===============================
name        type                    default      meaning
==========  ======================  ===========  ===============================
radiance    (float, float, float)   (1, 1, 1)    radiance ``L`` of the sky, linear RGB
scale       float                   1.0          multiplies ``radiance``
==========  ======================  ===========  ===============================

Use it for furnace tests (a white environment around a white diffuse object must render
white) and for soft ambient light. At most one environment light per scene.

Sampling: directions uniform on the sphere, pdf ``1 / (4 pi)``; ``dist`` is infinite.

Power (for light selection): ``pi * (4 pi r^2) * luminance(L)``, the flux that enters the
scene's bounding sphere of radius ``r``, measured like an area light's ``pi A L``
(pbrt-v4's ``UniformInfiniteLight::Phi``, ``4 pi * pi r^2 * L``).

Row layout (``LAYOUT``)
    ``light_params``: ``RADIANCE`` radiance times scale (3), ``POWER``.
    ``light_iparams`` unused (-1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import LIGHT_PARAMS, NO_NORMAL
from luxel.lights.light import CompiledLight, LightContext, register_light
from luxel.lights.validation import nonnegative, vec3
from luxel.util.color import luminance
from luxel.util.jit import device
from luxel.util.sampling import INV_4PI, sample_uniform_sphere

__all__ = [
    "LAYOUT",
    "LIGHT_CONSTANT",
    "ConstantEnvironment",
    "compile_constant",
    "environment_power",
    "constant_sample_li",
    "constant_Le",
    "constant_pdf",
]


RADIANCE = 0
POWER = 3
LAYOUT = Layout(LIGHT_PARAMS, [Param("radiance", RADIANCE, 3), Param("power", POWER)])


def environment_power(mean_luminance: float, scene_radius: float) -> float:
    """Selection power of an environment: ``pi * 4 pi r^2 * mean luminance``.

    ``mean_luminance`` is the luminance averaged over the sphere of directions.
    """
    return float(4.0 * math.pi * math.pi * scene_radius * scene_radius * mean_luminance)


@dataclass(frozen=True)
class ConstantEnvironment:
    """Uniform radiance ``radiance * scale`` from all directions (module docstring)."""

    radiance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    scale: float = 1.0

    def __post_init__(self) -> None:
        radiance = vec3(self.radiance, "constant environment.radiance", nonneg=True)
        object.__setattr__(self, "radiance", radiance)
        scale = nonnegative(self.scale, "constant environment.scale")
        object.__setattr__(self, "scale", scale)


def compile_constant(
    light: ConstantEnvironment, scene_radius: float
) -> tuple[np.ndarray, np.ndarray, float]:
    """Rows of the constant environment.

    Returns
    -------
    params : (LIGHT_PARAMS,) float64
    iparams : (4,) int32
    power : float
    """
    L = np.array(light.radiance) * light.scale
    power = environment_power(float(luminance(L)), scene_radius)
    params = np.zeros(LIGHT_PARAMS)
    params[RADIANCE : RADIANCE + 3] = L
    params[POWER] = power
    return params, np.full(4, -1, np.int32), power


# ---- Kernel side ---------------------------------------------------------------------


@device
def constant_sample_li(scene, light, p, u1, u2):
    """A uniform direction on the sphere: (wi, L, 1 / 4 pi, inf, False, NO_NORMAL)."""
    row = scene.light_params[light]
    wi = sample_uniform_sphere(u1, u2)
    k = RADIANCE
    return wi, (row[k], row[k + 1], row[k + 2]), INV_4PI, math.inf, False, NO_NORMAL


@device
def constant_Le(scene, light, d):
    row = scene.light_params[light]
    return (row[RADIANCE], row[RADIANCE + 1], row[RADIANCE + 2])


@device
def constant_pdf(scene, light, d):
    return INV_4PI


def _compile(light: ConstantEnvironment, ctx: LightContext) -> CompiledLight:
    return CompiledLight(*compile_constant(light, ctx.scene_radius))


LIGHT_CONSTANT = register_light(
    "constant", ConstantEnvironment, layout=LAYOUT, role="environment",
    compile=_compile, tag=2, sample_li=constant_sample_li, Le=constant_Le,
    pdf=constant_pdf,
)  # fmt: skip
