"""What an integrator with a pre-pass is given, before the render kernel runs.

Most integrators are a ``li`` function alone. One that must build something first (the
irradiance cache's records, a photon map) also defines::

    def prepare(ctx: PrepareContext) -> tuple[tuple, dict]

which :func:`luxel.render` calls once, after the scene is compiled and the thread count
set, before the first pass. It returns ``(aux, info)``: ``aux`` is a tuple of arrays (or
numbers) that every call of its ``li`` receives, as ``li(scene, opts, aux, o, d, ...)``,
read-only and borrowed (:mod:`luxel.kernel.borrow`); ``info`` is a dict of plain values
(statistics, timings) merged into the image's metadata under ``"prepare"``. ``prepare``
may launch its own kernels; whatever it computes must depend only on the context, so an
image stays a function of the seed and the sample count.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from luxel.kernel.scene_data import SceneData

__all__ = ["PrepareContext"]


@dataclass(frozen=True)
class PrepareContext:
    """The render's settings, as ``prepare`` sees them.

    Attributes
    ----------
    data : SceneData
        The compiled scene the kernels read.
    opts : (N,) float64
        The integrator's option row (``OPTIONS.row``; its length is the
        integrator's own).
    options : dict
        The options as the user gave them (names to values).
    sampler : int
        Sampler tag (``luxel.samplers.SAMPLERS``).
    seed : int
    spp : int
        Samples per pixel the render will take.
    resolution : (width, height)
    window : (x0, y0, x1, y1)
        The pixels rendered (x1, y1 exclusive).
    cache_file : Path or None
        Where to load and save what ``prepare`` builds (``luxel render --cache-file``).
    """

    data: SceneData
    opts: np.ndarray
    options: dict[str, Any]
    sampler: int
    seed: int
    spp: int
    resolution: tuple[int, int]
    window: tuple[int, int, int, int]
    cache_file: Path | None
