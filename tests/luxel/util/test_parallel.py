"""``parallel_for``: every item once, on the threads asked for, errors and Ctrl-C after
all chunks, compiled kernels called through their entry point."""

from __future__ import annotations

import threading
import time

import numba
import numpy as np
import pytest

from luxel.util import parallel
from luxel.util.parallel import parallel_for


def _count(k0, k1, hits, names):
    hits[k0:k1] += 1
    names.add(threading.current_thread().name)


@pytest.mark.parametrize("n", [0, 1, 7, 64, 1000, 4097])
@pytest.mark.parametrize("threads", [1, 2, 5])
def test_every_item_once(n, threads):
    hits = np.zeros(n, np.int64)
    parallel_for(_count, n, (hits, set()), threads=threads)
    assert (hits == 1).all()


def test_chunks_respect_the_minimum_and_spread_over_threads():
    chunks = []
    lock = threading.Lock()

    def record(k0, k1):
        with lock:
            chunks.append((k0, k1))
        time.sleep(0.002)  # let the other thread take some

    parallel_for(record, 1000, threads=2, min_chunk=100)
    chunks.sort()
    assert chunks[0][0] == 0 and chunks[-1][1] == 1000
    assert all(b == c for (_, b), (c, _) in zip(chunks, chunks[1:], strict=False))
    assert all(k1 - k0 == 100 for k0, k1 in chunks)


def test_one_thread_runs_in_the_caller():
    names = set()
    parallel_for(_count, 100, (np.zeros(100), names), threads=1)
    assert names == {threading.current_thread().name}


def test_many_threads_run_off_the_caller():
    names = set()
    parallel_for(_count, 10000, (np.zeros(10000), names), threads=2, min_chunk=1)
    assert threading.current_thread().name not in names
    assert all(n.startswith("luxel-worker-") for n in names)


def test_an_error_in_a_chunk_is_raised_after_the_others_stop():
    done = []

    def fail_at_500(k0, k1):
        if k0 <= 500 < k1:
            raise ValueError("chunk failed")
        done.append(k1 - k0)

    with pytest.raises(ValueError, match="chunk failed"):
        parallel_for(fail_at_500, 1000, threads=2, min_chunk=10)
    assert sum(done) < 1000


def test_ctrl_c_waits_for_every_chunk(monkeypatch):
    # The caller's wait is interrupted once; every chunk still runs, then the
    # interrupt is raised (the outputs are never left half-updated).
    hits = np.zeros(200, np.int64)
    real_join = threading.Thread.join
    interrupted = []

    def join(self, timeout=None):
        if not interrupted:
            interrupted.append(True)
            raise KeyboardInterrupt
        return real_join(self, timeout)

    def slow(k0, k1):
        time.sleep(0.001)
        hits[k0:k1] += 1

    monkeypatch.setattr(threading.Thread, "join", join)
    with pytest.raises(KeyboardInterrupt):
        parallel_for(slow, 200, threads=2, min_chunk=5)
    assert (hits == 1).all()


@numba.njit(nogil=True)
def _fill(k0, k1, out, value):
    for k in range(k0, k1):
        out[k] = value * k


@pytest.mark.skipif(numba.config.DISABLE_JIT, reason="dispatchers need the JIT")
def test_a_dispatcher_is_called_through_its_entry_point(monkeypatch):
    out = np.zeros(5000)
    parallel_for(_fill, out.size, (out, 2.0), threads=2)
    np.testing.assert_array_equal(out, 2.0 * np.arange(5000))
    seen = []
    real = parallel._entry_point

    def spy(fn, args):
        seen.append(real(fn, args))
        return seen[-1]

    monkeypatch.setattr(parallel, "_entry_point", spy)
    parallel_for(_fill, out.size, (out, 3.0), threads=2)
    assert not isinstance(seen[0], numba.core.dispatcher.Dispatcher)
    np.testing.assert_array_equal(out, 3.0 * np.arange(5000))
