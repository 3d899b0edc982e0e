"""Rendering a job's passes in this process, on every core the kernel is given."""

from __future__ import annotations

import time
from collections.abc import Callable

from luxel.rendering.job import Film, RenderJob

__all__ = ["render_locally"]


def render_locally(
    job: RenderJob,
    current: Callable[[], Film],
    commit: Callable[[Film, int | None], float],
    *,
    time_limit: float | None,
    copies: bool,
) -> None:
    """Render ``job``'s passes in this process, continuing the film ``current()``.

    ``commit(film, finished)`` takes each new film and returns the seconds elapsed.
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
