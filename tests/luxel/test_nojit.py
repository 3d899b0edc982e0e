"""The kernels stay valid Python: ``NUMBA_DISABLE_JIT=1`` renders the same image.

The debug mode runs every kernel as plain Python from the same source, for pdb and
coverage. A subprocess renders the default scene through the CLI with the JIT disabled;
its EXR must match, to float32 rounding (fast-math may reorder a few operations), the
jitted render of the same settings in this process. Tiny images: plain Python is slow.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

import luxel
from luxel.io.images import read_image

RES = (4, 4)


def render_without_jit(tmp_path, spp: int, *args: str) -> np.ndarray:
    out = tmp_path / "nojit.exr"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    cmd = [sys.executable, "-m", "luxel", "render", "--resolution", "4x4"]
    done = subprocess.run(
        [*cmd, "--spp", str(spp), *args, "-o", str(out), "-q"],
        env=env,
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    return read_image(out)


@pytest.mark.parametrize(
    ("integrator", "sampler", "spp"),
    [
        (None, None, 1),  # the default scene's own settings: path, independent
        ("randomwalk", "sobol", 16),  # enough paths that some find the small light
        ("direct", "stratified", 1),
        ("ao", None, 1),
        ("albedo", None, 1),
        ("normal", None, 1),
        ("depth", None, 1),
    ],
)
def test_nojit_render_matches_jit(integrator, sampler, spp, tmp_path):
    args: list[str] = []
    if integrator is not None:
        args += ["--integrator", integrator]
    if sampler is not None:
        args += ["--sampler", sampler]
    plain = render_without_jit(tmp_path, spp, *args)
    jitted = luxel.render(
        luxel.load(), spp=spp, resolution=RES, integrator=integrator, sampler=sampler
    ).pixels
    assert plain.shape == (RES[1], RES[0], 3)
    assert np.all(np.isfinite(plain))
    assert plain.max() > 0.0
    np.testing.assert_allclose(plain, jitted, rtol=1e-4, atol=1e-6)


def test_disable_jit_leaves_plain_python_functions():
    """The subprocess really ran Python: the kernels are plain functions there."""
    code = (
        "import types, luxel.rendering.job, luxel.integrators;"
        "assert isinstance(luxel.rendering.job.render_pass('path'), types.FunctionType);"
        "assert isinstance(luxel.integrators.radiance, types.FunctionType)"
    )
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    done = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
