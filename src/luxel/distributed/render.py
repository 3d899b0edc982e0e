"""A render on a Dask cluster: passes as tasks, merged in order on the client.

The client sends the job to the workers that lack it (:mod:`luxel.distributed.worker`),
then keeps a bounded number of pass tasks in flight, earliest passes first (two per
worker thread: enough to hide a round trip, few enough that the merge buffer stays
small and a time limit stops promptly). Each result is merged in pass order
(:mod:`luxel.distributed.merge`) and handed to the renderer's ``commit``, which
checkpoints, previews and reports progress exactly as for a single-process render.

Faults
    A worker that dies mid-pass (or holds a finished result the client has not yet
    fetched) has its tasks re-run elsewhere by Dask's scheduler; Dask gives up on a
    task that kills ``distributed.scheduler.allowed-failures`` + 1 workers (default 4)
    and the render stops with that. A task that raises is retried on workers it has
    not failed on, up to ``MAX_TRIES`` of them; when it has failed on all of those (or
    on every worker there is) the render stops with the worker's own error, on one line.
"""

from __future__ import annotations

import pickle
import time
import uuid
from collections import deque
from collections.abc import Callable
from typing import Any

from luxel.distributed.cluster import open_cluster
from luxel.distributed.merge import PassMerger, PassResult, tile_rows
from luxel.distributed.worker import (
    PassFailed,
    SceneMissing,
    install,
    lacking,
    run_pass,
    split,
)
from luxel.errors import LuxelError
from luxel.rendering.job import Film, RenderJob
from luxel.util.jit import source_digest

__all__ = ["render_on_cluster", "MAX_TRIES"]

#: Distinct workers a failing task is tried on before the render gives up.
MAX_TRIES = 3


class _Shipper:
    """Sends each worker the arrays of the job it lacks, once (:mod:`.worker`)."""

    def __init__(self, client: Any, job: RenderJob) -> None:
        self.client = client
        self.template, self.blobs = split(job, source_digest())
        self.template_bytes = len(pickle.dumps(self.template, protocol=5))
        arrays = sum(a.nbytes for a in self.blobs.values())
        self.scene_bytes = self.template_bytes + arrays
        self.sent_to: set[str] = set()  # workers sent anything
        self.sent_bytes = 0  # array bytes, all workers together

    def ensure(self, addresses: list[str] | None = None) -> None:
        """Send the workers ``addresses`` (default: all) the arrays they lack."""
        try:
            lack = self.client.run(lacking, list(self.blobs), workers=addresses)
        except Exception as err:  # e.g. a worker without luxel: one line, not a trace
            text = " ".join(str(err).split())
            raise LuxelError(
                f"a Dask worker cannot run luxel ({type(err).__name__}: {text}); "
                "install the client's luxel with its [distributed] extra on every worker"
            ) from None
        # Workers that lack the same arrays (usually all of them) get them together.
        groups: dict[tuple[str, ...], list[str]] = {}
        for address, digests in lack.items():
            if digests:
                groups.setdefault(tuple(sorted(digests)), []).append(address)
        for digests, workers in groups.items():
            keys = {f"luxel-array-{d[:32]}": d for d in digests}
            # To one of them, then copied worker to worker (Dask's replicate).
            futures = self.client.scatter({k: self.blobs[d] for k, d in keys.items()},
                                          workers=workers, broadcast=True,
                                          hash=False)  # fmt: skip
            self.client.run(install, keys, workers=workers)
            del futures  # the workers keep their own copies (worker._STORE)
            self.sent_to.update(workers)
            self.sent_bytes += len(workers) * sum(self.blobs[d].nbytes for d in digests)


def render_on_cluster(
    job: RenderJob,
    current: Callable[[], Film],
    commit: Callable[[Film, int | None], float],
    *,
    workers: int | None,
    scheduler: Any,
    threads: int | None,
    tiles: int,
    time_limit: float | None,
) -> dict[str, Any]:
    """Render the passes of ``job`` that the film ``current()`` lacks, on a cluster.

    ``commit(film, finished)`` takes each merged film (``finished``: samples per pixel
    done anywhere, merged or held) and returns the seconds spent since the start.

    Returns
    -------
    dict
        What the cluster did: ``workers`` (at the start), ``scene_bytes`` (the job:
        its arrays and its template), ``task_bytes`` (the template, sent with every
        task), ``scene_sends`` (workers sent arrays), ``sent_bytes`` (array bytes sent,
        all workers together), ``tasks``, ``reruns``
        (tasks submitted again after a failure or a missing scene; re-runs of a dead
        worker's tasks are Dask's and not counted), ``result_bytes`` (arrays sent
        back), ``task_seconds`` (kernel time, summed over tasks), ``passes_by``
        (worker address -> tasks it returned).
    """
    film = current()
    if film[3] >= job.spp:
        return {}
    with open_cluster(workers=workers, scheduler=scheduler, threads=threads) as (
        client,
        worker_threads,
    ):
        return _run(client, job, current, commit, worker_threads, tiles, time_limit)


def _run(
    client: Any,
    job: RenderJob,
    current: Callable[[], Film],
    commit: Callable[[Film, int | None], float],
    threads: int | None,
    tiles: int,
    time_limit: float | None,
) -> dict[str, Any]:
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    t_start = time.perf_counter()
    shipper = _Shipper(client, job)
    shipper.ensure()
    rows = tile_rows(job.film_shape()[0], tiles)
    film = current()
    first_pass = film[3] // job.pass_spp
    merger = PassMerger(job, rows, first_pass)
    todo = deque((k, t) for k in range(merger.next, job.passes) for t in range(len(rows)))
    info: dict[str, Any] = {
        "workers": len(client.scheduler_info()["workers"]),
        "scene_bytes": shipper.scene_bytes,
        "task_bytes": shipper.template_bytes,
        "scene_sends": 0,
        "sent_bytes": 0,
        "tasks": 0,
        "reruns": 0,
        "result_bytes": 0,
        "task_seconds": 0.0,
        "passes_by": {},
        "tiles": len(rows),
    }
    inflight: dict[Any, tuple[int, int]] = {}
    failed: dict[tuple[int, int], set[str]] = {}
    ac = as_completed()

    def submit(k: int, t: int, only: list[str] | None = None) -> None:
        where = {} if only is None else {"workers": only, "allow_other_workers": False}
        future = client.submit(
            run_pass, shipper.template, k, rows[t], threads,
            key=f"luxel-pass-{k}-{t}-{uuid.uuid4().hex[:8]}", pure=False,
            priority=-k, **where,
        )  # fmt: skip
        inflight[future] = (k, t)
        ac.add(future)
        info["tasks"] += 1

    def fill() -> None:
        slots = 2 * max(1, sum(client.nthreads().values()))
        while todo and len(inflight) < slots:
            submit(*todo.popleft())

    try:
        fill()
        for future in ac:
            k, t = inflight.pop(future)
            if future.status == "cancelled":
                raise LuxelError(f"the cluster cancelled pass {k}")
            if future.status == "error":
                err = future.exception()
                if isinstance(err, SceneMissing):
                    # A worker that joined (or restarted) after the start.
                    shipper.ensure([err.args[0]])
                    info["reruns"] += 1
                    submit(k, t)
                elif isinstance(err, PassFailed):
                    tried = failed.setdefault((k, t), set())
                    tried.add(err.args[0])
                    others = sorted(set(client.nthreads()) - tried)
                    if not others or len(tried) >= MAX_TRIES:
                        where = (f" (and {len(tried) - 1} other workers)"
                                 if len(tried) > 1 else "")  # fmt: skip
                        raise LuxelError(f"pass {k} failed {err}{where}")
                    info["reruns"] += 1
                    submit(k, t, others)
                elif isinstance(err, KilledWorker):
                    raise LuxelError(
                        f"pass {k} killed {err.allowed_failures + 1} workers in a row "
                        f"(last {getattr(err.last_worker, 'address', err.last_worker)})"
                    )
                else:
                    text = " ".join(str(err).split())
                    raise LuxelError(f"the cluster lost pass {k}: "
                                     f"{type(err).__name__}: {text}")  # fmt: skip
            else:
                result: PassResult = future.result()
                info["result_bytes"] += result.nbytes
                info["task_seconds"] += result.seconds
                by = info["passes_by"]
                by[result.worker] = by.get(result.worker, 0) + 1
                merger.add(k, t, result)
                new = merger.merge(current())
                elapsed = commit(new, new[3] + merger.held_samples)
                if current()[3] >= job.spp:
                    break
                # A time-limited render stops once a pass is merged and the time is up.
                if (
                    time_limit is not None
                    and elapsed >= time_limit
                    and merger.next > first_pass
                ):
                    break
            fill()
    finally:
        for future in inflight:
            future.cancel()
        info["scene_sends"] = len(shipper.sent_to)
        info["sent_bytes"] = shipper.sent_bytes
        info["seconds"] = time.perf_counter() - t_start
    return info
