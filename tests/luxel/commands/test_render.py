"""``luxel render``: outputs, overrides, progressive and pixel renders, the irradiance
cache's options, and the one-line note that kernels are being compiled."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import luxel
from luxel.cli import main
from luxel.io.images import read_image


def test_render_default_scene_writes_png_and_exr(tmp_path, capsys):
    out = tmp_path / "box.png"
    assert (
        main(["render", "-o", str(out), "--spp", "2", "--resolution", "16x12", "--quiet"])
        == 0
    )
    png = read_image(out)
    exr = read_image(out.with_suffix(".exr"))
    assert png.shape == (12, 16, 3) and exr.shape == (12, 16, 3)
    assert exr.max() > 0.0


def test_exr_only_and_overrides(tmp_path):
    out = tmp_path / "ao.exr"
    assert (
        main(
            [
                "render",
                "-o",
                str(out),
                "--spp",
                "1",
                "--resolution",
                "8x8",
                "--integrator",
                "ao",
                "--option",
                "samples=4",
                "--option",
                "sampling=stratified",
                "--seed",
                "3",
                "--threads",
                "1",
                "-q",
            ]
        )
        == 0
    )
    img = read_image(out)
    assert 0.0 < img.max() <= 1.0
    assert not out.with_suffix(".png").exists()


def test_pixel_prints_its_value(capsys):
    assert (
        main(["render", "--pixel", "8,8", "--resolution", "16x16", "--spp", "4", "-q"])
        == 0
    )
    line = capsys.readouterr().out.strip()
    assert line.startswith("pixel 8,8:")
    values = [float(v) for v in line.split(":")[1].split()]
    assert len(values) == 3 and min(values) >= 0.0


def test_time_limit_renders_at_least_one_sample(tmp_path):
    out = tmp_path / "t.exr"
    assert (
        main(
            [
                "render",
                "-o",
                str(out),
                "--resolution",
                "8x8",
                "--time-limit",
                "0.2",
                "--spp",
                "100000",
                "-q",
            ]
        )
        == 0
    )
    assert np.isfinite(read_image(out)).all()


def test_help_explains_every_option(capsys):
    with pytest.raises(SystemExit) as info:
        main(["render", "--help"])
    assert info.value.code == 0
    text = capsys.readouterr().out
    for option in (
        "--output",
        "--spp",
        "--integrator",
        "--max-depth",
        "--resolution",
        "--seed",
        "--threads",
        "--crop",
        "--pixel",
        "--time-limit",
        "--sampler",
        "--exposure",
        "--option",
        "--no-exr",
        "--quiet",
        "--define",
        "--cache-file",
        "--diagnostics",
    ):
        assert option in text


def test_cache_file_needs_an_integrator_with_a_pre_pass(tmp_path, capsys):
    cache = tmp_path / "records.npz"
    out = tmp_path / "out.png"
    code = main(["render", "--resolution", "8x8", "--spp", "1", "-q", "--no-exr",
                 "--cache-file", str(cache), "-o", str(out)])  # fmt: skip
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "keeps no cache" in err
    assert not out.exists() and not cache.exists()


def test_diagnostics_overlay_of_the_irradiance_cache(tmp_path, capsys):
    from PIL import Image

    out, diag = tmp_path / "out.png", tmp_path / "records.png"
    code = main(["render", "--integrator", "irradiance_cache", "--resolution", "24x16",
                 "--spp", "1", "-q", "--no-exr", "--option", "m=4", "--option", "n=8",
                 "--option", "prepass=4", "--diagnostics", str(diag), "-o",
                 str(out)])  # fmt: skip
    assert code == 0
    with Image.open(diag) as im:
        assert im.size == (24, 16)
        pixels = np.asarray(im.convert("RGB"))
    # Record dots are pure white; most pixels are image + heat map.
    white = np.all(pixels == 255, axis=2)
    assert 0 < white.sum() < white.size
    # Only the irradiance cache has records to show.
    code = main(["render", "--resolution", "8x8", "--spp", "1", "-q", "--no-exr",
                 "--diagnostics", str(tmp_path / "d.png"), "-o",
                 str(tmp_path / "o.png")])  # fmt: skip
    assert code == 2 and "irradiance_cache" in capsys.readouterr().err


def test_compiling_message_on_a_cold_kernel_cache_only(tmp_path):
    # A fresh kernel cache (a new NUMBA_CACHE_DIR) compiles everything: the note shows;
    # the second run finds the kernels cached: it does not. The render is the smallest
    # one of the simplest integrator, so that the cold compile stays short.
    src = str(Path(luxel.__file__).resolve().parents[1])  # this luxel, not an install
    env = {
        **os.environ,
        "NUMBA_CACHE_DIR": str(tmp_path / "kernels"),
        "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]),
    }
    command = [sys.executable, "-m", "luxel", "render", "--integrator", "albedo",
               "--resolution", "4x4", "--spp", "1", "--no-exr", "-o",
               str(tmp_path / "a.png")]  # fmt: skip
    runs = [
        subprocess.run(command, capture_output=True, text=True, env=env, cwd=tmp_path)
        for _ in range(2)
    ]
    for run in runs:
        assert run.returncode == 0, run.stderr
    cold, warm = (run.stderr for run in runs)
    assert "Compiling kernels" in cold
    assert "Compiling kernels" not in warm and "albedo, 1 spp, 4x4" in warm


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--exposure", "nan"], "must be finite"),
        (["--spp", "99999999999999999999"], "spp must be in [1, "),
        (["--seed", str(2**64)], "seed must be in ["),
        (["--resolution", "1000000000x1000000000"], "resolution width must be in"),
        (["--resolution", "9" * 400 + "x8"], "resolution width must be in"),
    ],
)
def test_absurd_numbers_are_one_line_errors(tmp_path, capsys, args, message):
    out = tmp_path / "out.png"
    try:
        code = main(["render", "-q", "--no-exr", "-o", str(out), *args])
    except SystemExit as stop:  # an option's own type refused it, in argparse
        code = stop.code
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and message in err and len(err) < 200
    assert not out.exists()
