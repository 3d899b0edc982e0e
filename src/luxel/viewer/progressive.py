"""Progressive rendering: passes of samples accumulated into running sums.

A :class:`Job` is one fixed view (camera, integrator, max depth). Each pass launches
luxel's own render kernel (:func:`luxel.rendering.job.render_pass`) for the next sample
indices of every pixel, continuing the same float64 sums that :func:`luxel.render`
keeps, so after ``n`` samples the image is bitwise the one ``luxel.render`` makes with
``spp=n`` when ``n`` is the job's cap (samplers that stratify over ``spp`` place sample
``i`` by the cap, not by ``n``; tests/luxel/viewer/test_progressive.py checks it).

A *preview* job renders the ``albedo`` integrator once, 1 spp at a quarter of the
resolution, and is shown upscaled: the image shown while the camera moves where the
raster preview (:mod:`luxel.viewer.preview`) cannot be had. With ``cpu_preview=False``
(the viewer has the raster preview) a preview view starts no job: the worker stops
within one band and leaves the cores to the raster driver until the camera rests.

A view's ``bump`` is a :mod:`luxel.viewer.bump` choice, applied to the compiled scene's
bump rows (:func:`luxel.viewer.bump.apply_to_data`) without compiling it again.

:class:`Progressive` runs jobs on a background thread and restarts whenever the view
changes. The render kernels are Numba ``parallel`` functions, whose parallel region
runs without the GIL: measured, the UI thread kept running every 9 ms or sooner while
a path-tracing pass ran on both cores (docs/ui.md, "Viewer").

On Linux the worker thread lowers its own scheduling priority (``nice``, default
``RENDER_NICE``) before its first pass, so that the OpenMP threads it starts for the
parallel kernels inherit it: when the UI thread and the render want the same core, the
kernel scheduler gives it to the UI (a nice-10 thread weighs about a tenth of a
nice-0 one in Linux's CFS), and the render takes whatever the UI leaves.
"""

from __future__ import annotations

import os
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from luxel.cameras import PerspectiveCamera
from luxel.errors import LuxelError
from luxel.integrators import INTEGRATORS, requested_options, resolve_options
from luxel.kernel.scene_data import SceneData
from luxel.rendering.job import render_pass
from luxel.samplers import SAMPLERS
from luxel.scene.compile import compile_scene
from luxel.scene.model import Scene
from luxel.viewer.bump import SCENE, apply_to_data

__all__ = ["View", "Job", "Snapshot", "Progressive", "PREVIEW_INTEGRATOR",
           "PREVIEW_SCALE"]  # fmt: skip

#: What a preview shows: base colour at the first hit, one sample, no bounces.
PREVIEW_INTEGRATOR = "albedo"
#: Preview resolution divisor (a 640 x 480 view previews at 160 x 120).
PREVIEW_SCALE = 4
#: Bands of rows per pass: how often a pass checks for a restart.
BANDS = 8
#: How much the worker lowers its priority (added to its nice value; Linux only).
RENDER_NICE = 10


@dataclass(frozen=True)
class View:
    """What a render depends on; a change of any field restarts it."""

    camera: PerspectiveCamera
    integrator: str
    #: Integrator options (name, value) on top of the scene's, as the panel sets them.
    options: tuple[tuple[str, Any], ...] = ()
    preview: bool = False
    bump: str = SCENE  # a luxel.viewer.bump choice


def _options(
    scene: Scene, integrator: str, options: Mapping[str, Any] = MappingProxyType({})
) -> np.ndarray:
    """The integrator's option row, as ``luxel.render`` builds it: the scene's options
    when it is the scene's integrator, then ``options``."""
    return resolve_options(
        integrator, requested_options(integrator, scene.settings, options)
    )


class Job:
    """The running sums of one view (see the module documentation).

    Parameters
    ----------
    scene : Scene
    data : SceneData
        ``compile_scene(scene)``; the camera row is replaced by the view's.
    view : View
    spp : int
        Sample cap (the ``spp`` the sampler is told); a preview renders 1.
    """

    def __init__(self, scene: Scene, data: SceneData, view: View, spp: int) -> None:
        camera = view.camera
        integrator = view.integrator
        self.spp_cap = spp
        if view.preview:
            w, h = camera.resolution
            camera = camera.with_resolution(
                (max(1, w // PREVIEW_SCALE), max(1, h // PREVIEW_SCALE))
            )
            integrator, self.spp_cap = PREVIEW_INTEGRATOR, 1
        if hasattr(INTEGRATORS[integrator], "prepare"):
            raise LuxelError(
                f"the viewer cannot show {integrator!r} (it needs a pre-pass)"
            )
        self.view = view
        self.width, self.height = camera.resolution
        self.data = apply_to_data(data, view.bump)._replace(camera=camera.params())
        self.opts = _options(
            scene, integrator, {} if view.preview else dict(view.options)
        )
        self.kernel = render_pass(integrator)
        settings = scene.settings
        self.sampler = SAMPLERS[settings.sampler]
        self.seed = settings.seed
        self.filter_tag, self.filter_params = scene.filter.tag, scene.filter.params()
        self.sums = np.zeros((self.height, self.width, 3))
        self.weights = np.zeros((self.height, self.width))
        self.bad = np.zeros((self.height, self.width), np.int64)
        self.spp = 0  # samples per pixel so far
        self.seconds = 0.0  # spent in passes

    @property
    def done(self) -> bool:
        return self.spp >= self.spp_cap

    def step(
        self, count: int = 1, *, stale: Callable[[], bool] | None = None
    ) -> float | None:
        """Render the next ``count`` samples of every pixel; returns the seconds spent.

        The pass runs in bands of rows (``BANDS`` launches) and ``stale()`` is asked
        between them: when it says True the pass stops and None is returned (the job
        is then half-updated and must be dropped). A restart so waits for one band,
        not a whole pass (a 640 x 480 path-traced pass takes about a second here).
        """
        count = min(count, self.spp_cap - self.spp)
        if count <= 0:
            return 0.0
        t0 = time.perf_counter()
        rows = -(-self.height // BANDS)
        for y0 in range(0, self.height, rows):
            if stale is not None and stale():
                return None
            y1 = min(y0 + rows, self.height)
            # Row slices of the sums are views: each pixel continues its own running
            # sum, so bands change nothing in the result.
            self.kernel(
                self.data, self.opts, (), self.sampler, self.seed, self.spp_cap,
                self.spp, count, 0, y0, self.width, y1, self.width,
                self.filter_tag, self.filter_params,
                self.sums[y0:y1], self.weights[y0:y1], self.bad[y0:y1],
            )  # fmt: skip
        dt = time.perf_counter() - t0
        self.spp += count
        self.seconds += dt
        return dt

    def image(self) -> NDArray[np.float32]:
        """The mean so far: linear ``(height, width, 3)`` float32, as ``luxel.render``."""
        with np.errstate(invalid="ignore", divide="ignore"):
            pixels = np.where(
                self.weights[..., None] > 0.0, self.sums / self.weights[..., None], 0.0
            )
        return pixels.astype(np.float32)


@dataclass(frozen=True)
class Snapshot:
    """What the display shows: the latest image and how it was made."""

    image: NDArray[np.float32]  # (height, width, 3) linear, at the view's resolution
    view: View | None
    spp: int
    samples_per_second: float  # of the last pass


class Progressive:
    """Renders the current :class:`View` pass after pass, optionally on a thread.

    Parameters
    ----------
    scene : Scene
        Its camera's resolution is the view's.
    spp : int
        Stop a view after this many samples per pixel.
    background : bool
        Render on a worker thread; otherwise the caller calls ``step``.
    threads : int, optional
        Numba threads of the render passes (default: all cores).
    cpu_preview : bool
        Render preview views (albedo, 1 spp, 1/4 resolution); with False a preview
        view renders nothing (the caller draws its own preview).
    nice : int, optional
        Added to the worker thread's nice value (Linux; default ``RENDER_NICE``, 0
        leaves it as it is).
    """

    def __init__(
        self,
        scene: Scene,
        *,
        spp: int,
        background: bool = True,
        threads: int | None = None,
        cpu_preview: bool = True,
        nice: int | None = None,
    ) -> None:
        if spp < 1:
            raise LuxelError(f"spp must be positive, got {spp}")
        if threads is not None and threads < 1:
            raise LuxelError(f"threads must be >= 1, got {threads}")
        self.threads = (
            None if threads is None else min(threads, numba.config.NUMBA_NUM_THREADS)
        )
        self.scene = scene
        self.spp = spp
        self.data = compile_scene(scene)
        self.background = background
        self.cpu_preview = cpu_preview
        self.nice = RENDER_NICE if nice is None else nice
        self.worker_id: int | None = None  # the worker's native thread id, once started
        self._view: View | None = None
        w, h = scene.camera.resolution
        self._job: Job | None = None
        self._snapshot = Snapshot(np.zeros((h, w, 3), np.float32), None, 0, 0.0)
        self._cond = threading.Condition()
        self._stop = False
        self._error: BaseException | None = None
        self._thread: threading.Thread | None = None
        if background:
            self._thread = threading.Thread(
                target=self._run, name="luxel-view", daemon=True
            )
            self._thread.start()

    # ---- Control (UI thread) -----------------------------------------------------------

    def set_view(self, view: View) -> None:
        """Render ``view`` from now on (a restart unless it is the current one)."""
        with self._cond:
            if self._view == view:
                return
            self._view = view
            # A preview view without a CPU preview: no job, the current pass stops.
            skip = view.preview and not self.cpu_preview
            self._job = None if skip else Job(self.scene, self.data, view, self.spp)
            self._cond.notify_all()

    def snapshot(self) -> Snapshot:
        """The latest finished pass (raises what the worker raised, if it failed)."""
        if self._error is not None:
            raise self._error
        with self._cond:
            return self._snapshot

    def step(self) -> bool:
        """Render one pass of the current view here; False when there is nothing to do."""
        with self._cond:
            job = self._job
        if job is None or job.done:
            return False
        previous = numba.get_num_threads()
        if self.threads is not None:
            numba.set_num_threads(self.threads)
        try:
            self._pass(job)
        finally:
            numba.set_num_threads(previous)
        return True

    def wait(self, spp: int, timeout: float = 60.0) -> bool:
        """Block until the current view has ``spp`` samples (or is done)."""
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                job = self._job
                if self._error is not None:
                    raise self._error
                if job is not None and (
                    self._snapshot.view == job.view
                    and (self._snapshot.spp >= spp or job.done)
                ):
                    return True
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)

    def close(self) -> None:
        """Stop the worker (after its current pass)."""
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        if self._thread is not None:
            self._thread.join()

    # ---- Work (worker thread, or the caller's with background=False) ----------------

    def _pass(self, job: Job) -> None:
        dt = job.step(1, stale=lambda: self._job is not job or self._stop)
        if dt is None:
            return  # restarted during the pass
        image = job.image()
        if job.view.preview:
            # Nearest-neighbour upscale to the view's size (the last rows/columns of an
            # odd size repeat the edge).
            h, w = self._snapshot.image.shape[:2]
            ys = np.minimum(np.arange(h) // PREVIEW_SCALE, job.height - 1)
            xs = np.minimum(np.arange(w) // PREVIEW_SCALE, job.width - 1)
            image = image[ys][:, xs]
        rate = job.width * job.height / max(dt, 1e-9)
        with self._cond:
            if self._job is job:  # a restart during the pass drops it
                self._snapshot = Snapshot(image, job.view, job.spp, rate)
                self._cond.notify_all()

    def _run(self) -> None:
        try:
            self.worker_id = threading.get_native_id()
            _lower_priority(self.nice)
            if self.threads is not None:
                # Numba's thread count is per calling thread: this sets the worker's.
                numba.set_num_threads(self.threads)
            while True:
                with self._cond:
                    while not self._stop and (self._job is None or self._job.done):
                        self._cond.wait()
                    if self._stop or self._job is None:
                        return
                    job = self._job
                self._pass(job)
        except BaseException as err:  # noqa: BLE001 - handed to the UI thread
            with self._cond:
                self._error = err
                self._cond.notify_all()


def _lower_priority(nice: int) -> None:
    """Add ``nice`` to the calling thread's nice value (Linux, where a thread id is a
    ``PRIO_PROCESS`` target; elsewhere nothing happens). Threads it starts later
    inherit the value."""
    if nice <= 0 or not sys.platform.startswith("linux"):
        return
    tid = threading.get_native_id()
    try:
        os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid) + nice)
    except OSError:  # lowering one's priority is always allowed; be safe anyway
        pass
