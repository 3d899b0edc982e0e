"""``luxel view --script`` runs headless and writes the frames; no glfw is needed."""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

from luxel.cli import main
from luxel.io.images import read_image


def _script(tmp_path):
    path = tmp_path / "script.json"
    path.write_text(json.dumps([
        {"events": [{"kind": "move", "x": 300, "y": 120}]},
        {"events": [{"kind": "press"}, {"kind": "move", "x": 330, "y": 110}]},
        {"events": [{"kind": "release"}], "wait_spp": 2},
    ]))  # fmt: skip
    return path


@pytest.mark.parametrize("sync", [True, False])
def test_script_writes_frames(tmp_path, capsys, sync):
    out = tmp_path / "frames"
    args = ["view", "--resolution", "360x240", "--integrator", "albedo", "--spp", "4",
            "--script", str(_script(tmp_path)), "--frames-out", str(out),
            "--save", str(tmp_path / "s.png")]  # fmt: skip
    assert main(args + (["--sync"] if sync else [])) == 0
    frames = sorted(out.glob("*.png"))
    assert [f.name for f in frames] == [f"frame-{i:04d}.png" for i in range(3)]
    images = [read_image(f) for f in frames]
    assert all(im.shape == (240, 360, 3) for im in images)
    assert not list(out.glob(".*"))  # no temporary files left
    # The drag turned the camera: the last frame differs from the first to its right.
    assert np.abs(images[2][:, 300:] - images[0][:, 300:]).mean() > 0.01
    assert "wrote 3 frames" in capsys.readouterr().err


def test_window_without_glfw_is_one_line_error(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "glfw", None)  # import glfw raises ImportError
    assert main(["view"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "glfw" in err and "pip install 'luxel[gl]'" in err


def test_headless_gl_without_moderngl_is_one_line_error(monkeypatch, capsys, tmp_path):
    monkeypatch.setitem(sys.modules, "moderngl", None)
    args = ["view", "--script", str(_script(tmp_path)), "--backend", "gl"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "moderngl" in err


def test_window_options_need_a_script(capsys):
    assert main(["view", "--sync"]) == 2
    assert "need --script" in capsys.readouterr().err


def test_help_explains_every_option(capsys):
    with pytest.raises(SystemExit):
        main(["view", "--help"])
    text = capsys.readouterr().out
    for option in (
        "--resolution",
        "--integrator",
        "--exposure",
        "--script",
        "--frames-out",
        "--sync",
        "--backend",
        "--save",
        "--spp",
    ):
        assert option in text
