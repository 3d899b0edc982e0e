"""``luxel bake``: both maps from one height map, and bad input on one line."""

from __future__ import annotations

import numpy as np

from luxel.textures.bump import bake_derivative_map, bake_normal_map


def test_luxel_bake_writes_both_maps(tmp_path):
    from luxel.cli import main
    from luxel.io.images import read_image, write_image

    rng = np.random.default_rng(8)
    heights = np.round(rng.random((12, 20)) * 255) / 255  # exact in 8 bits
    src = tmp_path / "height.png"
    write_image(src, np.repeat(heights[..., None], 3, axis=2), srgb=False)
    deriv, normal = tmp_path / "d.exr", tmp_path / "n.png"
    code = main(["bake", str(src), "--derivative-map", str(deriv), "--normal-map",
                 str(normal), "--scale", "0.1", "--size", "2,1"])  # fmt: skip
    assert code == 0
    d = read_image(deriv, srgb=False)
    np.testing.assert_allclose(d[..., :2], bake_derivative_map(heights), atol=1e-6)
    assert np.all(d[..., 2] == 0.0)
    n = read_image(normal, srgb=False) * 2.0 - 1.0
    np.testing.assert_allclose(
        n, bake_normal_map(heights, 0.1, (2.0, 1.0)), atol=1.5 / 255
    )


def test_luxel_bake_bad_input_is_one_line(tmp_path, capsys):
    from luxel.cli import main

    assert main(["bake", str(tmp_path / "missing.png"), "--normal-map",
                 str(tmp_path / "n.png")]) == 2  # fmt: skip
    assert main(["bake", str(tmp_path / "missing.png")]) == 2
    assert main(["bake", "h.png", "--derivative-map", str(tmp_path / "d.png")]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 3 and all(e.startswith("luxel: error:") for e in errors)
    assert "nothing to bake" in errors[1] and ".exr" in errors[2]
    assert not list(tmp_path.iterdir())


def test_luxel_bake_does_not_overwrite_its_height_map(tmp_path, capsys):
    from luxel.cli import main
    from luxel.io.images import write_image

    src = tmp_path / "height.png"
    write_image(src, np.full((4, 4, 3), 0.5, np.float32), srgb=False)
    before = src.read_bytes()
    assert main(["bake", str(src), "--normal-map", str(src)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith("height.png: the normal map would overwrite the height map: "
                        "choose another file"), err  # fmt: skip
    assert src.read_bytes() == before
