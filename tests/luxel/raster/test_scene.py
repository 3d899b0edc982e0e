"""The prepared scene re-aimed at another camera equals preparing it for that camera
(the viewer's preview redraws uploaded draws this way); no GL needed."""

from __future__ import annotations

import numpy as np

import luxel
from luxel.raster.scene import prepare


def test_with_camera_equals_preparing_for_the_camera():
    scene = luxel.load()
    prepared = prepare(scene)
    for eye, res in (((0.3, 1.2, 4.5), (64, 48)), ((-2.0, 0.5, 1.0), (31, 17))):
        camera = scene.camera.with_resolution(res)
        camera = type(camera)(**{**camera.__dict__, "eye": eye})
        moved = luxel.Scene(**{**scene.__dict__, "camera": camera})
        expected = prepare(moved)
        got = prepared.with_camera(camera)
        np.testing.assert_allclose(got.view_proj, expected.view_proj, rtol=1e-6)
        assert got.eye == expected.eye and got.resolution == res
        assert got.draws is prepared.draws  # nothing prepared again
