"""Per-region image means against a reference: where a render and a reference differ.

An image mean hides where a difference comes from; the ratio of means over a few named
regions (the backdrop, the floor, each plate's highlights) tells a wrong light from a
wrong material or a missing bounce. This is how ``docs/validation.md`` found what the
published veach-mis and veach-ajar files lost. Regions are fractions of the image, so
any resolution with the reference's aspect works.

Usage::

    python benchmarks/region_ratios.py "veach-mis (as rendered)" --width 320 --spp 256
    python benchmarks/region_ratios.py "veach-mis (pbrt-v4)" --image other.exr

The first argument names a scene of ``luxel validate`` (its adjustment included);
``--image`` compares an existing render (e.g. from ``mitsuba_from_luxel.py``) instead of
rendering with luxel.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path

import numpy as np

import luxel
from luxel.io.images import read_image
from luxel.tools.validate import SCENES, default_assets

#: (y0, y1, x0, x1) as fractions of the image height and width.
REGIONS = {
    "veach-mis": {
        "backdrop, middle": (0.056, 0.167, 0.391, 0.453),
        "backdrop, left": (0.056, 0.167, 0.016, 0.078),
        "floor, left": (0.833, 0.944, 0.008, 0.094),
        "floor, right": (0.833, 0.944, 0.922, 0.992),
        "plate 1, small light": (0.403, 0.472, 0.336, 0.383),
        "plate 1, middle light": (0.389, 0.486, 0.469, 0.531),
        "plate 1, large light": (0.364, 0.500, 0.594, 0.703),
        "plate 2, small light": (0.528, 0.625, 0.328, 0.391),
        "plate 3": (0.667, 0.736, 0.234, 0.781),
        "plate 4": (0.819, 0.903, 0.156, 0.844),
        "whole image": (0.0, 1.0, 0.0, 1.0),
    },
    "veach-ajar": {
        "wall, left": (0.056, 0.333, 0.031, 0.250),
        "wall, middle": (0.444, 0.667, 0.125, 0.250),
        "wall, right (lit)": (0.056, 0.139, 0.688, 0.938),
        "painting": (0.211, 0.400, 0.306, 0.538),
        "door": (0.222, 0.778, 0.688, 0.859),
        "floor, left": (0.844, 0.989, 0.0, 0.156),
        "floor, right": (0.833, 0.989, 0.719, 1.0),
        "table top": (0.678, 0.750, 0.188, 0.688),
        "teapots": (0.556, 0.694, 0.250, 0.609),
        "whole image": (0.0, 1.0, 0.0, 1.0),
    },
}


def downsample(image: np.ndarray, height: int, width: int) -> np.ndarray:
    h, w = image.shape[:2]
    k = w // width
    if k * width != w or k * height != h:
        raise SystemExit(f"reference {w}x{h} is not a multiple of {width}x{height}")
    return image.reshape(height, k, width, k, 3).mean(axis=(1, 3))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene", help="a scene name of luxel validate")
    parser.add_argument("--width", type=int, default=320)
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--image", type=Path, default=None, help="compare this EXR")
    parser.add_argument("--assets", type=Path, default=None)
    args = parser.parse_args()
    entry = next((s for s in SCENES if s.name == args.scene), None)
    if entry is None:
        raise SystemExit(
            f"unknown scene {args.scene!r}; known: " + ", ".join(s.name for s in SCENES)
        )
    assets = args.assets or default_assets()
    family = entry.scene.split("/")[0]
    if family not in REGIONS:
        raise SystemExit(f"no regions defined for {family}")
    ref_full = read_image(assets / entry.reference).astype(np.float64)
    if args.image is not None:
        image = read_image(args.image).astype(np.float64)
        what = str(args.image)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scene = luxel.load(assets / entry.scene)
        if entry.adjust is not None:
            entry.adjust(scene)
        h0, w0 = ref_full.shape[:2]
        size = (args.width, round(args.width * h0 / w0))
        result = luxel.render(scene, spp=args.spp, resolution=size, seed=args.seed)
        image = result.pixels.astype(np.float64)
        what = f"luxel, {size[0]}x{size[1]}, {args.spp} spp, seed {args.seed}"
    h, w = image.shape[:2]
    ref = downsample(ref_full, h, w)
    print(f"{entry.name}: {what} against {entry.reference}")
    print(f"{'region':24s} {'reference R':>12s} {'image R':>10s}   ratio R / G / B")
    for name, (y0, y1, x0, x1) in REGIONS[family].items():
        ys = slice(round(y0 * h), max(round(y1 * h), round(y0 * h) + 1))
        xs = slice(round(x0 * w), max(round(x1 * w), round(x0 * w) + 1))
        r = ref[ys, xs].mean(axis=(0, 1))
        m = image[ys, xs].mean(axis=(0, 1))
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = m / r
        print(
            f"{name:24s} {r[0]:12.4f} {m[0]:10.4f}   "
            + " / ".join(f"{c:.3f}" for c in ratio)
        )


if __name__ == "__main__":
    main()
