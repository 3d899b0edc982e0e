"""Image textures: the kernel lookup against an independent scipy/numpy reference."""

import numpy as np
import pytest
from PIL import Image as PILImage
from scipy import ndimage

from luxel.errors import LuxelError
from luxel.textures import ImageTexture, build_texture_table, texture_lookup


def _lookup_all(texels, info, tex_id, uv):
    return np.array([texture_lookup(texels, info, tex_id, u, v) for u, v in uv])


def _reference(img, uv, order):
    """scipy's periodic interpolation on the image flipped to rows-from-the-bottom."""
    h, w = img.shape[:2]
    bottom_up = img[::-1].astype(np.float64)
    # Sample (j, i) sits at v = (j + 0.5) / h, u = (i + 0.5) / w.
    coords = [uv[:, 1] * h - 0.5, uv[:, 0] * w - 0.5]
    return np.stack(
        [ndimage.map_coordinates(bottom_up[..., c], coords, order=order, mode="grid-wrap")
         for c in range(3)], axis=1,
    )  # fmt: skip


@pytest.mark.parametrize("shape", [(5, 7), (1, 4), (3, 1), (16, 16)])
def test_bilinear_matches_reference_including_wrap(shape):
    rng = np.random.default_rng(sum(shape))
    img = rng.random((*shape, 3)).astype(np.float32)
    texels, info = build_texture_table([ImageTexture(img)])
    uv = rng.uniform(-2.5, 3.5, (400, 2))
    uv[:20] = rng.uniform(-0.1, 0.1, (20, 2))  # straddling the wrap seam
    np.testing.assert_allclose(
        _lookup_all(texels, info, 0, uv), _reference(img, uv, 1), atol=1e-6
    )


def test_nearest_matches_floor_reference():
    rng = np.random.default_rng(3)
    img = rng.random((6, 9, 3)).astype(np.float32)
    texels, info = build_texture_table([ImageTexture(img, filter="nearest")])
    uv = rng.uniform(-3, 3, (400, 2))
    col = np.floor(uv[:, 0] * 9).astype(int) % 9
    row = 5 - np.floor(uv[:, 1] * 6).astype(int) % 6
    np.testing.assert_array_equal(_lookup_all(texels, info, 0, uv), img[row, col])


def test_orientation_texel_centres_and_edges():
    img = np.zeros((2, 3, 3), np.float32)
    img[0, 0] = (1, 0, 0)  # top-left
    img[1, 2] = (0, 0, 1)  # bottom-right
    for filt in ("bilinear", "nearest"):
        texels, info = build_texture_table([ImageTexture(img, filter=filt)])
        assert texture_lookup(texels, info, 0, 0.5 / 3, 0.75) == (1.0, 0.0, 0.0)
        assert texture_lookup(texels, info, 0, 2.5 / 3, 0.25) == (0.0, 0.0, 1.0)
    texels, info = build_texture_table([ImageTexture(img, filter="nearest")])
    assert texture_lookup(texels, info, 0, 0.9, 0.0) == (0.0, 0.0, 1.0)  # v = 0: row H-1
    assert texture_lookup(texels, info, 0, 0.9, np.nan) == (0.0, 0.0, 0.0)


def test_table_layout_and_multiple_textures():
    rng = np.random.default_rng(4)
    imgs = [rng.random((h, w, 3)).astype(np.float32) for h, w in [(2, 3), (4, 1), (5, 5)]]
    texs = [
        ImageTexture(imgs[0]),
        ImageTexture(imgs[1], "nearest"),
        ImageTexture(imgs[2]),
    ]
    texels, info = build_texture_table(texs)
    assert texels.dtype == np.float32
    assert info.dtype == np.float64 and info.shape == (3, 8)
    np.testing.assert_array_equal(
        info,
        [
            [0, 3, 2, 1, 1, 1, 0, 0],
            [18, 1, 4, 0, 1, 1, 0, 0],
            [30, 5, 5, 1, 1, 1, 0, 0],
        ],
    )
    assert texels.shape == (30 + 75,)
    np.testing.assert_array_equal(texels[18:30].reshape(4, 1, 3), imgs[1])  # row 0 = top
    uv = rng.random((50, 2))
    for k in (0, 2):
        np.testing.assert_allclose(
            _lookup_all(texels, info, k, uv), _reference(imgs[k], uv, 1), atol=1e-6
        )
    empty_texels, empty_info = build_texture_table([])
    assert empty_texels.shape == (3,)
    assert empty_info.tolist() == [[0, 1, 1, 1, 1, 1, 0, 0]]
    assert texture_lookup(empty_texels, empty_info, 0, 0.3, 0.7) == (0.0, 0.0, 0.0)


def test_image_texture_validation_and_from_file(tmp_path):
    with pytest.raises(LuxelError, match="shape"):
        ImageTexture(np.zeros((4, 4)))
    with pytest.raises(LuxelError, match="filter"):
        ImageTexture(np.zeros((1, 1, 3)), filter="cubic")
    tex = ImageTexture(np.zeros((2, 3, 3), np.float64))
    assert tex.texels.dtype == np.float32 and (tex.width, tex.height) == (3, 2)
    with pytest.raises(ValueError):
        tex.texels[0, 0, 0] = 1.0  # frozen
    PILImage.new("RGB", (2, 1), (255, 0, 0)).save(tmp_path / "t.png")
    tex = ImageTexture.from_file(tmp_path / "t.png", srgb=False, filter="nearest")
    assert tex.filter == "nearest"
    np.testing.assert_array_equal(tex.texels[0, 1], [1.0, 0.0, 0.0])


def test_uv_mapping_scales_and_offsets_the_lookup():
    """pbrt-v4's UVMapping: lookup (u, v) = plain lookup (su u + du, sv v + dv)."""
    rng = np.random.default_rng(7)
    img = rng.random((5, 7, 3)).astype(np.float32)
    plain = ImageTexture(img)
    mapped = ImageTexture(img, uv_scale=(2.0, -3.0), uv_offset=(0.1, 0.25))
    texels, info = build_texture_table([plain, mapped])
    uv = rng.uniform(-1.0, 2.0, (200, 2))
    moved = np.stack([2.0 * uv[:, 0] + 0.1, -3.0 * uv[:, 1] + 0.25], axis=1)
    np.testing.assert_allclose(
        _lookup_all(texels, info, 1, uv), _lookup_all(texels, info, 0, moved), atol=1e-6
    )
    # The identity mapping is the default and changes nothing.
    assert plain.uv_scale == (1.0, 1.0) and plain.uv_offset == (0.0, 0.0)
    with pytest.raises(LuxelError, match="'uv_scale' must be two finite numbers"):
        ImageTexture(img, uv_scale=(1.0, float("nan")))
    with pytest.raises(LuxelError, match="'uv_offset' must be two finite numbers"):
        ImageTexture(img, uv_offset=(1.0,))
