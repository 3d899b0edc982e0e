"""Memory budgets: what a load or a render may allocate, checked before it allocates.

A scene can ask for far more memory than the machine has (a film of 2^28 pixels, a
pbrt object instanced a million times, a texture of 13,000 x 13,000 texels); left
alone, the kernel's out-of-memory killer ends the process with no message. So the
loaders and :func:`luxel.render` estimate what they are about to allocate and compare it
with a *budget*: by default the memory the operating system says is available
(``MemAvailable`` in ``/proc/meminfo``, which counts reclaimable caches), or what
``--max-memory`` / ``luxel.render(max_memory=...)`` sets. An estimate over the budget
is one line naming what needs the memory, how much, and the budget.

The per-item costs below are measured, not derived: peak resident memory during
``compile_scene`` on the 2-core x86 VM (Python 3.11, numpy 2) for 1-2 million random
triangles was 450-700 bytes per triangle (the BVH build's temporaries dominate; the
compiled arrays keep 131), and the film holds float64 sums of radiance and weight and
an int64 count per pixel, once for the total and once per pass in flight.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar

from luxel.errors import LuxelError

__all__ = [
    "BYTES_PER_TRIANGLE",
    "BYTES_PER_PIXEL",
    "available",
    "budget",
    "check",
    "format_bytes",
    "limited",
    "parse_size",
]

#: Estimated peak bytes per triangle of building and holding the compiled scene.
BYTES_PER_TRIANGLE = 768
#: Estimated bytes per film pixel: the sums (40 bytes) for the total and a pass, and
#: the float32 image.
BYTES_PER_PIXEL = 96

_limit: ContextVar[int | None] = ContextVar("luxel_max_memory", default=None)


def available() -> int | None:
    """Bytes the operating system can give without swapping, or None if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def budget() -> int | None:
    """The bytes a load or render may use: the :func:`limited` value, else
    :func:`available` (None: unknown, nothing is checked)."""
    limit = _limit.get()
    return limit if limit is not None else available()


@contextmanager
def limited(max_bytes: int | None) -> Iterator[None]:
    """Within the block, :func:`budget` is ``max_bytes`` (None: the machine's)."""
    token = _limit.set(max_bytes)
    try:
        yield
    finally:
        _limit.reset(token)


def format_bytes(n: float) -> str:
    """``1536`` -> ``"1.5 KiB"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.0f} B" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    raise AssertionError  # pragma: no cover


_SIZE = re.compile(r"^\s*(\d+(?:\.\d+)?)\s*([kmgt]?)(i?b)?\s*$", re.IGNORECASE)


def parse_size(text: str) -> int:
    """``"8G"``, ``"512MiB"``, ``"1.5g"``, ``"1000000"`` as bytes (powers of 1024).

    Raises
    ------
    ValueError
        Not a size.
    """
    m = _SIZE.match(text)
    if m is None:
        raise ValueError(f"expected a size such as 8G or 512M, got {text!r}")
    scale = 1024 ** " kmgt".index(m.group(2).lower() or " ")
    value = int(float(m.group(1)) * scale)
    if value <= 0:
        raise ValueError(f"a memory size must be positive, got {text!r}")
    return value


def check(
    need: int,
    what: str,
    *,
    file: object = None,
    element: str | None = None,
) -> None:
    """Refuse ``need`` bytes for ``what`` when they exceed the budget.

    Raises
    ------
    LuxelError
        One line: what needs how much, and the budget (and how to change it).
    """
    limit = budget()
    if limit is None or need <= limit:
        return
    if _limit.get() is not None:
        than = f"the --max-memory limit of {format_bytes(limit)}"
    else:
        than = f"the {format_bytes(limit)} of memory available"
    raise LuxelError(
        f"{what} needs about {format_bytes(need)}, more than {than} "
        "(--max-memory SIZE to change the limit)",
        file=file,  # type: ignore[arg-type]
        element=element,
    )
