"""Benchmark the BVH: build time, SAH cost, memory, and ray throughput on ~1M triangles.

Run ``python benchmarks/bench_bvh.py [--level 8] [--rays 1048576] [--embree] [--box]``; it
prints one line per figure. Every ray figure is measured for both of luxel's backends:
``bvh`` (its own BVH) and ``embree`` (Embree 4 called from inside luxel's kernels,
:mod:`luxel.accel.embree`), with the share of rays on which they agree. With
``--embree`` Embree 4 through ``embreex``'s own batch call builds and traces the same
mesh and rays in the same run as the peer, and each figure gets a ratio line (issue 16
target: luxel's rays >= 1.0x Embree's own). ``--box``: the bundled Cornell box (36
triangles) and incoherent rays from inside it instead of the icosphere.

Scene
    A displaced icosphere. The 20 faces of a unit icosahedron are split ``level`` times
    into 4 (edge midpoints), giving ``20 * 4**level`` triangles (1,310,720 at level 8,
    the mesh of the Embree measurements in docs/performance.md); every vertex is then
    pushed onto the radius

        r(p) = 1 + 0.08 sin(7 x) sin(9 y) sin(11 z) + 0.02 sin(31 x + 17 y + 23 z)

    of its direction ``p = (x, y, z)`` (unit length). The mesh is a triangle soup, but
    ``r`` depends only on the vertex, so shared vertices coincide and the surface is
    closed.

Figures
    - build: :func:`luxel.accel.bvh.build_bvh` on the primitive boxes, and the whole
      :func:`luxel.accel.geometry.build_geometry`, both with the JIT warm (best of 2);
    - SAH cost (:func:`luxel.accel.bvh.sah_cost`), node count, leaf sizes, depth;
    - bytes per triangle of the BVH arrays and of the triangle arrays traversal reads;
    - Mrays/s of closest-hit and any-hit queries for primary-like rays (a pinhole camera
      at distance 3 looking at the sphere, one ray per pixel of a square grid) and
      incoherent rays (origins uniform in the bounding box, directions uniform on the
      sphere), on all threads and on one thread (``numba.set_num_threads(1)``); also
      closest-hit rays per CPU-second, which a shared, loaded machine disturbs less.
    - with ``--embree``: Embree's build (``TriangleMesh`` + the scene commit of the first
      query: geometry upload included) and its closest-hit Mrays/s with one Python
      thread per core, each calling ``EmbreeScene.run`` on its share of the rays
      (``run`` releases the GIL but traces one ray at a time; it does not thread
      itself). Embree's SAH cost is not exposed and is not reported.
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from luxel.accel.bvh import build_bvh, sah_cost, unpack_nodes
from luxel.accel.geometry import attach, build_geometry, primitive_bounds
from luxel.accel.traverse import trace_any, trace_closest


def icosphere(level: int) -> np.ndarray:
    """(20 * 4**level, 3, 3) float64 triangle soup of the displaced icosphere."""
    g = (1.0 + 5.0**0.5) / 2.0
    v = np.array(
        [
            [-1, g, 0], [1, g, 0], [-1, -g, 0], [1, -g, 0],
            [0, -1, g], [0, 1, g], [0, -1, -g], [0, 1, -g],
            [g, 0, -1], [g, 0, 1], [-g, 0, -1], [-g, 0, 1],
        ],
        np.float64,
    )  # fmt: skip
    f = np.array(
        [
            [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
            [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
            [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
            [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
        ]
    )  # fmt: skip
    tri = v[f] / np.linalg.norm(v[f], axis=2, keepdims=True)
    for _ in range(level):
        a, b, c = tri[:, 0], tri[:, 1], tri[:, 2]
        ab, bc, ca = (a + b) * 0.5, (b + c) * 0.5, (c + a) * 0.5
        tri = np.stack(
            [
                np.stack([a, ab, ca], 1),
                np.stack([ab, b, bc], 1),
                np.stack([ca, bc, c], 1),
                np.stack([ab, bc, ca], 1),
            ],
            1,
        ).reshape(-1, 3, 3)
    p = tri / np.linalg.norm(tri, axis=2, keepdims=True)
    x, y, z = p[..., 0], p[..., 1], p[..., 2]
    r = 1.0 + 0.08 * np.sin(7 * x) * np.sin(9 * y) * np.sin(11 * z)
    r += 0.02 * np.sin(31 * x + 17 * y + 23 * z)
    return p * r[..., None]


def camera_rays(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole camera at (0, 0, 3) looking down -z, 40 degree field of view."""
    side = int(np.sqrt(n))
    s = np.tan(np.radians(20.0))
    u = (np.arange(side) + 0.5) / side * 2.0 - 1.0
    px, py = np.meshgrid(u * s, -u * s)
    d = np.stack([px.ravel(), py.ravel(), -np.ones(side * side)], 1)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.broadcast_to(np.array([0.0, 0.0, 3.0]), d.shape).copy()
    return o, d


def random_rays(
    n: int, lo: np.ndarray, hi: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    o = lo + (hi - lo) * rng.random((n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return o, d


def best_of(fn, repeat: int = 2, clock=time.perf_counter) -> tuple[float, object]:
    best = np.inf
    for _ in range(repeat):
        t0 = clock()
        out = fn()
        best = min(best, clock() - t0)
    return best, out


def depth_of(node_count: np.ndarray, node_offset: np.ndarray) -> int:
    depth = np.zeros(node_count.shape[0], np.int64)
    for i in range(node_count.shape[0]):  # parents precede children
        if node_count[i] == 0:
            depth[i + 1] = depth[i] + 1
            depth[node_offset[i]] = depth[i] + 1
    return int(depth.max())


class Embree:
    """Embree 4 through embreex: build, and queries on ``threads`` Python threads."""

    def __init__(self, triangles: np.ndarray, threads: int):
        from embreex import rtcore_scene
        from embreex.mesh_construction import TriangleMesh

        self.threads = threads
        t0 = time.perf_counter()
        self.scene = rtcore_scene.EmbreeScene()
        TriangleMesh(self.scene, triangles.astype(np.float32))
        # The scene is committed (the BVH built) by the first query.
        self.scene.run(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
        self.build_time = time.perf_counter() - t0

    def _run(self, o: np.ndarray, d: np.ndarray, **kw) -> np.ndarray:
        o32 = np.ascontiguousarray(o, np.float32)
        d32 = np.ascontiguousarray(d, np.float32)
        parts = np.array_split(np.arange(o.shape[0]), self.threads)

        def run(idx):
            out = self.scene.run(o32[idx], d32[idx], **kw)
            return out["primID"] if isinstance(out, dict) else out

        with ThreadPoolExecutor(self.threads) as pool:
            return np.concatenate(list(pool.map(run, parts)))

    def closest(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Primitive ids of the closest hits, -1 for misses."""
        return self._run(o, d, output=1)

    def occluded(self, o: np.ndarray, d: np.ndarray) -> np.ndarray:
        return self._run(o, d, query="OCCLUDED")


def cornell_box() -> np.ndarray:
    """(36, 3, 3) triangles of the bundled Cornell box (the default scene)."""
    import luxel
    from luxel.scene.compile import compile_scene

    data = compile_scene(luxel.load(None), accel="bvh")
    p0 = data.tri_p0.astype(np.float64)
    return np.stack([p0, p0 + data.tri_e1, p0 + data.tri_e2], axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--level", type=int, default=8, help="subdivision level (default 8)")
    ap.add_argument("--rays", type=int, default=1 << 20, help="rays per figure")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--embree", action="store_true", help="also build and trace with Embree 4"
    )
    ap.add_argument(
        "--box",
        action="store_true",
        help="the bundled Cornell box (36 triangles) instead of the icosphere: "
        "incoherent rays from inside it",
    )
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)

    pos = cornell_box() if args.box else icosphere(args.level)
    n_tri = pos.shape[0]
    none = np.zeros(0)
    shape = np.zeros(n_tri, np.int32)

    def geometry(accel="bvh", n=n_tri):
        return build_geometry(pos[:n], None, None, shape[:n], none.reshape(0, 3), none,
                              none, accel=accel)  # fmt: skip

    # Warm the JIT on a small input, then time the real one.
    geometry(n=min(n_tri, 5000))
    t_geom, geom = best_of(geometry)
    lo, hi = primitive_bounds(geom)
    t_bvh, bvh = best_of(lambda: build_bvh(lo, hi))
    t_attach, with_embree = best_of(lambda: attach(geom, "embree"))

    nodes = unpack_nodes(geom.node_data, geom.prims)
    leaf = nodes.node_count > 0
    # What the renderer keeps: the packed node rows (node_idata views the same memory).
    bvh_bytes = geom.node_data.nbytes + geom.prims.nbytes
    tri_bytes = geom.tri_p0.nbytes + geom.tri_e1.nbytes + geom.tri_e2.nbytes
    all_bytes = sum(
        a.nbytes for name, a in geom._asdict().items()
        if isinstance(a, np.ndarray) and not name.endswith("node_idata")
    )  # fmt: skip
    print(f"threads                 {numba.get_num_threads()}")
    print(f"triangles               {n_tri}")
    print(f"build_bvh (warm)        {t_bvh:.3f} s")
    print(f"build_geometry (warm)   {t_geom:.3f} s")
    print(f"luxel's Embree scene    {t_attach:.3f} s (attach: vertex upload + build)")
    print(f"SAH cost                {sah_cost(bvh):.2f}")
    print(f"nodes                   {nodes.node_count.shape[0]} ({leaf.sum()} leaves)")
    print(f"mean leaf size          {nodes.node_count[leaf].mean():.2f}")
    print(f"max depth               {depth_of(nodes.node_count, nodes.node_offset)}")
    print(f"bytes/tri BVH           {bvh_bytes / n_tri:.1f}")
    print(f"bytes/tri BVH+p0,e1,e2  {(bvh_bytes + tri_bytes) / n_tri:.1f}")
    print(f"bytes/tri all Geometry  {all_bytes / n_tri:.1f} (+ Embree's own copy)")
    embree = None
    if args.embree:
        Embree(pos[:5000], numba.get_num_threads())  # load the library once
        embree = Embree(pos, numba.get_num_threads())
        print(f"embree build+upload     {embree.build_time:.3f} s")
        print(
            f"ratio build_geometry / embree  {t_geom / embree.build_time:.2f}x "
            "(target <= 1.5x)"
        )

    if args.box:
        # From inside the box: every ray hits a wall (the measurement).
        pad = 0.02 * (hi.max(0) - lo.min(0))
        sets = {"incoherent": random_rays(args.rays, lo.min(0) + pad,
                                          hi.max(0) - pad, rng)}  # fmt: skip
    else:
        sets = {
            "primary": camera_rays(args.rays),
            "incoherent": random_rays(args.rays, lo.min(0), hi.max(0), rng),
        }
    backends = {"bvh": geom, "embree": with_embree}
    n_threads = numba.get_num_threads()
    for threads in (n_threads, 1):
        numba.set_num_threads(threads)
        for name, (o, d) in sets.items():
            tmax = np.full(o.shape[0], np.inf)
            rates = {}
            answers = {}
            for label, g in backends.items():
                trace_closest(g, o[:64], d[:64], tmax[:64])
                trace_any(g, o[:64], d[:64], tmax[:64])
                t, answers[label] = best_of(
                    lambda g=g, o=o, d=d, tmax=tmax: trace_closest(g, o, d, tmax)
                )
                hit = np.isfinite(answers[label][0]).mean()
                rate = rates[label, "closest"] = o.shape[0] / t / 1e6
                print(f"closest {name:<10} {threads} thr  {label:<6} {rate:6.2f} "
                      f"Mrays/s  ({hit:.0%} hit)")  # fmt: skip
                t, _ = best_of(lambda g=g, o=o, d=d, tmax=tmax: trace_any(g, o, d, tmax))
                rate = rates[label, "any"] = o.shape[0] / t / 1e6
                print(f"any     {name:<10} {threads} thr  {label:<6} {rate:6.2f} Mrays/s")
            (t_b, p_b), (t_e, p_e) = answers["bvh"], answers["embree"]
            # Coplanar faces (the box's blocks stand on its floor) tie to float32
            # rounding of their vertices.
            same = (p_b == p_e) | np.isclose(t_b, t_e, rtol=1e-6, atol=0.0)
            print(f"backends agree          {same.mean():.6%} of {name} rays "
                  "(same primitive, or the same t to 1e-6)")  # fmt: skip
            for q in ("closest", "any"):
                print(f"ratio {q:<7} {name:<10} {threads} thr  embree backend / bvh  "
                      f"{rates['embree', q] / rates['bvh', q]:.2f}x")  # fmt: skip
            if embree is not None and threads == n_threads:
                for q, call in (("closest", embree.closest), ("any", embree.occluded)):
                    t_p, out = best_of(lambda o=o, d=d, call=call: call(o, d))
                    rate_p = o.shape[0] / t_p / 1e6
                    line = (
                        f"embreex {q:<7} {name:<10} {threads} thr  {rate_p:6.2f} Mrays/s"
                    )
                    if q == "closest":
                        agree = np.mean(np.isfinite(t_b) == (out >= 0))
                        line += f"  ({agree:.2%} of rays agree with luxel on hit / miss)"
                    print(line)
                    for label in backends:
                        ratio = rates[label, q] / rate_p
                        print(f"ratio {q:<7} {name:<10} luxel {label:<6} / embreex  "
                              f"{ratio:.2f}x (target >= 1.0x)")  # fmt: skip
    numba.set_num_threads(n_threads)


if __name__ == "__main__":
    main()
