"""Render time as the scene grows, and samples/s on 1 and all threads.

Prints one line per figure:

* the time of a ``path`` render (128x128, 4 spp, max depth 3, a constant sky) of the
  displaced icosphere of ``bench_bvh.py`` at subdivision levels 5-8 (20k to 1.3M
  triangles), scene compilation and BVH build excluded, and the time per doubling of the
  triangle count (a BVH should add roughly a constant per doubling: growth with log n);
* samples/s of the same render of the largest mesh on 1 thread and on all threads, and
  their ratio (target >= 1.9x on 2 cores). Each time is the best of ``--repeat``.

Usage::

    python benchmarks/bench_scaling.py [--levels 5,6,7,8] [--spp 4] [--resolution 128]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numba
import numpy as np

import luxel
from luxel.scene.compile import compile_scene
from luxel.scene.model import Shape
from luxel.shapes.mesh import TriangleMesh

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_bvh import icosphere  # noqa: E402


def mesh_scene(level: int, n: int) -> luxel.Scene:
    tris = icosphere(level)
    k = tris.shape[0]
    scene = luxel.scene_from_dict(
        {
            "camera": {"eye": [0.0, 0.0, 3.2], "look_at": [0.0, 0.0, 0.0], "fov": 40},
            "film": {"resolution": [n, n]},
            "materials": {"grey": {"type": "diffuse", "reflectance": 0.6}},
            "lights": [{"type": "constant", "radiance": 1.0}],
            "shapes": [],
        }
    )
    mesh = TriangleMesh(
        positions=tris.reshape(-1, 3), indices=np.arange(3 * k).reshape(k, 3)
    )
    scene.shapes.append(Shape(name="icosphere", material="grey", mesh=mesh))
    return scene


def best_time(scene, data, kw, repeat: int) -> float:
    times = [luxel.render(scene, **kw, compiled=data).metadata["time"]
             for _ in range(repeat)]  # fmt: skip
    return float(min(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", default="5,6,7,8")
    parser.add_argument("--spp", type=int, default=4)
    parser.add_argument("--resolution", type=int, default=128)
    parser.add_argument("--repeat", type=int, default=3, help="timings: best of N")
    args = parser.parse_args()
    n = args.resolution
    kw = {"spp": args.spp, "integrator": "path", "max_depth": 3, "seed": 1}
    threads = numba.get_num_threads()
    rows = []
    for level in (int(x) for x in args.levels.split(",")):
        scene = mesh_scene(level, n)
        # Compile the scene once, warm the JIT; then the best of the timed renders (a
        # render of a few tens of milliseconds is at the mercy of the machine).
        data = compile_scene(scene)
        luxel.render(scene, **{**kw, "spp": 1}, compiled=data)
        t = best_time(scene, data, kw, args.repeat)
        tris = scene.shapes[0].mesh.indices.shape[0]
        rows.append((tris, t))
        print(
            f"{tris:8d} triangles: {t:.3f} s "
            f"({n * n * args.spp / t / 1e6:.3f} M samples/s)"
        )
    for (n0, t0), (n1, t1) in zip(rows, rows[1:], strict=False):
        per = (t1 - t0) / math.log2(n1 / n0)
        print(f"{n0} -> {n1} triangles: +{per:.3f} s per doubling ({t1 / t0:.2f}x time)")
    rates = {}
    for t_count in sorted({1, threads}):
        numba.set_num_threads(t_count)
        t = best_time(scene, data, {**kw, "threads": t_count}, args.repeat)
        rates[t_count] = n * n * args.spp / t
        print(f"{t_count} thread(s): {rates[t_count] / 1e6:.3f} M samples/s")
    numba.set_num_threads(threads)
    if len(rates) > 1:
        print(
            f"scaling {threads} threads / 1: {rates[threads] / rates[1]:.2f}x "
            "(target >= 1.9x)"
        )


if __name__ == "__main__":
    main()
