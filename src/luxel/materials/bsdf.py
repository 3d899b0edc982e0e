"""The material registry and the BSDF interface every integrator calls.

A kernel sees a material at a hit as a :class:`BSDF`: the scene's plugin set (see
:mod:`luxel.kernel.registry`), the material's tag, and its parameter row *resolved* at
the hit: a tuple of ``MAT_PARAMS`` floats in which every textured parameter already
holds its texel (the surface step, :mod:`luxel.integrators.surface`, builds it). The
functions below dispatch on the tag to the plugin's own device functions; their
``if tag == ...`` chains are generated from :data:`MATERIALS`.

Kernel interface (directions in the local shading frame, +z = shading normal, ``wo``
toward the viewer, ``wi`` toward the light)

``bsdf_eval(bsdf, wo, wi) -> (r, g, b)``
    The BSDF value f, without the cosine; 0 for delta lobes.
``bsdf_pdf(bsdf, wo, wi) -> float``
    Solid-angle density with which ``bsdf_sample`` returns ``wi`` (non-delta part).
``bsdf_sample(bsdf, wo, uc, u1, u2) -> (wi, f, pdf, is_delta)``
    ``uc`` picks the lobe, ``(u1, u2)`` the direction. Non-delta: ``f`` and ``pdf``
    equal ``bsdf_eval`` and ``bsdf_pdf`` at ``wi``. Delta: ``pdf`` is the discrete
    probability of the chosen lobe and ``f |wi.z| / pdf`` the path weight. ``pdf == 0``
    means the sample failed (terminate the path).
``bsdf_is_delta(bsdf) -> bool``
    True when every lobe is a delta, so light sampling is pointless.
``bsdf_eta(bsdf, wo, wi) -> float``
    The relative index of refraction eta' crossed from ``wo`` to ``wi`` (pbrt-v4's
    ``BSDFSample::eta``): the IOR on ``wi``'s side over the one on ``wo``'s side for a
    refraction, 1 for a reflection and for materials that do not refract. Radiance
    through a refraction scales by 1 / eta'^2; Russian roulette undoes that.
``bsdf_base(bsdf) -> (r, g, b)``
    The material's base colour (its ``base`` parameter, what ``albedo`` shows).
``bsdf_is_lambertian(bsdf) -> bool``
    True when ``f = base / pi`` exactly (the irradiance cache stores irradiance there).

A plugin registers ``eval``, ``pdf`` and ``sample`` device functions taking
``(params, wo, wi)`` / ``(params, wo, uc, u1, u2)`` and, optionally, ``is_delta(params)``
(default: never delta) and ``eta(params, wo, wi)`` (default 1), plus the traits
``base`` (the name of its base-colour parameter) and ``lambertian``.
"""

from __future__ import annotations

from typing import Any, NamedTuple, Protocol

import numba
import numpy as np
from numba.extending import overload

from luxel.kernel.registry import Registry, check_token, current_plugins
from luxel.kernel.scene_data import MAT_PARAMS
from luxel.util.jit import FASTMATH

__all__ = [
    "BSDF",
    "MATERIALS",
    "Material",
    "bsdf_base",
    "bsdf_eta",
    "bsdf_eval",
    "bsdf_is_delta",
    "bsdf_is_lambertian",
    "bsdf_pdf",
    "bsdf_sample",
    "make_bsdf",
    "register_material",
]

#: Every material plugin, by scene-file type name.
MATERIALS = Registry(
    "material",
    width=MAT_PARAMS,
    slots=("eval", "pdf", "sample", "is_delta", "eta"),
    required=("eval", "pdf", "sample"),
)


class Material(Protocol):
    """What a material plugin's Python class provides."""

    def params(self) -> np.ndarray:
        """Its kernel row, ``(MAT_PARAMS,) float64``."""
        ...


class BSDF(NamedTuple):
    """A material at a hit, as kernels pass it around (module docstring)."""

    plugins: Any  # the scene's PluginSet (its type selects the dispatch)
    tag: int
    params: Any  # MAT_PARAMS floats: a tuple in kernels, or an array row


def make_bsdf(material: Any, params: np.ndarray | None = None) -> BSDF:
    """A :class:`BSDF` of a material object (its own row unless ``params`` is given),
    for calling the dispatch functions from Python or from a test's kernel."""
    row = material.params() if params is None else np.asarray(params, np.float64)
    return BSDF(current_plugins(), MATERIALS.of(material).tag, row)


# Overloads compile their chain with the options of luxel's device functions
# (util.jit.device): inlined into the caller, so a dispatch costs one branch per tag.
_JIT = {"fastmath": FASTMATH, "error_model": "numpy", "forceinline": True}
_BLACK = "(0.0, 0.0, 0.0)"
_FAILED = "((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False)"


def _python(slot: str, bsdf: BSDF, *args: Any, default: Any) -> Any:
    fn = MATERIALS.kernel(bsdf.tag, slot)
    return default if fn is None else fn(bsdf.params, *args)


def bsdf_eval(bsdf, wo, wi):
    """f(wo, wi) of ``bsdf``, without the cosine (module docstring)."""
    return _python("eval", bsdf, wo, wi, default=(0.0, 0.0, 0.0))


def bsdf_pdf(bsdf, wo, wi):
    """Solid-angle density of ``bsdf_sample`` returning ``wi`` (module docstring)."""
    return _python("pdf", bsdf, wo, wi, default=0.0)


def bsdf_sample(bsdf, wo, uc, u1, u2):
    """``(wi, f, pdf, is_delta)``: a direction sampled from ``bsdf``."""
    return _python(
        "sample", bsdf, wo, uc, u1, u2,
        default=((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, False),
    )  # fmt: skip


def bsdf_is_delta(bsdf):
    """Whether every lobe of ``bsdf`` is a delta."""
    return _python("is_delta", bsdf, default=False)


def bsdf_eta(bsdf, wo, wi):
    """The relative IOR crossed from ``wo`` to ``wi`` (module docstring)."""
    return _python("eta", bsdf, wo, wi, default=1.0)


def bsdf_base(bsdf):
    """The base colour of ``bsdf`` (its plugin's ``base`` parameter)."""
    plugin = MATERIALS.by_tag(bsdf.tag)
    if plugin.traits["base"] is None:
        return (0.0, 0.0, 0.0)
    k = plugin.layout.offset(plugin.traits["base"])
    return (bsdf.params[k], bsdf.params[k + 1], bsdf.params[k + 2])


def bsdf_is_lambertian(bsdf):
    """Whether ``bsdf`` is exactly ``base / pi``."""
    return bool(MATERIALS.by_tag(bsdf.tag).traits.get("lambertian", False))


if not numba.config.DISABLE_JIT:

    @overload(bsdf_eval, jit_options=_JIT)
    def _bsdf_eval(bsdf, wo, wi):
        return MATERIALS.dispatch_impl(
            "eval", "bsdf, wo, wi", "bsdf.tag", "bsdf.params, wo, wi", _BLACK,
            bsdf.types[0],
        )  # fmt: skip

    @overload(bsdf_pdf, jit_options=_JIT)
    def _bsdf_pdf(bsdf, wo, wi):
        return MATERIALS.dispatch_impl(
            "pdf", "bsdf, wo, wi", "bsdf.tag", "bsdf.params, wo, wi", "0.0",
            bsdf.types[0],
        )  # fmt: skip

    @overload(bsdf_sample, jit_options=_JIT)
    def _bsdf_sample(bsdf, wo, uc, u1, u2):
        return MATERIALS.dispatch_impl(
            "sample", "bsdf, wo, uc, u1, u2", "bsdf.tag",
            "bsdf.params, wo, uc, u1, u2", _FAILED, bsdf.types[0],
        )  # fmt: skip

    @overload(bsdf_is_delta, jit_options=_JIT)
    def _bsdf_is_delta(bsdf):
        return MATERIALS.dispatch_impl(
            "is_delta", "bsdf", "bsdf.tag", "bsdf.params", "False", bsdf.types[0]
        )

    @overload(bsdf_eta, jit_options=_JIT)
    def _bsdf_eta(bsdf, wo, wi):
        return MATERIALS.dispatch_impl(
            "eta", "bsdf, wo, wi", "bsdf.tag", "bsdf.params, wo, wi", "1.0",
            bsdf.types[0],
        )  # fmt: skip

    @overload(bsdf_base, jit_options=_JIT)
    def _bsdf_base(bsdf):
        check_token(bsdf.types[0])
        lines = ["def base(bsdf):", "    tag = bsdf.tag", "    p = bsdf.params"]
        for plugin in MATERIALS.used_by(bsdf.types[0]):
            if plugin.traits["base"] is None:
                continue
            k = plugin.layout.offset(plugin.traits["base"])
            lines += [f"    if tag == {plugin.tag}:",
                      f"        return (p[{k}], p[{k + 1}], p[{k + 2}])"]  # fmt: skip
        lines.append(f"    return {_BLACK}")
        names: dict[str, Any] = {}
        exec(compile("\n".join(lines) + "\n", "<luxel material base>", "exec"), names)
        return names["base"]

    @overload(bsdf_is_lambertian, jit_options=_JIT)
    def _bsdf_is_lambertian(bsdf):
        check_token(bsdf.types[0])
        tags = MATERIALS.tags_with("lambertian")
        if not tags:
            return lambda bsdf: False
        test = " or ".join(f"tag == {t}" for t in tags)
        names: dict[str, Any] = {}
        src = f"def lambertian(bsdf):\n    tag = bsdf.tag\n    return {test}\n"
        exec(compile(src, "<luxel material lambertian>", "exec"), names)
        return names["lambertian"]


def register_material(
    name: str,
    cls: type,
    *,
    layout: Any,
    base: str | None,
    lambertian: bool = False,
    tag: int | None = None,
    **kernels: Any,
) -> int:
    """Register a material plugin (its one registration call); returns its tag.

    Parameters
    ----------
    name : str
        Its type name in scene files.
    cls : type
        Its Python class: validates the scene-file values, ``params()`` gives the row.
        The registry sets ``cls.tag``.
    layout : Layout
        Its row by name (:class:`luxel.kernel.registry.Layout`).
    base : str or None
        The RGB parameter that is its base colour: what a scene's plain ``texture``
        replaces and what the ``albedo`` integrator shows. None for a material that is
        no BSDF itself (``mix``: its base colour reads as black).
    lambertian : bool
        ``f = base / pi`` exactly.
    tag : int, optional
        A fixed tag (the built-in materials keep theirs); by default the next free one.
    **kernels
        ``eval``, ``pdf``, ``sample`` and optionally ``is_delta`` and ``eta`` device
        functions.
    """
    if base is not None and (base not in layout or layout[base].size != 3):
        raise ValueError(f"material {name!r}: base {base!r} must be an RGB parameter")
    plugin = MATERIALS.register(
        name, cls, layout=layout, tag=tag,
        traits={"base": base, "lambertian": lambertian}, **kernels,
    )  # fmt: skip
    cls.tag = plugin.tag  # type: ignore[attr-defined]
    return plugin.tag
