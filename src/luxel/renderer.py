"""Rendering: the per-pixel kernel and the Python loop that runs it pass by pass.

Canonical passes
    The samples of every pixel are cut into *canonical passes* of ``pass_spp`` samples
    (indices ``k * pass_spp .. (k + 1) * pass_spp - 1``; the last pass may be shorter).
    Each pass is summed from zero, in sample-index order, into float64 sums, and the
    passes are added to the film in pass order. Floating-point addition is not
    associative, so this partition is part of what defines the image (and of a
    checkpoint's fingerprint); what does not matter is who computes a pass and when.
    One process launches several passes at once and the kernel merges each as it ends;
    a cluster (:mod:`luxel.distributed`) renders each pass from zero on some worker and
    the client adds them in pass order, buffering those that arrive early. The same
    IEEE additions happen in the same order, so the image for a given seed, sample
    count and pass size is bitwise identical for any thread count, worker count,
    arrival order, split into launches or tiles (the time-limited, checkpointed and
    progress-reporting modes included).

Reconstruction uses filter importance sampling (pbrt-v4 5.4.3): every sample lands in
exactly one pixel, weighted by f/pdf of its filter offset, so pixels never race.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np

from luxel.cameras.perspective import generate_ray
from luxel.errors import LuxelError
from luxel.film.checkpoint import (
    check_fingerprint,
    fingerprint,
    load_checkpoint,
    save_checkpoint,
)
from luxel.film.filters import sample_filter
from luxel.image import Image
from luxel.integrators import INTEGRATORS, radiance
from luxel.integrators.common import DIM_FILM, DIM_LENS, is_finite_rgb
from luxel.integrators.prepare import PrepareContext
from luxel.samplers import SAMPLERS, sample_2d
from luxel.scene.compile import compile_scene
from luxel.scene.data import SceneData
from luxel.scene.model import Scene
from luxel.util.borrow import borrow
from luxel.util.jit import kernel

__all__ = [
    "render",
    "RenderInterrupted",
    "RenderProgress",
    "render_pass",
    "TIME_LIMITED_SPP",
    "PASS_SPP",
    "RenderJob",
]

#: Sample cap of a time-limited render when no spp is given.
TIME_LIMITED_SPP = 1 << 20
#: Samples per pixel of a canonical pass (module docstring): small enough that a
#: checkpoint, a preview and a time limit come often, large enough that a 1080p pass
#: is a task of seconds for a cluster worker.
PASS_SPP = 8


@functools.cache
def render_pass(integrator: str) -> Callable[..., None]:
    """The render kernel of ``integrator`` (a name in ``INTEGRATORS``).

    One kernel per integrator, each compiled on first use and cached on disk: it holds
    only the code its integrator reaches, so a first render compiles what it needs.
    """
    tag = INTEGRATORS[integrator].TAG

    def render_pass(
        scene,
        opts,
        aux,
        skind,
        seed,
        spp,
        first,
        count,
        x0,
        y0,
        x1,
        y1,
        width,
        ftag,
        fparams,
        sums,
        weights,
        bad,
        pass_spp=0,
    ):
        """Add samples ``first .. first+count-1`` of every pixel in the window.

        ``sums (y1-y0, x1-x0, 3)`` and ``weights (y1-y0, x1-x0)`` are float64
        accumulators; ``bad`` counts samples whose radiance was NaN or infinite (they
        are dropped). With ``pass_spp > 0`` the samples of each canonical pass
        (indices ``k * pass_spp ..``, module docstring) are summed from zero and the
        pass's sum is then added to the running sums; ``first`` must start a pass.
        With ``pass_spp = 0`` the running sums continue sample by sample (the
        viewer's progressive passes).
        """
        nx = x1 - x0
        n = nx * (y1 - y0)
        for k in numba.prange(n):
            # The scene's arrays without reference counting (util.borrow): with it, a
            # bounce spent most of its time in refcount calls. Borrowed here, inside
            # the loop: a named tuple made before it cannot enter Numba's parfor.
            data = borrow(scene)
            extra = borrow(aux)
            ix = k % nx
            iy = k // nx
            px = x0 + ix
            py = y0 + iy
            pixel = py * width + px
            sr = sums[iy, ix, 0]
            sg = sums[iy, ix, 1]
            sb = sums[iy, ix, 2]
            sw = weights[iy, ix]
            # The open pass's sums: from zero in a canonical pass, else the running
            # sums themselves.
            carry = pass_spp <= 0
            ar = sr if carry else 0.0
            ag = sg if carry else 0.0
            ab = sb if carry else 0.0
            aw = sw if carry else 0.0
            pending = 0
            nbad = 0
            for index in range(first, first + count):
                f1, f2 = sample_2d(skind, seed, pixel, index, DIM_FILM, spp)
                dx, dy, w = sample_filter(ftag, fparams, f1, f2)
                l1, l2 = sample_2d(skind, seed, pixel, index, DIM_LENS, spp)
                o, d, rx_o, rx_d, ry_o, ry_d = generate_ray(
                    data.camera, px + 0.5 + dx, py + 0.5 + dy, l1, l2
                )
                L = radiance(
                    tag,
                    data,
                    opts,
                    extra,
                    o,
                    d,
                    rx_o,
                    rx_d,
                    ry_o,
                    ry_d,
                    skind,
                    seed,
                    pixel,
                    index,
                    spp,
                )
                if is_finite_rgb(L):
                    ar += w * L[0]
                    ag += w * L[1]
                    ab += w * L[2]
                else:
                    nbad += 1
                aw += w
                pending += 1
                if not carry and (index + 1) % pass_spp == 0:
                    # A pass is complete: merge it, exactly as the cluster's client
                    # adds a worker's pass to the film (luxel.distributed).
                    sr += ar
                    sg += ag
                    sb += ab
                    sw += aw
                    ar = 0.0
                    ag = 0.0
                    ab = 0.0
                    aw = 0.0
                    pending = 0
            if carry:
                sr = ar
                sg = ag
                sb = ab
                sw = aw
            elif pending > 0:  # the last, shorter pass of the render
                sr += ar
                sg += ag
                sb += ab
                sw += aw
            sums[iy, ix, 0] = sr
            sums[iy, ix, 1] = sg
            sums[iy, ix, 2] = sb
            weights[iy, ix] = sw
            bad[iy, ix] += nbad

    # Numba names the cache files after the qualified name: one set per integrator.
    render_pass.__qualname__ = render_pass.__name__ = f"render_pass_{integrator}"
    return kernel(render_pass)


@dataclass
class RenderProgress:
    """What a progress callback is told after each merged pass."""

    samples_done: int  # per pixel, in the film (merged passes)
    samples_total: int  # per pixel (the cap when time-limited)
    elapsed: float  # seconds
    pixels: int
    #: Per pixel, finished anywhere: the film's samples and, on a cluster, passes
    #: that arrived early and wait for an earlier one to be merged.
    samples_finished: int = 0


@dataclass(frozen=True)
class RenderJob:
    """Everything a render pass needs, as plain picklable values.

    The image is a function of these alone: a cluster worker that is sent a job renders
    the same pass bit for bit as the client would (:mod:`luxel.distributed`).

    Attributes
    ----------
    integrator : str
        Name in ``INTEGRATORS``.
    data : SceneData
        The compiled scene.
    opts : (N,) float64
        The integrator's option row.
    aux : tuple
        What the integrator's ``prepare`` built (empty without one).
    sampler : int
        Sampler tag.
    seed, spp : int
    window : (x0, y0, x1, y1)
        Pixels rendered, half-open.
    width : int
        Full image width (pixel ids are ``y * width + x``).
    filter_tag : int
    filter_params : (FILTER_PARAMS,) float64
    pass_spp : int
        Samples per pixel of a canonical pass (module docstring).
    """

    integrator: str
    data: SceneData
    opts: np.ndarray
    aux: tuple
    sampler: int
    seed: int
    spp: int
    window: tuple[int, int, int, int]
    width: int
    filter_tag: int
    filter_params: np.ndarray
    pass_spp: int

    @property
    def passes(self) -> int:
        """How many canonical passes make the image."""
        return -(-self.spp // self.pass_spp)

    def pass_range(self, k: int) -> tuple[int, int]:
        """``(first, count)``: the sample indices of pass ``k``."""
        first = k * self.pass_spp
        return first, min(self.pass_spp, self.spp - first)

    def film_shape(self, rows: tuple[int, int] | None = None) -> tuple[int, int]:
        """``(h, w)`` of the window, or of its rows ``r0 .. r1-1``."""
        x0, y0, x1, y1 = self.window
        r0, r1 = (0, y1 - y0) if rows is None else rows
        return r1 - r0, x1 - x0

    def launch(
        self,
        first: int,
        count: int,
        sums: np.ndarray,
        weights: np.ndarray,
        bad: np.ndarray,
        rows: tuple[int, int] | None = None,
    ) -> None:
        """Add samples ``first .. first+count-1`` to the running sums.

        ``first`` starts a canonical pass; ``count`` ends one or the render.
        ``rows`` restricts it to window rows ``r0 .. r1-1`` (a tile), whose arrays
        ``sums (r1-r0, w, 3)``, ``weights`` and ``bad (r1-r0, w)`` are then given.
        """
        x0, y0, x1, y1 = self.window
        if rows is not None:
            y0, y1 = y0 + rows[0], y0 + rows[1]
        render_pass(self.integrator)(
            self.data, self.opts, self.aux, self.sampler, self.seed, self.spp,
            first, count, x0, y0, x1, y1, self.width, self.filter_tag,
            self.filter_params, sums, weights, bad, self.pass_spp,
        )  # fmt: skip


def _options(name: str, overrides: dict[str, Any]) -> np.ndarray:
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


#: The film: running sums (h, w, 3), weight sums (h, w), invalid-sample counts (h, w)
#: and the samples per pixel done.
Film = tuple[np.ndarray, np.ndarray, np.ndarray, int]


def render(
    scene: Scene,
    *,
    spp: int | None = None,
    integrator: str | None = None,
    max_depth: int | None = None,
    seed: int | None = None,
    sampler: str | None = None,
    resolution: tuple[int, int] | None = None,
    crop: tuple[int, int, int, int] | None = None,
    pixel: tuple[int, int] | None = None,
    threads: int | None = None,
    time_limit: float | None = None,
    options: dict[str, Any] | None = None,
    progress: Callable[[RenderProgress], None] | None = None,
    compiled: SceneData | None = None,
    cache_file: str | Path | None = None,
    checkpoint: str | Path | None = None,
    checkpoint_interval: float = 60.0,
    resume: str | Path | None = None,
    argv: list[str] | None = None,
    pass_spp: int = PASS_SPP,
    workers: int | None = None,
    scheduler: Any = None,
    tiles: int = 1,
    preview: str | Path | None = None,
    preview_interval: float = 1.0,
) -> Image:
    """Render ``scene`` and return the image.

    Parameters
    ----------
    scene : Scene
        From :func:`luxel.load` or built through the API.
    spp : int, optional
        Samples per pixel (default: the scene's). With ``time_limit`` it is the cap
        (default ``TIME_LIMITED_SPP``).
    integrator : str, optional
        One of ``luxel.integrators.INTEGRATORS`` (default: the scene's).
    max_depth : int, optional
        Path length limit for ``path``/``randomwalk`` (Mitsuba convention).
    seed : int, optional
        Sampler seed (default: the scene's). The image depends only on the seed, the
        sample count, ``pass_spp`` and the scene, never on ``threads``, ``workers``
        or ``tiles``.
    sampler : str, optional
        ``independent``, ``stratified`` or ``sobol``.
    resolution : (width, height), optional
        Replace the film resolution.
    crop : (x0, y0, x1, y1), optional
        Render only this window of pixels (x1, y1 exclusive); the image is that size.
    pixel : (x, y), optional
        Render one pixel (a 1x1 crop), for debugging.
    threads : int, optional
        Worker threads (default: all cores); on a cluster, each worker's.
    time_limit : float, optional
        Seconds: render passes until the time is spent (at least one pass).
    options : dict, optional
        Integrator options (see each integrator's documentation).
    progress : callable, optional
        Called with a :class:`RenderProgress` after each pass.
    compiled : SceneData, optional
        A compiled scene to reuse (must match ``scene`` and the resolution).
    cache_file : path, optional
        For integrators with a pre-pass (``irradiance_cache``): load what it builds
        from this file when it matches the scene and settings, else build and save it.
    checkpoint : path, optional
        Write the film's sums there (atomically) every ``checkpoint_interval`` seconds,
        at the end, and on Ctrl-C (:mod:`luxel.film.checkpoint`).
    checkpoint_interval : float
        Seconds between checkpoints (default 60).
    resume : path, optional
        Continue the render a checkpoint holds; it must come from the same scene and
        settings (else :class:`LuxelError` names what differs). The result is bitwise
        the uninterrupted render's.
    argv : list of str, optional
        The command line stored in checkpoints (``luxel render --resume F``).
    pass_spp : int
        Samples per pixel of a canonical pass (default ``PASS_SPP``): each pass is
        summed from zero and the passes are added in order, here and on a cluster
        alike. It is part of what defines the image (and of a checkpoint's
        fingerprint).
    workers : int, optional
        Render on a local Dask cluster of this many worker processes
        (:mod:`luxel.distributed`; needs ``pip install 'luxel[distributed]'``).
    scheduler : str or distributed.Client, optional
        Render on an existing Dask cluster: its scheduler's address
        (``tcp://host:8786``) or a connected client.
    tiles : int
        On a cluster, split every pass into this many bands of rows (more tasks for
        large images; the image does not change).
    preview : path, optional
        Rewrite this PNG (atomically) with the film so far as passes are merged, at
        most every ``preview_interval`` seconds, and at the end.
    preview_interval : float
        Seconds between preview writes (default 1).

    Raises
    ------
    RenderInterrupted
        On Ctrl-C (a ``KeyboardInterrupt``), carrying the image of the samples done,
        after writing the checkpoint if one was asked for.

    Returns
    -------
    Image
        Linear radiance, float32 ``(height, width, 3)``, and its metadata.
    """
    settings = scene.settings
    name = integrator or settings.integrator
    if name not in INTEGRATORS:
        raise LuxelError(f"unknown integrator {name!r} (use {', '.join(INTEGRATORS)})")
    opts_dict = dict(settings.integrator_options) if name == settings.integrator else {}
    opts_dict.update(options or {})
    if max_depth is not None:
        if "max_depth" not in INTEGRATORS[name].OPTIONS:
            raise LuxelError(f"integrator {name!r} has no max_depth option")
        opts_dict["max_depth"] = max_depth
    opts = _options(name, opts_dict)
    if spp is None:
        # Time-limited renders are bounded by the clock, not by the scene's spp.
        spp = TIME_LIMITED_SPP if time_limit is not None else settings.spp
    if spp <= 0:
        raise LuxelError(f"spp must be positive, got {spp}")
    if pass_spp <= 0:
        raise LuxelError(f"pass size must be positive, got {pass_spp} spp")
    if tiles < 1:
        raise LuxelError(f"tiles must be >= 1, got {tiles}")
    if workers is not None and scheduler is not None:
        raise LuxelError("give workers (a local cluster) or a scheduler, not both")
    if tiles != 1 and workers is None and scheduler is None:
        raise LuxelError("tiles split a cluster's tasks: give workers or a scheduler")
    if workers is not None and workers < 1:
        raise LuxelError(f"workers must be >= 1, got {workers}")
    seed = settings.seed if seed is None else seed
    sampler_name = sampler or settings.sampler
    if sampler_name not in SAMPLERS:
        raise LuxelError(f"unknown sampler {sampler_name!r} (use {', '.join(SAMPLERS)})")
    if resolution is not None:
        w, h = resolution
        if w <= 0 or h <= 0:
            raise LuxelError(f"resolution must be positive, got {w}x{h}")
        if tuple(resolution) != tuple(scene.camera.resolution):
            camera = scene.camera.with_resolution((w, h))
            scene = Scene(**{**scene.__dict__, "camera": camera})
            compiled = None
    width, height = scene.camera.resolution
    if pixel is not None:
        crop = (pixel[0], pixel[1], pixel[0] + 1, pixel[1] + 1)
    x0, y0, x1, y1 = crop if crop is not None else (0, 0, width, height)
    if not (0 <= x0 < x1 <= width and 0 <= y0 < y1 <= height):
        raise LuxelError(
            f"crop window {x0},{y0},{x1},{y1} is empty or outside the "
            f"{width}x{height} image"
        )
    if time_limit is not None and not time_limit > 0:
        raise LuxelError(f"time limit must be positive, got {time_limit}")
    if not checkpoint_interval > 0:
        raise LuxelError(
            f"checkpoint interval must be positive, got {checkpoint_interval}"
        )
    if not preview_interval > 0:
        raise LuxelError(f"preview interval must be positive, got {preview_interval}")
    if preview is not None and Path(preview).suffix.lower() != ".png":
        raise LuxelError("the preview must be a .png", file=preview)
    data = compiled if compiled is not None else compile_scene(scene)
    fparams = scene.filter.params()
    previous_threads = numba.get_num_threads()
    if threads is not None:
        if threads < 1:
            raise LuxelError(f"threads must be >= 1, got {threads}")
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))

    module = INTEGRATORS[name]
    if cache_file is not None and not hasattr(module, "prepare"):
        raise LuxelError(f"integrator {name!r} keeps no cache (cache_file)")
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
            data, integrator=name, opts=opts, sampler=sampler_name, seed=seed, spp=spp,
            window=(x0, y0, x1, y1), filter=int(scene.filter.tag), fparams=fparams,
            pass_spp=pass_spp,
        )  # fmt: skip
    if resume is not None:
        cp = load_checkpoint(resume)
        check_fingerprint(resume, cp.fingerprint, fp)
        if (
            cp.sums.shape != film[0].shape
            or cp.done > spp
            or (cp.done % pass_spp and cp.done != spp)
        ):
            raise LuxelError(
                "corrupt checkpoint (film size or sample count)", file=resume
            )
        film = (cp.sums, cp.weights, cp.bad, cp.done)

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
            "options": opts_dict,
            "spp": f_done,
            "sampler": sampler_name,
            "seed": seed,
            "pass_spp": pass_spp,
            "resolution": (width, height),
            "crop": (x0, y0, x1, y1),
            "time": elapsed,
            "samples_per_second": (f_done - first) * n_pixels / max(elapsed, 1e-9),
            "invalid_samples": int(f_bad.sum()),
            "scene": scene.source,
            "exposure": settings.exposure,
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
            image(elapsed, first).save(preview, exposure=settings.exposure)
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
                scene=scene, data=data, opts=opts, options=dict(opts_dict),
                sampler=SAMPLERS[sampler_name], seed=seed, spp=spp,
                resolution=(width, height), window=(x0, y0, x1, y1),
                cache_file=None if cache_file is None else Path(cache_file),
            )  # fmt: skip
            aux, prepare_info = module.prepare(ctx)
            prepare_info = {**prepare_info, "seconds": time.perf_counter() - t_prepare}
        job = RenderJob(
            integrator=name, data=data, opts=opts, aux=aux,
            sampler=SAMPLERS[sampler_name], seed=seed, spp=spp,
            window=(x0, y0, x1, y1), width=width, filter_tag=int(scene.filter.tag),
            filter_params=fparams, pass_spp=pass_spp,
        )  # fmt: skip
        # A launch with no samples compiles the kernel (or loads it from the cache), so
        # that the clock, the time limit and samples/s measure rendering only (and a
        # local cluster's workers then load it from the disk cache).
        job.launch(0, 0, *film[:3])
        start = time.perf_counter()
        saved_at = previewed_at = start
        if workers is not None or scheduler is not None:
            from luxel.distributed import render_on_cluster

            cluster_info = render_on_cluster(
                job, lambda: film, commit, workers=workers, scheduler=scheduler,
                threads=threads, tiles=tiles, time_limit=time_limit,
            )  # fmt: skip
        else:
            _render_here(job, lambda: film, commit, time_limit=time_limit,
                         copies=checkpoint is not None)  # fmt: skip
        save()
        if preview is not None:
            image(time.perf_counter() - start, first).save(
                preview, exposure=settings.exposure
            )
    except KeyboardInterrupt:
        save()
        raise RenderInterrupted(image(time.perf_counter() - start, first)) from None
    finally:
        numba.set_num_threads(previous_threads)
    return image(time.perf_counter() - start, first)


def _render_here(
    job: RenderJob,
    current: Callable[[], Film],
    commit: Callable[[Film, int | None], float],
    *,
    time_limit: float | None,
    copies: bool,
) -> None:
    """Render ``job``'s passes in this process, continuing the film ``current()``.

    With ``copies`` each launch fills copies of the film's arrays, committed with the
    new count in one assignment (a checkpoint must never see uncounted samples).
    """
    # Launches take whole passes and grow so that each takes roughly half a second
    # after the first: frequent progress without the per-launch overhead dominating.
    batch = 1  # passes per launch
    while current()[3] < job.spp:
        sums, weights, bad, done = current()
        count = min(batch * job.pass_spp, job.spp - done)
        work = (sums, weights, bad)
        if copies:
            work = (sums.copy(), weights.copy(), bad.copy())
        t0 = time.perf_counter()
        job.launch(done, count, *work)
        dt = time.perf_counter() - t0
        elapsed = commit((*work, done + count), None)
        if time_limit is not None and elapsed >= time_limit:
            break
        per_pass = dt / -(-count // job.pass_spp)
        budget = 0.5 if time_limit is None else min(0.5, time_limit - elapsed)
        batch = max(1, min(4 * batch, int(budget / max(per_pass, 1e-9))))


class RenderInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`render`: ``image`` holds the samples done (and the
    checkpoint, when one was asked for, was written first)."""

    def __init__(self, image: Image) -> None:
        super().__init__("render interrupted")
        self.image = image
