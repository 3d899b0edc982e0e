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


# ---- Checkpoints and outputs: nothing lost, nothing chosen by someone else -----------

SMALL = ["--resolution", "8x8", "--spp", "4"]
SPHERE = (
    '[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n[materials.m]\ntype = "diffuse"\n'
    '[[shapes]]\ntype = "sphere"\nmaterial = "m"\n'
)


def _error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("luxel: error: "), err
    return err


def test_resume_alone_restores_only_what_defines_the_image(tmp_path, monkeypatch, capsys):
    from luxel.rendering.checkpoint import load_checkpoint, save_checkpoint

    monkeypatch.chdir(tmp_path)
    assert main(["render", *SMALL, "--seed", "3", "--checkpoint", "c.npz", "-q"]) == 0
    cp = load_checkpoint("c.npz")
    assert cp.argv == ["render", "--spp", "4", "--resolution", "8x8", "--seed", "3"]
    # Someone else's checkpoint: its command line says where to write and connect.
    (tmp_path / "theirs").mkdir()
    hostile = [*cp.argv, "-o", str(tmp_path / "theirs" / "x.png"), "--checkpoint",
               str(tmp_path / "theirs" / "c.npz"), "--scheduler", "tcp://192.0.2.1:8786",
               "--preview", str(tmp_path / "theirs" / "p.png")]  # fmt: skip
    save_checkpoint("c.npz", cp.fingerprint, cp.sums, cp.weights, cp.bad, cp.done,
                    hostile)  # fmt: skip
    capsys.readouterr()
    assert main(["render", "--resume", "c.npz"]) == 0
    err = capsys.readouterr().err
    assert "luxel: resuming c.npz with --spp 4 --resolution 8x8 --seed 3" in err, err
    assert "not taken from it: --output, --checkpoint, --scheduler, --preview" in err
    assert not any((tmp_path / "theirs").iterdir())  # nothing written there
    expect = luxel.render(luxel.load(), spp=4, resolution=(8, 8), seed=3).pixels
    assert np.array_equal(read_image(tmp_path / "cornell-box.exr"), expect)
    # The resumed render kept checkpointing to the file it resumed, storing only the
    # image's options again.
    assert load_checkpoint("c.npz").argv == cp.argv


def test_the_default_scene_with_overrides_resumes(tmp_path, monkeypatch):
    from luxel.rendering.checkpoint import load_checkpoint

    # The documented flow: a render of the default scene with CLI overrides stopped
    # part way (a time limit ends it after its first pass), then resumed alone.
    monkeypatch.chdir(tmp_path)
    first = ["render", "--resolution", "16x16", "--spp", "4096", "--seed", "2",
             "--time-limit", "0.001", "--checkpoint", "c.npz", "-q"]  # fmt: skip
    assert main(first) == 0
    done = load_checkpoint("c.npz").done
    assert 0 < done < 4096
    # The same render (the time limit is part of it): it continues from `done`.
    assert main(["render", "--resume", "c.npz", "-q", "-o", "more.exr"]) == 0
    assert load_checkpoint("c.npz").done > done
    assert read_image(tmp_path / "more.exr").shape == (16, 16, 3)


def test_an_existing_checkpoint_is_not_replaced(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["render", *SMALL, "--checkpoint", "c.npz", "-q", "-o", "a.exr"]) == 0
    before = (tmp_path / "c.npz").read_bytes()
    capsys.readouterr()
    assert main(["render", *SMALL, "--checkpoint", "c.npz", "-q", "-o", "b.exr"]) == 2
    assert "c.npz: holds 4 spp of this render: continue it with --resume" in _error(
        capsys
    )
    assert main(["render", *SMALL, "--seed", "9", "--checkpoint", "c.npz", "-q"]) == 2
    assert "c.npz: holds 4 spp of another render: not replaced without --overwrite" in (
        _error(capsys)
    )
    assert (tmp_path / "c.npz").read_bytes() == before
    assert not (tmp_path / "b.exr").exists()
    (tmp_path / "notes.npz").write_bytes(b"the user's own file")
    assert main(["render", *SMALL, "--checkpoint", "notes.npz", "-q"]) == 2
    assert "notes.npz: exists and is not a luxel checkpoint" in _error(capsys)
    assert (tmp_path / "notes.npz").read_bytes() == b"the user's own file"
    assert main(["render", *SMALL, "--seed", "9", "--checkpoint", "c.npz", "-q",
                 "--overwrite"]) == 0  # fmt: skip
    assert (tmp_path / "c.npz").read_bytes() != before


def test_an_output_that_is_an_input_is_refused(tmp_path, capsys):
    from luxel.io.images import write_image

    env = tmp_path / "sky.exr"
    write_image(env, np.full((4, 8, 3), 0.5, np.float32))
    scene = tmp_path / "scene.toml"
    scene.write_text(SPHERE + '[[lights]]\ntype = "envmap"\nfile = "sky.exr"\n')
    before = env.read_bytes()
    for out, what in ((env, "the output image"), (tmp_path / "sky.png", "the .exr"),
                      (tmp_path / "scene.png", None)):  # fmt: skip
        code = main(["render", str(scene), *SMALL, "-q", "-o", str(out)])
        if what is None:
            assert code == 0  # scene.png and scene.exr are not inputs
            continue
        assert code == 2
        err = _error(capsys)
        assert f"{what}" in err and "would overwrite a file the scene reads" in err, err
    assert env.read_bytes() == before
    # Two outputs that are one file, and a checkpoint over the image.
    assert main(["render", *SMALL, "-q", "-o", str(tmp_path / "a.png"), "--preview",
                 str(tmp_path / "a.png")]) == 2  # fmt: skip
    assert "the preview and the output image are the same file" in _error(capsys)


def test_max_memory_and_confine(tmp_path, capsys):
    assert main(["render", *SMALL, "-q", "--max-memory", "1K"]) == 2
    err = _error(capsys)
    assert "the render (the film 6.0 KiB" in err, err
    assert "more than the --max-memory limit of 1.0 KiB" in err, err
    with pytest.raises(SystemExit) as stop:
        main(["render", "--max-memory", "lots"])
    assert stop.value.code == 2
    assert "expected a size such as 8G or 512M" in capsys.readouterr().err
    inside = tmp_path / "jail"
    inside.mkdir()
    scene = tmp_path / "scene.toml"
    scene.write_text(SPHERE)
    assert main(["render", str(scene), "--confine", str(inside), "-q"]) == 2
    assert "outside the folder the load is confined to" in _error(capsys)


def test_accel_backends_and_the_fallback_note(tmp_path, monkeypatch, capsys):
    """``--accel`` picks the backend; an unknown ``LUXEL_ACCEL`` is a one-line error;
    where ``auto`` cannot load Embree, one line says so and the render goes on."""
    from luxel.accel import embree

    out = tmp_path / "o.png"
    args = ["render", "--resolution", "8x8", "--spp", "1", "--no-exr", "-o", str(out)]
    assert main([*args, "--accel", "bvh", "-q"]) == 0 and out.exists()
    monkeypatch.setenv("LUXEL_ACCEL", "kd")
    assert main([*args, "-q"]) == 2
    assert "LUXEL_ACCEL: unknown acceleration backend 'kd'" in _error(capsys)
    monkeypatch.delenv("LUXEL_ACCEL")
    monkeypatch.setattr(embree, "_EMBREE", None)
    monkeypatch.setattr(embree, "_REASON", "no libembree4 found (the embreex wheel ...)")
    assert main(args) == 0
    notes = [line for line in capsys.readouterr().err.splitlines() if "note:" in line]
    assert notes == [
        "note: tracing with luxel's own BVH, slower than Embree: no libembree4 found "
        "(the embreex wheel ...)"
    ]
    # Asked for by name, it is an error instead.
    assert main([*args, "--accel", "embree", "-q"]) == 2
    assert "Embree cannot be used: no libembree4 found" in _error(capsys)
