"""Run a compiled kernel over a range of work items on threads of this process.

Why not ``numba.prange``
    A ``prange`` loop is lowered by Numba's parallel back end into three pieces of code
    (the loop body as a "gufunc", its scheduling wrapper and the outer function), and
    each is optimised and turned into machine code with everything the body inlines.
    For the render kernels, whose body is a whole path tracer, that repeated the most
    expensive part of a cold compile three times: the ``path`` kernel of the Cornell box
    spent 14.5 s of its cold compile there (``benchmarks/bench_startup.py``). A kernel
    compiled once as a plain function that releases the GIL (``nogil``), called on
    chunks of the range from a few Python threads, runs the same machine code.

Scheduling
    The range is cut into chunks (several per thread, so that threads finishing early
    take more) handed out in order from a shared counter. The result must not depend on
    which thread ran which chunk: each work item writes only its own outputs.

Calling compiled code from Python
    A call of a Numba dispatcher types every argument to find its compiled version:
    for a kernel that takes the scene, a named tuple of some 50 arrays, that took about
    0.3 ms a call, which made a render of 128 x 128 pixels at 4 spp slower on two
    threads than on one when cut into 128 chunks. The dispatcher is asked once, for
    the types of this call's arguments (compiling if need be, in the calling thread),
    and the chunks call the compiled entry point, which only unboxes them.

Threads and signals
    The work runs on ``numba.get_num_threads()`` threads (as a ``prange`` would), started
    by the calling thread for this call, so they inherit its scheduling priority (the
    viewer lowers its worker's). The calling thread only waits: a Ctrl-C that arrives
    meanwhile is raised after every chunk has finished, as it was after a ``prange``
    kernel returned, so the outputs are never left half-updated. A Ctrl-C that CPython
    raised where it could not propagate (inside a callback from C while the kernel
    compiled: :mod:`luxel.util.interrupt`) is raised after the compile and after the
    chunks.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numba
from numba.core.dispatcher import Dispatcher

from luxel.util import interrupt

__all__ = ["CHUNKS_PER_THREAD", "parallel_for"]

#: Chunks a thread gets on average: enough to even out chunks of unequal cost (pixels
#: that see the sky against pixels deep in a glossy interior), few enough that the
#: cost of a call from Python (~10 us, measured: unboxing the scene) stays negligible.
CHUNKS_PER_THREAD = 16


def parallel_for(
    fn: Callable[..., None],
    n: int,
    args: Sequence[Any] = (),
    *,
    threads: int | None = None,
    min_chunk: int = 1,
) -> None:
    """Call ``fn(k0, k1, *args)`` over chunks ``[k0, k1)`` that cover ``range(n)``.

    Parameters
    ----------
    fn : callable
        Usually a Numba function compiled with ``nogil=True``; it must write only the
        outputs of items ``k0 .. k1-1``.
    n : int
        Work items.
    args : sequence
        Further arguments, the same for every chunk.
    threads : int, optional
        Default ``numba.get_num_threads()`` of the calling thread.
    min_chunk : int
        Smallest chunk (items).
    """
    if n <= 0:
        return
    fn = _entry_point(fn, args)
    interrupt.check()  # one the compile swallowed (module docstring)
    threads = numba.get_num_threads() if threads is None else threads
    size = max(min_chunk, -(-n // (max(1, threads) * CHUNKS_PER_THREAD)))
    chunks = -(-n // size)
    threads = max(1, min(threads, chunks))
    if threads == 1:
        fn(0, n, *args)
        interrupt.check()
        return
    lock = threading.Lock()
    next_k0 = 0
    errors: list[BaseException] = []

    def work() -> None:
        nonlocal next_k0
        while True:
            with lock:
                k0 = next_k0
                if k0 >= n or errors:
                    return
                next_k0 = k0 + size
            try:
                fn(k0, min(n, k0 + size), *args)
            except BaseException as err:  # noqa: BLE001 - re-raised by the caller
                with lock:
                    errors.append(err)
                return

    workers = [
        threading.Thread(target=work, name=f"luxel-worker-{i}", daemon=True)
        for i in range(threads)
    ]
    interrupted: KeyboardInterrupt | None = None
    try:
        with _signals_blocked():
            for w in workers:
                w.start()
    except KeyboardInterrupt as err:
        # A Ctrl-C that arrived while SIGINT was blocked is raised as the block ends,
        # with the workers running: wait for them all the same.
        interrupted = err
    for w in workers:
        if w.ident is None:  # never started: the others take its chunks
            continue
        while True:
            try:
                w.join()
                break
            except KeyboardInterrupt as err:  # finish the chunks first (docstring)
                interrupted = err
    if errors:
        raise errors[0]
    if interrupted is not None:
        interrupt.clear()  # this one is raised here
        raise interrupted
    interrupt.check()


@contextlib.contextmanager
def _signals_blocked() -> Iterator[None]:
    """Block SIGINT in the calling thread for the block: threads started in it inherit
    the mask, so the kernel delivers a Ctrl-C to the waiting thread (whose wait it then
    interrupts) and not to a worker, where CPython would only note it for later (the
    interpreter then died of the signal after luxel had handled it: exit -2, not
    130)."""
    if not hasattr(signal, "pthread_sigmask"):  # Windows: signals go to the main thread
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _entry_point(fn: Callable[..., None], args: Sequence[Any]) -> Callable[..., None]:
    """The compiled entry of dispatcher ``fn`` for ``(k0, k1, *args)`` (module
    docstring); anything else (a Python function without the JIT) is returned as is."""
    if not isinstance(fn, Dispatcher):
        return fn
    return fn.compile(tuple(fn.typeof_pyval(a) for a in (0, 0, *args)))
