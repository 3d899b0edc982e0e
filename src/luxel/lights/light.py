"""The light registry, the compilation of lights into the scene's tables, and the light
interface every integrator calls.

Each light type is one module that registers itself with :func:`register_light`: its
Python class, its row ``LAYOUT``, its *role*, a ``compile`` function and its device
functions. The role says which of the kernel entry points below reach it:

============== =====================================================================
role           kernel slots (all take the scene and the light index first)
============== =====================================================================
``"area"``     ``sample_li``, ``surface_Le(n_light, w)``, ``surface_pdf(p, wi, t, n)``
``"environment"`` ``sample_li``, ``Le(d)``, ``pdf(d)``; at most one per scene
``"delta"``    ``sample_li`` only (points, spots, directions)
============== =====================================================================

``sample_li(scene, light, p, u1, u2) -> (wi, Li, pdf, dist, is_delta, n_light)`` is
common to every light. ``compile(light, ctx) -> CompiledLight`` turns the Python object
into its rows (:class:`LightContext` gives it the scene's geometry and radius).

Light selection (pbrt-v4 12.6; the scene setting ``light_sampler``)
    ``"bvh"`` (the default): by how much a light may light the shading point, through
    a BVH over the lights' bounds, lights at infinity chosen apart
    (:mod:`luxel.lights.light_bvh`; each light's ``compile`` gives its
    :class:`~luxel.lights.light_bvh.LightBounds`, or none for a light at infinity).
    ``"power"``: with probability proportional to its power (each module says how it
    computes its own), wherever the point is; if every light has zero power the choice
    is uniform. The choice is compiled into ``SceneData.light_sampler``.

Kernel side (the integrators call exactly these)
    ``select_light(scene, p, n, u) -> (light, pmf)``, ``light_pmf(scene, p, n, light)``
    (``p`` the shading point, ``n`` its geometric normal or ``(0, 0, 0)``),
    ``sample_li(scene, light, p, u1, u2)``, ``area_pdf(scene, light, p, wi, t, n_light)``,
    ``area_Le(scene, light, n_light, w)``, ``env_Le(scene, d)``, ``env_pdf(scene, d)``.
    Pdfs are per unit solid angle and never include the selection pmf; a returned pdf of
    0 marks a sample to skip. The ``if tag == ...`` chains are generated from
    :data:`LIGHTS` (:mod:`luxel.kernel.registry`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numba
import numpy as np
from numba.extending import overload

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Registry
from luxel.kernel.scene_data import LIGHT_PARAMS, Geometry, empty_scene_data
from luxel.lights.light_bvh import (
    LightBounds,
    build_light_bvh,
    bvh_light_pmf,
    bvh_select_light,
)
from luxel.util.distribution import build_cdf, discrete_pmf, sample_discrete
from luxel.util.jit import FASTMATH, device

__all__ = [
    "LIGHTS",
    "LIGHT_SAMPLERS",
    "ROLES",
    "CompiledLight",
    "LightContext",
    "area_Le",
    "area_pdf",
    "compile_lights",
    "env_Le",
    "env_pdf",
    "light_pmf",
    "register_light",
    "sample_li",
    "select_light",
]

#: Every light plugin, by scene-file type name.
LIGHTS = Registry(
    "light",
    width=LIGHT_PARAMS,
    slots=("sample_li", "Le", "pdf", "surface_Le", "surface_pdf"),
    required=("sample_li",),
)

#: The light samplers, by setting name; the value is ``SceneData.light_sampler``.
LIGHT_SAMPLERS: dict[str, int] = {"power": 0, "bvh": 1}
_POWER = 0
_BVH = 1

ROLES: dict[str, tuple[str, ...]] = {
    "area": ("sample_li", "surface_Le", "surface_pdf"),
    "environment": ("sample_li", "Le", "pdf"),
    "delta": ("sample_li",),
}


@dataclass(frozen=True)
class LightContext:
    """What a light's ``compile`` may read.

    Attributes
    ----------
    geom : Geometry
        The scene's primitives (area lights look up their shape's triangles or sphere).
    scene_radius : float
        Radius of the scene's bounding sphere (powers of lights at infinity).
    first_area_tri : int
        Where this light's triangles would start in ``SceneData.area_tris``.
    shape_flags : (NS,) int32, optional
        The shapes' flags (``SceneData.shape_flags``), which orient one-sided
        emitters; ``None``: unknown (bounds then allow both sides).
    """

    geom: Geometry
    scene_radius: float
    first_area_tri: int
    shape_flags: np.ndarray | None = None


@dataclass
class CompiledLight:
    """A light's rows, its power, and whatever tables it adds to the scene.

    Attributes
    ----------
    params : (LIGHT_PARAMS,) float64
    iparams : (4,) int32
    power : float
        Its share in light selection.
    area_tris, area_cdf : (n,) int32 and float64, optional
        An area light's triangles and running area CDF (``SceneData.area_*``).
    fields : dict
        Other ``SceneData`` fields it sets (an environment map's image and CDFs).
    bounds : LightBounds, optional
        Where it may emit, for the BVH light sampler; ``None`` for a light at infinity
        (environments, directions), which that sampler chooses apart.
    """

    params: np.ndarray
    iparams: np.ndarray
    power: float
    area_tris: np.ndarray | None = None
    area_cdf: np.ndarray | None = None
    fields: dict[str, Any] = field(default_factory=dict)
    bounds: LightBounds | None = None


def register_light(
    name: str,
    cls: type,
    *,
    layout: Layout,
    role: str,
    compile: Callable[[Any, LightContext], CompiledLight],
    tag: int | None = None,
    **kernels: Callable[..., Any],
) -> int:
    """Register a light plugin (its one registration call); returns its tag.

    ``role`` is ``"area"``, ``"environment"`` or ``"delta"``, and must come with that
    role's kernel slots (module docstring).
    """
    if role not in ROLES:
        raise ValueError(f"light {name!r}: role must be one of {', '.join(ROLES)}")
    missing = [s for s in ROLES[role] if s not in kernels]
    if missing:
        raise ValueError(f"light {name!r} ({role}) lacks kernels {', '.join(missing)}")
    plugin = LIGHTS.register(
        name, cls, layout=layout, tag=tag,
        traits={"role": role, "compile": compile}, **kernels,
    )  # fmt: skip
    return plugin.tag


def compile_lights(
    lights: list,
    geom: Geometry,
    scene_center: Any,
    scene_radius: float,
    *,
    n_shapes: int | None = None,
    shape_flags: np.ndarray | None = None,
    light_sampler: str = "bvh",
) -> dict[str, Any]:
    """The light fields of :class:`~luxel.kernel.scene_data.SceneData`.

    Parameters
    ----------
    lights : list of registered light objects
        Light ``i`` of the list becomes light index ``i`` in the kernels.
    geom : Geometry
        The scene's primitives.
    scene_center : (3,) array_like
        Centre of the scene's bounding sphere (unused: environments are at infinity).
    scene_radius : float
        Radius of the scene's bounding sphere.
    n_shapes : int, optional
        Number of shapes; when given, the result also holds ``shape_light``
        ((n_shapes,) int32, the light index of each emitting shape, else -1).
    shape_flags : (NS,) int32, optional
        The shapes' flags, which orient one-sided emitters' bounds.
    light_sampler : str
        ``"bvh"`` or ``"power"`` (module docstring).

    Returns
    -------
    dict
        ``light_type``, ``light_params``, ``light_iparams``, ``light_cdf``,
        ``light_sampler``, ``light_bvh_nodes``, ``light_bvh_inodes``,
        ``light_bvh_bits``, ``light_infinite``, ``area_tris``, ``area_cdf``,
        ``env_light``, ``env_image``, ``env_marginal_cdf``, ``env_conditional_cdf``,
        ``env_func_int`` (and ``shape_light``), with the dtypes and shapes of SceneData.

    Raises
    ------
    LuxelError
        An unknown light object or light sampler, two environments, two lights on one
        shape, a zero-area emitter, or an emitting shape outside ``n_shapes``.
    """
    if light_sampler not in LIGHT_SAMPLERS:
        raise LuxelError(
            f"unknown light sampler {light_sampler!r} (use {', '.join(LIGHT_SAMPLERS)})"
        )
    del scene_center  # environments are at infinity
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
    bounds: list[LightBounds | None] = []
    for i, light in enumerate(lights):
        try:
            plugin = LIGHTS.of(light)
        except LuxelError as err:
            raise LuxelError(err.problem, element=f"light {i}") from None
        role = plugin.traits["role"]
        light_type[i] = plugin.tag
        if role == "area":
            if light.shape in shape_owner:
                raise LuxelError(
                    f"shape {light.shape} already has an area light", element=f"light {i}"
                )
            shape_owner[light.shape] = i
        elif role == "environment":
            if fields["env_light"] >= 0:
                raise LuxelError("more than one environment light", element=f"light {i}")
            fields["env_light"] = i
        ctx = LightContext(geom, radius, first, shape_flags)
        out = plugin.traits["compile"](light, ctx)
        params[i], iparams[i], power[i] = out.params, out.iparams, out.power
        bounds.append(out.bounds)
        if out.area_tris is not None:
            tris.append(out.area_tris)
            ends.append(out.area_cdf)
            first += out.area_tris.size
        fields.update(out.fields)
    if n:
        cdf, _ = build_cdf(power)
    else:
        cdf = np.zeros(1)
    fields.update(
        light_type=light_type,
        light_params=params,
        light_iparams=iparams,
        light_cdf=cdf,
        light_sampler=LIGHT_SAMPLERS[light_sampler],
        **build_light_bvh(bounds, power),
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
def select_light(scene, p, n, u):
    """A light for shading point ``p`` with geometric normal ``n`` (``(0, 0, 0)``: no
    surface) from the uniform number ``u``, by the scene's light sampler:
    ``(light, pmf)``; ``(-1, 0.0)`` if no light can light ``p``."""
    if scene.light_type.shape[0] == 0:
        return -1, 0.0
    if scene.light_sampler == _BVH:
        return bvh_select_light(scene.light_bvh_nodes, scene.light_bvh_inodes,
                                scene.light_infinite, p, n, u)  # fmt: skip
    i, pmf, _ = sample_discrete(scene.light_cdf, u)
    return i, pmf


@device
def light_pmf(scene, p, n, light):
    """Probability that :func:`select_light` returns ``light`` at ``p`` (0 for -1)."""
    if light < 0:
        return 0.0
    if scene.light_sampler == _BVH:
        return bvh_light_pmf(scene.light_bvh_nodes, scene.light_bvh_inodes,
                             scene.light_infinite, scene.light_bvh_bits, p, n,
                             light)  # fmt: skip
    return discrete_pmf(scene.light_cdf, light)


def _role(role: str) -> Callable[[Any], bool]:
    return lambda plugin: plugin.traits["role"] == role


def _python(slot: str, scene, light, *args: Any, default: Any) -> Any:
    fn = LIGHTS.kernel(scene.light_type[light], slot)
    return default if fn is None else fn(scene, light, *args)


_FAILED = "((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, math.inf, False, (0.0, 0.0, 0.0))"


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
    return _python("sample_li", scene, light, p, u1, u2,
                   default=eval(_FAILED, {"math": math}))  # fmt: skip


def area_pdf(scene, light, p, wi, t, n_light):
    """Solid-angle pdf that :func:`sample_li` from ``p`` yields point ``p + t wi``.

    For MIS when a BSDF-sampled ray hits area light ``light`` at distance ``t`` with
    geometric normal ``n_light``; 0 for lights that are not area lights.
    """
    if light < 0:
        return 0.0
    return _python("surface_pdf", scene, light, p, wi, t, n_light, default=0.0)


def area_Le(scene, light, n_light, w):
    """Radiance area light ``light`` emits toward ``w`` (from the light to the viewer)."""
    if light < 0:
        return (0.0, 0.0, 0.0)
    return _python("surface_Le", scene, light, n_light, w, default=(0.0, 0.0, 0.0))


def env_Le(scene, d):
    """Radiance of the environment along an escaping ray's direction ``d`` (unit)."""
    if scene.env_light < 0:
        return (0.0, 0.0, 0.0)
    return _python("Le", scene, scene.env_light, d, default=(0.0, 0.0, 0.0))


def env_pdf(scene, d):
    """Solid-angle pdf of :func:`sample_li` for the environment producing ``d``."""
    if scene.env_light < 0:
        return 0.0
    return _python("pdf", scene, scene.env_light, d, default=0.0)


def _token(scene):
    return scene.types[scene.fields.index("plugins")]


_JIT = {"fastmath": FASTMATH, "error_model": "numpy", "forceinline": True}

if not numba.config.DISABLE_JIT:

    @overload(sample_li, jit_options=_JIT)
    def _sample_li(scene, light, p, u1, u2):
        return LIGHTS.dispatch_impl(
            "sample_li", "scene, light, p, u1, u2", "scene.light_type[light]",
            "scene, light, p, u1, u2", _FAILED, _token(scene), env={"math": math},
        )  # fmt: skip

    @overload(area_pdf, jit_options=_JIT)
    def _area_pdf(scene, light, p, wi, t, n_light):
        sig = "scene, light, p, wi, t, n_light"
        return LIGHTS.dispatch_impl(
            "surface_pdf", sig, "scene.light_type[light]", sig, "0.0", _token(scene),
            only=_role("area"), prelude=["if light < 0:", "    return 0.0"],
        )  # fmt: skip

    @overload(area_Le, jit_options=_JIT)
    def _area_Le(scene, light, n_light, w):
        sig = "scene, light, n_light, w"
        black = "(0.0, 0.0, 0.0)"
        return LIGHTS.dispatch_impl(
            "surface_Le", sig, "scene.light_type[light]", sig, black, _token(scene),
            only=_role("area"), prelude=["if light < 0:", f"    return {black}"],
        )  # fmt: skip

    # The environment's own index is the scene's env_light (-1: none).
    _ENV = ["light = scene.env_light", "if light < 0:"]

    @overload(env_Le, jit_options=_JIT)
    def _env_Le(scene, d):
        black = "(0.0, 0.0, 0.0)"
        return LIGHTS.dispatch_impl(
            "Le", "scene, d", "scene.light_type[light]", "scene, light, d", black,
            _token(scene), only=_role("environment"),
            prelude=[*_ENV, f"    return {black}"],
        )  # fmt: skip

    @overload(env_pdf, jit_options=_JIT)
    def _env_pdf(scene, d):
        return LIGHTS.dispatch_impl(
            "pdf", "scene, d", "scene.light_type[light]", "scene, light, d", "0.0",
            _token(scene), only=_role("environment"), prelude=[*_ENV, "    return 0.0"],
        )  # fmt: skip
