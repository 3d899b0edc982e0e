"""Where a path sample's time goes: the registered integrators as cumulative stages.

Renders Bitterli's Cornell box (``scene_v3.xml``, the file of ``bench_vs_mitsuba.py``)
with integrators that each do a little more than the one before, on both ray backends,
and prints the time per sample per thread of each (render time x threads / samples):

* ``depth``: camera ray and closest hit;
* ``albedo``: + surface interaction and the material's base colour;
* ``direct``: + the surface step, one light sample with its shadow ray, one BSDF sample
  with its ray and the MIS of both (one bounce of a path);
* ``path`` at max depth 2, 3, 5, 8: whole paths (depth 8 is the benchmark's).

The difference between the two backends' columns is what traversal costs; the rest of
each row is shading, sampling and the kernel around them. Each figure is the best of
``--repeat`` renders after a warm-up render.

Usage::

    python benchmarks/bench_profile.py [--resolution 256] [--spp 16] [--repeat 3]
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numba

import luxel
from luxel.tools.validate import default_assets

SCENE = "cornell-box-bitterli/scene_v3.xml"
STAGES = (
    ("depth", "depth", None),
    ("albedo", "albedo", None),
    ("direct", "direct", None),
    ("path, max depth 2", "path", 2),
    ("path, max depth 3", "path", 3),
    ("path, max depth 5", "path", 5),
    ("path, max depth 8", "path", 8),
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=256)
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--assets", type=Path, default=None)
    args = parser.parse_args()
    path = (args.assets or default_assets()) / SCENE
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = luxel.load(path)
    n = args.resolution
    threads = numba.get_num_threads()
    samples = n * n * args.spp
    print(f"Cornell box {n}x{n}, {args.spp} spp, {threads} threads: microseconds per "
          "sample per thread")  # fmt: skip
    print(f"{'stage':<20} {'embree':>8} {'bvh':>8} {'bvh - embree':>13}")
    for label, integrator, depth in STAGES:
        us = {}
        for accel in ("embree", "bvh"):

            def render(accel=accel, integrator=integrator, depth=depth):
                image = luxel.render(scene, spp=args.spp, resolution=(n, n),
                                     integrator=integrator, max_depth=depth,
                                     accel=accel, seed=1)  # fmt: skip
                return float(image.metadata["time"])

            render()  # warm: the kernel's compilation, the scene's build
            best = min(render() for _ in range(args.repeat))
            us[accel] = best * threads / samples * 1e6
        print(f"{label:<20} {us['embree']:8.3f} {us['bvh']:8.3f} "
              f"{us['bvh'] - us['embree']:13.3f}")  # fmt: skip


if __name__ == "__main__":
    main()
