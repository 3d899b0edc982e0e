"""Render Bitterli's Cornell box (``scene_v3.xml``) with Mitsuba 3, for comparison.

Needs the optional peer: ``pip install "luxel[peers]"``. Writes a linear EXR that
``bench_render.py --compare --mitsuba FILE`` compares luxel against, and prints the
render time.

Usage::

    python benchmarks/mitsuba_cornell.py -o mitsuba.exr [--variant scalar_rgb]
        [--spp 256] [--resolution 256] [--max-depth 65] [--threads 2]

The ``llvm_ad_rgb`` variant needs an LLVM that Dr.Jit accepts (Debian's LLVM 15 aborts);
the peers extra installs one and :mod:`luxel.tools.peers` points Dr.Jit at it.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

SCENE = (
    Path(__file__).resolve().parents[1].parent
    / "shared"
    / "assets"
    / "cornell-box-bitterli"
    / "scene_v3.xml"
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", type=Path, required=True)
    parser.add_argument("--variant", default="scalar_rgb")
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--resolution", type=int, default=256)
    parser.add_argument("--max-depth", type=int, default=65)
    parser.add_argument("--threads", type=int, default=0, help="0 = all cores")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    from luxel.tools.peers import import_mitsuba

    mi = import_mitsuba(args.variant)
    if args.threads:
        mi.set_log_level(mi.LogLevel.Warn)
        import drjit as dr

        dr.set_thread_count(args.threads)
    scene = mi.load_file(
        str(SCENE),
        resx=args.resolution,
        resy=args.resolution,
        spp=args.spp,
        max_depth=args.max_depth,
    )
    mi.render(scene, spp=1)  # warm-up (JIT for llvm variants)
    t0 = time.perf_counter()
    image = mi.render(scene, spp=args.spp, seed=args.seed)
    import numpy as np

    pixels = np.array(image)
    dt = time.perf_counter() - t0
    mi.Bitmap(pixels).write(str(args.output))
    print(
        f"mitsuba {args.variant} {args.resolution}x{args.resolution} {args.spp} spp "
        f"max_depth {args.max_depth}: {dt:.2f} s "
        f"({args.resolution**2 * args.spp / dt / 1e6:.3f} M samples/s)"
    )


if __name__ == "__main__":
    main()
