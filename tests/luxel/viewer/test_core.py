"""The viewer under scripted input: camera drags, the panel's widgets, saving.

Frames are drawn by the software compositor here (no OpenGL needed) with one render
pass per frame (``background=False``), so every frame is reproducible; the GL
compositor is compared with it in test_compose.py.
"""

from __future__ import annotations

import numpy as np
import pytest

import luxel
from luxel.errors import LuxelError
from luxel.io.images import read_image
from luxel.viewer import Event, Viewer

RES = (400, 300)


@pytest.fixture
def viewer(tmp_path):
    v = Viewer(
        luxel.load(),
        resolution=RES,
        integrator="albedo",
        spp=64,
        background=False,
        backend="software",
        save_path=tmp_path / "saved.png",
        preview="cpu",  # the raster preview: test_preview.py
    )
    yield v
    v.close()


def _centre(rect, fraction=0.5):
    return (rect[0] + fraction * (rect[2] - rect[0]), 0.5 * (rect[1] + rect[3]))


def _slider_frame(v, name):
    x0, y0, x1, y1 = v.widget_rect(name)
    return (x0, y0, x0 + (x1 - x0) * v.ui.style.label_fraction, y1)


def _click(v, x, y):
    v.frame([Event("move", x=x, y=y), Event("press")])
    return v.frame([Event("release")])


def _scene_region(image):
    """Pixels right of the panel: the render alone."""
    return image[:, 320:, :3]


def test_frames_show_the_render_beside_the_panel(viewer):
    w, h, image = viewer.frame()
    assert (w, h) == RES and image.shape == (300, 400, 4) and image.dtype == np.float32
    assert np.all(image[..., 3] == 1.0)
    snap = viewer.progressive.snapshot()
    assert snap.spp == 1 and _scene_region(image).mean() > 0.05
    # Right of the panel the frame is the render, exposed and sRGB-encoded.
    from luxel.util.color import linear_to_srgb

    expected = linear_to_srgb(np.clip(snap.image[:, 320:], 0, 1))
    np.testing.assert_allclose(_scene_region(image), expected, atol=1e-5)


def test_frames_keep_refining(viewer):
    for _ in range(3):
        viewer.frame()
    assert viewer.progressive.snapshot().spp == 3
    assert len(viewer.history) == 3 and min(viewer.history) > 0


def test_exposure_slider_brightens_the_display_without_restarting(viewer):
    _, _, before = viewer.frame()
    frame = _slider_frame(viewer, "exposure")
    x, y = _centre(frame)
    viewer.frame([Event("move", x=x, y=y), Event("press")])
    viewer.frame([Event("move", x=frame[2] - 1, y=y)])
    _, _, after = viewer.frame([Event("release")])
    assert viewer.settings.exposure > 7.5
    assert _scene_region(after).mean() > _scene_region(before).mean() + 0.1
    assert viewer.progressive.snapshot().spp == 4  # the render went on


def test_integrator_combo_switches_the_render(viewer):
    viewer.frame()
    albedo = viewer.progressive.snapshot().image
    frame = _slider_frame(viewer, "integrator")
    _click(viewer, *_centre(frame))  # opens the list
    popup = viewer.ui.popup_rect
    assert popup is not None
    k = viewer.integrators.index("normal")
    row = viewer.ui.item_height
    _click(viewer, popup[0] + 20, popup[1] + (k + 0.5) * row)
    assert viewer.settings.integrator == "normal"
    viewer.frame()  # the new view's first pass
    snap = viewer.progressive.snapshot()
    assert snap.view.integrator == "normal" and snap.spp == 1
    assert not np.allclose(snap.image, albedo, atol=0.05)


def _choose(v, name, item):
    _click(v, *_centre(_slider_frame(v, name)))  # opens the list
    popup = v.ui.popup_rect
    assert popup is not None
    _click(v, popup[0] + 20, popup[1] + (item + 0.5) * v.ui.item_height)


def test_the_panel_shows_the_integrators_declared_options(viewer):
    from luxel.integrators import INTEGRATORS

    viewer.frame()
    names = [row for row, _ in viewer._rows()]
    assert not set(names) & set(INTEGRATORS["ao"].OPTIONS.names)  # albedo has none
    _choose(viewer, "integrator", viewer.integrators.index("ao"))
    assert viewer.settings.integrator == "ao"
    names = [row for row, _ in viewer._rows()]
    # ao declares samples (with a slider range) and sampling (a choice); max_distance
    # has no slider range, so the panel leaves it to the scene.
    assert "samples" in names and "sampling" in names and "max_distance" not in names
    assert viewer.settings.options["sampling"] == "cosine"  # the declared default
    _choose(
        viewer,
        "sampling",
        INTEGRATORS["ao"].OPTIONS["sampling"].type.names.index("uniform"),
    )
    assert viewer.settings.options["sampling"] == "uniform"
    # Dragging the samples slider to its left end asks for 1 ray; the view carries
    # both values to the render, which restarts with them.
    frame = _slider_frame(viewer, "samples")
    x, y = _centre(frame)
    viewer.frame([Event("move", x=x, y=y), Event("press")])
    viewer.frame([Event("move", x=frame[0] + 1, y=y)])
    viewer.frame([Event("release")])
    assert viewer.settings.options["samples"] == 1
    viewer.frame()
    view = viewer.progressive.snapshot().view
    assert dict(view.options) == {"samples": 1, "sampling": "uniform"}
    job_opts = viewer.progressive._job.opts
    ao = INTEGRATORS["ao"]
    assert job_opts[ao.SAMPLES] == 1 and job_opts[ao.SAMPLING] == 0


def test_the_depth_slider_shows_no_limit_as_zero():
    scene = luxel.load()
    v = Viewer(scene, resolution=RES, integrator="path", spp=4,
               background=False, backend="software", preview="cpu")  # fmt: skip
    try:
        # The bundled scene's own limit, beyond the slider's declared range.
        expected = scene.settings.integrator_options.get("max_depth", -1)
        assert v.settings.options["max_depth"] == expected
        assert dict(v.view().options)["max_depth"] == expected
        frame = _slider_frame(v, "max_depth")
        x, y = _centre(frame)
        v.frame([Event("move", x=x, y=y), Event("press")])
        v.frame([Event("move", x=frame[0] + 1, y=y)])
        v.frame([Event("release")])
        assert v.settings.options["max_depth"] == -1  # slider at 0: no limit
    finally:
        v.close()


def test_save_image_button_writes_the_file(viewer, tmp_path):
    for _ in range(2):
        viewer.frame()
    _click(viewer, *_centre(viewer.widget_rect("save")))
    saved = read_image(tmp_path / "saved.png")
    assert saved.shape == (300, 400, 3) and saved.mean() > 0.05
    assert viewer.status.startswith("saved saved.png")


def test_drag_shows_the_preview_then_renders_the_new_view(viewer):
    viewer.frame()
    start = viewer.orbit.eye()
    distance = viewer.orbit.distance
    viewer.frame([Event("move", x=350, y=150), Event("press")])
    viewer.frame([Event("move", x=380, y=140)])
    snap = viewer.progressive.snapshot()
    assert snap.view.preview and snap.spp == 1
    assert not np.allclose(viewer.orbit.eye(), start)
    assert np.isclose(viewer.orbit.distance, distance)
    viewer.frame([Event("release")])
    snap = viewer.progressive.snapshot()
    assert not snap.view.preview and snap.view.integrator == "albedo"


def test_scroll_zooms_and_r_resets(viewer):
    viewer.frame()
    d0 = viewer.orbit.distance
    viewer.frame([Event("move", x=350, y=150), Event("scroll", dy=3)])
    assert viewer.orbit.distance < d0
    viewer.frame([Event("key", key="r")])
    assert np.isclose(viewer.orbit.distance, d0)


def test_panel_input_does_not_move_the_camera(viewer):
    viewer.frame()
    eye = viewer.orbit.eye()
    x, y = _centre(viewer.widget_rect("plot"))
    viewer.frame([Event("move", x=x, y=y), Event("press"), Event("move", x=x + 40, y=y)])
    viewer.frame([Event("release"), Event("scroll", dy=2)])
    np.testing.assert_array_equal(viewer.orbit.eye(), eye)


def test_bad_options():
    with pytest.raises(LuxelError, match="save path"):
        Viewer(luxel.load(), save_path="x.jpg", backend="software", background=False)
    with pytest.raises(LuxelError, match="unknown backend"):
        Viewer(luxel.load(), backend="vulkan", background=False)


def test_changed_only_when_a_pass_landed(viewer):
    assert viewer.changed()  # nothing drawn yet
    viewer.frame()
    assert not viewer.changed()
    viewer.progressive.step()
    assert viewer.changed()


def test_default_resolution_leaves_room_for_the_panel():
    from luxel.viewer.core import default_resolution

    scene = luxel.load()
    assert scene.camera.resolution == (256, 256)
    assert default_resolution(scene) == (640, 640)
    camera = scene.camera.with_resolution((1280, 720))
    wide = luxel.Scene(**{**scene.__dict__, "camera": camera})
    assert default_resolution(wide) == (1280, 720)


def test_without_gl_the_preview_falls_back_to_the_cpu_and_says_so(monkeypatch):
    import luxel.viewer.core as core

    monkeypatch.setattr(core, "open_preview", lambda *a, **k: (None, "no EGL (test)"))
    v = Viewer(luxel.load(), resolution=RES, integrator="albedo", spp=4,
               background=False, backend="software")  # fmt: skip
    try:
        assert v.preview is None and "no GL" in v.preview_note
        v.frame([Event("move", x=350, y=150), Event("press")])
        v.frame([Event("move", x=380, y=140)])
        assert v.showing == "preview" and v.progressive.snapshot().view.preview
        # The panel's line says which preview this is, and why.
        assert "albedo" in v.shown_label(v.progressive.snapshot())
        assert "no GL" in v.shown_label(v.progressive.snapshot())
    finally:
        v.close()
    with pytest.raises(LuxelError, match="no raster preview: no EGL"):
        Viewer(luxel.load(), backend="software", background=False, preview="raster")
