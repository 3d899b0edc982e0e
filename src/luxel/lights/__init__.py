"""Lights: area, point, spot, directional, constant and image environments.

=================  ============================  ===================  ===============
tag                class                         module               registry name
=================  ============================  ===================  ===============
LIGHT_AREA         :class:`AreaLight`            :mod:`.area`         ``"area"``
LIGHT_POINT        :class:`PointLight`           :mod:`.point`        ``"point"``
LIGHT_CONSTANT     :class:`ConstantEnvironment`  :mod:`.constant`     ``"constant"``
LIGHT_ENVMAP       :class:`ImageEnvironment`     :mod:`.envmap`       ``"envmap"``
LIGHT_DIRECTIONAL  :class:`DirectionalLight`     :mod:`.directional`  ``"directional"``
LIGHT_SPOT         :class:`SpotLight`            :mod:`.spot`         ``"spot"``
=================  ============================  ===================  ===============

Each module documents its parameters and its row ``LAYOUT`` of
``SceneData.light_params`` / ``light_iparams``, and registers itself with
:func:`~luxel.lights.light.register_light` (its role, its ``compile`` and its device
functions); :mod:`luxel.lights.light` holds the registry :data:`LIGHTS`, the compiler
:func:`compile_lights` and the kernel entry points the integrators call (their tag
chains generated from the registry). A scene holds at most one environment (constant or
image); directional lights are delta lights at infinity, not environments. A new light
is one module plus its import below. :mod:`.light_bvh` is the BVH light sampler
(the default ``light_sampler``), which chooses a light by what it may contribute at the
shading point.
"""

from __future__ import annotations

from luxel.lights.area import LIGHT_AREA, AreaLight
from luxel.lights.constant import LIGHT_CONSTANT, ConstantEnvironment
from luxel.lights.directional import LIGHT_DIRECTIONAL, DirectionalLight
from luxel.lights.envmap import LIGHT_ENVMAP, ImageEnvironment
from luxel.lights.light import (
    LIGHT_SAMPLERS,
    LIGHTS,
    area_Le,
    area_pdf,
    compile_lights,
    env_Le,
    env_pdf,
    light_pmf,
    register_light,
    sample_li,
    select_light,
)
from luxel.lights.point import LIGHT_POINT, PointLight
from luxel.lights.spot import LIGHT_SPOT, SpotLight

__all__ = [
    "LIGHT_AREA",
    "LIGHT_POINT",
    "LIGHT_CONSTANT",
    "LIGHT_ENVMAP",
    "LIGHT_DIRECTIONAL",
    "LIGHT_SPOT",
    "LIGHTS",
    "LIGHT_SAMPLERS",
    "AreaLight",
    "PointLight",
    "ConstantEnvironment",
    "ImageEnvironment",
    "DirectionalLight",
    "SpotLight",
    "compile_lights",
    "register_light",
    "select_light",
    "light_pmf",
    "sample_li",
    "area_pdf",
    "area_Le",
    "env_Le",
    "env_pdf",
]
