"""Start-up cost of ``luxel render``: warm and cold kernel cache, and peak memory.

Runs the command a user runs, in a fresh process each time, and prints one line per
figure:

* warm: ``luxel render`` of the default scene at 64x64, 1 spp, with the kernels already
  in the on-disk cache (target: <= 1 s in total, interpreter start included);
* cold: the same with an empty cache directory (``NUMBA_CACHE_DIR`` pointed at a fresh
  folder; target <= 30 s), and whether the one-line "compiling kernels" message appeared;
* peak RSS of a render of the ~1.3M-triangle displaced icosphere of ``bench_bvh.py``
  (``--mesh-level``), with its bytes per triangle.

``--python`` times another interpreter: a virtual environment made as the README's first
command makes it (``python3 -m venv .venv && .venv/bin/pip install .``) is what a user
starts. Two things of a development checkout cost a user nothing and are reported:
SciPy (a test dependency; Numba imports ``scipy.linalg``'s BLAS at its first compile or
cache load when it is installed, ~0.25 s here) and ``PYTHONDONTWRITEBYTECODE`` (set on
the project's machines; without byte code every module is compiled from source at each
start, ~0.2 s). The runs here clear that variable, so a checkout gets its ``.pyc`` files
as an installed package has them.

Usage::

    python benchmarks/bench_startup.py [--repeat 3] [--skip-cold] [--mesh-level 8]
        [--python .venv/bin/python]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def user_env(**extra: str) -> dict[str, str]:
    """The environment of the timed runs: ours, byte code allowed (module docstring)."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env.update(extra)
    return env


def run(args: list[str], env: dict[str, str] | None = None) -> tuple[float, str]:
    t0 = time.perf_counter()
    proc = subprocess.run(args, env=env or user_env(), capture_output=True, text=True,
                          check=False)  # fmt: skip
    dt = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(args)} failed:\n{proc.stderr}")
    return dt, proc.stderr + proc.stdout


def luxel_cmd(python: str, out: Path, quiet: bool = True) -> list[str]:
    cmd = [python, "-m", "luxel", "render", "--resolution", "64x64",
           "--spp", "1", "-o", str(out), "--no-exr"]  # fmt: skip
    return cmd + ["-q"] if quiet else cmd


MESH_RENDER = """
import sys, numpy as np, resource, luxel
sys.path.insert(0, {here!r})
from bench_bvh import icosphere
tris = icosphere({level})
scene = luxel.scene_from_dict({{
    "camera": {{"eye": [0, 0, 3.2], "look_at": [0, 0, 0], "fov": 40}},
    "film": {{"resolution": [64, 64]}},
    "materials": {{"grey": {{"type": "diffuse", "reflectance": 0.6}}}},
    "lights": [{{"type": "constant", "radiance": 1.0}}],
    "shapes": [],
}})
from luxel.scene.model import Shape
from luxel.shapes.mesh import TriangleMesh
n = tris.shape[0]
mesh = TriangleMesh(positions=tris.reshape(-1, 3), indices=np.arange(3 * n).reshape(n, 3))
scene.shapes.append(Shape(name="icosphere", material="grey", mesh=mesh))
luxel.render(scene, spp=1, integrator="path", max_depth=3)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(n, peak)
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--skip-cold", action="store_true")
    parser.add_argument("--mesh-level", type=int, default=8)
    parser.add_argument("--python", default=sys.executable,
                        help="interpreter to time (default: this one)")  # fmt: skip
    args = parser.parse_args()
    python = args.python
    probe = "import importlib.util as u; print(u.find_spec('scipy') is not None)"
    scipy = run([python, "-c", probe])[1].split()[-1] == "True"
    print(f"interpreter {python}; SciPy installed there: {scipy}")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "box.png"
        run(luxel_cmd(python, out))  # make sure the user cache is warm
        warm = min(run(luxel_cmd(python, out))[0] for _ in range(args.repeat))
        print(f"warm luxel render 64x64 1 spp: {warm:.2f} s (target <= 1 s)")
        if not args.skip_cold:
            env = user_env(NUMBA_CACHE_DIR=str(Path(tmp) / "empty-cache"))
            # Not quiet: the compile message is part of what is measured.
            cold, text = run(luxel_cmd(python, out, quiet=False), env)
            said = "compiling" in text.lower()
            print(
                f"cold luxel render 64x64 1 spp: {cold:.1f} s (target <= 30 s); "
                f"compile message shown: {said}"
            )
        code = MESH_RENDER.format(here=str(HERE), level=args.mesh_level)
        _, text = run([python, "-c", code])
        n, peak = (int(v) for v in text.split()[-2:])
        print(
            f"peak RSS, {n} triangles (render 64x64): {peak / 2**20:.0f} MiB, "
            f"{peak / n:.0f} bytes per triangle (whole process)"
        )


if __name__ == "__main__":
    main()
