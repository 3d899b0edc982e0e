"""``luxel.render``: a :class:`~luxel.scene.model.Scene` and keyword arguments in, an
:class:`~luxel.rendering.image.Image` out.

This is the one place that turns what a user asks for (a scene, an integrator name,
options, a resolution or crop, a cluster) into the kernel's terms: it validates every
argument, compiles the scene, resolves the integrator's options through their
declarations, and runs the :class:`~luxel.rendering.session.RenderRequest` here or on a
cluster (:mod:`luxel.distributed`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numba

from luxel.errors import LuxelError
from luxel.integrators import INTEGRATORS, requested_options, resolve_options
from luxel.kernel.scene_data import SceneData
from luxel.lights import LIGHT_SAMPLERS
from luxel.rendering.image import Image
from luxel.rendering.job import PASS_SPP, TIME_LIMITED_SPP, RenderProgress
from luxel.rendering.local import render_locally
from luxel.rendering.session import RenderRequest, Runner, run
from luxel.samplers import SAMPLERS
from luxel.scene.compile import compile_scene
from luxel.scene.model import Scene
from luxel.util.limits import MAX_SIDE, MAX_SPP, SEED_RANGE, integer
from luxel.util.memory import (
    BYTES_PER_PIXEL,
    BYTES_PER_TRIANGLE,
    format_bytes,
    limited,
)
from luxel.util.memory import check as check_memory

__all__ = ["render"]


def render(
    scene: Scene,
    *,
    spp: int | None = None,
    integrator: str | None = None,
    max_depth: int | None = None,
    seed: int | None = None,
    sampler: str | None = None,
    light_sampler: str | None = None,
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
    overwrite: bool = False,
    argv: list[str] | None = None,
    pass_spp: int = PASS_SPP,
    workers: int | None = None,
    scheduler: Any = None,
    tiles: int = 1,
    preview: str | Path | None = None,
    preview_interval: float = 1.0,
    max_memory: int | None = None,
    accel: str | None = None,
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
    light_sampler : str, optional
        How next-event estimation chooses a light: ``bvh`` (by what each may give the
        shading point) or ``power`` (default: the scene's; ``luxel.lights.light``).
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
        at the end, and on Ctrl-C (:mod:`luxel.rendering.checkpoint`).
    checkpoint_interval : float
        Seconds between checkpoints (default 60).
    resume : path, optional
        Continue the render a checkpoint holds; it must come from the same scene and
        settings (else :class:`LuxelError` names what differs). The result is bitwise
        the uninterrupted render's.
    overwrite : bool
        Let ``checkpoint`` replace an existing file that is not the ``resume`` one:
        without it, a checkpoint of another render (or of this one, not resumed) or
        any other file there is an error, so that no render's progress is lost.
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
    max_memory : int, optional
        Bytes the render may use (default: the memory available now). The film,
        textures, geometry and BVH are estimated before anything is built, and an
        estimate over the limit is a :class:`LuxelError` (:mod:`luxel.util.memory`).
    accel : {"auto", "embree", "bvh"}, optional
        What traces the rays (:mod:`luxel.accel.embree`): Embree 4 called from the
        kernels, luxel's own BVH, or ``auto`` (Embree where it loads); default
        ``LUXEL_ACCEL`` or ``auto``. Ignored with ``compiled``, whose backend is its
        own. The image is the same to floating-point tolerance.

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
    opts_dict = requested_options(name, settings, options, max_depth=max_depth)
    opts = resolve_options(name, opts_dict)
    if spp is None:
        # Time-limited renders are bounded by the clock, not by the scene's spp.
        spp = TIME_LIMITED_SPP if time_limit is not None else settings.spp
    # Integers are integers, within the documented limits (luxel.util.limits), before
    # anything is compiled or allocated.
    spp = integer(spp, "spp", 1, MAX_SPP)
    pass_spp = integer(pass_spp, "pass size (spp)", 1, MAX_SPP)
    tiles = integer(tiles, "tiles", 1, MAX_SIDE)
    if workers is not None and scheduler is not None:
        raise LuxelError("give workers (a local cluster) or a scheduler, not both")
    if tiles != 1 and workers is None and scheduler is None:
        raise LuxelError("tiles split a cluster's tasks: give workers or a scheduler")
    if workers is not None:
        workers = integer(workers, "workers", 1, 4096)
    seed = integer(settings.seed if seed is None else seed, "seed", *SEED_RANGE)
    sampler_name = sampler or settings.sampler
    if sampler_name not in SAMPLERS:
        raise LuxelError(f"unknown sampler {sampler_name!r} (use {', '.join(SAMPLERS)})")
    if light_sampler is not None and light_sampler != settings.light_sampler:
        if light_sampler not in LIGHT_SAMPLERS:
            raise LuxelError(
                f"unknown light sampler {light_sampler!r} "
                f"(use {', '.join(LIGHT_SAMPLERS)})"
            )
        settings = replace(settings, light_sampler=light_sampler)
        scene = Scene(**{**scene.__dict__, "settings": settings})
        compiled = None
    if resolution is not None:
        w, h = resolution
        w = integer(w, "resolution width", 1, MAX_SIDE)
        h = integer(h, "resolution height", 1, MAX_SIDE)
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
    if max_memory is not None:
        max_memory = integer(max_memory, "max_memory (bytes)", 1, 1 << 62)
    with limited(max_memory):
        # What the build and the film will take, before anything is built.
        estimate = memory_estimate(scene, (x1 - x0) * (y1 - y0), compiled is None)
        check_memory(sum(estimate.values()), _describe(estimate), file=scene.source)
        data = compiled if compiled is not None else compile_scene(scene, accel=accel)
    fparams = scene.filter.params()
    previous_threads = numba.get_num_threads()
    if threads is not None:
        threads = integer(threads, "threads", 1, 1 << 16)
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))

    runner: Runner = render_locally
    if workers is not None or scheduler is not None:
        from luxel.distributed import render_on_cluster

        def runner(job, current, commit, *, time_limit, copies):
            del copies  # the cluster's client merges into fresh arrays anyway
            return render_on_cluster(
                job, current, commit, workers=workers, scheduler=scheduler,
                threads=threads, tiles=tiles, time_limit=time_limit,
            )  # fmt: skip

    request = RenderRequest(
        integrator=name, options=opts_dict, opts=opts, data=data,
        sampler=sampler_name, seed=seed, spp=spp, window=(x0, y0, x1, y1),
        resolution=(width, height), filter_tag=int(scene.filter.tag),
        filter_params=fparams, pass_spp=pass_spp, exposure=settings.exposure,
        source=scene.source,
    )  # fmt: skip
    try:
        return run(
            request, runner=runner, progress=progress, time_limit=time_limit,
            cache_file=cache_file, checkpoint=checkpoint,
            checkpoint_interval=checkpoint_interval, resume=resume,
            overwrite=overwrite, argv=argv,
            preview=preview, preview_interval=preview_interval,
        )  # fmt: skip
    finally:
        numba.set_num_threads(previous_threads)


def memory_estimate(scene: Scene, pixels: int, build: bool = True) -> dict[str, int]:
    """Bytes a render of ``pixels`` pixels of ``scene`` will allocate, by part: the
    film, the textures' table and, when the scene is to be compiled (``build``), its
    geometry and BVH (:mod:`luxel.util.memory` for the per-item figures)."""
    textures = 0
    seen: set[int] = set()
    for entry in scene.materials.values():
        for tex in (entry.texture, entry.bump, *entry.textures.values()):
            textures += _array_bytes(tex, seen)
    for light in scene.lights:
        textures += _array_bytes(light, seen)
    out = {"the film": pixels * BYTES_PER_PIXEL, "the textures": textures}
    if build:
        out["the geometry and BVH"] = scene.triangle_count() * BYTES_PER_TRIANGLE
    return out


def _array_bytes(obj: Any, seen: set[int]) -> int:
    """The bytes of the numpy arrays among ``obj``'s attributes, each array once (the
    build copies them into the scene's tables)."""
    total = 0
    for value in getattr(obj, "__dict__", {}).values():
        if hasattr(value, "nbytes") and id(value) not in seen:
            seen.add(id(value))
            total += int(value.nbytes)
    return total


def _describe(estimate: dict[str, int]) -> str:
    parts = ", ".join(f"{k} {format_bytes(v)}" for k, v in estimate.items() if v)
    return f"the render ({parts})"
