"""Peak memory of loading and rendering a scene with one large 8-bit RGB PNG texture.

The issue's target: an 8192 x 8192 8-bit PNG (201 MB decoded, 3 bytes a texel) costs
at most about twice its decoded size. This script writes, into a temporary folder,

* an 8192 x 8192 RGB PNG of uniform noise from a seeded generator (incompressible, so
  the file is as large as its pixels and the decoder has nothing to shortcut), and
* a native TOML scene: a textured rectangle filling the view under a constant
  environment, and the same scene with a plain grey material (the baseline),

then runs ``luxel render`` (32x32, 1 spp, ``--no-exr -q``) three times, each in a fresh
process: a warm-up that fills the kernel cache (not measured), the baseline and the
textured scene. Each render runs under a small measuring process that prints
``resource.getrusage(RUSAGE_CHILDREN).ru_maxrss``: the peak resident set of that render
alone (the measurer's only child). It prints both peaks, the textured peak above the
baseline, and that as a multiple of the decoded size.

``--large`` adds the issue's other kind of file: a 13000 x 13000 PNG of half a megabyte
(horizontal bands of 7 colours, which deflate reduces ~1000-fold; 169 M pixels, 507 MB
decoded), the kind luxel's float decode ran out of memory on.

The script uses only ``python -m luxel render`` and the scene format, so it measures
older code too: run it with ``PYTHONPATH`` at another checkout's ``src``.

Usage::

    python benchmarks/bench_texture_memory.py [--size 8192] [--large] [--keep DIR]
"""

from __future__ import annotations

import argparse
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

# Runs the command in argv and prints its peak RSS (KiB on Linux) on the last line.
MEASURE = (
    "import resource, subprocess, sys\n"
    "r = subprocess.run(sys.argv[1:])\n"
    "print(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)\n"
    "sys.exit(r.returncode)\n"
)

SCENE = """\
[camera]
eye = [0, 0, 2.5]
look_at = [0, 0, 0]
fov = 45

[film]
resolution = [32, 32]

[sampler]
spp = 1

[materials.quad]
type = "diffuse"
{material}

[[shapes]]
type = "rectangle"
material = "quad"

[[lights]]
type = "constant"
radiance = 1
"""


def write_noise_png(path: Path, size: int) -> None:
    rng = np.random.default_rng(0)
    pixels = rng.integers(0, 256, (size, size, 3), dtype=np.uint8)
    Image.fromarray(pixels, "RGB").save(path, compress_level=1)


def write_banded_png(path: Path, size: int) -> None:
    colours = np.array(
        [[200, 40, 40], [40, 200, 40], [40, 40, 200], [220, 220, 60], [60, 220, 220],
         [220, 60, 220], [128, 128, 128]], np.uint8,
    )  # fmt: skip
    rows = colours[(np.arange(size) // 97) % len(colours)]
    pixels = np.broadcast_to(rows[:, None, :], (size, size, 3))
    Image.fromarray(np.ascontiguousarray(pixels), "RGB").save(path, compress_level=9)


def peak_kib(scene: Path, out: Path) -> tuple[int, float]:
    """Peak RSS (KiB) and wall time of one ``luxel render`` of ``scene``."""
    cmd = [sys.executable, "-m", "luxel", "render", str(scene), "--resolution", "32x32",
           "--spp", "1", "-o", str(out), "--no-exr", "-q"]  # fmt: skip
    t0 = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", MEASURE, *cmd], capture_output=True, text=True
    )
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"render of {scene.name} failed:\n{proc.stderr}")
    return int(proc.stdout.strip().splitlines()[-1]), dt


def measure(folder: Path, png: Path, label: str) -> None:
    textured = folder / f"{png.stem}.toml"
    textured.write_text(SCENE.format(material=f'texture = "{png.name}"'))
    plain = folder / "plain.toml"
    plain.write_text(SCENE.format(material="reflectance = 0.5"))
    with png.open("rb") as f:
        w, h = struct.unpack(">II", f.read(24)[16:24])  # IHDR, without Pillow
    decoded = w * h * 3
    peak_kib(plain, folder / "warm.png")  # fills the kernel cache
    base, t_base = peak_kib(plain, folder / "plain.png")
    peak, t_tex = peak_kib(textured, folder / "textured.png")
    above = (peak - base) * 1024
    print(f"{label}: {w} x {h} PNG, file {png.stat().st_size / 1e6:.1f} MB, decoded "
          f"{decoded / 1e6:.1f} MB")  # fmt: skip
    print(f"  baseline render peak RSS  {base / 1024:8.1f} MiB  ({t_base:.2f} s)")
    print(f"  textured render peak RSS  {peak / 1024:8.1f} MiB  ({t_tex:.2f} s)")
    print(f"  above the baseline        {above / 1e6:8.1f} MB = "
          f"{above / decoded:.2f} x the decoded size")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--size", type=int, default=8192, help="side of the noise PNG")
    ap.add_argument("--large", action="store_true", help="also the 13000^2 banded PNG")
    ap.add_argument("--keep", type=Path, help="write the files here, and keep them")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.keep or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        noise = folder / f"noise{args.size}.png"
        if not noise.exists():
            write_noise_png(noise, args.size)
        measure(folder, noise, "noise")
        if args.large:
            bands = folder / "bands13000.png"
            if not bands.exists():
                write_banded_png(bands, 13000)
            measure(folder, bands, "bands")


if __name__ == "__main__":
    main()
