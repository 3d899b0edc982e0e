"""``luxel.util.interrupt``: a Ctrl-C swallowed where it could not propagate is raised
at the next check, once; without the handler nothing is recorded."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

import pytest

from luxel.util import interrupt
from luxel.util.parallel import parallel_for


@pytest.fixture
def handler():
    old, hook = signal.getsignal(signal.SIGINT), sys.unraisablehook
    interrupt.install()
    yield
    signal.signal(signal.SIGINT, old)
    sys.unraisablehook = hook
    interrupt.clear()


class _SwallowsCtrlC:
    """Like a ctypes callback from C: an exception raised in ``__del__`` is printed as
    "Exception ignored" and lost."""

    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(100_000):  # the handler runs at a bytecode boundary, here
            pass


def _swallow() -> None:
    obj = _SwallowsCtrlC()
    del obj


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_swallowed_ctrl_c_is_raised_by_the_next_launch(handler):
    _swallow()  # the KeyboardInterrupt died in __del__
    assert interrupt.pending()
    hits = []
    with pytest.raises(KeyboardInterrupt):  # as if the kernel's compile had lost it
        parallel_for(lambda k0, k1: hits.append((k0, k1)), 10, threads=1)
    assert hits == [] and not interrupt.pending()
    parallel_for(lambda k0, k1: None, 10, threads=2)  # raised once only


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_after_a_threaded_launch_too(handler):
    hits = []

    def work(k0, k1):
        hits.append(k0)
        if k0 == 0:
            _swallow()

    with pytest.raises(KeyboardInterrupt):
        parallel_for(work, 1000, threads=2)
    # Every chunk ran before the interrupt was raised, and it is raised once.
    assert not interrupt.pending()
    assert sorted(hits) == list(range(0, 1000, 32))


def test_a_handled_ctrl_c_is_not_raised_again(handler):
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000_000):
            pass
    interrupt.clear()  # what luxel.cli.main does when it reports one
    interrupt.check()


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_the_next_compile_raises_a_swallowed_ctrl_c(handler):
    import numba

    import luxel.util.jit  # noqa: F401 - registers the compile listener

    @numba.njit(cache=False)
    def f(x):
        return x + 1

    _swallow()
    with pytest.raises(KeyboardInterrupt):  # luxel.util.jit's compile listener
        f(1)
    assert f(1) == 2 and not interrupt.pending()


def test_without_the_handler_nothing_is_recorded():
    assert signal.getsignal(signal.SIGINT) is not interrupt._handler
    interrupt.check()
    assert not interrupt.pending()


def test_the_command_reports_a_ctrl_c_in_a_finaliser_once_with_status_130(tmp_path):
    # The command's entry installs the handler; a Ctrl-C that a finaliser swallows
    # while a subcommand runs is still an interrupt: "luxel: interrupted", status 130.
    script = textwrap.dedent(
        """
        import os, signal, sys
        import luxel.cli
        from luxel.util.parallel import parallel_for

        class Swallow:
            def __del__(self):
                os.kill(os.getpid(), signal.SIGINT)
                for _ in range(100_000):
                    pass

        def run(args):
            obj = Swallow()
            del obj
            parallel_for(lambda k0, k1: None, 4, threads=1)
            return 0

        import luxel.commands.info as info
        info.run = run
        sys.argv = ["luxel", "info"]
        luxel.cli.entry()
        """
    )
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=120)  # fmt: skip
    assert proc.returncode == 130, proc.stderr
    # One line: no "Exception ignored" report of the swallowed interrupt.
    assert proc.stderr == "luxel: interrupted\n", proc.stderr
