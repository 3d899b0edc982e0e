"""The loop around a render job: pre-pass, progress, previews, checkpoints, Ctrl-C.

:func:`run` takes a validated :class:`RenderRequest` (what :func:`luxel.render` makes of
a scene and its arguments), builds the :class:`~luxel.rendering.job.RenderJob` (running
the integrator's pre-pass first, :mod:`luxel.integrators.prepare`), and hands its passes
to a *runner*: :func:`luxel.rendering.local.render_locally` by default, or a cluster's
(:func:`luxel.distributed.render_on_cluster`, chosen from above this package). Whatever
runs the passes, this loop owns the film: each new film is committed as one tuple, then
checkpointed, previewed and reported.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from luxel.errors import LuxelError
from luxel.integrators import INTEGRATORS
from luxel.integrators.prepare import PrepareContext
from luxel.kernel.scene_data import SceneData
from luxel.rendering.checkpoint import (
    check_fingerprint,
    fingerprint,
    load_checkpoint,
    save_checkpoint,
)
from luxel.rendering.image import Image
from luxel.rendering.job import Film, RenderJob, RenderProgress
from luxel.rendering.local import render_locally
from luxel.samplers import SAMPLERS

__all__ = ["RenderInterrupted", "RenderRequest", "Runner", "run"]

#: Runs a job's passes: ``runner(job, current, commit, time_limit=, copies=)``, where
#: ``current()`` is the film so far and ``commit(film, finished)`` takes a new one
#: (and returns the seconds elapsed); it may return a dict of statistics for the
#: image's metadata (a cluster's, under ``"distributed"``).
Runner = Callable[..., dict[str, Any] | None]


@dataclass(frozen=True)
class RenderRequest:
    """A validated render, in the kernel's terms.

    Attributes
    ----------
    integrator : str
        Name in ``INTEGRATORS``.
    options : dict
        The integrator's options as given (names to values), for the metadata and
        the pre-pass.
    opts : (N,) float64
        The same options as the kernel's row.
    data : SceneData
        The compiled scene.
    sampler : str
        Name in ``SAMPLERS``.
    seed, spp, pass_spp : int
    window : (x0, y0, x1, y1)
        The pixels rendered (x1, y1 exclusive).
    resolution : (width, height)
        The full image.
    filter_tag : int
    filter_params : (FILTER_PARAMS,) float64
    exposure : float
        Stops applied when the image is written (metadata, previews).
    source : str or None
        Where the scene came from (metadata).
    """

    integrator: str
    options: dict[str, Any]
    opts: np.ndarray
    data: SceneData
    sampler: str
    seed: int
    spp: int
    window: tuple[int, int, int, int]
    resolution: tuple[int, int]
    filter_tag: int
    filter_params: np.ndarray
    pass_spp: int
    exposure: float = 0.0
    source: str | None = None


def run(
    request: RenderRequest,
    *,
    runner: Runner = render_locally,
    progress: Callable[[RenderProgress], None] | None = None,
    time_limit: float | None = None,
    cache_file: str | Path | None = None,
    checkpoint: str | Path | None = None,
    checkpoint_interval: float = 60.0,
    resume: str | Path | None = None,
    overwrite: bool = False,
    argv: list[str] | None = None,
    preview: str | Path | None = None,
    preview_interval: float = 1.0,
) -> Image:
    """Render ``request`` and return the image (see :func:`luxel.render` for the
    keyword arguments).

    Raises
    ------
    RenderInterrupted
        On Ctrl-C, carrying the image of the samples done, after writing the
        checkpoint if one was asked for.
    """
    req = request
    name = req.integrator
    spp = req.spp
    module = INTEGRATORS[name]
    if cache_file is not None and not hasattr(module, "prepare"):
        raise LuxelError(f"integrator {name!r} keeps no cache (cache_file)")
    x0, y0, x1, y1 = req.window
    prepare_info: dict[str, Any] = {}
    cluster_info: dict[str, Any] = {}

    # The film, replaced as one tuple after each pass so that a Ctrl-C between two
    # statements never leaves sums and count out of step (a checkpoint must not hold
    # a pass's samples without counting them).
    shape = (y1 - y0, x1 - x0)
    film: Film = (np.zeros((*shape, 3)), np.zeros(shape), np.zeros(shape, np.int64), 0)

    fp = None
    if checkpoint is not None or resume is not None:
        fp = fingerprint(
            req.data, integrator=name, opts=req.opts, sampler=req.sampler,
            seed=req.seed, spp=spp, window=req.window, filter=req.filter_tag,
            fparams=req.filter_params, pass_spp=req.pass_spp,
        )  # fmt: skip
    if resume is not None:
        cp = load_checkpoint(resume)
        check_fingerprint(resume, cp.fingerprint, fp)
        if (
            cp.sums.shape != film[0].shape
            or cp.done > spp
            or (cp.done % req.pass_spp and cp.done != spp)
        ):
            raise LuxelError(
                "corrupt checkpoint (film size or sample count)", file=resume
            )
        film = (cp.sums, cp.weights, cp.bad, cp.done)
    if checkpoint is not None and not overwrite:
        _refuse_to_replace(Path(checkpoint), resume, fp)

    def save() -> None:
        if checkpoint is not None:
            save_checkpoint(checkpoint, fp, *film, argv)

    def image(elapsed: float, first: int) -> Image:
        f_sums, f_weights, f_bad, f_done = film
        with np.errstate(invalid="ignore", divide="ignore"):
            pixels = np.where(
                f_weights[..., None] > 0.0, f_sums / f_weights[..., None], 0.0
            )
        n_pixels = f_sums.shape[0] * f_sums.shape[1]
        metadata = {
            "integrator": name,
            "options": req.options,
            "spp": f_done,
            "sampler": req.sampler,
            "seed": req.seed,
            "pass_spp": req.pass_spp,
            "resolution": req.resolution,
            "crop": req.window,
            "time": elapsed,
            "samples_per_second": (f_done - first) * n_pixels / max(elapsed, 1e-9),
            "invalid_samples": int(f_bad.sum()),
            "scene": req.source,
            "exposure": req.exposure,
        }
        if prepare_info:
            metadata["prepare"] = prepare_info
        if cluster_info:
            metadata["distributed"] = cluster_info
        return Image(pixels.astype(np.float32), metadata)

    first = film[3]
    start = time.perf_counter()
    saved_at = previewed_at = start

    def commit(new: Film, finished: int | None = None) -> float:
        """Take ``new`` as the film; checkpoint, preview and report; the time spent."""
        nonlocal film, saved_at, previewed_at
        film = new
        now = time.perf_counter()
        elapsed = now - start
        if checkpoint is not None and now - saved_at >= checkpoint_interval:
            save()
            saved_at = time.perf_counter()
        if preview is not None and (
            now - previewed_at >= preview_interval or film[3] >= spp
        ):
            image(elapsed, first).save(preview, exposure=req.exposure)
            previewed_at = time.perf_counter()
        if progress is not None:
            pixels = film[0].shape[0] * film[0].shape[1]
            done = film[3]
            progress(RenderProgress(done, spp, elapsed, pixels,
                                    max(done, finished or 0)))  # fmt: skip
        return elapsed

    try:
        aux: tuple = ()
        if hasattr(module, "prepare"):
            # The pre-pass (luxel.integrators.prepare), run once here, also for a
            # cluster render (its workers are sent what it built); its time is
            # reported apart.
            t_prepare = time.perf_counter()
            ctx = PrepareContext(
                data=req.data, opts=req.opts, options=dict(req.options),
                sampler=SAMPLERS[req.sampler], seed=req.seed, spp=spp,
                resolution=req.resolution, window=req.window,
                cache_file=None if cache_file is None else Path(cache_file),
            )  # fmt: skip
            aux, prepare_info = module.prepare(ctx)
            prepare_info = {**prepare_info, "seconds": time.perf_counter() - t_prepare}
        job = RenderJob(
            integrator=name, data=req.data, opts=req.opts, aux=aux,
            sampler=SAMPLERS[req.sampler], seed=req.seed, spp=spp,
            window=req.window, width=req.resolution[0], filter_tag=req.filter_tag,
            filter_params=req.filter_params, pass_spp=req.pass_spp,
        )  # fmt: skip
        # A launch with no samples compiles the kernel (or loads it from the cache), so
        # that the clock, the time limit and samples/s measure rendering only (and a
        # local cluster's workers then load it from the disk cache).
        job.launch(0, 0, *film[:3])
        start = time.perf_counter()
        saved_at = previewed_at = start
        stats = runner(job, lambda: film, commit, time_limit=time_limit,
                       copies=checkpoint is not None)  # fmt: skip
        cluster_info = dict(stats or {})
        save()
        if preview is not None:
            image(time.perf_counter() - start, first).save(preview, exposure=req.exposure)
    except KeyboardInterrupt:
        # A checkpoint is written only for samples taken in this run: Ctrl-C before
        # the first pass (during a compile) must not replace an existing checkpoint's
        # progress with an empty film.
        if film[3] > first:
            save()
        raise RenderInterrupted(image(time.perf_counter() - start, first)) from None
    return image(time.perf_counter() - start, first)


def _refuse_to_replace(path: Path, resume: str | Path | None, fp: Any) -> None:
    """An existing file at the checkpoint path holds work: it is replaced only by the
    render it belongs to when resumed from it, or with ``overwrite`` (the messages
    name the CLI's flags; ``luxel.render`` takes ``resume=`` and ``overwrite=True``)."""
    if not path.exists() or (resume is not None and os.path.samefile(path, resume)):
        return
    try:
        cp = load_checkpoint(path)
    except LuxelError:
        raise LuxelError(
            "exists and is not a luxel checkpoint: not replaced without --overwrite",
            file=path,
        ) from None
    if cp.fingerprint == fp:
        raise LuxelError(
            f"holds {cp.done} spp of this render: continue it with --resume, or start "
            "again with --overwrite",
            file=path,
        )
    raise LuxelError(
        f"holds {cp.done} spp of another render: not replaced without --overwrite",
        file=path,
    )


class RenderInterrupted(KeyboardInterrupt):
    """Ctrl-C during a render: ``image`` holds the samples done (and the checkpoint,
    when one was asked for, was written first)."""

    def __init__(self, image: Image) -> None:
        super().__init__("render interrupted")
        self.image = image
