"""The ``luxel`` command: outputs, options, and one-line errors that touch nothing."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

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


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["render", "missing.toml"], "file not found"),
        (["render", "--spp", "0"], "must be positive"),
        (["render", "--resolution", "0x10"], "resolution must be positive"),
        (["render", "--resolution", "big"], "WIDTHxHEIGHT"),
        (["render", "--integrator", "photon"], "invalid choice"),
        (["render", "--crop", "0,0,500,500", "--resolution", "8x8"], "crop window"),
        (["render", "--option", "samples=4"], "unknown option 'samples'"),
        (["render", "-o", "x.jpg"], "unsupported output format"),
        (["render", "--bogus"], "unrecognized arguments"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_touches_nothing(
    tmp_path, capsys, args, fragment, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    keep = tmp_path / "cornell-box.png"
    keep.write_bytes(b"precious")
    with pytest.raises(SystemExit) as info:
        raise SystemExit(main(args))
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert keep.read_bytes() == b"precious"


def test_malformed_scene_from_a_subprocess_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[camera\n")
    run = subprocess.run(
        [sys.executable, "-m", "luxel", "render", str(bad)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    assert str(bad) in run.stderr and "malformed TOML" in run.stderr
    assert not any(tmp_path.glob("*.png"))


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


def test_info_prints_the_scene(capsys):
    assert main(["info"]) == 0
    text = capsys.readouterr().out
    assert "triangles" in text and "36" in text and "light" in text


def test_ui_bench_is_a_subcommand_with_its_own_help(capsys):
    assert main(["ui-bench", "--list"]) == 0
    listed = capsys.readouterr().out
    assert "button" in listed and "abutting" in listed
    with pytest.raises(SystemExit) as done:
        main(["ui-bench", "--help"])
    assert done.value.code == 0
    helptext = capsys.readouterr().out
    for option in ("--output", "--widths", "--shapes", "--ssaa", "--no-cairo", "--zoom"):
        assert option in helptext
    with pytest.raises(SystemExit) as done:
        main(["ui-bench", "--bogus"])
    assert done.value.code == 2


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
