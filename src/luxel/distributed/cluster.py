"""Connecting to a Dask cluster: an existing scheduler, or a local cluster of processes.

==================  =====================================================================
how                 what happens
==================  =====================================================================
``workers=N``       ``distributed.LocalCluster`` of N worker processes (under nannies,
                    which restart a killed one), one Dask thread each; each process's
                    kernels use ``threads`` Numba threads (default: the cores / N).
                    Closed when the render ends.
``scheduler=ADDR``  ``distributed.Client(ADDR)`` to a running ``dask scheduler`` and its
                    ``dask worker`` processes (docs/distributed.md); left running.
``scheduler=C``     a connected ``distributed.Client``, used as it is.
==================  =====================================================================

Workers should run one Dask thread each (``dask worker --nthreads 1``): a pass is one
parallel Numba kernel that uses all of the worker's cores (``threads``).
"""

from __future__ import annotations

import contextlib
import logging
import os
from collections.abc import Iterator
from typing import Any

from luxel.errors import LuxelError

__all__ = ["open_cluster", "require_distributed", "CONNECT_TIMEOUT"]

#: Seconds to reach a scheduler and to wait for its first worker.
CONNECT_TIMEOUT = 30.0


def require_distributed() -> Any:
    """The ``distributed`` module, or a one-line error saying how to install it."""
    try:
        import distributed
    except ImportError:
        raise LuxelError(
            "cluster rendering needs Dask's distributed: pip install 'luxel[distributed]'"
        ) from None
    return distributed


@contextlib.contextmanager
def open_cluster(
    *, workers: int | None, scheduler: Any, threads: int | None
) -> Iterator[tuple[Any, int | None]]:
    """Yield ``(client, threads)``: a connected client with at least one worker, and
    the Numba threads each pass should use (None: all the worker's cores)."""
    distributed = require_distributed()
    if isinstance(scheduler, distributed.Client):
        _wait_for_workers(scheduler, str(scheduler.scheduler.address))
        yield scheduler, threads
        return
    with contextlib.ExitStack() as stack:
        if workers is not None:
            cluster = stack.enter_context(
                distributed.LocalCluster(
                    n_workers=workers,
                    threads_per_worker=1,
                    processes=True,
                    host="127.0.0.1",
                    # Port 0: never the "port 8787 is in use" warning.
                    dashboard_address="127.0.0.1:0",
                    silence_logs=logging.ERROR,
                )
            )
            client = stack.enter_context(distributed.Client(cluster))
            if threads is None:
                threads = max(1, (os.cpu_count() or 1) // workers)
            where = "the local cluster"
        else:
            try:
                client = stack.enter_context(
                    distributed.Client(str(scheduler), timeout=CONNECT_TIMEOUT)
                )
            except (OSError, TimeoutError, ValueError) as err:
                raise LuxelError(
                    f"cannot reach the Dask scheduler at {scheduler} ({err})"
                ) from None
            where = str(scheduler)
        _wait_for_workers(client, where)
        yield client, threads


def _wait_for_workers(client: Any, where: str) -> None:
    try:
        client.wait_for_workers(1, timeout=CONNECT_TIMEOUT)
    except TimeoutError:
        raise LuxelError(
            f"no Dask worker joined {where} within {CONNECT_TIMEOUT:.0f} s"
        ) from None
