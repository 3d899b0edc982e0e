"""Ray queries against a :class:`~luxel.kernel.scene_data.Geometry`: closest and any
hit.

Per-ray device functions that kernels call, batch kernels over arrays of rays (tests,
benchmarks, tools), and brute-force references that test every primitive.

Backends
    :func:`intersect_closest` and :func:`intersect_any` read the geometry's ``accel``
    handle: non-zero, Embree traces the triangles (:mod:`luxel.accel.embree`) and the
    spheres' own BVH is walked beside it; zero, luxel's BVH below answers for everything.

Algorithm
    Iterative traversal of the flattened BVH (:mod:`luxel.accel.bvh`) with a fixed-size
    stack, near child first: the child on the side of the split axis the ray comes from
    (pbrt-v4, ``BVHAggregate::Intersect``). Both children's boxes are tested at the
    parent with the slab method (Kay & Kajiya, "Ray tracing complex scenes", SIGGRAPH
    1986), using the precomputed inverse direction and, per axis, the face the ray enters
    first (no per-node branch on the direction); the far child is stacked with its entry
    distance and skipped when popped beyond the nearest hit. Measured against testing a
    node when popped: 15-20 % faster on incoherent rays, equal on primary rays.
    Closest-hit shrinks ``tmax`` to the nearest hit so far; any-hit returns at the first.

Robustness
    - A zero direction component gives an infinite inverse; ``0 * inf`` (the ray lies in
      a slab's boundary plane) is NaN, and the comparisons are written so a NaN never
      shrinks the interval: that ray counts as inside the slab.
    - The slab exit is scaled by ``_SLAB_PAD``. Ize, "Robust BVH Ray Traversal",
      JCGT 2(2), 2013, shows ``1 + 2 gamma(3)`` makes the test conservative; the larger
      margin here also covers the rounding of the primitive tests, which may report a hit
      a few ulps outside the primitive's box (a grazing hit on an edge or a vertex). The
      tests fail without it.
    - The slab test is compiled without the ``reassoc`` fast-math flag, which could
      rewrite ``(b - o) * inv`` as ``b * inv - o * inv`` and lose the conservative bound.
    - Primitive boxes are rounded outward to float32 (:mod:`luxel.accel.geometry`), so a
      BVH query returns exactly what :func:`brute_force_closest` returns (ties between
      primitives at the same ``t`` aside).

Conventions
    Hits need ``tmin < t < tmax``. ``prim`` is a primitive id (triangles ``0 .. T-1``,
    spheres ``T .. T+S-1``), ``-1`` for no hit, with ``t = inf``. ``b1, b2`` are the
    triangle barycentrics of ``p1, p2`` (0 for spheres). Rays need not be normalised.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from luxel.accel.embree import rtc_intersect, rtc_occluded
from luxel.kernel.borrow import borrow
from luxel.shapes.sphere import intersect_sphere
from luxel.shapes.triangle import intersect_triangle
from luxel.util.jit import FASTMATH, device, kernel

__all__ = [
    "STACK_SIZE",
    "intersect_closest",
    "intersect_any",
    "trace_closest",
    "trace_any",
    "brute_force_closest",
    "brute_force_any",
]

#: Entries of the traversal stack: the build keeps trees at most 64 levels deep.
STACK_SIZE = 64
#: Relative widening of a box's exit distance (see Robustness above); 2^-40 is far
#: above 2 gamma(3) = 3.3e-16 and far below anything visible.
_SLAB_PAD = 1.0 + 2.0**-40


# ---- Stack storage ------------------------------------------------------------------
# The traversal stack lives in the kernel's stack frame (LLVM alloca), not on the heap:
# measured 5-11 % faster than np.empty per ray. Without the JIT it is a numpy array.

if numba.config.DISABLE_JIT:

    def _stack_int32():
        return np.empty(STACK_SIZE, np.int32)

    def _stack_float64():
        return np.empty(STACK_SIZE, np.float64)

else:

    def _alloca(dtype):
        @intrinsic
        def alloca(typingctx):
            def codegen(context, builder, signature, args):
                ty = context.get_value_type(dtype)
                return cgutils.alloca_once(builder, ty, size=STACK_SIZE)

            return types.CPointer(dtype)(), codegen

        return alloca

    _alloca_int32 = _alloca(types.int32)
    _alloca_float64 = _alloca(types.float64)

    @numba.njit(inline="always")
    def _stack_int32():
        return numba.carray(_alloca_int32(), STACK_SIZE)

    @numba.njit(inline="always")
    def _stack_float64():
        return numba.carray(_alloca_float64(), STACK_SIZE)


# ---- Primitive tests ----------------------------------------------------------------


@device
def _hit_prim(p0, e1, e2, sph_center, sph_radius, prim, o, d, tmin, tmax, n_tri):
    """Test one primitive; returns ``(t, b1, b2)``, ``t = inf`` when it misses."""
    if prim < n_tri:
        return intersect_triangle(
            o,
            d,
            (p0[prim, 0], p0[prim, 1], p0[prim, 2]),
            (e1[prim, 0], e1[prim, 1], e1[prim, 2]),
            (e2[prim, 0], e2[prim, 1], e2[prim, 2]),
            tmin,
            tmax,
        )
    s = prim - n_tri
    c = sph_center
    t = intersect_sphere(o, d, (c[s, 0], c[s, 1], c[s, 2]), sph_radius[s], tmin, tmax)
    return t, 0.0, 0.0


#: Squared sine of the smallest ray-plane angle that can hit (as ``intersect_triangle``).
_GRAZING2 = 1e-24


@device(fastmath=FASTMATH - {"reassoc"})
def _leaf_triangles(
    p0, e1, e2, prims, start, count, n_tri, o, d, tmin, tmax, lt, lb1, lb2
):
    """First pass over a leaf: ``t, b1, b2`` of each primitive into ``lt, lb1, lb2``.

    The arithmetic and the rules of :func:`luxel.shapes.triangle.intersect_triangle`
    (float64 on float32 data, strict ``tmin < t < tmax``, edges included, grazing rays
    rejected), but with no early exit: every test runs to the end and a select gives the
    verdict (``t = inf`` for a miss and for a sphere, which the second pass tests). A
    loop without branches is one LLVM can vectorise, and random rays no longer mispredict
    the scalar test's early exits: on the Cornell box's 36 triangles, 1.5x faster per
    test than a loop of :func:`~luxel.shapes.triangle.intersect_triangle`, and the BVH
    walk 1.3x faster (``benchmarks/bench_leaf_test.py``). The caller's second pass
    picks the nearest. The same primitives are hit as with the scalar test (all 2M rays
    of that benchmark; the Cornell box render's mean and relMSE are unchanged to the
    printed 5 digits).
    """
    o0 = o[0]
    o1 = o[1]
    o2 = o[2]
    d0 = d[0]
    d1 = d[1]
    d2 = d[2]
    dd = d0 * d0 + d1 * d1 + d2 * d2
    last = max(n_tri - 1, 0)
    for k in range(count):
        prim = prims[start + k]
        j = min(prim, last)
        a0 = np.float64(e1[j, 0])
        a1 = np.float64(e1[j, 1])
        a2 = np.float64(e1[j, 2])
        c0 = np.float64(e2[j, 0])
        c1 = np.float64(e2[j, 1])
        c2 = np.float64(e2[j, 2])
        # Products of float32 values are exact in float64: n = 0 for a zero area.
        n0 = a1 * c2 - a2 * c1
        n1 = a2 * c0 - a0 * c2
        n2 = a0 * c1 - a1 * c0
        den = d0 * n0 + d1 * n1 + d2 * n2
        inv = 1.0 / (den if den != 0.0 else 1.0)
        s0 = o0 - np.float64(p0[j, 0])
        s1 = o1 - np.float64(p0[j, 1])
        s2 = o2 - np.float64(p0[j, 2])
        t = -(s0 * n0 + s1 * n1 + s2 * n2) * inv
        q0 = s1 * d2 - s2 * d1
        q1 = s2 * d0 - s0 * d2
        q2 = s0 * d1 - s1 * d0
        b1 = -(c0 * q0 + c1 * q1 + c2 * q2) * inv
        b2 = (a0 * q0 + a1 * q1 + a2 * q2) * inv
        nn = n0 * n0 + n1 * n1 + n2 * n2
        # Positive tests only, so that a NaN anywhere is a miss.
        hit = (prim < n_tri) & (den != 0.0) & (t > tmin) & (t < tmax)
        hit = hit & (b1 >= 0.0) & (b2 >= 0.0) & (b1 + b2 <= 1.0)
        hit = hit & (den * den > _GRAZING2 * dd * nn)
        lt[k] = t if hit else math.inf
        lb1[k] = b1
        lb2[k] = b2


# ---- Traversal ----------------------------------------------------------------------


@device
def _inverse(x):
    """``1 / x`` with ``1 / +-0 = +-inf`` (as the JIT's numpy error model; no warning)."""
    if x == 0.0:
        return math.copysign(math.inf, x)
    return 1.0 / x


@device(fastmath=FASTMATH - {"reassoc"})
def _slab(nodes, node, n0, n1, n2, o0, o1, o2, inv0, inv1, inv2, tmin, tmax):
    """Entry distance of the ray into a node's box within ``[tmin, tmax]``, inf if none.

    ``n0, n1, n2`` are the columns of the face the ray enters by on each axis (``a`` for
    the minimum corner, ``a + 3`` for the maximum, by the direction's sign); the exit
    face is the other one. ``if t > tn`` keeps ``tn`` when ``t`` is NaN (Robustness).
    """
    tn = tmin
    tf = tmax
    t = (nodes[node, n0] - o0) * inv0
    if t > tn:
        tn = t
    t = (nodes[node, 3 - n0] - o0) * inv0
    if t < tf:
        tf = t
    t = (nodes[node, n1] - o1) * inv1
    if t > tn:
        tn = t
    t = (nodes[node, 5 - n1] - o1) * inv1
    if t < tf:
        tf = t
    t = (nodes[node, n2] - o2) * inv2
    if t > tn:
        tn = t
    t = (nodes[node, 7 - n2] - o2) * inv2
    if t < tf:
        tf = t
    if tn <= tf * _SLAB_PAD:
        return tn
    return math.inf


if numba.config.DISABLE_JIT:
    # Pure Python: numpy scalars warn on the intended 0 * inf = NaN.
    _slab_jit_free = _slab

    def _slab(*args):
        with np.errstate(invalid="ignore"):
            return _slab_jit_free(*args)


@device
def _traverse(
    node_data,
    node_idata,
    prims,
    tri_p0,
    tri_e1,
    tri_e2,
    sph_center,
    sph_radius,
    o,
    d,
    tmin,
    tmax,
    any_hit,
):
    """Shared walk of :func:`intersect_closest` and :func:`intersect_any`.

    Takes the arrays it reads rather than the whole geometry, so that one compiled walk
    serves ``Geometry`` and ``SceneData`` callers alike (in a serial microbenchmark a
    call passing the whole ``SceneData`` cost 1.1 us against 0.6 us for ``Geometry``;
    inside the render kernel no difference was measurable).
    """
    if prims.shape[0] == 0:
        return math.inf, -1, 0.0, 0.0
    n_tri = tri_p0.shape[0]
    o0 = o[0]
    o1 = o[1]
    o2 = o[2]
    inv0 = _inverse(d[0])
    inv1 = _inverse(d[1])
    inv2 = _inverse(d[2])
    # Per axis, the column of the face the ray enters by: the maximum corner (a + 3)
    # when the direction is negative.
    neg = (inv0 < 0.0, inv1 < 0.0, inv2 < 0.0)
    n0 = 3 if neg[0] else 0
    n1 = 4 if neg[1] else 1
    n2 = 5 if neg[2] else 2
    best_t = tmax
    best_prim = -1
    best_b1 = 0.0
    best_b2 = 0.0
    # Far children still to visit, with the distance at which the ray enters them.
    stack_node = _stack_int32()
    stack_t = _stack_float64()
    # A leaf's hits from the first pass (at most MAX_LEAF <= STACK_SIZE entries).
    leaf_t = _stack_float64()
    leaf_b1 = _stack_float64()
    leaf_b2 = _stack_float64()
    sp = 0
    node = 0
    if (
        _slab(node_data, 0, n0, n1, n2, o0, o1, o2, inv0, inv1, inv2, tmin, best_t)
        == math.inf
    ):  # fmt: skip
        return math.inf, -1, 0.0, 0.0
    while True:
        meta = node_idata[node, 7]
        count = meta >> 2
        if count == 0:
            # ---- Interior: test both children, go to the near one, stack the far ----
            first = node + 1
            second = node_idata[node, 6]
            t_first = _slab(node_data, first, n0, n1, n2, o0, o1, o2, inv0, inv1, inv2,
                            tmin, best_t)  # fmt: skip
            t_second = _slab(node_data, second, n0, n1, n2, o0, o1, o2, inv0, inv1, inv2,
                             tmin, best_t)  # fmt: skip
            if t_first < math.inf and t_second < math.inf:
                # The second child lies on the high side of the split axis.
                if neg[meta & 3]:
                    stack_node[sp] = first
                    stack_t[sp] = t_first
                    node = second
                else:
                    stack_node[sp] = second
                    stack_t[sp] = t_second
                    node = first
                sp += 1
                continue
            if t_first < math.inf:
                node = first
                continue
            if t_second < math.inf:
                node = second
                continue
        else:
            # ---- Leaf: triangles in a branch-free pass, then the nearest ----
            start = node_idata[node, 6]
            _leaf_triangles(tri_p0, tri_e1, tri_e2, prims, start, count, n_tri,
                            o, d, tmin, best_t, leaf_t, leaf_b1, leaf_b2)  # fmt: skip
            for k in range(count):
                prim = prims[start + k]
                if prim < n_tri:
                    t = leaf_t[k]
                    b1 = leaf_b1[k]
                    b2 = leaf_b2[k]
                else:
                    t, b1, b2 = _hit_prim(tri_p0, tri_e1, tri_e2, sph_center, sph_radius,
                                          prim, o, d, tmin, best_t, n_tri)  # fmt: skip
                if t < best_t:
                    if any_hit:
                        return t, prim, b1, b2
                    best_t = t
                    best_prim = prim
                    best_b1 = b1
                    best_b2 = b2
        # ---- Pop the next stacked node that the ray enters before the best hit ----
        found = False
        while sp > 0:
            sp -= 1
            if stack_t[sp] <= best_t * _SLAB_PAD:
                node = stack_node[sp]
                found = True
                break
        if not found:
            break
    if best_prim < 0:
        return math.inf, -1, 0.0, 0.0
    return best_t, best_prim, best_b1, best_b2


@device
def _walk(geom, o, d, tmin, tmax, any_hit):
    """luxel's own BVH over every primitive."""
    return _traverse(geom.node_data, geom.node_idata, geom.prims, geom.tri_p0,
                     geom.tri_e1, geom.tri_e2, geom.sph_center, geom.sph_radius,
                     o, d, tmin, tmax, any_hit)  # fmt: skip


@device
def _walk_spheres(geom, o, d, tmin, tmax, any_hit):
    """The spheres' own BVH (beside Embree's triangles)."""
    return _traverse(geom.sph_node_data, geom.sph_node_idata, geom.sph_prims,
                     geom.tri_p0, geom.tri_e1, geom.tri_e2, geom.sph_center,
                     geom.sph_radius, o, d, tmin, tmax, any_hit)  # fmt: skip


@device
def _embree_closest(geom, scene, o, d, tmin, tmax):
    """Closest hit with Embree tracing the triangles and luxel the spheres.

    Embree's ``t`` and barycentrics are float32: the same hit as luxel's BVH gives, to
    float32 rounding (``tests/luxel/accel/test_embree.py``). Testing its triangle again
    in float64 made them luxel's to the bit but cost 1.25x the time of an incoherent
    ray on a 1.3M-triangle mesh (three more cache misses a ray; docs/performance.md).
    """
    t32, u, v, k, hit = rtc_intersect(scene, o, d, tmin, tmax)
    best_t = tmax
    best_prim = -1
    best_b1 = 0.0
    best_b2 = 0.0
    if hit:
        best_t = np.float64(t32)
        best_prim = np.int64(k)
        best_b1 = np.float64(u)
        best_b2 = np.float64(v)
    # (A walk of no spheres returns at once.)
    t, prim, _, _ = _walk_spheres(geom, o, d, tmin, best_t, False)
    if prim >= 0:
        return t, prim, 0.0, 0.0
    if best_prim < 0:
        return math.inf, -1, 0.0, 0.0
    return best_t, best_prim, best_b1, best_b2


@device
def intersect_closest(geom, o, d, tmin, tmax):
    """Nearest hit along a ray.

    Parameters
    ----------
    geom : Geometry
    o, d : 3-tuples of float
        Ray origin and direction.
    tmin, tmax : float
        Open interval of accepted ray parameters.

    Returns
    -------
    t : float
        ``inf`` when nothing is hit.
    prim : int
        Primitive id, ``-1`` when nothing is hit.
    b1, b2 : float
        Barycentrics of the triangle's ``p1``, ``p2`` (0 for spheres and misses).
    """
    scene = geom.accel[0]
    if scene != 0:
        return _embree_closest(geom, scene, o, d, tmin, tmax)
    return _walk(geom, o, d, tmin, tmax, False)


@device
def intersect_any(geom, o, d, tmin, tmax):
    """Whether anything is hit with ``tmin < t < tmax`` (shadow rays); stops at the first.

    Parameters
    ----------
    geom : Geometry
    o, d : 3-tuples of float
    tmin, tmax : float

    Returns
    -------
    bool
    """
    scene = geom.accel[0]
    if scene != 0:
        if rtc_occluded(scene, o, d, tmin, tmax):
            return True
        return _walk_spheres(geom, o, d, tmin, tmax, True)[1] >= 0
    return _walk(geom, o, d, tmin, tmax, True)[1] >= 0


# ---- Brute force (references for tests) ---------------------------------------------


@device
def _brute(geom, ids, o, d, tmin, tmax, any_hit):
    """Every primitive, in chunks through the leaf test the traversal uses.

    ``ids`` is ``arange(primitive count)``: the chunks are "leaves" of consecutive ids.
    """
    n_tri = geom.tri_p0.shape[0]
    n_prims = ids.shape[0]
    best_t = tmax
    best_prim = -1
    lt = _stack_float64()
    lb1 = _stack_float64()
    lb2 = _stack_float64()
    for start in range(0, n_prims, STACK_SIZE):
        count = min(STACK_SIZE, n_prims - start)
        _leaf_triangles(geom.tri_p0, geom.tri_e1, geom.tri_e2, ids, start, count,
                        n_tri, o, d, tmin, best_t, lt, lb1, lb2)  # fmt: skip
        for k in range(count):
            prim = start + k
            if prim < n_tri:
                t = lt[k]
            else:
                t, _, _ = _hit_prim(geom.tri_p0, geom.tri_e1, geom.tri_e2,
                                    geom.sph_center, geom.sph_radius, prim, o, d,
                                    tmin, best_t, n_tri)  # fmt: skip
            if t < best_t:
                best_t = t
                best_prim = prim
                if any_hit:
                    return best_t, best_prim
    if best_prim < 0:
        return math.inf, -1
    return best_t, best_prim


# ---- Batch kernels ------------------------------------------------------------------


@device
def _ray(origins, dirs, i):
    # np.float64, not float(): in Numba float() of a float32 stays float32.
    o = (np.float64(origins[i, 0]), np.float64(origins[i, 1]), np.float64(origins[i, 2]))
    d = (np.float64(dirs[i, 0]), np.float64(dirs[i, 1]), np.float64(dirs[i, 2]))
    return o, d


@kernel
def trace_closest(geom, origins, dirs, tmax):
    """Closest hits of a batch of rays (``tmin = 0``), in parallel.

    Parameters
    ----------
    geom : Geometry
    origins, dirs : (n, 3) float
    tmax : (n,) float

    Returns
    -------
    t : (n,) float64
        ``inf`` for misses.
    prim : (n,) int32
        ``-1`` for misses.
    """
    n = origins.shape[0]
    t_out = np.empty(n, np.float64)
    prim_out = np.empty(n, np.int32)
    for i in numba.prange(n):
        o, d = _ray(origins, dirs, i)
        g = borrow(geom)  # no reference counting per ray (util.borrow)
        t, prim, _, _ = intersect_closest(g, o, d, 0.0, np.float64(tmax[i]))
        t_out[i] = t
        prim_out[i] = prim
    return t_out, prim_out


@kernel
def trace_any(geom, origins, dirs, tmax):
    """Any-hit queries of a batch of rays (``tmin = 0``), in parallel.

    Parameters
    ----------
    geom : Geometry
    origins, dirs : (n, 3) float
    tmax : (n,) float

    Returns
    -------
    (n,) bool
    """
    n = origins.shape[0]
    out = np.empty(n, np.bool_)
    for i in numba.prange(n):
        o, d = _ray(origins, dirs, i)
        out[i] = intersect_any(borrow(geom), o, d, 0.0, np.float64(tmax[i]))
    return out


@kernel
def brute_force_closest(geom, origins, dirs, tmax):
    """:func:`trace_closest` by testing every primitive (reference for tests)."""
    n = origins.shape[0]
    t_out = np.empty(n, np.float64)
    prim_out = np.empty(n, np.int32)
    ids = np.arange(geom.tri_p0.shape[0] + geom.sph_radius.shape[0]).astype(np.int32)
    for i in numba.prange(n):
        o, d = _ray(origins, dirs, i)
        t, prim = _brute(geom, ids, o, d, 0.0, np.float64(tmax[i]), False)
        t_out[i] = t
        prim_out[i] = prim
    return t_out, prim_out


@kernel
def brute_force_any(geom, origins, dirs, tmax):
    """:func:`trace_any` by testing every primitive (reference for tests)."""
    n = origins.shape[0]
    out = np.empty(n, np.bool_)
    ids = np.arange(geom.tri_p0.shape[0] + geom.sph_radius.shape[0]).astype(np.int32)
    for i in numba.prange(n):
        o, d = _ray(origins, dirs, i)
        out[i] = _brute(geom, ids, o, d, 0.0, np.float64(tmax[i]), True)[1] >= 0
    return out
