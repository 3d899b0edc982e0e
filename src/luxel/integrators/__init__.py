"""Integrators: each one file with a ``TAG``, its ``OPTIONS`` and ``li``.

A kernel sees an integrator as its integer tag, a compile-time constant: :func:`radiance`
resolves the tag while Numba types the kernel, so each integrator gets its own render
kernel that compiles (and caches) only the code that integrator reaches. Adding an
integrator is one new module plus one line in ``INTEGRATORS``; one that needs a
pre-pass also defines ``prepare`` (:mod:`luxel.integrators.prepare`).

``OPTIONS`` is the integrator's one declaration of its options
(:class:`~luxel.integrators.options.Options`): the defaults, the validation, the offsets
its ``li`` reads the option row at and the help text all come from it.
:func:`resolve_options` turns a render's options into the row, :func:`requested_options`
says which options a render asks for, and :func:`options_help` lists them all.

================  ================================================================
name              what it computes
================  ================================================================
``albedo``        base colour at the first hit (the seed's simple integrator)
``normal``        shading normal at the first hit
``depth``         distance to the first hit
``ao``            ambient occlusion, uniform / cosine / stratified sampling
``direct``        direct light, light + BSDF sampling with MIS
``path``          path tracing with NEE, MIS and Russian roulette
``randomwalk``    reference path tracer without NEE or MIS (cross-check)
``irradiance_cache`` Ward's irradiance caching with gradients (pre-pass ``prepare``)
================  ================================================================
"""

from __future__ import annotations

from collections.abc import Mapping
from types import ModuleType
from typing import Any, Protocol

import numpy as np
from numba.core import types
from numba.core.errors import TypingError
from numba.extending import overload

from luxel.errors import LuxelError
from luxel.integrators import (
    albedo,
    ao,
    depth,
    direct,
    irradiance_cache,
    normal,
    path,
    randomwalk,
)

__all__ = [
    "INTEGRATORS",
    "radiance",
    "resolve_options",
    "requested_options",
    "options_help",
]

INTEGRATORS: dict[str, ModuleType] = {
    "albedo": albedo,
    "normal": normal,
    "depth": depth,
    "ao": ao,
    "direct": direct,
    "path": path,
    "randomwalk": randomwalk,
    "irradiance_cache": irradiance_cache,
}

_BY_TAG: dict[int, ModuleType] = {module.TAG: module for module in INTEGRATORS.values()}
if len(_BY_TAG) != len(INTEGRATORS):
    raise ImportError("two integrators share a TAG")


def resolve_options(name: str, overrides: Mapping[str, Any] | None = None) -> np.ndarray:
    """The option row of integrator ``name`` with ``overrides`` (names to values).

    Parameters
    ----------
    name : str
        A key of ``INTEGRATORS``.
    overrides : mapping of str to object, optional
        Options that replace the integrator's declared defaults.

    Returns
    -------
    (N,) float64 ndarray
        What the kernel reads (``OPTIONS.row``): ``N`` is at least
        ``options.ROW_LENGTH``.

    Raises
    ------
    LuxelError
        An unknown option name (the valid ones are listed) or an invalid value.
    """
    return INTEGRATORS[name].OPTIONS.row(overrides)


class _Settings(Protocol):
    """What :func:`requested_options` reads of a scene's ``RenderSettings``."""

    @property
    def integrator(self) -> str: ...

    @property
    def integrator_options(self) -> Mapping[str, Any]: ...


def requested_options(
    name: str,
    settings: _Settings | None = None,
    options: Mapping[str, Any] | None = None,
    *,
    max_depth: int | None = None,
) -> dict[str, Any]:
    """The options a render with integrator ``name`` asks for, as names to values.

    The scene's own options (``settings.integrator_options``) count only when ``name``
    is the scene's integrator; ``options`` replace them, and ``max_depth`` (a render
    argument of its own) replaces both. Not validated: :func:`resolve_options` does.

    Parameters
    ----------
    name : str
        The integrator that renders (a key of ``INTEGRATORS``).
    settings : RenderSettings, optional
        The scene's settings (anything with ``integrator`` and ``integrator_options``).
    options : mapping of str to object, optional
        Options asked for on top of the scene's (``render(options=...)``).
    max_depth : int, optional
        ``render(max_depth=...)``.

    Returns
    -------
    dict of str to object

    Raises
    ------
    LuxelError
        ``max_depth`` given for an integrator that declares no such option.
    """
    merged: dict[str, Any] = {}
    if settings is not None and settings.integrator == name:
        merged.update(settings.integrator_options)
    merged.update(options or {})
    if max_depth is not None:
        if "max_depth" not in INTEGRATORS[name].OPTIONS:
            raise LuxelError(f"integrator {name!r} has no max_depth option")
        merged["max_depth"] = max_depth
    return merged


def options_help(name: str | None = None) -> str:
    """Every integrator's options (or only integrator ``name``'s), one line each: name
    and default, help, type and rule; the epilog of ``luxel render --help``.

    Parameters
    ----------
    name : str, optional
        Only this integrator (a key of ``INTEGRATORS``).

    Returns
    -------
    str
        Lines without trailing newline, indented for a help text (print it raw, e.g.
        with ``argparse.RawDescriptionHelpFormatter``).
    """
    lines = ["integrator options (--option NAME=VALUE):"]
    for n in INTEGRATORS if name is None else [name]:
        lines += [f"  {n}:", INTEGRATORS[n].OPTIONS.help(indent="    ")]
    return "\n".join(lines)


def radiance(
    tag, scene, opts, aux, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp
):
    """Radiance arriving along the camera ray ``o + t d`` for integrator ``tag``.

    ``aux`` is what the integrator's ``prepare`` built (``()`` for integrators without
    one, whose ``li`` does not take it; :mod:`luxel.integrators.prepare`). In Python
    (``NUMBA_DISABLE_JIT=1``) this is a table lookup; compiled, the overload below picks
    the integrator from the constant tag while typing.
    """
    module = _BY_TAG[tag]
    if hasattr(module, "prepare"):
        return module.li(
            scene, opts, aux, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index,
            spp,
        )  # fmt: skip
    return module.li(
        scene, opts, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp
    )


@overload(radiance, prefer_literal=True)
def _radiance_for_tag(
    tag, scene, opts, aux, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp
):
    # A run-time tag would have to compile every integrator into one kernel, which
    # made the cold start ~80 s and cost the cheap integrators 25-50 % in dispatch
    # (docs/performance.md): insist on a constant.
    if not isinstance(tag, types.IntegerLiteral):
        raise TypingError("radiance() needs the integrator tag as a constant")
    if tag.literal_value not in _BY_TAG:
        raise TypingError(f"no integrator has tag {tag.literal_value}")
    module = _BY_TAG[tag.literal_value]
    li = module.li
    if hasattr(module, "prepare"):

        def with_aux(
            tag, scene, opts, aux, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel,
            index, spp,
        ):  # fmt: skip
            return li(
                scene, opts, aux, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel,
                index, spp,
            )  # fmt: skip

        return with_aux

    def impl(
        tag, scene, opts, aux, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index,
        spp,
    ):  # fmt: skip
        return li(
            scene, opts, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp
        )

    return impl
