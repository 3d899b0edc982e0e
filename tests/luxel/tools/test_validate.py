"""``luxel validate`` on the smallest setting: the Cornell box from both importers."""

from __future__ import annotations

import numpy as np
import pytest

from luxel.cli import main
from luxel.tools.validate import SCENES, rel_mse, validate


def test_rel_mse_closed_form():
    ref = np.full((2, 2, 3), 1.0)
    img = ref * 1.1
    assert rel_mse(img, ref) == pytest.approx(0.01 / 1.01)


def test_cornell_box_from_both_formats_matches_the_reference(assets, tmp_path):
    cornell = tuple(s for s in SCENES if s.name.startswith("cornell"))
    results = validate(assets, width=64, spp=32, scenes=cornell, output=tmp_path)
    assert len(results) == 2
    for r in results:
        assert r.error is None
        assert r.resolution == (64, 64)
        # The mean is dominated by the few pixels that see the light, whose coverage is
        # noisy at 32 spp: measured within 1.5 % of the reference (seed 0).
        np.testing.assert_allclose(r.ratio, 1.0, atol=0.03)
    np.testing.assert_allclose(results[0].mean, results[1].mean, rtol=0.04)
    assert sorted(p.name for p in tmp_path.glob("*.png")) == [
        "cornell-box-mitsuba-3-reference.png",
        "cornell-box-mitsuba-3.png",
        "cornell-box-pbrt-v4-reference.png",
        "cornell-box-pbrt-v4.png",
    ]


def _scene(name: str):
    return next(s for s in SCENES if s.name == name)


def test_veach_mis_as_rendered_matches_the_reference(assets):
    """Direct light, Beckmann, albedo 0.3 (see docs/validation.md): within 3 %.

    The file as published is 40-65 % brighter, which the same render shows.
    """
    published, adjusted = validate(
        assets,
        width=128,
        spp=64,
        scenes=(_scene("veach-mis (pbrt-v4)"), _scene("veach-mis (as rendered)")),
    )
    assert adjusted.error is None and published.error is None
    assert adjusted.resolution == (128, 72)
    # Measured 1.0020 / 1.0006 / 1.0001 (seed 0); at 256 spp 0.3 %.
    np.testing.assert_allclose(adjusted.ratio, 1.0, atol=0.03)
    assert np.all(published.ratio > 1.3)


def test_veach_mis_adjustment(assets):
    import luxel
    from luxel.materials import Conductor

    scene = luxel.load(assets / "veach-mis/scene-v4.pbrt")
    _scene("veach-mis (as rendered)").adjust(scene)
    plates = [e.material for e in scene.materials.values()]
    plates = [m for m in plates if isinstance(m, Conductor)]
    assert len(plates) == 4
    for m in plates:
        assert m.distribution == "beckmann" and m.specular_reflectance == (0.3,) * 3
    assert sorted(m.alpha for m in plates) == [0.01, 0.05, 0.1, 0.25]
    assert scene.settings.integrator_options["max_depth"] == 2


def test_veach_ajar_reference_lies_between_the_bounds(assets):
    """With the floor at albedo 0.5, black and white stand-ins for the two missing
    textures bracket the reference in every channel (docs/validation.md)."""
    low, high = validate(
        assets,
        width=128,
        spp=32,
        scenes=tuple(s for s in SCENES if s.name.startswith("veach-ajar (floor 0.5, ")),
    )
    assert low.error is None and high.error is None
    assert np.all(low.ratio < 1.0) and np.all(high.ratio > 1.0), (low.ratio, high.ratio)


def test_scene_selection(assets, capsys):
    from luxel.tools.validate import select_scenes

    assert select_scenes(None) == SCENES
    assert [s.name for s in select_scenes(["veach-mis"])] == [
        "veach-mis (pbrt-v4)",
        "veach-mis (as rendered)",
    ]
    assert main(["validate", "--assets", str(assets), "--scene", "nothing"]) == 2
    err = capsys.readouterr().err
    assert "no validation scene matches ['nothing']" in err and "cornell-box" in err
