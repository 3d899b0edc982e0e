"""Checkpoints of a render in progress: the film's sums, so that a killed render resumes.

A render accumulates, per pixel and in sample-index order, float64 sums of weighted
radiance and of weights (:mod:`luxel.rendering.job`). A checkpoint stores those sums, the
count of invalid samples, the number of samples per pixel done, and a *fingerprint* of
everything that decides the image: a SHA-256 of every array of the compiled scene and
the settings (integrator and its option row, sampler, seed, spp, window, filter, and
the canonical pass size, which decides the order of the additions).
Resuming continues the same sums from the next sample index, so the final image is
bitwise the one an uninterrupted render gives.

File format: a NumPy ``.npz`` (``sums``, ``weights``, ``bad``, ``done``, and ``meta``, a
JSON string of the fingerprint, the format version and, for the CLI, the command line
that started the render), written to a temporary file in the same directory and moved
over the old one with ``os.replace``, so a kill at any moment leaves either the old or
the new checkpoint, never a torn one.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.scene_data import content_fields
from luxel.util.atomic import atomic_path
from luxel.util.limits import MAX_PIXELS, MAX_SPP
from luxel.util.memory import check as check_memory

__all__ = [
    "Checkpoint",
    "fingerprint",
    "save_checkpoint",
    "load_checkpoint",
    "check_fingerprint",
    "update_digest",
]

#: Bumped when the layout changes; older files are refused.
VERSION = 2  # 2: passes of pass_spp samples summed from zero


@dataclass
class Checkpoint:
    """What :func:`load_checkpoint` returns."""

    fingerprint: dict[str, Any]
    sums: np.ndarray
    weights: np.ndarray
    bad: np.ndarray
    done: int
    argv: list[str] | None


def update_digest(value: Any, h: Any) -> None:
    """Feed ``value`` (an array, a tuple of them, or a plain value) into hash ``h``:
    arrays by dtype, shape and bytes, anything else by its ``repr``."""
    if isinstance(value, np.ndarray):
        a = np.ascontiguousarray(value)
        h.update(f"{a.dtype.str}{a.shape}".encode())
        h.update(a.reshape(-1).view(np.uint8))  # its bytes, not copied as tobytes()
    elif isinstance(value, tuple):
        for v in value:
            update_digest(v, h)
    else:
        h.update(repr(value).encode())


def fingerprint(data: Any, **settings: Any) -> dict[str, Any]:
    """The fingerprint of a render: the compiled scene's hash and the settings.

    ``data`` is the ``SceneData``; ``settings`` are plain values (arrays are hashed).
    """
    h = hashlib.sha256()
    for name, value in content_fields(data):
        h.update(name.encode())
        update_digest(value, h)
    out: dict[str, Any] = {"scene": h.hexdigest()}
    for key, value in sorted(settings.items()):
        if isinstance(value, np.ndarray):
            out[key] = hashlib.sha256(np.ascontiguousarray(value).tobytes()).hexdigest()
        elif isinstance(value, tuple):
            out[key] = list(value)
        else:
            out[key] = value
    return out


def save_checkpoint(
    path: str | Path,
    fp: dict[str, Any],
    sums: np.ndarray,
    weights: np.ndarray,
    bad: np.ndarray,
    done: int,
    argv: list[str] | None = None,
) -> None:
    """Write a checkpoint atomically (module docstring)."""
    p = Path(path)
    meta = json.dumps({"version": VERSION, "fingerprint": fp, "argv": argv})
    with atomic_path(p, "checkpoint") as tmp, open(tmp, "wb") as f:
        np.savez(f, sums=sums, weights=weights, bad=bad, done=np.int64(done),
                 meta=np.array(meta))  # fmt: skip
        f.flush()
        os.fsync(f.fileno())


#: What each array of the file must be: dtype and number of dimensions.
_ARRAYS = {
    "sums": (np.float64, 3),
    "weights": (np.float64, 2),
    "bad": (np.int64, 2),
    "done": (np.int64, 0),
    "meta": (np.str_, 0),
}
#: What a film pixel of a checkpoint holds: sums (3 float64), weight (float64), bad
#: samples (int64).
_FILM_BYTES_PER_PIXEL = 40
#: The metadata is a short JSON text: a fingerprint and a command line.
_MAX_META_CHARS = 1 << 20


def _headers(z: Any, p: Path) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Each array's shape and dtype from its ``.npy`` header, read before any data, so
    that a small file declaring a huge film is refused instead of allocated."""
    out = {}
    for name in _ARRAYS:
        try:
            with z.zip.open(f"{name}.npy") as f:
                version = np.lib.format.read_magic(f)
                read = (
                    np.lib.format.read_array_header_1_0
                    if version == (1, 0)
                    else np.lib.format.read_array_header_2_0
                )
                shape, _, dtype = read(f)
        except KeyError:
            raise LuxelError(f"corrupt checkpoint (no {name!r} array)", file=p) from None
        out[name] = (tuple(shape), np.dtype(dtype))
    return out


def _check_layout(headers: dict[str, Any], p: Path) -> None:
    for name, (kind, ndim) in _ARRAYS.items():
        shape, dtype = headers[name]
        if len(shape) != ndim or not np.issubdtype(dtype, kind):
            raise LuxelError(
                f"corrupt checkpoint ({name!r} is {dtype} of shape {shape})", file=p
            )
    h, w, c = headers["sums"][0]
    if c != 3 or headers["weights"][0] != (h, w) or headers["bad"][0] != (h, w):
        raise LuxelError("corrupt checkpoint (inconsistent arrays)", file=p)
    if h * w > MAX_PIXELS:
        raise LuxelError(
            f"checkpoint declares a {w}x{h} film, more than {MAX_PIXELS} pixels", file=p
        )
    if headers["meta"][1].itemsize > 4 * _MAX_META_CHARS:
        raise LuxelError("corrupt checkpoint (metadata too long)", file=p)
    check_memory(h * w * _FILM_BYTES_PER_PIXEL, f"the checkpoint's {w}x{h} film", file=p)


def _check_meta(meta: Any, p: Path) -> None:
    """The metadata's fields are there and of the right types."""
    if not isinstance(meta, dict) or meta.get("version") != VERSION:
        raise LuxelError("not a luxel checkpoint of this version", file=p)
    fp, argv = meta.get("fingerprint"), meta.get("argv")
    if not isinstance(fp, dict) or not all(isinstance(k, str) for k in fp):
        raise LuxelError("corrupt checkpoint (no fingerprint)", file=p)
    if argv is not None and (
        not isinstance(argv, list) or not all(isinstance(a, str) for a in argv)
    ):
        raise LuxelError("corrupt checkpoint (the stored command line)", file=p)


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Read a checkpoint; a missing, corrupt, truncated or foreign file is refused.

    Every array's dtype and shape is checked from its header before it is read, the
    film against :data:`~luxel.util.limits.MAX_PIXELS` and the memory budget
    (:mod:`luxel.util.memory`); the metadata's fields and types, and the sums' values
    (finite), after.

    Raises
    ------
    LuxelError
        One line naming the file and what is wrong with it.
    """
    p = Path(path)
    if not p.is_file():
        raise LuxelError("no such checkpoint", file=p)
    try:
        # Our own file object, closed even when numpy fails half-way into the zip.
        with open(p, "rb") as f:
            z = np.load(f, allow_pickle=False)
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise ValueError("not an .npz archive")
            with z:
                _check_layout(_headers(z, p), p)
                meta = json.loads(str(z["meta"][()]))
                _check_meta(meta, p)
                sums = np.array(z["sums"], np.float64)
                weights = np.array(z["weights"], np.float64)
                bad = np.array(z["bad"], np.int64)
                done = int(z["done"][()])
    except LuxelError:
        raise
    except Exception as err:  # noqa: BLE001 - any failure of the zip, zlib, npy or JSON
        # readers on a damaged file (zlib.error, NotImplementedError for an unknown zip
        # version, tokenize errors in an npy header...) is the file's fault, one line.
        raise LuxelError(
            f"corrupt or truncated checkpoint ({type(err).__name__}: {err})", file=p
        ) from None
    if done < 0 or done > MAX_SPP:
        raise LuxelError(f"corrupt checkpoint (sample count {done})", file=p)
    if not (np.isfinite(sums).all() and np.isfinite(weights).all()) or (bad < 0).any():
        raise LuxelError("corrupt checkpoint (sums that are not finite)", file=p)
    return Checkpoint(meta["fingerprint"], sums, weights, bad, done, meta.get("argv"))


#: What each fingerprint key is called in a refusal, most telling first.
_NAMES = {
    "scene": "the scene",
    "integrator": "integrator",
    "opts": "the integrator's options",
    "sampler": "sampler",
    "seed": "seed",
    "spp": "spp",
    "window": "the image window (resolution or crop)",
    "filter": "the reconstruction filter",
    "fparams": "the reconstruction filter",
    "pass_spp": "the pass size (--pass-spp)",
}


def check_fingerprint(
    path: str | Path, stored: dict[str, Any], now: dict[str, Any]
) -> None:
    """Refuse a checkpoint made with another scene or other settings, naming one."""
    keys = [k for k in _NAMES if k in stored or k in now]
    keys += sorted((set(stored) | set(now)) - set(keys))
    for key in keys:
        if stored.get(key) == now.get(key):
            continue
        what = _NAMES.get(key, key)
        if key in ("scene", "opts", "fparams"):  # hashes: the values say nothing
            detail = ""
        else:
            detail = f" (checkpoint {stored.get(key)!r}, now {now.get(key)!r})"
        raise LuxelError(f"checkpoint is for another render: {what} differs{detail}",
                         file=path)  # fmt: skip
