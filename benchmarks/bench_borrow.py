"""What reference counting costs a render: one kernel with and without ``borrow``.

Numba increments and decrements the reference count of every array a function binds,
and a device function taking the ``SceneData`` tuple binds all ~40 of them: hundreds of
(non-inlined) reference-count calls per bounce. :func:`luxel.kernel.borrow.borrow`
retypes the scene's arrays as arrays without reference counting. This script renders
Bitterli's Cornell box through two otherwise identical bare kernels (one camera ray
through each pixel centre per sample), one that borrows the scene and one that passes
it as is, and prints the time per sample of each and their ratio (alternating rounds,
best of ``--repeat``). Both must produce the same image.

Usage::

    python benchmarks/bench_borrow.py [--integrator path] [--size 128] [--spp 8]
"""

from __future__ import annotations

import argparse
import time
import warnings

import numba
import numpy as np

import luxel
from luxel.cameras.perspective import generate_ray
from luxel.integrators import INTEGRATORS, radiance
from luxel.kernel.borrow import borrow
from luxel.scene.compile import compile_scene
from luxel.scene.model import Scene
from luxel.tools.validate import default_assets
from luxel.util.jit import FASTMATH


def make_kernel(tag: int, borrowed: bool):
    # A bare render loop: one camera ray through each pixel centre per sample.
    @numba.njit(parallel=True, fastmath=FASTMATH, error_model="numpy")
    def run(scene, opts, spp, width, height, out):
        for k in numba.prange(width * height):
            data = borrow(scene) if borrowed else scene
            px = k % width
            py = k // width
            acc = 0.0
            for index in range(spp):
                o, d, rx_o, rx_d, ry_o, ry_d = generate_ray(
                    data.camera, px + 0.5, py + 0.5, 0.5, 0.5
                )
                L = radiance(tag, data, opts, (), o, d, rx_o, rx_d, ry_o, ry_d, 0, 7,
                             k, index, spp)  # fmt: skip
                acc += L[0] + L[1] + L[2]
            out[k] = acc

    return run


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--integrator", default="path", choices=sorted(INTEGRATORS))
    parser.add_argument("--size", type=int, default=128, help="image width and height")
    parser.add_argument("--spp", type=int, default=8, help="samples per pixel")
    parser.add_argument("--repeat", type=int, default=3, help="rounds (best is kept)")
    args = parser.parse_args()
    assets = default_assets()
    if assets is None:
        raise SystemExit("needs ../shared/assets (Bitterli's Cornell box)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = luxel.load(assets / "cornell-box-bitterli" / "scene_v3.xml")
    n = args.size
    scene = Scene(**{**scene.__dict__, "camera": scene.camera.with_resolution((n, n))})
    data = compile_scene(scene)
    module = INTEGRATORS[args.integrator]
    opts = module.OPTIONS.row()
    kernels = {b: make_kernel(module.TAG, b) for b in (False, True)}
    outs = {}
    for b, k in kernels.items():  # compile
        outs[b] = np.zeros(n * n)
        k(data, opts, 1, n, n, outs[b])
    best = {False: np.inf, True: np.inf}
    for _ in range(args.repeat):
        for b, k in kernels.items():
            t0 = time.perf_counter()
            k(data, opts, args.spp, n, n, outs[b])
            best[b] = min(best[b], time.perf_counter() - t0)
    if not np.array_equal(outs[False], outs[True]):
        raise SystemExit("the two kernels disagree")
    per = {b: best[b] * numba.get_num_threads() / (n * n * args.spp) * 1e6 for b in best}
    print(
        f"{args.integrator}, {n}x{n}, {args.spp} spp, {numba.get_num_threads()} threads"
    )
    print(f"counted scene:  {per[False]:.3f} us per sample per thread")
    print(f"borrowed scene: {per[True]:.3f} us per sample per thread")
    print(f"speed-up from borrowing: {best[False] / best[True]:.2f}x (same image)")


if __name__ == "__main__":
    main()
