"""What runs on a cluster worker: a cache of render jobs and the pass task.

Scenes travel once per worker
    A render's :class:`~luxel.renderer.RenderJob` (the compiled scene's arrays, the
    integrator's option row and what its pre-pass built, the settings) is identified by
    a SHA-256 of its content and of the luxel sources that made it. The client asks
    every worker which digests it holds (:func:`holds`), scatters the job only to the
    workers that lack it, and has each of them keep it in this process's cache
    (:func:`install`), where it stays for later renders of the same scene: a worker
    that holds a job is never sent it again. Tasks carry only the digest and a pass
    number. A worker that joins mid-render (or a restarted one) answers its first task
    with :class:`SceneMissing` and the client sends it the job then.

Failures
    Every error of a task is raised as :class:`PassFailed` with the worker's address and
    a one-line message, so that the client can retry the pass on other workers and,
    when it fails everywhere, report what the worker said. A worker whose luxel sources
    differ from the client's (whose kernels would make other bits) fails every task.
"""

from __future__ import annotations

import functools
import time
from collections import OrderedDict
from typing import Any

import numba
import numpy as np

from luxel.distributed.merge import PassResult
from luxel.renderer import RenderJob
from luxel.util.jit import _source_digest

__all__ = ["SceneMissing", "PassFailed", "holds", "install", "run_pass", "CACHE_SIZE"]

#: Jobs a worker keeps (least recently used dropped first).
CACHE_SIZE = 4

# digest -> the job, or the one-line reason this worker cannot render it.
_JOBS: OrderedDict[str, RenderJob | str] = OrderedDict()
# Digests whose kernel this process has loaded.
_WARM: set[str] = set()


class SceneMissing(Exception):
    """This worker does not hold the job (``args``: worker address, digest)."""


class PassFailed(Exception):
    """A pass failed on a worker (``args``: worker address, one-line message)."""

    def __str__(self) -> str:
        return f"on worker {self.args[0]}: {self.args[1]}"


@functools.cache
def _sources() -> str:
    return _source_digest()


def _owned(value: Any) -> Any:
    """``value`` with every array writeable and C-contiguous (a received array may be
    a read-only view of the network buffer, which Numba types, and so compiles,
    differently from the client's arrays)."""
    if isinstance(value, np.ndarray):
        ok = value.flags.writeable and value.flags.c_contiguous
        return value if ok else np.array(value, order="C")
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return type(value)(*(_owned(v) for v in value))
    if isinstance(value, tuple):
        return tuple(_owned(v) for v in value)
    return value


def holds(digest: str) -> bool:
    """Whether this worker process holds the job ``digest`` (for ``Client.run``)."""
    return digest in _JOBS


def install(key: str, digest: str, sources: str, dask_worker: Any = None) -> None:
    """Move the scattered job under ``key`` from the worker's data into the cache.

    ``sources`` is the client's luxel source digest; a worker with other sources keeps
    the reason instead of the job, and fails its tasks with it.
    """
    job = dask_worker.data[key]
    if sources != _sources():
        _JOBS[digest] = (
            f"luxel on this worker is another version (sources {_sources()}, "
            f"client {sources}): install the client's luxel there"
        )
    else:
        _JOBS[digest] = RenderJob(**{f: _owned(getattr(job, f))
                                     for f in job.__dataclass_fields__})  # fmt: skip
    _JOBS.move_to_end(digest)
    while len(_JOBS) > CACHE_SIZE:
        _JOBS.popitem(last=False)


def _address() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except ValueError:  # not inside a worker (tests call run_pass directly)
        return "local"


def run_pass(
    digest: str, k: int, rows: tuple[int, int], threads: int | None
) -> PassResult:
    """Render tile ``rows`` (window rows ``r0 .. r1-1``) of pass ``k`` from zero.

    Raises
    ------
    SceneMissing
        The job is not in this worker's cache.
    PassFailed
        Anything else went wrong (the message is the error's, on one line).
    """
    address = _address()
    job = _JOBS.get(digest)
    if job is None:
        raise SceneMissing(address, digest)
    if isinstance(job, str):
        raise PassFailed(address, job)
    try:
        if threads is not None:
            numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
        h, w = job.film_shape(rows)
        sums, weights = np.zeros((h, w, 3)), np.zeros((h, w))
        bad = np.zeros((h, w), np.int64)
        first, count = job.pass_range(k)
        if digest not in _WARM:
            # Load the kernel from the disk cache (or compile it) outside the clock.
            job.launch(first, 0, sums[:1], weights[:1], bad[:1], (rows[0], rows[0] + 1))
            _WARM.add(digest)
        t0 = time.perf_counter()
        job.launch(first, count, sums, weights, bad, rows)
        seconds = time.perf_counter() - t0
    except Exception as err:  # reported to the client, which retries elsewhere
        text = " ".join(str(err).split()) or "no message"
        raise PassFailed(address, f"{type(err).__name__}: {text}") from None
    return PassResult(sums, weights, bad if bad.any() else None, address, seconds)
