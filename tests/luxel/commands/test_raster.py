"""``luxel raster``: writes the image and the stats, and bad input is one line, exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

from luxel.cli import main
from luxel.io.images import read_image
from luxel.raster import unavailable_reason

_REASON = unavailable_reason()

SCENE = """
[camera]
eye = [0, 1, 3]
look_at = [0, 0, 0]
[film]
resolution = [32, 24]
[materials.m]
type = "blinn_phong"
diffuse = 0.5
specular = 0.2
[[shapes]]
type = "rectangle"
material = "m"
transform = [{ rotate = [1, 0, 0], angle = -90 }]
[[lights]]
type = "point"
position = [0, 2, 1]
intensity = 5
"""


@pytest.mark.skipif(_REASON is not None, reason=f"no GL here: {_REASON}")
def test_raster_writes_image_and_stats(tmp_path, capsys):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    out, stats = tmp_path / "o.exr", tmp_path / "s.json"
    rc = main(
        ["raster", str(scene), "-o", str(out), "--frames", "2", "--stats", str(stats)]
    )
    assert rc == 0
    image = read_image(out)
    assert image.shape == (24, 32, 3) and image.max() > 0.0
    data = json.loads(stats.read_text())
    assert data["memory"]["bytes_per_vertex"] == {"plain": 32, "tangent": 48}
    assert len(data["frame_ms"]) == 1
    assert "ms per frame" in capsys.readouterr().out


@pytest.mark.skipif(_REASON is not None, reason=f"no GL here: {_REASON}")
def test_raster_normals_png(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE)
    out = tmp_path / "n.png"
    assert main(["raster", str(scene), "-o", str(out), "--show", "normal"]) == 0
    n = 2.0 * read_image(out, srgb=False) - 1.0
    covered = np.abs(n).sum(-1) < 2.9  # misses are written as 0, i.e. (-1, -1, -1)
    np.testing.assert_allclose(
        n[covered], np.tile([0, 1, 0], (covered.sum(), 1)), atol=1 / 127
    )


def test_bad_input_is_one_line(tmp_path, capsys):
    assert main(["raster", str(tmp_path / "missing.toml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "missing.toml" in err
    with pytest.raises(SystemExit) as exit_info:
        main(["raster", "--resolution", "0x5"])
    assert exit_info.value.code == 2
