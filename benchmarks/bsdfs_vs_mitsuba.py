"""Each Mitsuba 3 BSDF luxel reads, rendered by luxel and by Mitsuba 3 from one XML file.

For every entry of :data:`BSDFS` the script writes ``luxel.tools.peers.bsdf_scene`` (the
BSDF on a sphere over a checkerboard floor, a small area light and a constant
environment) to ``--out``, renders it ``--seeds`` times with each renderer and prints
:class:`luxel.tools.peers.Agreement`: the squared difference of the two mean images
over what their noise alone gives (about 1 when they agree) and the ratio of the image
means with its standard error. The mean images go to ``--out`` as EXR. Needs the
``peers`` extra (``pip install "luxel[peers]"``).

Usage::

    python benchmarks/bsdfs_vs_mitsuba.py [--spp 256] [--seeds 4] [--resolution 64]
        [--filter rough] [--out out/bsdfs]
"""

from __future__ import annotations

import argparse
import platform
from pathlib import Path

import numpy as np

from luxel.io.images import write_image
from luxel.tools.peers import bsdf_scene, mitsuba_agreement

#: name -> the <bsdf> element, as a published Mitsuba 3 scene would write it.
BSDFS: dict[str, str] = {
    "diffuse": (
        '<bsdf type="diffuse"><rgb name="reflectance" value="0.7, 0.4, 0.2"/></bsdf>'
    ),
    "dielectric": '<bsdf type="dielectric"/>',
    "thindielectric": (
        '<bsdf type="thindielectric"><rgb name="specular_transmittance" '
        'value="0.9, 0.7, 0.5"/></bsdf>'
    ),
    "roughdielectric-beckmann-0.1": '<bsdf type="roughdielectric"/>',
    "roughdielectric-ggx-0.3": (
        '<bsdf type="roughdielectric"><string name="distribution" value="ggx"/>'
        '<float name="alpha" value="0.3"/><float name="int_ior" value="1.33"/></bsdf>'
    ),
    "roughdielectric-ggx-aniso": (
        '<bsdf type="roughdielectric"><string name="distribution" value="ggx"/>'
        '<float name="alpha_u" value="0.35"/><float name="alpha_v" value="0.05"/></bsdf>'
    ),
    "plastic": (
        '<bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.6, 0.2, 0.1"/>'
        "</bsdf>"
    ),
    "plastic-nonlinear": (
        '<bsdf type="plastic"><rgb name="diffuse_reflectance" value="0.6, 0.2, 0.1"/>'
        '<boolean name="nonlinear" value="true"/><float name="int_ior" value="1.7"/>'
        "</bsdf>"
    ),
    "blendbsdf": (
        '<bsdf type="blendbsdf"><float name="weight" value="0.3"/>'
        '<bsdf type="diffuse"><rgb name="reflectance" value="0.2, 0.6, 0.2"/></bsdf>'
        '<bsdf type="roughconductor"><float name="alpha" value="0.15"/>'
        '<string name="material" value="Cu"/></bsdf></bsdf>'
    ),
    "roughconductor-ggx-0.2": (
        '<bsdf type="roughconductor"><string name="material" value="Au"/>'
        '<string name="distribution" value="ggx"/><float name="alpha" value="0.2"/>'
        "</bsdf>"
    ),
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--seeds", type=int, default=4)
    ap.add_argument("--resolution", type=int, default=64)
    ap.add_argument("--variant", default="scalar_rgb", help="Mitsuba variant")
    ap.add_argument("--filter", default="", help="only BSDFs whose name contains this")
    ap.add_argument("--out", type=Path, default=Path("out/bsdfs"))
    args = ap.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    print(f"{platform.processor() or platform.machine()}, {args.resolution}^2, "
          f"{args.spp} spp x {args.seeds} seeds, Mitsuba {args.variant}")  # fmt: skip
    print(f"{'bsdf':30s} {'diff/noise':>10s} {'mean l/m':>9s} {'+-':>7s} "
          f"{'luxel s':>8s} {'mitsuba s':>9s}")  # fmt: skip
    for name, bsdf in BSDFS.items():
        if args.filter not in name:
            continue
        path = args.out / f"{name}.xml"
        path.write_text(bsdf_scene(bsdf, resolution=args.resolution))
        a = mitsuba_agreement(path, spp=args.spp, seeds=args.seeds, variant=args.variant)
        write_image(args.out / f"{name}-luxel.exr", a.luxel.astype(np.float32))
        write_image(args.out / f"{name}-mitsuba.exr", a.mitsuba.astype(np.float32))
        print(f"{name:30s} {a.ratio:10.3f} {a.mean_ratio:9.4f} {a.mean_ratio_err:7.4f} "
              f"{a.luxel_seconds:8.2f} {a.mitsuba_seconds:9.2f}")  # fmt: skip


if __name__ == "__main__":
    main()
