"""A lever for faster traversal: a branch-free triangle loop against the scalar test.

A measurement for the performance issue, not production code. Random rays inside
Bitterli's Cornell box (36 triangles) are tested against every triangle three ways, on
one thread, and the closest hits compared:

* ``scalar``: a loop calling :func:`luxel.shapes.triangle.intersect_triangle` per
  triangle (early-out branches that random rays mispredict), the way luxel's BVH leaves
  were tested before they got a branch-free first pass;
* ``branch-free, AoS``: the traversal's leaf pass (``_leaf_triangles``): the same
  Moller-Trumbore arithmetic (float64 on float32 data, the same grazing rejection) with
  every test run to the end and the verdict a select, reading luxel's ``(T, 3)`` arrays
  and forming the normal per test;
* ``branch-free, SoA``: the same on structure-of-arrays float32 vertices with the
  float64 normals precomputed, which LLVM can vectorise;

and, for scale, luxel's brute-force reference (which runs the traversal's branch-free
leaf pass over chunks of 64 triangles) and its BVH traversal
(:func:`luxel.accel.traverse.trace_closest`).
The closest hit is taken from a per-ray buffer of the distances (on the kernel's stack)
in a second, scalar loop.

Usage::

    python benchmarks/bench_leaf_test.py [--rays 2000000]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numba
import numpy as np

import luxel
from luxel.accel.traverse import STACK_SIZE, brute_force_closest, trace_closest
from luxel.accel.traverse import _leaf_triangles as leaf_triangles
from luxel.accel.traverse import _stack_float64 as stack_buffer
from luxel.scene.compile import compile_scene
from luxel.shapes.triangle import intersect_triangle
from luxel.tools.validate import default_assets
from luxel.util.jit import FASTMATH

#: The grazing threshold of ``intersect_triangle`` (1e-12 rad, squared).
GRAZING2 = 1e-24
_MATH = FASTMATH - {"reassoc"}


@numba.njit(fastmath=_MATH)
def _t_soa(v, n, count, o0, o1, o2, d0, d1, d2, tmax, out):
    dd = d0 * d0 + d1 * d1 + d2 * d2
    for j in range(count):
        n0 = n[0, j]
        n1 = n[1, j]
        n2 = n[2, j]
        den = d0 * n0 + d1 * n1 + d2 * n2
        s0 = o0 - np.float64(v[0, j])
        s1 = o1 - np.float64(v[1, j])
        s2 = o2 - np.float64(v[2, j])
        inv = 1.0 / den
        t = -(s0 * n0 + s1 * n1 + s2 * n2) * inv
        q0 = s1 * d2 - s2 * d1
        q1 = s2 * d0 - s0 * d2
        q2 = s0 * d1 - s1 * d0
        b1 = -(np.float64(v[6, j]) * q0 + np.float64(v[7, j]) * q1
               + np.float64(v[8, j]) * q2) * inv  # fmt: skip
        b2 = (np.float64(v[3, j]) * q0 + np.float64(v[4, j]) * q1
              + np.float64(v[5, j]) * q2) * inv  # fmt: skip
        nn = n0 * n0 + n1 * n1 + n2 * n2
        ok = (t > 0.0) & (t < tmax) & (b1 >= 0.0) & (b2 >= 0.0) & (b1 + b2 <= 1.0)
        ok = ok & (den * den > GRAZING2 * dd * nn)
        out[j] = t if ok else np.inf


@numba.njit(parallel=True, fastmath=_MATH)
def _closest(p0, e1, e2, v, n, soa, o, d, tmax):
    m = o.shape[0]
    count = p0.shape[0]
    ids = np.arange(count).astype(np.int32)
    t_out = np.empty(m)
    prim_out = np.empty(m, np.int32)
    for i in numba.prange(m):
        buf = stack_buffer()  # alloca'd, as the traversal stack: no heap per ray
        b1 = stack_buffer()
        b2 = stack_buffer()
        if soa:
            _t_soa(v, n, count, o[i, 0], o[i, 1], o[i, 2], d[i, 0], d[i, 1], d[i, 2],
                   tmax[i], buf)  # fmt: skip
        else:
            # luxel's own leaf pass, over all triangles as one leaf.
            oi = (o[i, 0], o[i, 1], o[i, 2])
            di = (d[i, 0], d[i, 1], d[i, 2])
            leaf_triangles(p0, e1, e2, ids, 0, count, count, oi, di, 0.0, tmax[i],
                           buf, b1, b2)  # fmt: skip
        best = np.inf
        k = -1
        for j in range(count):
            if buf[j] < best:
                best = buf[j]
                k = j
        t_out[i] = best
        prim_out[i] = k
    return t_out, prim_out


@numba.njit(parallel=True)
def _scalar(p0, e1, e2, o, d, tmax):
    m = o.shape[0]
    t_out = np.empty(m)
    prim_out = np.empty(m, np.int32)
    for i in numba.prange(m):
        oi = (o[i, 0], o[i, 1], o[i, 2])
        di = (d[i, 0], d[i, 1], d[i, 2])
        best = tmax[i]
        k = -1
        for j in range(p0.shape[0]):
            t, _, _ = intersect_triangle(
                oi, di, (p0[j, 0], p0[j, 1], p0[j, 2]), (e1[j, 0], e1[j, 1], e1[j, 2]),
                (e2[j, 0], e2[j, 1], e2[j, 2]), 0.0, best,
            )  # fmt: skip
            if t < best:
                best = t
                k = j
        t_out[i] = best if k >= 0 else np.inf
        prim_out[i] = k
    return t_out, prim_out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rays", type=int, default=2_000_000)
    args = parser.parse_args()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = luxel.load(default_assets() / "cornell-box-bitterli/scene_v3.xml")
    g = compile_scene(scene)
    assert g.tri_p0.shape[0] <= STACK_SIZE
    v = np.concatenate([g.tri_p0.T, g.tri_e1.T, g.tri_e2.T]).astype(np.float32)
    e1 = g.tri_e1.astype(np.float64)
    e2 = g.tri_e2.astype(np.float64)
    n = np.ascontiguousarray(np.cross(e1, e2).T)  # exact: float32 products in float64
    lo = g.node_data[0, 0:3].astype(np.float64)
    hi = g.node_data[0, 3:6].astype(np.float64)
    rng = np.random.default_rng(0)
    m = args.rays
    o = lo + (hi - lo) * (0.05 + 0.9 * rng.random((m, 3)))
    d = rng.normal(size=(m, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    tmax = np.full(m, np.inf)
    numba.set_num_threads(1)
    runs = {
        "scalar": lambda a, b, c: _scalar(g.tri_p0, g.tri_e1, g.tri_e2, a, b, c),
        "branch-free, AoS": lambda a, b, c: _closest(
            g.tri_p0, g.tri_e1, g.tri_e2, v, n, False, a, b, c
        ),
        "branch-free, SoA": lambda a, b, c: _closest(
            g.tri_p0, g.tri_e1, g.tri_e2, v, n, True, a, b, c
        ),
        "brute force (luxel)": lambda a, b, c: brute_force_closest(g, a, b, c),
        "BVH (luxel)": lambda a, b, c: trace_closest(g, a, b, c),
    }
    print(f"{g.tri_p0.shape[0]} triangles, {m} random rays inside the box, 1 thread")
    reference = None
    for name, fn in runs.items():
        fn(o[:64], d[:64], tmax[:64])  # compile
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            _, prim = fn(o, d, tmax)
            best = min(best, time.perf_counter() - t0)
        reference = prim if reference is None else reference
        agree = np.mean(prim == reference)
        print(f"{name:20s} {best / m * 1e9:7.0f} ns per ray  (hits agree: {agree:.6f})")


if __name__ == "__main__":
    main()
