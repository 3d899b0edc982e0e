"""The two decorators every compiled function in luxel uses.

``device`` marks a small pure helper called from kernels; ``kernel`` marks an entry point
that loops over work items with ``prange``. Both cache to disk (``cache=True``) so a warm
start costs a fraction of a second, and both leave the function valid Python, so
``NUMBA_DISABLE_JIT=1`` runs everything under pdb and coverage.

Fast-math flags exclude ``nnan`` and ``ninf``: the slab test of the BVH and the
"no hit" distance rely on IEEE infinities.
"""

from __future__ import annotations

import functools
import hashlib
import os
import types
from pathlib import Path

import numba
from numba.core import event

from luxel.util import interrupt

__all__ = ["FASTMATH", "DeviceFunction", "cache_dir", "device", "kernel", "source_digest"]


def source_digest() -> str:
    """Hash of every luxel source file.

    Numba's cache checks only a function's own file, so a kernel that inlines helpers
    from other modules would keep running stale code after those change
    (docs/performance.md, "Facts"). Keying the cache directory by the whole package's
    source makes any
    change start a fresh cache.
    """
    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha1()
    for path in sorted(root.rglob("*.py")):
        h.update(path.relative_to(root).as_posix().encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def _configure_cache() -> str:
    # Respect a user's explicit NUMBA_CACHE_DIR; otherwise a per-source directory in
    # the user's cache folder (also keeps caches out of a read-only site-packages).
    if os.environ.get("NUMBA_CACHE_DIR"):
        return os.environ["NUMBA_CACHE_DIR"]
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    path = base / "luxel" / "numba" / source_digest()
    numba.config.CACHE_DIR = str(path)
    return str(path)


_CACHE_DIR = _configure_cache()


def cache_dir() -> str:
    """Where compiled kernels are cached."""
    return _CACHE_DIR


class _InterruptBetweenCompiles(event.Listener):
    """Raise a recorded Ctrl-C as the next function's compile starts.

    Numba spends a cold compile in LLVM, and the first bytecodes Python runs after a
    stretch of LLVM are often those of a callback from C, where a KeyboardInterrupt is
    printed and lost (:mod:`luxel.util.interrupt`). Numba triggers a compile event in
    Python before every function it compiles (each callee too), so a lost Ctrl-C stops
    the compile within one function's time instead of after the whole kernel's.
    """

    def on_start(self, event) -> None:
        interrupt.check()

    def on_end(self, event) -> None:
        pass


event.register("numba:compile", _InterruptBetweenCompiles())

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


def device(fn=None, **kwargs):
    """Compile a helper for use inside kernels (``njit(cache=True, forceinline=True)``).

    ``forceinline`` marks the function ``alwaysinline`` for LLVM, not for Numba's IR
    inliner (``inline="always"``, which re-binds the arguments and was measured, before
    the scene was borrowed, to cost ~0.4 us of reference counting a call). Without it LLVM
    keeps the larger helpers as calls, and a call that takes ``SceneData`` passes ~40
    array structs by value. Measured on the Cornell box's ``path`` kernel at depth 8,
    with the scene borrowed (:mod:`luxel.kernel.borrow`): 3.08 us per sample per thread
    as calls, 1.57 us inlined; the cold compile of the render kernel took no longer.

    Returns a :class:`DeviceFunction`: kernels call a version compiled without Numba's
    Python and C entry wrappers, Python calls a twin that has them.

    ``inline="always"`` asks Numba to inline the function's IR into its callers instead
    (a plain dispatcher then, which the inliner must see as one; it is never compiled
    for a kernel). For the few functions that wrap a whole integrator, called once a
    sample (each integrator's ``li``, path's ``trace``): a function compiled on its own
    is optimised and turned into machine code with everything it inlines, once for
    itself and again in each caller, so every level above the path tracer cost the
    cold compile another pass over all of it (the Cornell box's ``path`` kernel: 44.5 s
    with ``li`` and ``trace`` as functions, 39.7 s inlined, the same speed). The scene
    is borrowed (:mod:`luxel.kernel.borrow`), so inlining adds no reference counting.
    """
    options = {
        "cache": True,
        "fastmath": FASTMATH,
        "error_model": "numpy",
        "forceinline": True,
    }
    options.update(kwargs)
    if fn is None:
        return lambda f: _device(f, options)
    return _device(fn, options)


def _device(fn, options):
    if numba.config.DISABLE_JIT:
        return fn
    if options.get("inline") == "always":
        return numba.njit(**options)(fn)
    return DeviceFunction(fn, options)


class DeviceFunction:
    """A device function: a dispatcher for kernels, and a twin for Python callers.

    Why two
        Numba compiles every function a kernel reaches as a library of its own, and
        gives each a Python entry wrapper (which unboxes every argument: for a function
        that takes ``SceneData`` that is some 50 arrays) and a C wrapper, each optimised
        and turned into machine code, although kernels only ever inline the function
        itself. Without the wrappers the cold compile of the Cornell box's ``path``
        kernel fell from 82 s to 51 s (``benchmarks/bench_startup.py``; the kernels'
        code is unchanged). A function compiled without its Python wrapper cannot be
        called from Python, so Python calls (tests, debugging, the odd helper run from
        Python) go to a twin compiled with it, on first use.

    How kernels see it
        ``_numba_type_`` makes Numba type a ``DeviceFunction`` found in a kernel's
        globals as its kernel dispatcher, so calls from compiled code never touch the
        twin. The twin is a copy of the function under another qualified name, so
        Numba's disk cache (keyed by module, qualified name and signature, not by the
        wrapper flags) keeps the two apart.
    """

    def __init__(self, fn, options):
        self.py_func = fn
        self._options = dict(options)
        self.dispatcher = numba.njit(
            no_cpython_wrapper=True, no_cfunc_wrapper=True, **self._options
        )(fn)
        self._python = None
        functools.update_wrapper(self, fn)

    @property
    def _numba_type_(self):
        return self.dispatcher._numba_type_

    @property
    def python(self):
        """The twin Python calls (compiled with entry wrappers, on first use)."""
        if self._python is None:
            fn = self.py_func
            twin = types.FunctionType(fn.__code__, fn.__globals__, fn.__name__,
                                      fn.__defaults__, fn.__closure__)  # fmt: skip
            twin.__qualname__ = f"{fn.__qualname__}_python"
            twin.__kwdefaults__ = fn.__kwdefaults__
            twin.__module__ = fn.__module__
            self._python = numba.njit(**self._options)(twin)
        return self._python

    def __call__(self, *args, **kwargs):
        return self.python(*args, **kwargs)

    def __repr__(self) -> str:
        return f"<luxel device function {self.py_func.__module__}.{self.__qualname__}>"


def kernel(fn=None, **kwargs):
    """Compile a parallel entry point (``njit(cache=True, parallel=True)``)."""
    options = {
        "cache": True,
        "parallel": True,
        "fastmath": FASTMATH,
        "error_model": "numpy",
    }
    options.update(kwargs)
    if fn is None:
        return lambda f: numba.njit(**options)(f)
    return numba.njit(**options)(fn)
