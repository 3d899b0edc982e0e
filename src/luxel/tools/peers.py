"""Set-up of the comparison renderers of the optional extra ``luxel[peers]``.

Mitsuba 3's ``llvm_*`` variants load LLVM at run time. Debian's LLVM 15 aborts on these
CPUs ("Cannot select ... fminimum", docs/performance.md); the extra therefore installs
``karellen-llvm-core``, whose ``libLLVM.so`` (LLVM 23) Dr.Jit accepts, and
:func:`configure_drjit_llvm` points ``DRJIT_LIBLLVM_PATH`` at it before Mitsuba loads.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["configure_drjit_llvm", "import_mitsuba"]


def configure_drjit_llvm() -> str | None:
    """Set ``DRJIT_LIBLLVM_PATH`` to the environment's ``libLLVM.so`` unless it is set.

    Returns the path in effect, or None where no libLLVM was found.
    """
    if os.environ.get("DRJIT_LIBLLVM_PATH"):
        return os.environ["DRJIT_LIBLLVM_PATH"]
    for lib in sorted(Path(sys.prefix, "lib").glob("libLLVM*.so*"), reverse=True):
        os.environ["DRJIT_LIBLLVM_PATH"] = str(lib)
        return str(lib)
    return None


def import_mitsuba(variant: str = "llvm_ad_rgb"):
    """Import Mitsuba 3 with ``variant`` set, falling back to ``scalar_rgb``.

    Raises
    ------
    luxel.errors.LuxelError
        Mitsuba is not installed.
    """
    from luxel.errors import LuxelError

    configure_drjit_llvm()
    try:
        import mitsuba as mi
    except ImportError:
        raise LuxelError(
            "Mitsuba 3 is not installed (pip install 'luxel[peers]')"
        ) from None
    try:
        mi.set_variant(variant)
    except (ImportError, AttributeError, RuntimeError):
        mi.set_variant("scalar_rgb")
    return mi
