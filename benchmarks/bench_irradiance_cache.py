"""Irradiance caching against path tracing: error against time, with and without the
cache's refinements.

Measures, against a converged ``path`` reference (cached in ``--out``):

Times are CPU seconds of this process (all render threads together; ``timed``), which
the other jobs of a shared machine disturb far less than wall time.

* **Cornell box, full and indirect only** (``min_depth = 3`` in both integrators): the
  relMSE and HDR-FLIP of ``path`` at growing sample counts and of ``irradiance_cache``
  (pre-pass included in its time), and the time ``path`` needs to reach each cache
  error (path's relMSE x time is constant, fitted on its curve): the speed-up factor;
* error with and without gradients at equal record counts (``gradient_limit`` off in
  both, so records and radii are identical and only the extrapolation differs), and
  with and without neighbour clamping (indirect only, where the cache's error shows);
* record count, time and error as ``a`` varies from 0.05 to 0.4 (plotted);
* with ``--veach``: ``../shared/assets/veach-ajar`` at a small size against
  unlimited-depth ``path``, with the adaptive gathers on (the default) and off.

relMSE = mean over pixels and channels of (x - ref)^2 / (ref^2 + 0.01). The reference is
itself a path render of ``--ref-spp`` samples, so every measured relMSE holds its noise
too; it is estimated as path's fitted constant / ref_spp and subtracted (the tables say
so). FLIP is NVIDIA's HDR-FLIP (``flip-evaluator``, in the ``peers`` extra), skipped
with a note when it is not installed.

Usage::

    python benchmarks/bench_irradiance_cache.py [--resolution 128] [--ref-spp 2048]
        [--veach] [--out docs/irradiance-cache]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import luxel
from luxel.scene.compile import compile_scene

try:
    import flip_evaluator
except ImportError:  # optional: the peers extra
    flip_evaluator = None

VEACH = Path(__file__).resolve().parents[1] / "../shared/assets/veach-ajar/scene-v4.pbrt"


def relmse(x: np.ndarray, ref: np.ndarray) -> float:
    return float(np.mean((x - ref) ** 2 / (ref**2 + 0.01)))


def flip(x: np.ndarray, ref: np.ndarray) -> float | None:
    if flip_evaluator is None:
        return None
    clean = [np.ascontiguousarray(np.clip(i, 0.0, None), np.float32) for i in (ref, x)]
    _, mean, _ = flip_evaluator.evaluate(clean[0], clean[1], "HDR", applyMagma=False)
    return float(mean)


def timed(scene, **kw) -> tuple[luxel.Image, float]:
    """The image and the CPU seconds the render took (all threads of this process):
    on a machine shared with other jobs, wall time measures their load as much as
    ours, while CPU time is what the render itself consumed."""
    t0 = time.process_time()
    image = luxel.render(scene, **kw)
    return image, time.process_time() - t0


def tonemap(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, None)
    return (np.clip(x / (1 + x), 0, 1) ** (1 / 2.2) * 255).astype(np.uint8)


class Study:
    """One scene and reference: path's error curve, then cache renders measured on it."""

    def __init__(self, name, scene, res, ref_spp, out: Path, min_depth: int = 1,
                 path_spp=(16, 64, 256, 1024)) -> None:  # fmt: skip
        self.name, self.scene, self.res, self.out = name, scene, res, out
        self.opts = {"min_depth": min_depth, "max_depth": -1}
        # Compiled once: the times are of rendering, not of building the BVH.
        self.data = compile_scene(scene)
        ref_file = out / f"reference_{name}_{res[0]}x{res[1]}_{ref_spp}.npy"
        if ref_file.exists():
            self.ref = np.load(ref_file)
        else:
            img, t = timed(scene, integrator="path", spp=ref_spp, resolution=res,
                           seed=12345, options=self.opts, compiled=self.data)  # fmt: skip
            self.ref = img.pixels.astype(np.float64)
            np.save(ref_file, self.ref)
            print(f"[{name}] reference: path {ref_spp} spp in {t:.1f} s")
        self.ref_spp = ref_spp
        # ---- path: error vs time -----------------------------------------------------
        raw = []
        for spp in path_spp:
            img, t = timed(scene, integrator="path", spp=spp, resolution=res, seed=1,
                           options=self.opts, compiled=self.data)  # fmt: skip
            raw.append((spp, t, relmse(img.pixels, self.ref), img.pixels))
        # measured(s) = C / s + C / ref_spp  =>  C = measured * s / (1 + s / ref_spp)
        c_spp = float(np.median([e * s / (1 + s / ref_spp) for s, _, e, _ in raw]))
        self.ref_noise = c_spp / ref_spp
        self.path = []
        for spp, t, e, pixels in raw:
            row = {"spp": spp, "time": t, "relmse": e - self.ref_noise,
                   "flip": flip(pixels, self.ref)}  # fmt: skip
            self.path.append(row)
            print(f"[{name}] path spp={spp:5d} {t:7.2f} s relMSE={row['relmse']:.6f} "
                  f"FLIP={row['flip']}")  # fmt: skip
        self.path_const = float(np.median([r["relmse"] * r["time"] for r in self.path]))
        self.path_per_spp = self.path[-1]["time"] / self.path[-1]["spp"]

    def cache(self, spp: int, options: dict | None = None, label: str = "") -> dict:
        options = {**self.opts, **(options or {})}
        img, t = timed(self.scene, integrator="irradiance_cache", spp=spp,
                       resolution=self.res, seed=1, options=options,
                       compiled=self.data)  # fmt: skip
        info = img.metadata["prepare"]
        err = relmse(img.pixels, self.ref) - self.ref_noise
        path_t = self.path_const / err if err > 0 else float("inf")
        rays = [g["rays_per_record"] for g in info.get("gather_rounds", [])]
        row = {
            "label": label, "options": options, "spp": spp, "time": t,
            "prepare_s": info["seconds"], "records": info["records"],
            "records_per_lookup": info["mean_records_per_lookup"], "relmse": err,
            "flip": flip(img.pixels, self.ref), "path_time_same_error": path_t,
            "speedup": path_t / t,
            "rays_per_record": float(np.mean(rays)) if rays else None,
            "mean_ratio": (img.pixels.mean(axis=(0, 1))
                           / self.ref.mean(axis=(0, 1))).tolist(),
        }  # fmt: skip
        row["pixels"] = img.pixels
        print(f"[{self.name}] ic {label or options} spp={spp:4d} {t:6.2f} s (prepare "
              f"{info['seconds']:.2f}) records={info['records']} relMSE={err:.6f} "
              f"FLIP={row['flip']} path needs {path_t:.2f} s: x{row['speedup']:.2f} "
              f"mean/ref {np.round(row['mean_ratio'], 3)}")  # fmt: skip
        return row


def strip(images: list[np.ndarray], path: Path, scale: int = 2) -> None:
    from PIL import Image

    tiles = np.concatenate([tonemap(i) for i in images], 1)
    im = Image.fromarray(tiles)
    im.resize((im.width * scale, im.height * scale), Image.NEAREST).save(path)


def public(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "pixels"} for r in rows]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=128)
    parser.add_argument("--ref-spp", type=int, default=2048)
    parser.add_argument("--out", type=Path, default=Path("docs/irradiance-cache"))
    parser.add_argument("--veach", action="store_true", help="also veach-ajar (slow)")
    parser.add_argument("--skip-sweeps", action="store_true")
    parser.add_argument(
        "--report",
        action="store_true",
        help="print the markdown tables of OUT/results.json and stop",
    )
    args = parser.parse_args()
    if args.report:
        print(markdown(json.loads((args.out / "results.json").read_text())))
        return
    args.out.mkdir(parents=True, exist_ok=True)
    scene = luxel.load()
    res = (args.resolution, args.resolution)
    results: dict = {"resolution": res, "ref_spp": args.ref_spp}
    # Warm-up (JIT compile / cache load), not timed.
    luxel.render(scene, integrator="path", spp=1, resolution=(16, 16))
    luxel.render(scene, integrator="irradiance_cache", spp=1, resolution=(32, 32))

    # ---- Cornell box: full, then indirect only ---------------------------------------
    for name, min_depth in (("cornell", 1), ("cornell_indirect", 3)):
        study = Study(name, scene, res, args.ref_spp, args.out, min_depth)
        rows = [study.cache(spp) for spp in (4, 16, 64, 256)]
        rows.append(study.cache(64, {"gather_error": 0.0}, "one round (512 rays)"))
        rows.append(study.cache(64, {"m": 8, "n": 16}, "8 x 16 rays"))
        results[name] = {"path": study.path, "ref_noise": study.ref_noise,
                         "irradiance_cache": public(rows)}  # fmt: skip
        # Equal time: path at the samples it renders in the cache's 16-spp time.
        ic = rows[1]
        spp_eq = max(1, int(round(ic["time"] / study.path_per_spp)))
        eq, _ = timed(scene, integrator="path", spp=spp_eq, resolution=res, seed=1,
                      options=study.opts, compiled=study.data)  # fmt: skip
        results[name]["equal_time"] = {
            "seconds": ic["time"], "path_spp": spp_eq,
            "path_relmse": relmse(eq.pixels, study.ref) - study.ref_noise,
            "path_flip": flip(eq.pixels, study.ref), "ic_relmse": ic["relmse"],
            "ic_flip": ic["flip"],
        }  # fmt: skip
        strip([study.ref, eq.pixels, ic["pixels"]], args.out / f"{name}_equal_time.png")
        print(f"[{name}] {name}_equal_time.png: reference | path {spp_eq} spp | "
              f"irradiance_cache 16 spp ({ic['time']:.2f} s each)")  # fmt: skip
        if name != "cornell_indirect" or args.skip_sweeps:
            continue
        # ---- Gradients at equal record counts; neighbour clamping -------------------
        ablation = []
        for label, options in (
            ("gradients", {"gradient_limit": False, "gradients": True}),
            ("no gradients", {"gradient_limit": False, "gradients": False}),
            ("neighbour clamp", {"neighbour_clamp": True}),
            ("no neighbour clamp", {"neighbour_clamp": False}),
        ):
            ablation.append(study.cache(256, options, label))
        results["ablation"] = public(ablation)
        strip([study.ref] + [r["pixels"] for r in ablation], args.out / "ablation.png")
        # ---- Accuracy sweep ----------------------------------------------------------
        sweep = [study.cache(64, {"a": a}, f"a={a}") for a in (0.05, 0.1, 0.15, 0.2,
                                                               0.3, 0.4)]  # fmt: skip
        results["a_sweep"] = public(sweep)
        plot_sweep(sweep, res, args.out / "a_sweep.png")

    # ---- veach-ajar --------------------------------------------------------------------
    if args.veach:
        if not VEACH.exists():
            print(f"veach-ajar skipped: {VEACH} not found")
        else:
            import warnings

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # its two missing textures
                veach = luxel.load(VEACH)
            study = Study("veach_ajar", veach, (96, 64), 1024, args.out, 1,
                          path_spp=(16, 64, 256))  # fmt: skip
            rows = [study.cache(16), study.cache(16, {"gather_error": 0.0}, "one round")]
            results["veach_ajar"] = {"path": study.path, "ref_noise": study.ref_noise,
                                     "irradiance_cache": public(rows)}  # fmt: skip
            strip([study.ref] + [r["pixels"] for r in rows],
                  args.out / "veach_ajar.png", scale=3)  # fmt: skip
    (args.out / "results.json").write_text(json.dumps(results, indent=1))
    print(markdown(results))


def markdown(results: dict) -> str:
    """The tables of docs/irradiance-cache.md, from ``results.json``."""

    def f(x, fmt="{:.5f}"):
        return "-" if x is None else fmt.format(x)

    lines = []
    for name in ("cornell", "cornell_indirect", "veach_ajar"):
        if name not in results:
            continue
        r = results[name]
        lines += [
            f"#### {name} (reference noise {r['ref_noise']:.6f} subtracted)",
            "",
            "| path spp | CPU (s) | relMSE | FLIP |",
            "|---:|---:|---:|---:|",
        ]
        for p in r["path"]:
            lines.append(f"| {p['spp']} | {p['time']:.2f} | {f(p['relmse'])} | "
                         f"{f(p['flip'], '{:.4f}')} |")  # fmt: skip
        lines += ["", "| irradiance_cache | spp | records | rays/record | pre-pass wall "
                  "(s) | CPU (s) | relMSE | FLIP | path needs CPU (s) | factor | "
                  "mean / ref |",
                  "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]  # fmt: skip
        for c in r["irradiance_cache"]:
            mean = " / ".join(f"{m:.3f}" for m in c["mean_ratio"])
            lines.append(
                f"| {c['label'] or 'defaults'} | {c['spp']} | {c['records']} | "
                f"{f(c['rays_per_record'], '{:.0f}')} | {c['prepare_s']:.2f} | "
                f"{c['time']:.2f} | {f(c['relmse'])} | {f(c['flip'], '{:.4f}')} | "
                f"{c['path_time_same_error']:.2f} | {c['speedup']:.2f}x | {mean} |"
            )
        if "equal_time" in r:
            e = r["equal_time"]
            lines += ["", f"Equal time ({e['seconds']:.2f} CPU s): path {e['path_spp']} "
                      "spp "
                      f"relMSE {e['path_relmse']:.5f} FLIP {f(e['path_flip'], '{:.4f}')}"
                      f"; irradiance_cache 16 spp relMSE {e['ic_relmse']:.5f} FLIP "
                      f"{f(e['ic_flip'], '{:.4f}')}."]  # fmt: skip
        lines.append("")
    for key, title in (("ablation", "ablation (indirect only, 256 spp)"),
                       ("a_sweep", "a (indirect only, 64 spp)")):  # fmt: skip
        if key not in results:
            continue
        lines += [
            f"| {title} | records | records/lookup | pre-pass wall (s) | CPU (s) | "
            "relMSE | FLIP |",
            "|---|---:|---:|---:|---:|---:|---:|",
        ]
        for c in results[key]:
            lines.append(f"| {c['label']} | {c['records']} | "
                         f"{c['records_per_lookup']:.1f} | {c['prepare_s']:.2f} | "
                         f"{c['time']:.2f} | {f(c['relmse'])} | "
                         f"{f(c['flip'], '{:.4f}')} |")  # fmt: skip
        lines.append("")
    return "\n".join(lines)


def plot_sweep(sweep: list[dict], res, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    a = [r["options"]["a"] for r in sweep]
    fig, ax = plt.subplots(1, 3, figsize=(12, 3.5))
    ax[0].plot(a, [r["records"] for r in sweep], "o-")
    ax[0].set_ylabel("records")
    ax[1].plot(a, [r["prepare_s"] for r in sweep], "o-", label="pre-pass")
    ax[1].plot(a, [r["time"] for r in sweep], "s-", label="total (64 spp)")
    ax[1].set_ylabel("seconds")
    ax[1].legend()
    ax[2].plot(a, [r["relmse"] for r in sweep], "o-")
    ax[2].set_ylabel("relMSE (indirect only)")
    for x in ax:
        x.set_xlabel("accuracy a")
    fig.suptitle(f"irradiance_cache, Cornell box indirect only, {res[0]}x{res[1]}, "
                 "2 threads")  # fmt: skip
    fig.tight_layout()
    fig.savefig(path, dpi=100)


if __name__ == "__main__":
    main()
