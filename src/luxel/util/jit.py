"""The two decorators every compiled function in luxel uses.

``device`` marks a small pure helper called from kernels; ``kernel`` marks an entry point
that loops over work items with ``prange``. Both cache to disk (``cache=True``) so a warm
start costs a fraction of a second, and both leave the function valid Python, so
``NUMBA_DISABLE_JIT=1`` runs everything under pdb and coverage.

Fast-math flags exclude ``nnan`` and ``ninf``: the slab test of the BVH and the
"no hit" distance rely on IEEE infinities.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

__all__ = ["FASTMATH", "cache_dir", "device", "kernel", "source_digest"]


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


FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}


def device(fn=None, **kwargs):
    """Compile a helper for use inside kernels (``njit(cache=True, forceinline=True)``).

    ``forceinline`` marks the function ``alwaysinline`` for LLVM, not for Numba's IR
    inliner (``inline="always"``, which re-binds the arguments and was measured to cost
    ~0.4 us of reference counting per call over the scene's arrays). Without it LLVM
    keeps the larger helpers as calls, and a call that takes ``SceneData`` passes ~40
    array structs by value. Measured on the Cornell box's ``path`` kernel at depth 8,
    with the scene borrowed (:mod:`luxel.kernel.borrow`): 3.08 us per sample per thread
    as calls, 1.57 us inlined; the cold compile of the render kernel took no longer.
    """
    options = {
        "cache": True,
        "fastmath": FASTMATH,
        "error_model": "numpy",
        "forceinline": True,
    }
    options.update(kwargs)
    if fn is None:
        return lambda f: numba.njit(**options)(f)
    return numba.njit(**options)(fn)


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
