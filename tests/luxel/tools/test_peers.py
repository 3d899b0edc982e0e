"""``luxel.tools.peers``: one Mitsuba 3 file rendered by luxel and by Mitsuba agrees
within the two renders' noise, BSDF by BSDF (needs the ``peers`` extra; skipped in CI,
which installs ``.[test]`` only). ``benchmarks/bsdfs_vs_mitsuba.py`` runs the full set
at a higher sample count; ``docs/validation.md`` records its table."""

from __future__ import annotations

import pytest

from luxel.tools.peers import bsdf_scene, mitsuba_agreement

BSDFS = {
    "diffuse": '<bsdf type="diffuse"/>',
    "roughdielectric": '<bsdf type="roughdielectric"/>',
    "thindielectric": '<bsdf type="thindielectric"/>',
    "plastic": '<bsdf type="plastic"><boolean name="nonlinear" value="true"/></bsdf>',
    "roughconductor": (
        '<bsdf type="roughconductor"><string name="material" value="Au"/>'
        '<float name="alpha" value="0.3"/></bsdf>'
    ),
}


@pytest.mark.parametrize("name", list(BSDFS))
def test_agrees_with_mitsuba(tmp_path, name):
    pytest.importorskip("mitsuba", reason="Mitsuba 3 is a comparison peer: luxel[peers]")
    path = tmp_path / f"{name}.xml"
    path.write_text(bsdf_scene(BSDFS[name], resolution=24))
    a = mitsuba_agreement(path, spp=64, seeds=4)
    # Agreement: the mean images differ by what their noise gives (ratio ~1; a
    # systematic difference grows it with spp), and the image means within 4 sigma.
    assert a.ratio < 1.6, str(a)
    assert abs(a.mean_ratio - 1.0) < 4.0 * a.mean_ratio_err + 1e-3, str(a)
