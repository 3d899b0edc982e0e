"""The files a scene load reads: one gate for confinement and for the record of inputs.

Every reader that opens a file on behalf of a scene (the scene file itself, pbrt
``Include``/``Import``, Mitsuba ``<include>``, meshes, an OBJ's material library, glTF
buffers and images, image textures and environment maps) passes the path through
:func:`admit` first. Within :func:`reading` that does two things:

* **Confinement** (``luxel.load(..., confine=DIR)``, ``luxel render --confine DIR``):
  a path whose real location (symbolic links followed) is not inside ``DIR`` is refused
  with one line naming the file and the element that asked for it, before anything is
  opened. A render service or a cluster that loads scene files it did not write uses
  it so that a scene cannot make luxel read ``/etc/passwd`` or another user's files;
  the formats' own rules (pbrt relative to the including file, Mitsuba's ``<path>``
  folders, glTF URIs relative to the asset) decide *which* file a name means, the
  confinement only whether it may be read.
* **The record of inputs**: the real paths admitted, so that ``luxel render`` can
  refuse to write its image over a file the scene reads (an environment map, the
  scene itself).

Outside :func:`reading` (a reader called directly) :func:`admit` only resolves.
The state is a :class:`contextvars.ContextVar`, so concurrent loads in other threads
or tasks keep their own.
"""

from __future__ import annotations

import errno
import os
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from luxel.errors import LuxelError, shorten

T = TypeVar("T")

__all__ = ["Reads", "admit", "once", "reading", "resolved"]


@dataclass
class Reads:
    """What one :func:`reading` block admitted, and the folder it is confined to."""

    confine: Path | None = None
    paths: list[Path] = field(default_factory=list)
    seen: set[Path] = field(default_factory=set)
    #: What :func:`once` made in this block, by key.
    made: dict[Any, Any] = field(default_factory=dict)


_current: ContextVar[Reads | None] = ContextVar("luxel_reads", default=None)


def real(path: str | os.PathLike[str]) -> Path:
    """``path`` made absolute with every symbolic link followed (a link loop is left
    as it is: opening it then fails with the reader's own error)."""
    return Path(os.path.realpath(os.path.abspath(os.fspath(path))))


def resolved(
    path: str | os.PathLike[str],
    *,
    element: str | None = None,
    file: str | os.PathLike[str] | None = None,
) -> Path:
    """``Path(path).resolve()``, or a one-line LuxelError for a name no file can have
    (a NUL byte, a name too long for the system) or a loop of symbolic links, naming who
    asked for it. A name that is merely missing resolves: the caller says "not found"."""
    try:
        p = Path(path).resolve()
        os.stat(p)  # a name the system cannot look up fails here, not in exists()
        return p
    except (FileNotFoundError, NotADirectoryError):
        return p
    except ValueError:
        problem = "a file name with a NUL byte"
    except RuntimeError:  # Python 3.11's resolve() on a loop
        problem = "a loop of symbolic links"
    except OSError as err:
        problem = (
            "a loop of symbolic links"
            if err.errno == errno.ELOOP
            else f"a file name the system cannot look up ({err.strerror})"
        )
    shown = shorten(os.fspath(path), 80, keep=60)
    raise LuxelError(f"{problem}: {shown!r}", file=file, element=element)


def once(key: Any, make: Callable[[], T]) -> T:
    """``make()``, made once per :func:`reading` block for each ``key`` (outside one,
    every time): a scene whose 500 shapes name one mesh file reads and parses it once."""
    reads = _current.get()
    if reads is None:
        return make()
    if key not in reads.made:
        reads.made[key] = make()
    return reads.made[key]


@contextmanager
def reading(confine: str | os.PathLike[str] | None = None) -> Iterator[Reads]:
    """Record the files admitted inside the block; with ``confine``, refuse others.

    Raises
    ------
    LuxelError
        ``confine`` is not an existing folder.
    """
    root = None
    if confine is not None:
        root = real(confine)
        if not root.is_dir():
            raise LuxelError("no such folder to confine reads to", file=confine)
    reads = Reads(root)
    token = _current.set(reads)
    try:
        yield reads
    finally:
        _current.reset(token)


def admit(
    path: str | os.PathLike[str],
    *,
    element: str | None = None,
    file: str | os.PathLike[str] | None = None,
) -> Path:
    """Let a reader open ``path``, or refuse it; returns ``path`` as a :class:`Path`.

    Parameters
    ----------
    path
        The file about to be read (already resolved by the format's rules).
    element, file
        Who asked for it (the directive, element or key, and the file it is in), for
        the refusal's message; ``file`` defaults to ``path`` itself.

    Raises
    ------
    LuxelError
        The load is confined and ``path`` lies outside the folder.
    """
    p = Path(path)
    reads = _current.get()
    if reads is None:
        return p
    where = real(p)
    if reads.confine is not None and not where.is_relative_to(reads.confine):
        raise LuxelError(
            f"reads {p} outside the folder the load is confined to ({reads.confine})",
            file=file if file is not None else p,
            element=element,
        )
    if where not in reads.seen:  # a set beside the list: scenes name thousands of files
        reads.seen.add(where)
        reads.paths.append(where)
    return p
