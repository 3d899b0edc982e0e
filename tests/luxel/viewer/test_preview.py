"""The viewer's raster preview, headless (EGL): scripted drags show it, the captured
frame changes with the camera, and the bump combo switches the method of the preview
and of the path tracer.

Skips, with the reason, where no EGL context can be made.
"""

from __future__ import annotations

import numpy as np
import pytest

import luxel
from luxel.raster import render_raster, unavailable_reason
from luxel.viewer import Event, Viewer
from luxel.viewer.bump import apply_to_scene

_REASON = unavailable_reason()
pytestmark = pytest.mark.skipif(_REASON is not None, reason=f"no GL here: {_REASON}")

RES = (400, 300)


def _scene_region(image):
    return image[:, 320:, :3]  # right of the panel


def _click(v, x, y):
    v.frame([Event("move", x=x, y=y), Event("press")])
    return v.frame([Event("release")])


@pytest.fixture
def viewer(bumped_plane):
    v = Viewer(bumped_plane(RES), integrator="direct", spp=16, background=False,
               backend="gl", preview="raster", preview_scale=2)  # fmt: skip
    yield v
    v.close()


def test_preview_is_the_raster_renderers_image(bumped_plane):
    scene = bumped_plane(RES)
    v = Viewer(scene, spp=4, background=False, backend="software", preview="raster",
               preview_scale=2)  # fmt: skip
    try:
        assert v.preview is not None
        camera = v.orbit.camera()
        image = v.preview.render(camera)
        assert image.shape == (150, 200, 3)
        expected = render_raster(scene, resolution=(200, 150)).pixels
        np.testing.assert_allclose(image, expected, atol=1e-5)
        assert v.preview.render(camera) is image  # same camera: no redraw
    finally:
        v.close()


def test_drag_shows_the_raster_preview_and_the_frame_moves(viewer):
    _, _, start = viewer.frame()
    assert viewer.showing == "render"
    viewer.frame([Event("move", x=350, y=150), Event("press")])
    _, _, moved = viewer.frame([Event("move", x=390, y=130)])
    assert viewer.showing == "raster"
    assert viewer.shown_label(viewer.progressive.snapshot()).startswith("preview: raster")
    # No CPU preview job: the path tracer waits for the camera to rest.
    assert viewer.progressive.snapshot().view.preview is False
    assert np.abs(_scene_region(moved) - _scene_region(start)).mean() > 0.01
    _, _, rested = viewer.frame([Event("release")])
    assert viewer.showing == "render"
    snap = viewer.progressive.snapshot()
    assert snap.view == viewer.view() and snap.spp == 1
    assert np.abs(_scene_region(rested) - _scene_region(start)).mean() > 0.01


def test_bump_combo_switches_the_method(viewer):
    viewer.frame()
    before = viewer.progressive.snapshot().image
    x0, y0, x1, y1 = viewer.widget_rect("bump")
    frame_x = x0 + 0.5 * (x1 - x0) * viewer.ui.style.label_fraction
    _click(viewer, frame_x, 0.5 * (y0 + y1))  # opens the list
    popup = viewer.ui.popup_rect
    assert popup is not None
    k = viewer.bump_choices.index("none")
    _click(viewer, popup[0] + 20, popup[1] + (k + 0.5) * viewer.ui.item_height)
    assert viewer.bump_choices[viewer.settings.bump] == "none"
    viewer.frame()
    snap = viewer.progressive.snapshot()
    assert snap.view.bump == "none" and snap.spp == 1
    # The ripples are gone from the path-traced image ...
    assert not np.allclose(snap.image, before, atol=0.02)
    unbumped = luxel.render(apply_to_scene(viewer.scene, "none"), spp=1,
                            integrator="direct")  # fmt: skip
    np.testing.assert_allclose(snap.image, unbumped.pixels, atol=1e-6)
    # ... and from the preview, which the raster renderer draws without them.
    viewer.frame([Event("move", x=350, y=150), Event("press")])
    viewer.frame([Event("move", x=360, y=150)])
    assert viewer.showing == "raster"
    camera = viewer.orbit.camera()
    flat = viewer.preview.render(camera)  # what the frame showed (cached)
    moved = luxel.Scene(**{**viewer.scene.__dict__, "camera": camera})
    size = flat.shape[1::-1]
    expected = render_raster(apply_to_scene(moved, "none"), resolution=size).pixels
    np.testing.assert_allclose(flat, expected, atol=1e-5)
    bumped = render_raster(moved, resolution=size).pixels
    assert np.abs(flat - bumped).max() > 0.05


def test_scale_adapts_to_the_budget(bumped_plane):
    v = Viewer(bumped_plane(RES), spp=4, background=False, backend="software",
               preview="raster")  # fmt: skip
    try:
        p = v.preview
        camera = v.orbit.camera()
        for dx in range(3):  # the first frame is not timed
            camera = type(camera)(**{**camera.__dict__, "eye": (0.1 * dx, 1.6, 2.2)})
            p.render(camera)
        # The scale chosen is the finest whose predicted time fits the budget.
        pixels = RES[0] * RES[1]
        s = p.scale
        assert 1 <= s <= 8
        assert s == 8 or pixels * p._cost / s**2 <= p.budget_ms
        assert s == 1 or pixels * p._cost / (s - 1) ** 2 > p.budget_ms
    finally:
        v.close()


def test_headless_cli_captures_the_raster_preview(tmp_path):
    import json

    from luxel.cli import main
    from luxel.io.images import read_image

    script = tmp_path / "drag.json"
    script.write_text(json.dumps([
        {"events": [{"kind": "move", "x": 300, "y": 120}], "wait_spp": 1},
        {"events": [{"kind": "press"}, {"kind": "move", "x": 340, "y": 100}]},
        {"events": [{"kind": "move", "x": 400, "y": 70}], "wait_spp": 1},
    ]))  # fmt: skip
    out = tmp_path / "frames"
    args = ["view", "--resolution", "360x240", "--integrator", "albedo", "--spp", "2",
            "--script", str(script), "--frames-out", str(out), "--backend", "gl",
            "--preview", "raster"]  # fmt: skip
    assert main(args) == 0
    rest, first, second = (read_image(f) for f in sorted(out.glob("*.png")))
    # The drag frames show the raster preview, moving with the camera (wait_spp does
    # not hold them: the path tracer waits for the camera to rest).
    assert np.abs(first[:, 300:] - rest[:, 300:]).mean() > 0.01
    assert np.abs(second[:, 300:] - first[:, 300:]).mean() > 0.002
