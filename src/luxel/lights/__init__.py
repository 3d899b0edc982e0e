"""Lights: area, point, spot, directional, constant and image environments, by tag.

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

Each module documents its parameters and its row of ``SceneData.light_params`` /
``light_iparams``. A scene holds at most one environment (constant or image);
directional lights are delta lights at infinity, not environments.

Python side
    :func:`compile_lights` turns a list of light objects into the light fields of
    :class:`luxel.kernel.scene_data.SceneData`; the scene compiler applies them with
    ``empty_scene_data(...)._replace(**fields)``.

Light selection (pbrt-v4 12.6, power light sampler)
    A light is chosen with probability proportional to its power: area ``pi A lum(L)``
    (x2 two-sided), point ``4 pi lum(I)``, spot ``2 pi lum(I) ((1 - cos_start) +
    (cos_start - cos_end) / 2)``, directional ``pi r^2 lum(E)``, environment
    ``pi (4 pi r^2) lum_mean``, for a scene bounding sphere of radius ``r`` (the flux
    entering that sphere, measured like an area light, as pbrt-v4's infinite lights).
    If every light has zero power the choice is uniform.

Kernel side (the integrators call exactly these)
    ``select_light(scene, u) -> (light, pmf)``, ``light_pmf(scene, light)``,
    ``sample_li(scene, light, p, u1, u2) -> (wi, Li, pdf, dist, is_delta, n_light)``,
    ``area_pdf(scene, light, p, wi, t, n_light)``, ``area_Le(scene, light, n_light, w)``,
    ``env_Le(scene, d)``, ``env_pdf(scene, d)``. Pdfs are per unit solid angle and never
    include the selection pmf; a returned pdf of 0 marks a sample to skip.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.scene_data import LIGHT_PARAMS, Geometry, empty_scene_data
from luxel.lights.area import (
    AreaLight,
    area_light_Le,
    area_light_pdf,
    area_light_sample_li,
    compile_area,
)
from luxel.lights.constant import (
    ConstantEnvironment,
    compile_constant,
    constant_Le,
    constant_pdf,
    constant_sample_li,
)
from luxel.lights.directional import (
    DirectionalLight,
    compile_directional,
    directional_light_sample_li,
)
from luxel.lights.envmap import (
    ImageEnvironment,
    compile_envmap,
    envmap_Le,
    envmap_pdf,
    envmap_sample_li,
)
from luxel.lights.point import PointLight, compile_point, point_light_sample_li
from luxel.lights.spot import SpotLight, compile_spot, spot_light_sample_li
from luxel.util.distribution import build_cdf, discrete_pmf, sample_discrete
from luxel.util.jit import device

__all__ = [
    "LIGHT_AREA",
    "LIGHT_POINT",
    "LIGHT_CONSTANT",
    "LIGHT_ENVMAP",
    "LIGHT_DIRECTIONAL",
    "LIGHT_SPOT",
    "LIGHTS",
    "AreaLight",
    "PointLight",
    "ConstantEnvironment",
    "ImageEnvironment",
    "DirectionalLight",
    "SpotLight",
    "compile_lights",
    "select_light",
    "light_pmf",
    "sample_li",
    "area_pdf",
    "area_Le",
    "env_Le",
    "env_pdf",
]

LIGHT_AREA = 0
LIGHT_POINT = 1
LIGHT_CONSTANT = 2
LIGHT_ENVMAP = 3
LIGHT_DIRECTIONAL = 4
LIGHT_SPOT = 5

#: Registry: scene-file name -> light class.
LIGHTS: dict[str, type] = {
    "area": AreaLight,
    "point": PointLight,
    "constant": ConstantEnvironment,
    "envmap": ImageEnvironment,
    "directional": DirectionalLight,
    "spot": SpotLight,
}

_TAGS = {
    AreaLight: LIGHT_AREA,
    PointLight: LIGHT_POINT,
    ConstantEnvironment: LIGHT_CONSTANT,
    ImageEnvironment: LIGHT_ENVMAP,
    DirectionalLight: LIGHT_DIRECTIONAL,
    SpotLight: LIGHT_SPOT,
}


def compile_lights(
    lights: list,
    geom: Geometry,
    scene_center: Any,
    scene_radius: float,
    *,
    n_shapes: int | None = None,
) -> dict[str, Any]:
    """The light fields of :class:`~luxel.kernel.scene_data.SceneData`.

    Parameters
    ----------
    lights : list of AreaLight, PointLight, SpotLight, DirectionalLight,
        ConstantEnvironment, ImageEnvironment
        Light ``i`` of the list becomes light index ``i`` in the kernels.
    geom : Geometry
        The scene's primitives (area lights look up their shape's triangles or sphere).
    scene_center : (3,) array_like
        Centre of the scene's bounding sphere (kept for future use by environments that
        need it; powers only need the radius).
    scene_radius : float
        Radius of the scene's bounding sphere, for the powers of environments and
        directional lights.
    n_shapes : int, optional
        Number of shapes; when given, the result also holds ``shape_light``
        ((n_shapes,) int32, the light index of each emitting shape, else -1).

    Returns
    -------
    dict
        ``light_type``, ``light_params``, ``light_iparams``, ``light_cdf``,
        ``area_tris``, ``area_cdf``, ``env_light``, ``env_image``, ``env_marginal_cdf``,
        ``env_conditional_cdf``, ``env_func_int`` (and ``shape_light``), with the dtypes
        and shapes of SceneData.

    Raises
    ------
    LuxelError
        An unknown light object, two environments, two lights on one shape, a
        zero-area emitter, or an emitting shape outside ``n_shapes``.
    """
    del scene_center  # unused: environments are at infinity
    radius = float(scene_radius)
    if not math.isfinite(radius) or radius < 0.0:
        raise LuxelError("scene radius must be finite and non-negative")
    n = len(lights)
    base = empty_scene_data()
    fields: dict[str, Any] = {
        "env_light": -1,
        "env_image": base.env_image,
        "env_marginal_cdf": base.env_marginal_cdf,
        "env_conditional_cdf": base.env_conditional_cdf,
        "env_func_int": base.env_func_int,
    }
    light_type = np.zeros(n, np.int32)
    params = np.zeros((n, LIGHT_PARAMS))
    iparams = np.full((n, 4), -1, np.int32)
    power = np.zeros(n)
    tris: list[np.ndarray] = []
    ends: list[np.ndarray] = []
    first = 0
    shape_owner: dict[int, int] = {}
    for i, light in enumerate(lights):
        tag = _TAGS.get(type(light))
        if tag is None:
            raise LuxelError(
                f"unknown light type {type(light).__name__}", element=f"light {i}"
            )
        light_type[i] = tag
        if tag == LIGHT_AREA:
            if light.shape in shape_owner:
                raise LuxelError(
                    f"shape {light.shape} already has an area light", element=f"light {i}"
                )
            shape_owner[light.shape] = i
            params[i], iparams[i], power[i], t, e = compile_area(light, geom, first)
            tris.append(t)
            ends.append(e)
            first += t.size
        elif tag == LIGHT_POINT:
            params[i], iparams[i], power[i] = compile_point(light)
        elif tag == LIGHT_SPOT:
            params[i], iparams[i], power[i] = compile_spot(light)
        elif tag == LIGHT_DIRECTIONAL:
            params[i], iparams[i], power[i] = compile_directional(light, radius)
        else:
            if fields["env_light"] >= 0:
                raise LuxelError("more than one environment light", element=f"light {i}")
            fields["env_light"] = i
            if tag == LIGHT_CONSTANT:
                params[i], iparams[i], power[i] = compile_constant(light, radius)
            else:
                params[i], iparams[i], power[i], env = compile_envmap(light, radius)
                fields.update(env)
    if n:
        cdf, _ = build_cdf(power)
    else:
        cdf = np.zeros(1)
    fields.update(
        light_type=light_type,
        light_params=params,
        light_iparams=iparams,
        light_cdf=cdf,
        area_tris=np.concatenate(tris).astype(np.int32)
        if tris
        else np.zeros(0, np.int32),
        area_cdf=np.concatenate(ends) if ends else np.zeros(0),
    )
    if n_shapes is not None:
        shape_light = np.full(n_shapes, -1, np.int32)
        for shape, i in shape_owner.items():
            if shape >= n_shapes:
                raise LuxelError(
                    f"area light on unknown shape {shape}", element=f"light {i}"
                )
            shape_light[shape] = i
        fields["shape_light"] = shape_light
    return fields


# ---- Kernel side ---------------------------------------------------------------------


@device
def select_light(scene, u):
    """A light chosen proportionally to power: ``(light, pmf)``; ``(-1, 0.0)`` if none."""
    if scene.light_type.shape[0] == 0:
        return -1, 0.0
    i, pmf, _ = sample_discrete(scene.light_cdf, u)
    return i, pmf


@device
def light_pmf(scene, light):
    """Probability that :func:`select_light` returns ``light`` (0 for -1)."""
    return discrete_pmf(scene.light_cdf, light)


@device
def sample_li(scene, light, p, u1, u2):
    """Sample incident light at point ``p`` from ``light``.

    Returns
    -------
    (wi, Li, pdf, dist, is_delta, n_light)
        Unit direction toward the light, the radiance arriving along it, the pdf per
        unit solid angle (without the selection pmf; 1 for delta lights, 0 marks a
        sample to skip), the distance to the sampled point (inf for environments),
        whether the light is a delta light, and the light surface's unit normal at
        the point (either orientation; ``NO_NORMAL`` for lights without a surface),
        with which the caller lifts its shadow ray's end off the light.
    """
    tag = scene.light_type[light]
    if tag == LIGHT_AREA:
        return area_light_sample_li(scene, light, p, u1, u2)
    if tag == LIGHT_POINT:
        return point_light_sample_li(scene, light, p)
    if tag == LIGHT_SPOT:
        return spot_light_sample_li(scene, light, p)
    if tag == LIGHT_DIRECTIONAL:
        return directional_light_sample_li(scene, light)
    if tag == LIGHT_CONSTANT:
        return constant_sample_li(scene, light, u1, u2)
    return envmap_sample_li(scene, light, u1, u2)


@device
def area_pdf(scene, light, p, wi, t, n_light):
    """Solid-angle pdf that :func:`sample_li` from ``p`` yields point ``p + t wi``.

    For MIS when a BSDF-sampled ray hits area light ``light`` at distance ``t`` with
    geometric normal ``n_light``; 0 for lights that are not area lights.
    """
    if light < 0 or scene.light_type[light] != LIGHT_AREA:
        return 0.0
    return area_light_pdf(scene, light, p, wi, t, n_light)


@device
def area_Le(scene, light, n_light, w):
    """Radiance area light ``light`` emits toward ``w`` (from the light to the viewer)."""
    if light < 0 or scene.light_type[light] != LIGHT_AREA:
        return (0.0, 0.0, 0.0)
    return area_light_Le(scene, light, n_light, w)


@device
def env_Le(scene, d):
    """Radiance of the environment along an escaping ray's direction ``d`` (unit)."""
    light = scene.env_light
    if light < 0:
        return (0.0, 0.0, 0.0)
    if scene.light_type[light] == LIGHT_CONSTANT:
        return constant_Le(scene, light)
    return envmap_Le(scene, light, d)


@device
def env_pdf(scene, d):
    """Solid-angle pdf of :func:`sample_li` for the environment producing ``d``."""
    light = scene.env_light
    if light < 0:
        return 0.0
    if scene.light_type[light] == LIGHT_CONSTANT:
        return constant_pdf()
    return envmap_pdf(scene, light, d)
