"""Integrators: each one file with a ``TAG``, ``OPTIONS``, ``options_array`` and ``li``.

A kernel sees an integrator as its integer tag, a compile-time constant: :func:`radiance`
resolves the tag while Numba types the kernel, so each integrator gets its own render
kernel that compiles (and caches) only the code that integrator reaches. Adding an
integrator is one new module plus one line in ``INTEGRATORS``; one that needs a
pre-pass also defines ``prepare`` (:mod:`luxel.integrators.prepare`).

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

from types import ModuleType
from typing import Any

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

__all__ = ["INTEGRATORS", "radiance", "resolve_options"]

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


def resolve_options(name: str, overrides: dict[str, Any]) -> np.ndarray:
    """The option row of integrator ``name`` with ``overrides`` (names to values).

    Raises
    ------
    LuxelError
        An unknown option name (the valid ones are listed) or an invalid value.
    """
    module = INTEGRATORS[name]
    known = module.OPTIONS
    for key in overrides:
        if key not in known:
            valid = ", ".join(known) or "none"
            raise LuxelError(
                f"unknown option {key!r} for integrator {name!r} (valid: {valid})"
            )
    try:
        return module.options_array(**overrides)
    except (ValueError, TypeError) as err:
        raise LuxelError(f"integrator {name!r}: {err}") from None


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
