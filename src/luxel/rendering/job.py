"""The render job: the per-pixel kernel and everything a pass of it needs.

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
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numba import literally

from luxel.cameras.perspective import generate_ray
from luxel.film.filters import sample_filter
from luxel.integrators import INTEGRATORS, radiance
from luxel.integrators.common import DIM_FILM, DIM_LENS, is_finite_rgb
from luxel.kernel.borrow import borrow
from luxel.kernel.scene_data import SceneData
from luxel.samplers import sample_2d
from luxel.util.jit import device, kernel
from luxel.util.parallel import parallel_for

__all__ = [
    "Film",
    "PASS_SPP",
    "RenderJob",
    "RenderProgress",
    "TIME_LIMITED_SPP",
    "render_pass",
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
    only the code its integrator reaches, so a first render compiles what it needs. The
    kernel renders a chunk of the window's pixels and releases the GIL; the function
    returned runs it over the whole window on ``numba.get_num_threads()`` threads
    (:func:`luxel.util.parallel.parallel_for`, which says why this is not a ``prange``).

    The returned function takes ``(scene, opts, aux, skind, seed, spp, first, count,
    x0, y0, x1, y1, width, ftag, fparams, sums, weights, bad, pass_spp=0)`` and adds
    samples ``first .. first+count-1`` of every pixel in the window.
    """
    pixels = _pixels_kernel(integrator)

    def render_pass(
        scene, opts, aux, skind, seed, spp, first, count, x0, y0, x1, y1, width,
        ftag, fparams, sums, weights, bad, pass_spp=0,
    ):  # fmt: skip
        args = (scene, opts, aux, skind, seed, spp, first, count, x0, y0, x1, y1, width,
                ftag, fparams, sums, weights, bad, pass_spp)  # fmt: skip
        parallel_for(pixels, (x1 - x0) * (y1 - y0), args, min_chunk=MIN_CHUNK)

    render_pass.__qualname__ = render_pass.__name__ = f"render_pass_{integrator}"
    return render_pass


#: Fewest pixels a thread takes at a time (a chunk of a 64 x 64 preview is still worth
#: the ~10 us a call from Python costs, which is unboxing the scene).
MIN_CHUNK = 64


@device(forceinline=False)
def render_pixel(tag, k, data, opts, extra, skind, seed, spp, first, count, x0, y0, x1,
                 y1, width, ftag, fparams, sums, weights, bad, pass_spp):  # fmt: skip
    """The samples of window pixel ``k`` (``render_pixels`` says which).

    ``tag`` is the integrator's, a constant of the calling kernel: ``literally`` makes
    Numba compile one version per integrator (``radiance`` dispatches on it while
    typing). A function of its own, called (not inlined) once a pixel: inlined into
    the chunk loop, the Cornell box's ``path`` kernel ran 1.28x slower on one thread
    (11.0 s against 8.6 s for 256 x 256 at 64 spp), the loop around the whole path
    tracer costing LLVM's optimiser what a call a pixel does not.
    """
    literally(tag)
    nx = x1 - x0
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


def _pixels_kernel(integrator: str) -> Callable[..., None]:
    tag = INTEGRATORS[integrator].TAG

    def render_pixels(
        k0,
        k1,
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
        pass_spp,
    ):
        """Add samples ``first .. first+count-1`` of window pixels ``k0 .. k1-1``
        (row-major in the window).

        ``sums (y1-y0, x1-x0, 3)`` and ``weights (y1-y0, x1-x0)`` are float64
        accumulators; ``bad`` counts samples whose radiance was NaN or infinite (they
        are dropped). With ``pass_spp > 0`` the samples of each canonical pass
        (indices ``k * pass_spp ..``, module docstring) are summed from zero and the
        pass's sum is then added to the running sums; ``first`` must start a pass.
        With ``pass_spp = 0`` the running sums continue sample by sample (the
        viewer's progressive passes).
        """
        # The scene's arrays without reference counting (util.borrow): with it, a
        # bounce spent most of its time in refcount calls.
        data = borrow(scene)
        extra = borrow(aux)
        for k in range(k0, k1):
            render_pixel(tag, k, data, opts, extra, skind, seed, spp, first, count, x0,
                         y0, x1, y1, width, ftag, fparams, sums, weights, bad,
                         pass_spp)  # fmt: skip

    # Numba names the cache files after the qualified name: one set per integrator.
    render_pixels.__qualname__ = render_pixels.__name__ = f"render_pixels_{integrator}"
    return kernel(render_pixels, parallel=False, nogil=True)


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


#: The film: running sums (h, w, 3), weight sums (h, w), invalid-sample counts (h, w)
#: and the samples per pixel done.
Film = tuple[np.ndarray, np.ndarray, np.ndarray, int]
