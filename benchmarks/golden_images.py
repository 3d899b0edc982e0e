"""Golden images: SHA-256 digests of the float32 pixels of a fixed set of renders.

A refactoring that is meant to change nothing for users must leave every digest as it
was, bit for bit. Record them before moving code, check them after::

    python benchmarks/golden_images.py --write docs/golden-images.json
    python benchmarks/golden_images.py --check docs/golden-images.json

The digests are those of one machine. Recorded on one 2-core VM and checked on another
(an AMD EPYC), 16 of the 21 differed with the code unchanged; the 5 that agreed
(albedo, normal, ao, ao-stratified, randomwalk of the default scene) depend on a hit
only through which surface it is or whether a ray is blocked, the others on where the
hit lies. The likely cause is Embree, which picks its traversal kernels for the CPU
(AVX-512, AVX2, ...) and whose float32 hits then differ in the last bits. Check on the
machine that recorded them, or record before and check after on the same one.

The set: the default scene with every registered integrator, the Bitterli Cornell box
from its pbrt-v4 and Mitsuba 3 files, veach-mis, a bump-mapped scene (height map,
derivative-map method and a normal-mapped glTF asset), a textured glTF asset, an
irradiance-cache render and a 2-worker cluster render. Renders are small (the digests
check identity, not quality); the third-party scenes are read from ``../shared/assets``
and skipped, with the reason, where that is absent.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import luxel

ASSETS = Path(__file__).resolve().parents[2] / "shared" / "assets"
RES = (40, 32)


def _digest(image: luxel.Image) -> str:
    pixels = np.ascontiguousarray(image.pixels, dtype=np.float32)
    return hashlib.sha256(pixels.tobytes()).hexdigest()


def _asset(*parts: str) -> Path:
    path = ASSETS.joinpath(*parts)
    if not path.exists():
        raise FileNotFoundError(f"asset missing: {path}")
    return path


def _bump_scene(tmp: Path) -> luxel.Scene:
    height = _asset("heightmap-materialx-plain", "plain_heightmap.png")
    glb = _asset(
        "gltf-NormalTangentMirrorTest", "glTF-Binary", "NormalTangentMirrorTest.glb"
    )
    text = f"""
[camera]
eye = [0.0, 1.2, 5.0]
look_at = [0.0, 0.4, 0.0]
fov = 40
[film]
resolution = [{RES[0]}, {RES[1]}]
[sampler]
type = "sobol"
spp = 8
[integrator]
type = "path"
max_depth = 5
[materials.ground]
type = "diffuse"
reflectance = 0.6
bump = "{height.as_posix()}"
bump_scale = 0.05
bump_filter = "bicubic"
bump_uv_scale = [3, 3]
[materials.ball]
type = "blinn_phong"
diffuse = [0.2, 0.3, 0.6]
specular = 0.2
exponent = 64
bump = "{height.as_posix()}"
bump_scale = 0.02
[[shapes]]
type = "rectangle"
material = "ground"
transform = [{{ rotate = [1, 0, 0], angle = -90 }}, {{ scale = 4 }}]
[[shapes]]
type = "sphere"
material = "ball"
center = [-1.0, 0.7, 0.0]
radius = 0.7
[[shapes]]
type = "mesh"
file = "{glb.as_posix()}"
transform = [{{ scale = 0.6 }}, {{ translate = [1.0, 0.7, 0.5] }}]
[[lights]]
type = "point"
position = [2.0, 4.0, 3.0]
intensity = 30
[[lights]]
type = "constant"
radiance = 0.2
"""
    path = tmp / "bump.toml"
    path.write_text(text)
    return luxel.load(path)


def _gltf_scene(tmp: Path) -> luxel.Scene:
    glb = _asset("gltf-TextureCoordinateTest", "glTF-Binary", "TextureCoordinateTest.glb")
    text = f"""
[camera]
eye = [0.0, 0.0, 4.0]
look_at = [0.0, 0.0, 0.0]
fov = 45
[film]
resolution = [{RES[0]}, {RES[1]}]
[sampler]
type = "independent"
spp = 8
[integrator]
type = "path"
max_depth = 4
[[shapes]]
type = "mesh"
file = "{glb.as_posix()}"
[[lights]]
type = "constant"
radiance = 1.0
"""
    path = tmp / "gltf.toml"
    path.write_text(text)
    return luxel.load(path)


def cases(tmp: Path) -> dict[str, Callable[[], luxel.Image]]:
    """Name -> a function that renders that golden image."""
    from luxel.integrators import INTEGRATORS

    default = luxel.load()
    out: dict[str, Callable[[], luxel.Image]] = {}
    for name in INTEGRATORS:
        spp = 4 if name == "irradiance_cache" else 8

        def run(name=name, spp=spp):
            return luxel.render(default, integrator=name, spp=spp, resolution=RES, seed=3)

        out[f"default/{name}"] = run
    out["default/path-sobol-gaussian"] = lambda: luxel.render(
        default, spp=16, sampler="sobol", resolution=RES, seed=5, max_depth=6
    )
    out["default/ao-stratified"] = lambda: luxel.render(
        default, integrator="ao", spp=16, resolution=RES,
        options={"sampling": "stratified", "samples": 4},
    )  # fmt: skip
    out["default/irradiance_cache-gather1"] = lambda: luxel.render(
        default, integrator="irradiance_cache", spp=4, resolution=RES,
        options={"max_bounces": 1},
    )  # fmt: skip
    out["cornell-pbrt"] = lambda: luxel.render(
        luxel.load(_asset("cornell-box-bitterli", "scene-v4.pbrt")), spp=8,
        resolution=RES, max_depth=8,
    )  # fmt: skip
    out["cornell-mitsuba"] = lambda: luxel.render(
        luxel.load(_asset("cornell-box-bitterli", "scene_v3.xml")), spp=8,
        resolution=RES, max_depth=8,
    )  # fmt: skip
    out["veach-mis"] = lambda: luxel.render(
        luxel.load(_asset("veach-mis", "scene-v4.pbrt")), spp=8, resolution=RES
    )
    out["veach-ajar"] = lambda: luxel.render(
        luxel.load(_asset("veach-ajar", "scene-v4.pbrt")), spp=4, resolution=RES,
        max_depth=6,
    )  # fmt: skip
    for name in ("path", "direct", "normal", "irradiance_cache"):
        out[f"bump/{name}"] = lambda name=name: luxel.render(
            _bump_scene(tmp), integrator=name, spp=4 if name == "irradiance_cache" else 8
        )
    out["gltf/path"] = lambda: luxel.render(_gltf_scene(tmp))
    out["cluster-2-workers"] = lambda: luxel.render(
        default, spp=16, resolution=RES, workers=2, seed=7
    )
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    group = parser.add_mutually_exclusive_group(required=True)
    group.add_argument("--write", type=Path, help="record the digests in this JSON file")
    group.add_argument("--check", type=Path, help="compare with the digests in this file")
    parser.add_argument("--only", help="render only the cases whose name contains this")
    args = parser.parse_args(argv)
    expected = json.loads(args.check.read_text()) if args.check else {}
    got: dict[str, str] = {}
    failed = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name, run in cases(Path(tmp)).items():
            if args.only and args.only not in name:
                continue
            t0 = time.perf_counter()
            try:
                digest = _digest(run())
            except FileNotFoundError as err:
                print(f"{name:40s} skipped ({err})")
                continue
            got[name] = digest
            status = ""
            if args.check:
                want = expected.get(name)
                status = "same" if want == digest else f"DIFFERS (was {want})"
                failed += want != digest
            print(f"{name:40s} {digest[:16]} {time.perf_counter() - t0:6.1f} s {status}")
    if args.write:
        old = json.loads(args.write.read_text()) if args.write.exists() else {}
        args.write.write_text(json.dumps({**old, **got}, indent=2, sort_keys=True) + "\n")
    if args.check:
        print(f"{len(got) - failed} same, {failed} differ")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
