"""Path-tracing time and error against Mitsuba 3, same scene, same machine, same run.

Bitterli's Cornell box (``../shared/assets/cornell-box-bitterli/scene_v3.xml``, the file
both renderers read) at 256x256, max depth 8, unidirectional path tracing with light
sampling and MIS in both. For each renderer and each sample count the script prints the
render time (scene loading excluded, JIT warm: every configuration is rendered once
before it is timed) and the relative MSE against Tungsten's reference image, then the
ratios the issue asks for:

    ratio time mitsuba-llvm / luxel at 64 spp  (target >= 1.0, at equal or lower error)
    ratio time mitsuba-scalar / luxel at 64 spp
    ratio time luxel-bvh / luxel at 64 spp     (Embree's gain over luxel's own BVH)

``luxel`` traces with Embree (``accel="embree"``), ``luxel-bvh`` with luxel's own BVH.

Each relMSE is the mean over the ``--repeat`` timed renders (seeds 1..N). The scene's
tent filter is reconstructed differently by the two (luxel samples it by importance, so
each sample lands in one pixel; Mitsuba splats every sample into the pixels it covers,
which averages noise across neighbours); ``--filter box`` gives both a one-pixel box,
for which the two estimators are the same.

With ``--plot FILE.png`` it draws relMSE against time for every renderer (log-log), the
figure of ``docs/performance.md``. Needs ``pip install "luxel[peers]"``.

Usage::

    python benchmarks/bench_vs_mitsuba.py [--spp 64] [--sweep 4,8,16,32,64,128]
        [--resolution 256] [--max-depth 8] [--plot docs/performance/error-vs-time.png]

Error and time both fall with the sample count; a renderer is ahead where its curve lies
below the other's. relMSE is ``mean((x - ref)^2 / (ref^2 + 0.01))`` over all pixels, as
in ``luxel validate``; the reference is the 65-bounce Tungsten render, so both curves
flatten at the same floor set by the depth-8 truncation.
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

import luxel
from luxel.film.filters import BoxFilter
from luxel.io.images import read_image
from luxel.scene.model import Scene
from luxel.tools.validate import default_assets, rel_mse

SCENE = "cornell-box-bitterli/scene_v3.xml"
REFERENCE = "cornell-box-bitterli/TungstenRender.exr"


def luxel_renderer(path: Path, n: int, max_depth: int, box: bool, accel: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = luxel.load(path)
    if box:
        scene = Scene(**{**scene.__dict__, "filter": BoxFilter(0.5)})

    def render(spp: int, seed: int) -> tuple[np.ndarray, float]:
        image = luxel.render(
            scene,
            spp=spp,
            resolution=(n, n),
            integrator="path",
            max_depth=max_depth,
            seed=seed,
            accel=accel,
        )
        return image.pixels.astype(np.float64), float(image.metadata["time"])

    return render


def mitsuba_renderer(path: Path, n: int, max_depth: int, variant: str, box: bool):
    from luxel.tools.peers import import_mitsuba

    mi = import_mitsuba(variant)
    if mi.variant() != variant:
        raise SystemExit(f"Mitsuba variant {variant} is not available here")
    if box:
        text = path.read_text()
        if '<rfilter type="tent" />' not in text:
            raise SystemExit(f"{path}: expected a tent rfilter to replace")
        mi.file_resolver().prepend(str(path.parent))
        text = text.replace('<rfilter type="tent" />', '<rfilter type="box" />')
        scene = mi.load_string(text, resx=n, resy=n, max_depth=max_depth)
    else:
        scene = mi.load_file(str(path), resx=n, resy=n, max_depth=max_depth)

    def render(spp: int, seed: int) -> tuple[np.ndarray, float]:
        mi.set_variant(variant)
        t0 = time.perf_counter()
        image = mi.render(scene, spp=spp, seed=seed)
        pixels = np.array(image)[..., :3].astype(np.float64)  # forces evaluation
        return pixels, time.perf_counter() - t0

    return render


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=64, help="spp of the ratio lines")
    parser.add_argument(
        "--sweep", default="4,16,64,256", help="comma-separated spp for the curves"
    )
    parser.add_argument("--resolution", type=int, default=256)
    parser.add_argument("--max-depth", type=int, default=8)
    parser.add_argument("--repeat", type=int, default=3, help="timings: best of N")
    parser.add_argument("--assets", type=Path, default=None)
    parser.add_argument("--plot", type=Path, default=None)
    parser.add_argument(
        "--filter",
        choices=("scene", "box"),
        default="scene",
        help="scene: the file's tent filter (luxel samples it by importance, Mitsuba "
        "splats); box: a one-pixel box in both, the same estimator",
    )
    args = parser.parse_args()

    assets = args.assets or default_assets()
    n = args.resolution
    ref = read_image(assets / REFERENCE).astype(np.float64)
    k = ref.shape[0] // n
    ref = ref.reshape(n, k, n, k, 3).mean(axis=(1, 3))
    box = args.filter == "box"
    renderers = {
        "luxel": luxel_renderer(assets / SCENE, n, args.max_depth, box, "embree"),
        "luxel-bvh": luxel_renderer(assets / SCENE, n, args.max_depth, box, "bvh"),
        "mitsuba-llvm": mitsuba_renderer(
            assets / SCENE, n, args.max_depth, "llvm_ad_rgb", box
        ),
        "mitsuba-scalar": mitsuba_renderer(
            assets / SCENE, n, args.max_depth, "scalar_rgb", box
        ),
    }
    sweep = sorted({int(s) for s in args.sweep.split(",")} | {args.spp})
    curves: dict[str, list[tuple[int, float, float]]] = {}
    for name, render in renderers.items():
        curves[name] = []
        for spp in sweep:
            render(spp, 0)  # warm: JIT, kernel caches, Mitsuba's own compilation
            best = np.inf
            errs = []
            for rep in range(args.repeat):
                pixels, seconds = render(spp, rep + 1)
                best = min(best, seconds)
                errs.append(rel_mse(pixels, ref))
            # One image's relMSE swings with its fireflies: the mean over the seeds.
            err = float(np.mean(errs))
            curves[name].append((spp, best, err))
            print(
                f"{name:15s} {n}x{n} {spp:4d} spp max_depth {args.max_depth}: "
                f"{best:7.3f} s  relMSE {err:.5f}  mean "
                + " ".join(f"{c:.4f}" for c in pixels.mean(axis=(0, 1)))
            )
    at = {name: next(c for c in cs if c[0] == args.spp) for name, cs in curves.items()}
    for peer in ("mitsuba-llvm", "mitsuba-scalar", "luxel-bvh"):
        ratio = at[peer][1] / at["luxel"][1]
        err = at["luxel"][2] / at[peer][2]
        print(
            f"ratio time {peer} / luxel at {args.spp} spp: {ratio:.3f}x "
            f"(luxel relMSE / {peer} relMSE: {err:.3f})"
        )
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4.2), dpi=120)
        # Distinct markers and line styles: curves that coincide stay visible.
        styles = {"luxel": "o-", "luxel-bvh": "x-", "mitsuba-llvm": "s--",
                  "mitsuba-scalar": "^:"}  # fmt: skip
        for name, cs in curves.items():
            t = [c[1] for c in cs]
            e = [c[2] for c in cs]
            ax.loglog(t, e, styles[name], label=name, markerfacecolor="none")
            for spp, ti, ei in cs:
                ax.annotate(str(spp), (ti, ei), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")  # fmt: skip
        ax.set_xlabel("render time (s), 2 threads")
        ax.set_ylabel("relMSE vs Tungsten reference")
        ax.set_title(
            f"Cornell box {n}x{n}, max depth {args.max_depth}, {args.filter} filter "
            "(labels: spp)"
        )
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        args.plot.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.plot)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
