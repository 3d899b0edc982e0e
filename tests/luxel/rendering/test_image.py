"""The Image result object: statistics, saving, Jupyter display."""

import io
import os

import numpy as np
import pytest
from PIL import Image as PILImage

from luxel.io import read_image
from luxel.rendering.image import Image


def _image():
    px = np.random.default_rng(0).random((4, 6, 3)).astype(np.float32)
    return Image(px, {"spp": 16, "integrator": "path", "seed": 3, "time": 1.25}), px


def test_shape_and_statistics():
    img, px = _image()
    assert (img.width, img.height) == (6, 4) and img.pixels.dtype == np.float32
    np.testing.assert_allclose(img.mean(), px.astype(np.float64).reshape(-1, 3).mean(0))
    assert img.mean().dtype == np.float64 and img.mean().shape == (3,)
    with pytest.raises(ValueError):
        Image(np.zeros((4, 4)))


def test_save_exr_and_png(tmp_path):
    img, px = _image()
    img.save(tmp_path / "a.exr")
    np.testing.assert_array_equal(read_image(tmp_path / "a.exr"), px)
    img.save(tmp_path / "b.png", exposure=1.0)
    assert sorted(os.listdir(tmp_path)) == ["a.exr", "b.png"]  # nothing else written
    with PILImage.open(tmp_path / "b.png") as im:
        np.testing.assert_array_equal(np.asarray(im), img.to_srgb8(exposure=1.0))


def test_srgb8_and_repr_png():
    img, px = _image()
    s8 = img.to_srgb8()
    assert s8.dtype == np.uint8 and s8.shape == (4, 6, 3)
    # Independent sRGB encode of a value: 0.5 linear -> 0.7354 -> 188.
    assert Image(np.full((1, 1, 3), 0.5)).to_srgb8()[0, 0, 0] == 188
    with PILImage.open(io.BytesIO(img._repr_png_())) as im:
        assert im.size == (6, 4)
        np.testing.assert_array_equal(np.asarray(im), s8)


def test_repr_is_short():
    img, _ = _image()
    r = repr(img)
    assert r.startswith("Image(6x4") and "spp=16" in r and "integrator='path'" in r
    assert "time=1.25" in r and "mean=(" in r and len(r) < 120
