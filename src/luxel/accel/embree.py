"""Embree 4 as the ray-query backend of the kernels: triangles traced by ``rtcIntersect1``
and ``rtcOccluded1`` called from inside the jitted code.

Why
    Traversal was most of a bounce (docs/performance.md). Embree's wide, quantised BVH
    and SIMD primitive tests trace about 3x the incoherent rays per second of luxel's
    binary BVH on the same cores; called from the kernels themselves, one call per ray,
    it also beats Embree's own batch entry point through ``embreex`` (no Python between
    rays, no copies of ray arrays).

How
    The ``embreex`` wheel ships ``libembree4`` (Linux x86-64, Windows, macOS). This
    module loads it with :mod:`ctypes` without importing ``embreex`` and registers the
    two query functions with LLVM under names of luxel's own (``add_symbol``), so that a
    kernel declares them as external C functions: the compiled code calls them
    directly, and Numba's disk cache keeps working because the cached object code
    names the symbol rather than holding an address of this process. Where Embree
    cannot be loaded the names are bound to a stub that is never called: every kernel
    tests the scene handle first, and a zero handle means luxel's own BVH
    (:mod:`luxel.accel.traverse`).

    The ray and hit records (``RTCRayHit``, ``RTCRay``) live in the calling thread's
    stack frame (an ``alloca`` in the kernel), 16-byte aligned as Embree requires.

Scope
    Embree holds the triangles only: a copy of their vertices in buffers it owns (48
    bytes a triangle), from which it builds its own BVH. Spheres stay with luxel (a
    small BVH of their own, float64 tests), so a sphere is hit exactly as before.

Handles
    :func:`build` returns the scene handle as a one-element ``uint64`` array; releasing
    the last reference to that array releases the Embree scene. The handle is an
    address in this process: it is never hashed into a fingerprint, and a scene sent to
    another process gets a fresh one there (:func:`luxel.accel.geometry.attach`).

Settings
    ``LUXEL_ACCEL``: ``auto`` (default, Embree where it loads), ``embree`` (an error
    where it does not) or ``bvh`` (luxel's own BVH). ``LUXEL_EMBREE``: the path of a
    ``libembree4`` to load instead of the one in ``embreex`` (e.g. a system Embree on a
    platform without wheels).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib.util
import os
import sys
import weakref
from pathlib import Path

import numba
import numpy as np
from llvmlite import binding as llvm_binding
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from luxel.errors import LuxelError

__all__ = [
    "ACCELS",
    "available",
    "unavailable_reason",
    "version",
    "choose",
    "build",
    "NO_SCENE",
    "rtc_intersect",
    "rtc_occluded",
]

#: The backends a user can ask for (``LUXEL_ACCEL``, ``luxel render --accel``).
ACCELS = ("auto", "embree", "bvh")
#: Embree's "no geometry" id (``RTC_INVALID_GEOMETRY_ID``).
INVALID_ID = 0xFFFFFFFF

# Names under which the kernels call Embree (luxel's own, so that another Embree in the
# process, e.g. Mitsuba's libembree3 with the same C names, is never picked up).
_INTERSECT = "luxel_embree4_rtcIntersect1"
_OCCLUDED = "luxel_embree4_rtcOccluded1"

# Embree 4 API constants (include/embree4/rtcore_*.h).
_GEOMETRY_TYPE_TRIANGLE = 0
_BUFFER_TYPE_INDEX = 0
_BUFFER_TYPE_VERTEX = 1
_FORMAT_UINT3 = 0x5003
_FORMAT_FLOAT3 = 0x9003
_SCENE_FLAG_ROBUST = 1 << 2
_BUILD_QUALITY_MEDIUM = 1
_DEVICE_PROPERTY_VERSION = 0
_DEVICE_PROPERTY_VERSION_MAJOR = 1


class _Embree:
    """The loaded library and this process's Embree device."""

    def __init__(self, lib: ctypes.CDLL, path: str) -> None:
        vp, u32, i32, sz = ctypes.c_void_p, ctypes.c_uint, ctypes.c_int, ctypes.c_size_t
        sigs = {
            "rtcNewDevice": (vp, [ctypes.c_char_p]),
            "rtcGetDeviceError": (i32, [vp]),
            "rtcGetDeviceProperty": (ctypes.c_ssize_t, [vp, i32]),
            "rtcNewScene": (vp, [vp]),
            "rtcSetSceneFlags": (None, [vp, i32]),
            "rtcSetSceneBuildQuality": (None, [vp, i32]),
            "rtcNewGeometry": (vp, [vp, i32]),
            "rtcSetNewGeometryBuffer": (vp, [vp, i32, u32, i32, sz, sz]),
            "rtcCommitGeometry": (None, [vp]),
            "rtcAttachGeometryByID": (None, [vp, vp, u32]),
            "rtcReleaseGeometry": (None, [vp]),
            "rtcCommitScene": (None, [vp]),
            "rtcReleaseScene": (None, [vp]),
        }
        for name, (res, args) in sigs.items():
            fn = getattr(lib, name)
            fn.restype = res
            fn.argtypes = args
        self.lib = lib
        self.path = path
        self.device = lib.rtcNewDevice(None)
        if not self.device:
            raise OSError(f"rtcNewDevice failed in {path}")
        major = lib.rtcGetDeviceProperty(self.device, _DEVICE_PROPERTY_VERSION_MAJOR)
        if major != 4:
            raise OSError(f"{path} is Embree {major}, luxel needs Embree 4")
        v = lib.rtcGetDeviceProperty(self.device, _DEVICE_PROPERTY_VERSION)
        self.version = f"{v // 10000}.{v // 100 % 100}.{v % 100}"

    def address(self, name: str) -> int:
        return ctypes.cast(getattr(self.lib, name), ctypes.c_void_p).value

    def check(self, what: str) -> None:
        code = self.lib.rtcGetDeviceError(self.device)
        if code != 0:
            raise LuxelError(f"Embree failed to {what} (error code {code})")


def _candidates() -> list[str]:
    """Library files to try, the ``LUXEL_EMBREE`` override alone when it is set."""
    override = os.environ.get("LUXEL_EMBREE")
    if override:
        return [override]
    out: list[str] = []
    try:
        spec = importlib.util.find_spec("embreex")
    except (ImportError, ValueError):
        spec = None
    if spec is not None and spec.submodule_search_locations:
        pkg = Path(next(iter(spec.submodule_search_locations)))
        # auditwheel (Linux) and delvewheel (Windows) put the bundled libraries beside
        # the package in embreex.libs; delocate (macOS) inside it in .dylibs.
        for folder in (pkg.parent / "embreex.libs", pkg / ".dylibs", pkg):
            if folder.is_dir():
                out += [str(p) for p in sorted(folder.glob("*embree4*"))]
    if not out:  # (find_library runs ldconfig: tens of milliseconds, so only then)
        system = ctypes.util.find_library("embree4")
        if system:
            out.append(system)
    return out


def _load() -> tuple[_Embree | None, str | None]:
    if numba.config.DISABLE_JIT:
        return None, "NUMBA_DISABLE_JIT is set (Embree is called from compiled code only)"
    paths = _candidates()
    if not paths:
        return None, "no libembree4 found (the embreex wheel is not installed)"
    errors = []
    for path in paths:
        try:
            if sys.platform == "win32":  # its tbb12.dll sits beside it
                os.add_dll_directory(str(Path(path).parent))
            return _Embree(ctypes.CDLL(path), path), None
        except (OSError, AttributeError) as err:
            text = str(err)  # dlopen's message names the file; ours may not
            errors.append(text if path in text else f"{path}: {text}")
    return None, "; ".join(errors)


_EMBREE, _REASON = _load()

# A function with the queries' signature that does nothing, bound to their names where
# Embree is absent so that kernels still link; no kernel calls it (handles are 0 then).
_QUERY = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p)
_STUB = _QUERY(lambda scene, ray, args: None)
if _EMBREE is not None:
    llvm_binding.add_symbol(_INTERSECT, _EMBREE.address("rtcIntersect1"))
    llvm_binding.add_symbol(_OCCLUDED, _EMBREE.address("rtcOccluded1"))
else:
    _stub_address = ctypes.cast(_STUB, ctypes.c_void_p).value
    llvm_binding.add_symbol(_INTERSECT, _stub_address)
    llvm_binding.add_symbol(_OCCLUDED, _stub_address)


def available() -> bool:
    """Whether Embree 4 is loaded in this process."""
    return _EMBREE is not None


def unavailable_reason() -> str | None:
    """Why Embree is not loaded (``None`` when it is)."""
    return _REASON


def version() -> str | None:
    """The loaded Embree's version, e.g. ``"4.4.0"``."""
    return None if _EMBREE is None else _EMBREE.version


def choose(accel: str | None = None) -> str:
    """The backend to use, ``"embree"`` or ``"bvh"``.

    Parameters
    ----------
    accel : {"auto", "embree", "bvh"} or None
        ``None`` reads ``LUXEL_ACCEL`` (default ``auto``).

    Raises
    ------
    LuxelError
        An unknown name, or ``embree`` where Embree cannot be loaded.
    """
    where = "" if accel is not None else "LUXEL_ACCEL: "
    name = accel if accel is not None else os.environ.get("LUXEL_ACCEL", "auto")
    name = name.strip().lower()
    if name not in ACCELS:
        raise LuxelError(
            f"{where}unknown acceleration backend {name!r} "
            f"(expected one of {', '.join(ACCELS)})"
        )
    if name == "bvh":
        return "bvh"
    if _EMBREE is None:
        if name == "embree":
            raise LuxelError(f"Embree cannot be used: {_REASON}")
        return "bvh"
    return "embree"


#: The handle of "no Embree scene": kernels then walk luxel's own BVH.
NO_SCENE = np.zeros(1, np.uint64)


def build(p0: np.ndarray, e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """An Embree scene of the triangles ``p0, p0 + e1, p0 + e2``.

    Parameters
    ----------
    p0, e1, e2 : (T, 3) float32
        As in :class:`~luxel.kernel.scene_data.Geometry`.

    Returns
    -------
    (1,) uint64
        The scene handle; the scene is released with the array. ``NO_SCENE``'s value
        for a scene without triangles.

    Raises
    ------
    LuxelError
        Embree is not loaded or failed.
    """
    if _EMBREE is None:
        raise LuxelError(f"Embree cannot be used: {_REASON}")
    n = int(p0.shape[0])
    if n == 0:
        return NO_SCENE.copy()
    emb, lib = _EMBREE, _EMBREE.lib
    scene = lib.rtcNewScene(emb.device)
    if not scene:
        emb.check("create a scene")
    try:
        # Robust: watertight edges (no ray slips between two triangles sharing an
        # edge), which luxel's own test also guarantees; it costs 0-15 % of the rays
        # per second. Build quality: Embree's default; "high" was not faster to trace
        # here (docs/performance.md) and builds slower.
        lib.rtcSetSceneFlags(scene, _SCENE_FLAG_ROBUST)
        lib.rtcSetSceneBuildQuality(scene, _BUILD_QUALITY_MEDIUM)
        geom = lib.rtcNewGeometry(emb.device, _GEOMETRY_TYPE_TRIANGLE)
        vbuf = lib.rtcSetNewGeometryBuffer(
            geom, _BUFFER_TYPE_VERTEX, 0, _FORMAT_FLOAT3, 12, 3 * n
        )
        ibuf = lib.rtcSetNewGeometryBuffer(
            geom, _BUFFER_TYPE_INDEX, 0, _FORMAT_UINT3, 12, n
        )
        if not vbuf or not ibuf:
            lib.rtcReleaseGeometry(geom)
            emb.check(f"allocate buffers for {n} triangles")
            raise LuxelError(f"Embree failed to allocate buffers for {n} triangles")
        verts = np.ctypeslib.as_array(
            (ctypes.c_float * (9 * n)).from_address(vbuf)
        ).reshape(n, 3, 3)
        verts[:, 0] = p0
        np.add(p0, e1, out=verts[:, 1])
        np.add(p0, e2, out=verts[:, 2])
        index = np.ctypeslib.as_array((ctypes.c_uint32 * (3 * n)).from_address(ibuf))
        index[:] = np.arange(3 * n, dtype=np.uint32)
        lib.rtcCommitGeometry(geom)
        lib.rtcAttachGeometryByID(scene, geom, 0)
        lib.rtcReleaseGeometry(geom)
        lib.rtcCommitScene(scene)
        emb.check(f"build its BVH over {n} triangles")
    except BaseException:
        lib.rtcReleaseScene(scene)
        raise
    handle = np.array([scene], np.uint64)
    release = weakref.finalize(handle, lib.rtcReleaseScene, scene)
    release.atexit = False  # at exit the process's memory goes anyway
    return handle


# ---- Calls from kernels -------------------------------------------------------------

_F32 = ir.FloatType()
_I32 = ir.IntType(32)
_VOIDP = ir.IntType(8).as_pointer()
_QUERY_IR = ir.FunctionType(ir.VoidType(), [_VOIDP, _VOIDP, _VOIDP])
# Words of RTCRayHit (Embree 4, one instance level, instance arrays): the ray is
# org xyz, tnear, dir xyz, time, tfar, mask, id, flags; the hit Ng xyz, u, v, primID,
# geomID, instID, instPrimID. 32 words leave room for the 16-byte alignment padding.
_WORDS = 32
_T_FAR, _MASK, _U, _V, _PRIM_ID, _GEOM_ID, _INST_ID, _INST_PRIM_ID = (
    8, 9, 15, 16, 17, 18, 19, 20
)  # fmt: skip


def _record(builder, ray):
    """A 16-byte-aligned ray record in the frame, filled with ``ray``'s 9 floats."""
    buf = cgutils.alloca_once(builder, ir.ArrayType(_I32, _WORDS))
    buf.align = 16
    floats = builder.bitcast(buf, _F32.as_pointer())
    ints = builder.bitcast(buf, _I32.as_pointer())
    for k, value in enumerate(ray):
        builder.store(value, builder.gep(floats, [ir.Constant(_I32, k)]))
    builder.store(ir.Constant(_I32, -1), builder.gep(ints, [ir.Constant(_I32, _MASK)]))
    for k in (_MASK + 1, _MASK + 2):  # id, flags
        builder.store(ir.Constant(_I32, 0), builder.gep(ints, [ir.Constant(_I32, k)]))
    return buf, floats, ints


def _call(builder, name, scene, buf):
    fn = cgutils.get_or_insert_function(builder.module, _QUERY_IR, name)
    builder.call(
        fn,
        [builder.inttoptr(scene, _VOIDP), builder.bitcast(buf, _VOIDP),
         ir.Constant(_VOIDP, None)],
    )  # fmt: skip


_F = types.float32
_RAY = (_F,) * 8


@intrinsic
def _intersect(typingctx, scene, ox, oy, oz, tnear, dx, dy, dz, tfar):
    ret = types.Tuple((_F, _F, _F, types.uint32, types.uint32))

    def codegen(context, builder, signature, args):
        scene_v, ox, oy, oz, tnear, dx, dy, dz, tfar = args
        zero = ir.Constant(_F32, 0.0)
        buf, floats, ints = _record(builder, (ox, oy, oz, tnear, dx, dy, dz, zero, tfar))
        for k in (_GEOM_ID, _INST_ID, _INST_PRIM_ID):
            builder.store(
                ir.Constant(_I32, -1), builder.gep(ints, [ir.Constant(_I32, k)])
            )
        _call(builder, _INTERSECT, scene_v, buf)

        def load(ptr, k):
            return builder.load(builder.gep(ptr, [ir.Constant(_I32, k)]))

        values = [load(floats, _T_FAR), load(floats, _U), load(floats, _V),
                  load(ints, _PRIM_ID), load(ints, _GEOM_ID)]  # fmt: skip
        return context.make_tuple(builder, ret, values)

    return ret(types.uint64, *_RAY), codegen


@intrinsic
def _occluded(typingctx, scene, ox, oy, oz, tnear, dx, dy, dz, tfar):
    def codegen(context, builder, signature, args):
        scene_v, ox, oy, oz, tnear, dx, dy, dz, tfar = args
        zero = ir.Constant(_F32, 0.0)
        buf, floats, _ = _record(builder, (ox, oy, oz, tnear, dx, dy, dz, zero, tfar))
        _call(builder, _OCCLUDED, scene_v, buf)
        # Embree sets tfar to -inf when the ray is occluded.
        t = builder.load(builder.gep(floats, [ir.Constant(_I32, _T_FAR)]))
        return builder.fcmp_ordered("<", t, zero)

    return types.boolean(types.uint64, *_RAY), codegen


@numba.njit(inline="always")
def rtc_intersect(scene, o, d, tmin, tmax):
    """Closest triangle hit by Embree: ``(t, b1, b2, prim, hit)`` in float32, ``prim``
    the triangle, ``hit`` False for a miss. ``scene`` is a handle from :func:`build`."""
    t, u, v, prim, geom = _intersect(
        scene, np.float32(o[0]), np.float32(o[1]), np.float32(o[2]), np.float32(tmin),
        np.float32(d[0]), np.float32(d[1]), np.float32(d[2]), np.float32(tmax),
    )  # fmt: skip
    return t, u, v, prim, geom != INVALID_ID


@numba.njit(inline="always")
def rtc_occluded(scene, o, d, tmin, tmax):
    """Whether Embree finds any triangle with ``tmin <= t <= tmax``."""
    return _occluded(
        scene, np.float32(o[0]), np.float32(o[1]), np.float32(o[2]), np.float32(tmin),
        np.float32(d[0]), np.float32(d[1]), np.float32(d[2]), np.float32(tmax),
    )  # fmt: skip
