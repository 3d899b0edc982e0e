"""Equal-spp error of light selection (issue 16, item 3): luxel's ``power`` and ``bvh``
light samplers against Mitsuba 3, on the same Mitsuba 3 XML files.

Two scenes, written by this script into ``--out`` (default ``out/lights``, git-ignored):

``env_sphere``
    A small sphere light (r 0.1), a dim ``constant`` environment (0.05), a diffuse floor
    rectangle (40 x 40), a ``dielectric`` sphere and a rough gold (``roughconductor``, Au,
    alpha 0.2) sphere. Power-proportional selection gives the environment, whose
    "power" grows with the scene's bounding sphere, most of the light samples.
``many_lights``
    256 small emissive spheres (r 0.03, random colours and heights 0.2-1.2) over an
    8 x 8 floor with two diffuse spheres among them.

Both: 128 x 128, box filter (one pixel, the same estimator in both renderers), path
tracing to depth 8, independent sampler, 256 spp. luxel renders each with
``light_sampler="power"`` and ``"bvh"``; Mitsuba (``scalar_rgb`` or ``--variant``)
renders the same file. The reference is luxel with ``bvh`` at ``--ref-spp`` (4096),
cached as ``<scene>_ref.npy`` in ``--out``.

Printed per scene and renderer, averaged over ``--seeds`` pairs of seeds: relMSE against
the reference (``mean((x - ref)^2 /
(ref^2 + 0.01))``, as ``luxel validate``), over the whole image and over the floor
(pixels whose primary ray meets the floor over their whole footprint: luxel's
``normal`` integrator reads the floor's normal there), and the noise-only relMSE from
two seeds, ``mean((x1 - x2)^2 / 2 / (ref^2 + 0.01))``, which leaves out any systematic
difference between the renderers (Mitsuba's error against luxel's reference includes
it). Then the ratios luxel/Mitsuba (target <= 1 with ``bvh``).

Usage::

    python benchmarks/bench_light_sampling.py [--spp 256] [--ref-spp 4096]
        [--resolution 128] [--variant scalar_rgb] [--out out/lights] [--seeds 1]
"""

from __future__ import annotations

import argparse
import time
import warnings
from pathlib import Path

import numpy as np

import luxel
from luxel.tools.validate import rel_mse

HEADER = """<scene version="3.0.0">
  <integrator type="path"><integer name="max_depth" value="8"/></integrator>
  <sensor type="perspective">
    <float name="fov" value="{fov}"/>
    <transform name="to_world">
      <lookat origin="{eye}" target="{target}" up="0, 1, 0"/>
    </transform>
    <sampler type="independent"><integer name="sample_count" value="{spp}"/></sampler>
    <film type="hdrfilm">
      <integer name="width" value="{n}"/><integer name="height" value="{n}"/>
      <rfilter type="box"/>
    </film>
  </sensor>
  <shape type="rectangle">
    <transform name="to_world">
      <scale value="{floor}"/><rotate x="1" angle="-90"/>
    </transform>
    <bsdf type="diffuse"><rgb name="reflectance" value="0.6"/></bsdf>
  </shape>
"""


def _sphere(center, radius, inner: str) -> str:
    x, y, z = center
    return (
        f'  <shape type="sphere"><point name="center" x="{x:.6f}" y="{y:.6f}" '
        f'z="{z:.6f}"/><float name="radius" value="{radius}"/>{inner}</shape>\n'
    )


def _emitter(rgb) -> str:
    r, g, b = rgb
    value = f"{r:.4f}, {g:.4f}, {b:.4f}"
    return f'<emitter type="area"><rgb name="radiance" value="{value}"/></emitter>'


def env_sphere_xml(n: int, spp: int) -> str:
    # A floor 40 wide makes the scene's bounding sphere, and with it the environment's
    # selection power, large (the configuration of the issue).
    text = HEADER.format(fov=40, eye="0, 2.2, 5.5", target="0, 0.4, 0", spp=spp, n=n,
                         floor=20)  # fmt: skip
    text += '  <emitter type="constant"><rgb name="radiance" value="0.05"/></emitter>\n'
    text += _sphere((1.0, 2.0, 0.8), 0.1, _emitter((300.0, 300.0, 300.0)))
    text += _sphere((-0.7, 0.5, 0.0), 0.5, '<bsdf type="dielectric"/>')
    gold = (
        '<bsdf type="roughconductor"><string name="material" value="Au"/>'
        '<float name="alpha" value="0.2"/></bsdf>'
    )
    text += _sphere((0.7, 0.5, -0.3), 0.5, gold)
    return text + "</scene>\n"


def many_lights_xml(n: int, spp: int, count: int = 256) -> str:
    rng = np.random.default_rng(16)
    text = HEADER.format(fov=50, eye="0, 6, 6", target="0, 0, 0", spp=spp, n=n,
                         floor=4)  # fmt: skip
    for _ in range(count):
        c = (rng.uniform(-4, 4), rng.uniform(0.2, 1.2), rng.uniform(-4, 4))
        text += _sphere(c, 0.03, _emitter(rng.uniform(20.0, 200.0, 3)))
    diffuse = '<bsdf type="diffuse"><rgb name="reflectance" value="0.5"/></bsdf>'
    text += _sphere((-1.0, 0.6, 0.5), 0.6, diffuse)
    text += _sphere((1.2, 0.8, -0.8), 0.8, diffuse)
    return text + "</scene>\n"


def load(path: Path) -> luxel.Scene:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return luxel.load(path)


def luxel_render(
    scene, spp: int, seed: int, light_sampler: str
) -> tuple[np.ndarray, float]:
    image = luxel.render(scene, spp=spp, seed=seed, light_sampler=light_sampler)
    return image.pixels.astype(np.float64), float(image.metadata["time"])


def floor_mask(scene) -> np.ndarray:
    """Pixels whose whole footprint sees the floor (its normal +y, mapped 0.5 (n + 1))."""
    image = luxel.render(scene, spp=16, integrator="normal", seed=0).pixels
    return np.all(np.abs(image - np.array([0.5, 1.0, 0.5])) < 1e-4, axis=-1)


def mitsuba_renderer(path: Path, variant: str):
    from luxel.tools.peers import import_mitsuba

    mi = import_mitsuba(variant)
    scene = mi.load_file(str(path))

    def render(spp: int, seed: int) -> tuple[np.ndarray, float]:
        t0 = time.perf_counter()
        image = mi.render(scene, spp=spp, seed=seed)
        pixels = np.array(image)[..., :3].astype(np.float64)
        return pixels, time.perf_counter() - t0

    return render, mi.variant()


def _errors(render, pairs: int, ref, mask) -> tuple[float, float, float, float]:
    """relMSE (whole, floor) averaged over ``2 * pairs`` seeds, the noise of each pair
    of seeds averaged over the pairs, and the first render's time. One image's error
    swings with its fireflies: the mean over seeds is what settles a comparison."""
    whole, floor, noise, first = [], [], [], None
    for k in range(pairs):
        a, ta = render(2 * k + 1)
        b, _ = render(2 * k + 2)
        first = ta if first is None else first
        for x in (a, b):
            whole.append(rel_mse(x, ref))
            floor.append(rel_mse(x[mask], ref[mask]))
        noise.append(float(np.mean((a - b) ** 2 / 2.0 / (ref * ref + 0.01))))
    return float(np.mean(whole)), float(np.mean(floor)), float(np.mean(noise)), first


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--ref-spp", type=int, default=4096)
    parser.add_argument("--resolution", type=int, default=128)
    parser.add_argument("--variant", default="scalar_rgb", help="Mitsuba variant")
    parser.add_argument("--out", type=Path, default=Path("out/lights"))
    parser.add_argument("--no-mitsuba", action="store_true")
    parser.add_argument(
        "--seeds", type=int, default=1, help="pairs of seeds each error is averaged over"
    )
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    n, spp = args.resolution, args.spp
    scenes = {
        "env_sphere": env_sphere_xml(n, spp),
        "many_lights": many_lights_xml(n, spp),
    }
    rows = []
    for name, xml in scenes.items():
        path = args.out / f"{name}.xml"
        path.write_text(xml)
        scene = load(path)
        ref_path = args.out / f"{name}_ref_{n}_{args.ref_spp}.npy"
        if ref_path.exists():
            ref = np.load(ref_path)
        else:
            ref, t = luxel_render(scene, args.ref_spp, 1000, "bvh")
            np.save(ref_path, ref)
            print(f"{name}: reference {args.ref_spp} spp in {t:.1f} s")
        mask = floor_mask(scene)
        results = {}
        for sampler in ("power", "bvh"):
            results[f"luxel-{sampler}"] = _errors(
                lambda seed, sc=scene, ls=sampler: luxel_render(sc, spp, seed, ls),
                args.seeds, ref, mask,
            )  # fmt: skip
        if not args.no_mitsuba:
            try:
                render, variant = mitsuba_renderer(path, args.variant)
            except Exception as err:  # noqa: BLE001 - report and go on without it
                print(f"{name}: Mitsuba unavailable ({err})")
            else:
                results[f"mitsuba-{variant}"] = _errors(
                    lambda seed, r=render: r(spp, seed), args.seeds, ref, mask
                )
        for key, (whole, floor, noise, t) in results.items():
            rows.append((name, key, whole, floor, noise, t))
        mits = [k for k in results if k.startswith("mitsuba")]
        if mits:
            m = results[mits[0]]
            for sampler in ("power", "bvh"):
                r = results[f"luxel-{sampler}"]
                rows.append((name, f"ratio luxel-{sampler}/mitsuba", r[0] / m[0],
                             r[1] / m[1], r[2] / m[2], np.nan))  # fmt: skip
    print(f"\n{spp} spp, {n}x{n}, path depth 8, reference luxel bvh {args.ref_spp} spp, "
          f"errors averaged over {2 * args.seeds} seeds")  # fmt: skip
    print(f"{'scene':12s} {'renderer':30s} {'relMSE':>10s} {'floor':>10s} "
          f"{'noise':>10s} {'time s':>8s}")  # fmt: skip
    for name, key, whole, floor, noise, t in rows:
        print(f"{name:12s} {key:30s} {whole:10.4g} {floor:10.4g} {noise:10.4g} {t:8.2f}")


if __name__ == "__main__":
    main()
