"""Atomic file writes: a temporary file beside the target, moved over it when complete.

A kill at any moment leaves either the old file or the new one, never a torn one, and
a failed write leaves nothing behind (the house rule for outputs; the images of
:mod:`luxel.io.images` and the checkpoints of :mod:`luxel.rendering.checkpoint` use it).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from luxel.errors import LuxelError

__all__ = ["atomic_path"]

# The process umask, read once (os.umask can only be read by setting it).
_UMASK = os.umask(0o022)
os.umask(_UMASK)


@contextmanager
def atomic_path(path: str | os.PathLike[str], what: str) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    ``what`` names the file in errors: an ``OSError`` (missing directory, permissions,
    disk full) becomes one :class:`LuxelError` line, "cannot write <what> (...)".
    """
    p = Path(path)
    directory = p.parent if str(p.parent) else Path(".")
    try:
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{p.name}.", suffix=".tmp", dir=directory
        )
    except OSError as e:
        raise LuxelError(f"cannot write {what} ({e.strerror or e})", file=p) from e
    tmp = Path(tmp_name)
    try:
        os.close(fd)
        # mkstemp creates the file private (0600); give it the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~_UMASK)
        yield tmp
        os.replace(tmp, p)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise LuxelError(f"cannot write {what} ({e.strerror or e})", file=p) from e
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
