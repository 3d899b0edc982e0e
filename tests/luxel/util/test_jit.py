"""``device``: kernels get the wrapper-less dispatcher, Python gets a twin that works."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numba
import pytest

from luxel.util.jit import DeviceFunction, device

pytestmark = pytest.mark.skipif(
    numba.config.DISABLE_JIT, reason="without the JIT a device function is the function"
)


@device
def _scaled(x, k):
    return x * k + 1.0


@device
def _twice_scaled(x):
    return _scaled(_scaled(x, 2.0), 3.0)


@numba.njit
def _kernel_calls(x):
    return _twice_scaled(x)


def test_python_and_kernels_see_the_same_function():
    assert isinstance(_scaled, DeviceFunction)
    assert _scaled(2.0, 3.0) == 7.0
    assert _kernel_calls(1.5) == _twice_scaled(1.5) == (1.5 * 2.0 + 1.0) * 3.0 + 1.0
    assert _scaled.__name__ == "_scaled" and _scaled.__doc__ is None
    assert _scaled.__wrapped__ is _scaled.py_func


def test_kernels_call_the_version_without_entry_wrappers():
    _kernel_calls(0.25)
    assert numba.typeof(_twice_scaled).dispatcher is _twice_scaled.dispatcher
    assert _twice_scaled.dispatcher.targetoptions["no_cpython_wrapper"] is True
    assert _twice_scaled.dispatcher.targetoptions["no_cfunc_wrapper"] is True
    assert _twice_scaled.dispatcher.signatures, "the kernel compiled it"
    assert "no_cpython_wrapper" not in _twice_scaled.python.targetoptions


MODULE = """
import numba
from luxel.util.jit import device

@device
def helper(x):
    return x + 0.5

@numba.njit(cache=True)
def kernel(x):
    return helper(x) * 2.0
"""


def test_the_disk_cache_keeps_the_twin_apart(tmp_path: Path):
    # A kernel cached first stores the wrapper-less helper under the helper's name; a
    # later process that calls the helper from Python must not load that (it has no
    # Python entry point and would crash the interpreter).
    (tmp_path / "cached_mod.py").write_text(MODULE)
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    env["PYTHONPATH"] = os.pathsep.join([str(tmp_path), *sys.path])
    steps = [
        "import cached_mod; print(cached_mod.kernel(1.0))",
        "import cached_mod; print(cached_mod.helper(1.0), cached_mod.kernel(2.0))",
        "import cached_mod; print(cached_mod.helper(3.0))",
    ]
    out = []
    for code in steps:
        proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], env=env,
                              capture_output=True, text=True, timeout=300)  # fmt: skip
        assert proc.returncode == 0, proc.stderr
        out.append(proc.stdout.split())
    assert out == [["3.0"], ["1.5", "5.0"], ["3.5"]]
    assert any((tmp_path / "cache").rglob("*helper_python*")), "the twin was cached"
