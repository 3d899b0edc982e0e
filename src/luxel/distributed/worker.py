"""What runs on a cluster worker: a content-addressed array store and the pass task.

Scenes travel once per worker
    A render's :class:`~luxel.rendering.job.RenderJob` is split on the client
    (:func:`split`): every array of the compiled scene and of the pre-pass's output of
    at least ``BLOB_BYTES`` (meshes, BVH, textures, environment maps, irradiance
    records) is replaced by a reference to its SHA-256; what remains is a small
    *template* (settings, camera row, small tables). The client asks each worker which
    of the referenced arrays it lacks (:func:`lacking`), scatters only those, and the
    worker moves them into this process's store (:func:`install`), where they stay for
    later renders: a worker that holds an array is never sent it again, so moving the
    camera or changing the spp re-sends nothing but the template, which travels with
    each task (a few hundred bytes). A worker that joins mid-render (or a restarted
    one) answers its first task with :class:`SceneMissing` and is sent what it lacks.

Failures
    Every error of a task is raised as :class:`PassFailed` with the worker's address and
    a one-line message, so that the client can retry the pass on other workers and,
    when it fails everywhere, report what the worker said. A worker whose luxel sources
    differ from the client's (whose kernels could make other bits) fails every task.
"""

from __future__ import annotations

import functools
import hashlib
import time
from collections import OrderedDict
from dataclasses import dataclass, replace
from typing import Any

import numba
import numpy as np

from luxel.accel.embree import NO_SCENE
from luxel.accel.geometry import attach
from luxel.distributed.merge import PassResult
from luxel.rendering.checkpoint import update_digest
from luxel.rendering.job import RenderJob
from luxel.util.jit import source_digest

__all__ = [
    "SceneMissing",
    "PassFailed",
    "Ref",
    "split",
    "join",
    "lacking",
    "install",
    "run_pass",
    "BLOB_BYTES",
    "STORE_BYTES",
]

#: Arrays at least this large travel by content hash, once per worker.
BLOB_BYTES = 1024
#: Bytes of arrays a worker keeps (least recently used dropped first, never below one
#: render's worth).
STORE_BYTES = 4 << 30

# SHA-256 -> array, in least-recently-used order.
_STORE: OrderedDict[str, np.ndarray] = OrderedDict()
# Templates whose kernel this process has loaded.
_WARM: set[str] = set()


class SceneMissing(Exception):
    """This worker lacks arrays of the job (``args``: worker address, their hashes)."""


class PassFailed(Exception):
    """A pass failed on a worker (``args``: worker address, one-line message)."""

    def __str__(self) -> str:
        return f"on worker {self.args[0]}: {self.args[1]}"


@dataclass(frozen=True)
class Ref:
    """An array left out of a template: its SHA-256 (and, for errors, its size)."""

    digest: str
    nbytes: int


@dataclass(frozen=True)
class Template:
    """A job with its large arrays replaced by :class:`Ref` (see :func:`split`)."""

    job: RenderJob
    sources: str  # the client's luxel source digest
    digest: str  # of the whole job: tells a worker it has loaded this kernel


@functools.cache
def _sources() -> str:
    return source_digest()


def _hash(a: np.ndarray) -> str:
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def _map(value: Any, fn) -> Any:
    """``value`` with ``fn`` applied to every leaf of its (named) tuples."""
    if isinstance(value, tuple) and hasattr(value, "_fields"):
        return type(value)(*(_map(v, fn) for v in value))
    if isinstance(value, tuple):
        return tuple(_map(v, fn) for v in value)
    return fn(value)


def split(job: RenderJob, sources: str) -> tuple[Template, dict[str, np.ndarray]]:
    """The job's template and its large arrays by SHA-256 (module docstring);
    ``sources`` is the client's luxel source digest (``util.jit``)."""
    blobs: dict[str, np.ndarray] = {}

    def out(v: Any) -> Any:
        if isinstance(v, np.ndarray) and v.nbytes >= BLOB_BYTES:
            d = _hash(v)
            blobs[d] = v
            return Ref(d, v.nbytes)
        return v

    # The Embree handle is an address of this process: the worker makes its own (join).
    data = job.data._replace(accel=NO_SCENE)
    small = replace(job, data=_map(data, out), aux=_map(job.aux, out))
    h = hashlib.sha256(sources.encode())
    for name in small.__dataclass_fields__:
        h.update(name.encode())
        update_digest(getattr(small, name), h)  # a Ref hashes as its repr: its SHA-256
    return Template(small, sources, h.hexdigest()), blobs


def join(template: Template) -> RenderJob:
    """The job of ``template`` with its arrays from this worker's store.

    Raises
    ------
    KeyError
        With the hashes this worker lacks.
    """
    missing: list[str] = []

    def back(v: Any) -> Any:
        if isinstance(v, Ref):
            a = _STORE.get(v.digest)
            if a is None:
                missing.append(v.digest)
                return None
            _STORE.move_to_end(v.digest)
            return a
        return v

    job = template.job
    key = tuple(_digest(getattr(job.data, name)) for name in _PRIMITIVES)
    job = replace(job, data=_map(job.data, back), aux=_map(job.aux, back))
    if missing:
        raise KeyError(missing)
    return replace(job, data=_attached(job.data, key))


#: Ray-query backends made on this worker, by the job's primitives (the digests of
#: their arrays): the passes of one job, and later jobs of the same scene, share one.
_ACCEL: OrderedDict[tuple[str, ...], dict[str, Any]] = OrderedDict()
_ACCEL_KEEP = 4
#: What :func:`attach` makes: Embree's handle, or luxel's BVH where this worker traces
#: with it (a client with Embree sends no BVH).
_BACKEND_FIELDS = ("accel", "node_data", "node_idata", "prims")


_PRIMITIVES = ("tri_p0", "tri_e1", "tri_e2", "sph_center", "sph_radius")


def _digest(value: Any) -> str:
    return value.digest if isinstance(value, Ref) else _hash(value)


def _attached(data: Any, key: tuple[str, ...]) -> Any:
    """``data`` with this worker's backend for its primitives (:func:`attach`);
    ``key`` names the primitives (their arrays' digests)."""
    fields = _ACCEL.get(key)
    if fields is None:
        made = attach(data)
        fields = {name: getattr(made, name) for name in _BACKEND_FIELDS}
        _ACCEL[key] = fields
        while len(_ACCEL) > _ACCEL_KEEP:
            _ACCEL.popitem(last=False)
    _ACCEL.move_to_end(key)
    return data._replace(**fields)


def lacking(digests: list[str]) -> list[str]:
    """Which of ``digests`` this worker process lacks (for ``Client.run``)."""
    return [d for d in digests if d not in _STORE]


def install(keys: dict[str, str], dask_worker: Any = None) -> None:
    """Move scattered arrays (Dask key -> SHA-256) from the worker's data into the store.

    A received array may be a read-only view of the network buffer, which Numba types,
    and so compiles, differently from the client's arrays: it is copied then.
    """
    for key, digest in keys.items():
        a = dask_worker.data[key]
        ok = a.flags.writeable and a.flags.c_contiguous
        _STORE[digest] = a if ok else np.array(a, order="C")
        _STORE.move_to_end(digest)
    kept = set(keys.values())
    total = sum(a.nbytes for a in _STORE.values())
    for digest in list(_STORE):
        if total <= STORE_BYTES:
            break
        if digest not in kept:
            total -= _STORE.pop(digest).nbytes


def _address() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except ValueError:  # not inside a worker (tests call run_pass directly)
        return "local"


def run_pass(
    template: Template, k: int, rows: tuple[int, int], threads: int | None
) -> PassResult:
    """Render tile ``rows`` (window rows ``r0 .. r1-1``) of pass ``k`` from zero.

    Raises
    ------
    SceneMissing
        Arrays of the job are not in this worker's store.
    PassFailed
        Anything else went wrong (the message is the error's, on one line).
    """
    address = _address()
    if template.sources != _sources():
        raise PassFailed(
            address,
            f"luxel on this worker is another version (sources {_sources()}, client "
            f"{template.sources}): install the client's luxel there",
        )
    try:
        job = join(template)
    except KeyError as err:
        raise SceneMissing(address, err.args[0]) from None
    try:
        if threads is not None:
            numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
        h, w = job.film_shape(rows)
        sums, weights = np.zeros((h, w, 3)), np.zeros((h, w))
        bad = np.zeros((h, w), np.int64)
        first, count = job.pass_range(k)
        if template.digest not in _WARM:
            # Load the kernel from the disk cache (or compile it) outside the clock.
            job.launch(first, 0, sums[:1], weights[:1], bad[:1], (rows[0], rows[0] + 1))
            _WARM.add(template.digest)
        t0 = time.perf_counter()
        job.launch(first, count, sums, weights, bad, rows)
        seconds = time.perf_counter() - t0
    except Exception as err:  # reported to the client, which retries elsewhere
        text = " ".join(str(err).split()) or "no message"
        raise PassFailed(address, f"{type(err).__name__}: {text}") from None
    return PassResult(sums, weights, bad if bad.any() else None, address, seconds)
