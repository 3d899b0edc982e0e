"""Path tracing on large scenes against Mitsuba 3 ``llvm_ad_rgb``, at equal error.

Issue 16's second target beyond the Cornell box, two scenes both renderers are given:

* ``mesh-env``: the 1.3M-triangle displaced icosphere of ``bench_bvh.py`` (level 8),
  diffuse reflectance 0.6, under a constant environment of radiance 1, seen from
  ``(0, 0, 3.2)`` with a 40 degree field of view;
* ``veach-ajar``: ``../shared/assets/veach-ajar/scene-v4.pbrt`` through luxel's pbrt-v4
  importer, handed to Mitsuba by ``mitsuba_from_luxel.to_mitsuba`` (the same meshes,
  materials and light as luxel reads them), a glossy interior lit indirectly.

Both render with a one-pixel box filter (the same estimator in both, as
``bench_vs_mitsuba.py --filter box``) and the scene's path depth. Each renderer renders
once to warm up (compile), then twice, with seeds 1 and 2. Printed per scene and
renderer: the best of the two times, the image mean, and the *noise*
``mean((a - b)^2 / 2 / (m^2 + 0.01))`` of the pair (``m`` their mean), an estimate of the
variance of one render that no systematic difference between the renderers enters.
Variance falls as 1/spp, so the time a renderer needs to reach a given noise is
proportional to ``time x noise``, and the equal-error speed ratio is

    mitsuba-llvm (time x noise) / luxel (time x noise)    (target >= 1.0)

which is what the Cornell-box table's "Mitsuba-llvm time / luxel time at equal error"
measures. Needs ``pip install "luxel[peers]"`` and the shared assets.

Usage::

    python benchmarks/bench_large_scenes.py [--scenes mesh-env,veach-ajar]
        [--spp 16] [--width 256] [--level 8]
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import luxel
from luxel.film.filters import BoxFilter
from luxel.scene.compile import compile_scene
from luxel.scene.model import Scene, Shape
from luxel.shapes.mesh import TriangleMesh
from luxel.tools.peers import import_mitsuba

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_bvh import icosphere  # noqa: E402
from mitsuba_from_luxel import to_mitsuba  # noqa: E402

AJAR = HERE.parent.parent / "shared" / "assets" / "veach-ajar" / "scene-v4.pbrt"


def noise(a: np.ndarray, b: np.ndarray) -> float:
    m = 0.5 * (a + b)
    return float(np.mean((a - b) ** 2 / 2.0 / (m * m + 0.01)))


def mesh_env(level: int, width: int) -> tuple[Scene, dict]:
    """The icosphere under a constant sky, as a luxel scene and a Mitsuba dict."""
    tris = icosphere(level)
    n = tris.shape[0]
    positions = tris.reshape(-1, 3)
    indices = np.arange(3 * n).reshape(n, 3)
    scene = luxel.scene_from_dict({
        "camera": {"eye": [0, 0, 3.2], "look_at": [0, 0, 0], "up": [0, 1, 0],
                   "fov": 40},
        "film": {"resolution": [width, width], "filter": {"type": "box",
                                                          "radius": 0.5}},
        "materials": {"grey": {"type": "diffuse", "reflectance": 0.6}},
        "lights": [{"type": "constant", "radiance": 1.0}],
        "shapes": [],
        "integrator": {"type": "path", "max_depth": 8},
    })  # fmt: skip
    mesh = TriangleMesh(positions=positions, indices=indices)
    scene.shapes.append(Shape(name="icosphere", material="grey", mesh=mesh))
    return scene, {"positions": positions, "indices": indices}


def mitsuba_mesh_env(mi, mesh: dict, width: int, spp: int):
    props = mi.Properties()
    props["bsdf"] = mi.load_dict(
        {"type": "twosided",
         "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": 0.6}}}
    )  # fmt: skip
    m = mi.Mesh("icosphere", mesh["positions"].shape[0], mesh["indices"].shape[0],
                props=props)  # fmt: skip
    params = mi.traverse(m)
    params["vertex_positions"] = mesh["positions"].astype(np.float32).ravel()
    params["faces"] = mesh["indices"].astype(np.uint32).ravel()
    params.update()
    to_world = mi.ScalarTransform4f().look_at(
        origin=[0, 0, 3.2], target=[0, 0, 0], up=[0, 1, 0]
    )
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "path", "max_depth": 8},
        "sensor": {
            "type": "perspective", "fov": 40.0, "fov_axis": "y", "to_world": to_world,
            "film": {"type": "hdrfilm", "width": width, "height": width,
                     "rfilter": {"type": "box"}},
            "sampler": {"type": "independent", "sample_count": spp},
        },
        "sky": {"type": "constant", "radiance": {"type": "rgb", "value": 1.0}},
        "icosphere": m,
    })  # fmt: skip


def timed(render) -> tuple[float, list[np.ndarray]]:
    render(1)  # warm-up: compile
    images, times = [], []
    for seed in (1, 2):
        t0 = time.perf_counter()
        images.append(render(seed))
        times.append(time.perf_counter() - t0)
    return min(times), images


def report(name: str, rows: dict[str, tuple[float, list[np.ndarray]]]) -> None:
    cost = {}
    for who, (t, (a, b)) in rows.items():
        nz = noise(a, b)
        cost[who] = t * nz
        mean = " ".join(f"{c:.4f}" for c in (0.5 * (a + b)).mean(axis=(0, 1)))
        print(f"{name:10s} {who:13s} time {t:7.3f} s  noise {nz:.5f}  mean {mean}")
    lx, mi = cost["luxel"], cost["mitsuba-llvm"]
    print(f"{name:10s} ratio mitsuba-llvm / luxel (time x noise): {mi / lx:.3f} "
          f"(time alone {rows['mitsuba-llvm'][0] / rows['luxel'][0]:.3f})")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", default="mesh-env,veach-ajar")
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--level", type=int, default=8, help="icosphere subdivision")
    args = parser.parse_args()
    mi = import_mitsuba("llvm_ad_rgb")
    if mi.variant() != "llvm_ad_rgb":
        raise SystemExit("Mitsuba's llvm_ad_rgb variant is not available here")
    spp, width = args.spp, args.width
    for name in args.scenes.split(","):
        if name == "mesh-env":
            scene, mesh = mesh_env(args.level, width)
            msc = mitsuba_mesh_env(mi, mesh, width, spp)
            print(f"mesh-env: {mesh['indices'].shape[0]} triangles, {width}x{width}, "
                  f"{spp} spp, max depth 8")  # fmt: skip
        elif name == "veach-ajar":
            if not AJAR.exists():
                print(f"veach-ajar: skipped, {AJAR} is absent")
                continue
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                scene = luxel.load(AJAR)
            scene = Scene(**{**scene.__dict__, "filter": BoxFilter(0.5)})
            w0, h0 = scene.camera.resolution
            height = round(width * h0 / w0)
            camera = scene.camera.with_resolution((width, height))
            scene = Scene(**{**scene.__dict__, "camera": camera})
            msc = to_mitsuba(scene, mi, "ggx", width, height, spp, rfilter="box")
            depth = scene.settings.integrator_options.get("max_depth", -1)
            print(f"veach-ajar: {width}x{height}, {spp} spp, max depth {depth}")
        else:
            raise SystemExit(f"unknown scene {name!r}")
        compiled = compile_scene(scene)

        def lx(seed, scene=scene, compiled=compiled):
            img = luxel.render(scene, spp=spp, seed=seed, compiled=compiled)
            return np.asarray(img.pixels, np.float64)

        def mt(seed, msc=msc):
            return np.array(mi.render(msc, spp=spp, seed=seed), np.float64)[..., :3]

        report(name, {"luxel": timed(lx), "mitsuba-llvm": timed(mt)})


if __name__ == "__main__":
    main()
