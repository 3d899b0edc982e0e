"""A Ctrl-C that cannot be lost while compiled code runs.

Why this exists
    CPython runs a SIGINT handler in the main thread at the next bytecode boundary and
    raises :class:`KeyboardInterrupt` from wherever that thread happens to be. While
    Numba compiles a kernel, that can be inside a callback that C code made into
    Python (llvmlite's object-cache notification is a ``ctypes`` callback): an
    exception there cannot propagate, so ctypes prints "Exception ignored ..." and the
    compile, and the render after it, carry on as if nobody had pressed Ctrl-C. A stack
    dump of such a lost interrupt showed exactly that.

What it does
    :func:`install` (the ``luxel`` command calls it first) replaces the SIGINT handler
    with one that records the interrupt before raising it as the default handler does.
    Code that has just returned from a stretch where an interrupt may have been
    swallowed (a compile, a compiled kernel) calls :func:`check`, which raises the
    recorded interrupt. An interrupt that propagated normally is taken back with
    :func:`clear` by whoever handles it, so it is not raised twice. The "Exception
    ignored" report of a swallowed interrupt is dropped: it is not lost any more, and
    the user is told once, by whoever handles it.

Without :func:`install` (luxel used as a library, where the embedding program owns
SIGINT) nothing is recorded and :func:`check` never raises.
"""

from __future__ import annotations

import signal
import sys
import threading
from types import FrameType
from typing import Any

__all__ = ["check", "clear", "install", "pending"]

_pending = threading.Event()


def _handler(signum: int, frame: FrameType | None) -> None:
    _pending.set()
    raise KeyboardInterrupt


def install() -> None:
    """Record every Ctrl-C (module docstring); only from the main thread."""
    _pending.clear()
    signal.signal(signal.SIGINT, _handler)
    if getattr(sys.unraisablehook, "__wrapped__", None) is None:
        sys.unraisablehook = _quiet_about_interrupts(sys.unraisablehook)


def _quiet_about_interrupts(hook: Any) -> Any:
    def unraisable(info: Any) -> None:
        if isinstance(info.exc_value, KeyboardInterrupt) and _pending.is_set():
            return  # recorded, raised later (module docstring)
        hook(info)

    unraisable.__wrapped__ = hook
    return unraisable


def pending() -> bool:
    """Whether a Ctrl-C was recorded and not yet raised by :func:`check` or taken
    back by :func:`clear`."""
    return _pending.is_set()


def clear() -> None:
    """Forget a recorded Ctrl-C: the caller is handling the one that was raised."""
    _pending.clear()


def check() -> None:
    """Raise :class:`KeyboardInterrupt` if a Ctrl-C was recorded and not yet raised."""
    if _pending.is_set():
        _pending.clear()
        raise KeyboardInterrupt
