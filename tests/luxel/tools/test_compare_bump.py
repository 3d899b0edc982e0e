"""``luxel compare-bump``: its ground truth and a tiny run.

* The closed-form normal of the displaced plane is ``normalize(n - grad h)`` of the
  B-spline height (checked against finite differences of the B-spline's values), and
  the real displaced geometry's own normals (faces summed at vertices) agree with it.
* The same on the sphere, against finite differences of the displaced positions.
* A tiny run (one height map, one surface, one distance, two methods, 48 x 36 pixels)
  writes a report whose JSON, markdown and grid agree with each other; exact
  derivatives of the bicubic height match the bicubic ground truth better than the
  bilinear one does at the close-up.

The run skips, with the reason, without ``../shared/assets`` or an EGL context.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from luxel.tools.compare_bump import (
    bicubic,
    displaced_mesh,
    load_height,
    markdown,
    reference_normals,
)


def _smooth_heights(n: int = 32) -> np.ndarray:
    j, i = np.mgrid[0:n, 0:n]
    return 0.5 + 0.3 * np.sin(2 * np.pi * i / n) * np.cos(4 * np.pi * j / n)


def test_plane_reference_is_the_height_gradient():
    h = _smooth_heights()
    rng = np.random.default_rng(3)
    u, v = rng.random(200), rng.random(200)
    scale, rep = 0.02, (2.0, 3.0)
    n = reference_normals("plane", h, scale, rep, u, v)
    # Finite differences of the B-spline's values, world space: x = 2u - 1, z = 1 - 2v.
    e = 1e-6
    dhdu = (bicubic(h, rep[0] * (u + e), rep[1] * v)[:, 0]
            - bicubic(h, rep[0] * (u - e), rep[1] * v)[:, 0]) / (2 * e)  # fmt: skip
    dhdv = (bicubic(h, rep[0] * u, rep[1] * (v + e))[:, 0]
            - bicubic(h, rep[0] * u, rep[1] * (v - e))[:, 0]) / (2 * e)  # fmt: skip
    gx, gz = scale * dhdu / 2.0, -scale * dhdv / 2.0
    want = np.stack([-gx, np.ones_like(gx), -gz], -1)
    want /= np.linalg.norm(want, axis=-1, keepdims=True)
    np.testing.assert_allclose(n, want, atol=1e-6)
    assert np.degrees(np.arccos(n[:, 1].min())) > 1.0  # the bump is there


@pytest.mark.parametrize("surface", ["plane", "sphere"])
def test_displaced_geometry_normals_match_the_closed_form(surface):
    h = _smooth_heights()
    rep = (1.0, 1.0)
    box = (0.3, 0.5, 0.35, 0.55)
    mesh, dens = displaced_mesh(surface, h, 0.02, rep, box, density=8.0)
    assert dens == 8.0
    want = reference_normals(surface, h, 0.02, rep, mesh.uvs[:, 0], mesh.uvs[:, 1])
    inner = (
        (mesh.uvs[:, 0] > box[0] + 0.01) & (mesh.uvs[:, 0] < box[1] - 0.01)
        & (mesh.uvs[:, 1] > box[2] + 0.01) & (mesh.uvs[:, 1] < box[3] - 0.01)
    )  # fmt: skip
    cos = (mesh.normals[inner] * want[inner]).sum(-1)
    angle = np.degrees(np.arccos(np.clip(cos, -1, 1)))
    # Tessellation error of 8 vertices per texel: measured max ~0.02 degrees.
    assert angle.max() < 0.1
    if surface == "plane":  # the bump is there
        assert np.degrees(np.arccos(want[inner][:, 1].min())) > 1.0


def test_missing_assets_is_one_line(tmp_path):
    from luxel.errors import LuxelError

    with pytest.raises(LuxelError, match="height map not found"):
        load_height(tmp_path, "plain")


@pytest.fixture(scope="module")
def tiny(tmp_path_factory, assets):
    from luxel.raster import unavailable_reason

    reason = unavailable_reason()
    if reason is not None:
        pytest.skip(f"no GL here: {reason}")
    from luxel.tools.compare_bump import compare

    out = tmp_path_factory.mktemp("compare")
    report = compare(
        out,
        heights=["plain"],
        surfaces=["plane"],
        methods=["height_bilinear", "height_bicubic"],
        distances=["close"],
        resolution=(48, 36),
        frames=2,
        spp=1,
        assets=assets,
    )
    return out, report


def test_tiny_run_writes_a_consistent_report(tiny):
    from luxel.io.images import read_image

    out, report = tiny
    on_disk = json.loads((out / "report.json").read_text())
    assert on_disk["rows"] == json.loads(json.dumps(report["rows"]))
    assert (out / "report.md").read_text() == markdown(on_disk)
    rows = {r["method"]: r for r in on_disk["rows"]}
    assert set(rows) == {"height_bilinear", "height_bicubic"}
    for r in rows.values():
        assert r["pixels"] > 0.3 * 48 * 36
        assert 0 <= r["raster"]["mean_deg"] <= r["raster"]["p95_deg"]
        assert r["raster_ms_per_frame"] > 0 and r["path_tracer_ns_per_sample"] > 0
        # Both pipelines draw the same surface.
        assert r["raster_vs_path_tracer_mean_deg"] < 0.05
        assert r["vertex_bytes_per_vertex"] == 32  # no tangents without a normal map
        assert r["texture_bytes"]["8bit"] == 512 * 512
    # The bicubic height is the ground truth's own reconstruction: (near) exact.
    assert rows["height_bicubic"]["raster"]["mean_deg"] < 0.05
    assert (
        rows["height_bilinear"]["raster"]["mean_deg"]
        > rows["height_bicubic"]["raster"]["mean_deg"] * 3
    )
    grid = read_image(out / on_disk["grids"][0])
    # Rows: reference + 2 methods; columns: image + heat map per distance.
    assert grid.shape == (3 * 40 + 4, 2 * 52 + 4, 3)
    view = on_disk["views"][0]
    assert view["displaced_mesh"]["mean_deg"] < 5.0
