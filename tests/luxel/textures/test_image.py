"""Image textures: the kernel lookup against an independent scipy/numpy reference, and
8-bit textures against the float decode luxel used before it kept 8-bit codes."""

import tracemalloc

import numpy as np
import pytest
from PIL import Image as PILImage
from scipy import ndimage

from luxel.errors import LuxelError
from luxel.io.images import read_image, write_image
from luxel.textures import ImageTexture, build_texture_table, texture_lookup
from luxel.textures.texture import ENCODING_FLOAT32, ENCODING_LINEAR8, ENCODING_SRGB8
from luxel.util.color import srgb_to_linear


def _lookup_all(tables, tex_id, uv):
    return np.array([texture_lookup(*tables, tex_id, u, v) for u, v in uv])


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
    tables = build_texture_table([ImageTexture(img)])
    uv = rng.uniform(-2.5, 3.5, (400, 2))
    uv[:20] = rng.uniform(-0.1, 0.1, (20, 2))  # straddling the wrap seam
    np.testing.assert_allclose(
        _lookup_all(tables, 0, uv), _reference(img, uv, 1), atol=1e-6
    )


def test_nearest_matches_floor_reference():
    rng = np.random.default_rng(3)
    img = rng.random((6, 9, 3)).astype(np.float32)
    tables = build_texture_table([ImageTexture(img, filter="nearest")])
    uv = rng.uniform(-3, 3, (400, 2))
    col = np.floor(uv[:, 0] * 9).astype(int) % 9
    row = 5 - np.floor(uv[:, 1] * 6).astype(int) % 6
    np.testing.assert_array_equal(_lookup_all(tables, 0, uv), img[row, col])


def test_orientation_texel_centres_and_edges():
    img = np.zeros((2, 3, 3), np.float32)
    img[0, 0] = (1, 0, 0)  # top-left
    img[1, 2] = (0, 0, 1)  # bottom-right
    for filt in ("bilinear", "nearest"):
        tables = build_texture_table([ImageTexture(img, filter=filt)])
        assert texture_lookup(*tables, 0, 0.5 / 3, 0.75) == (1.0, 0.0, 0.0)
        assert texture_lookup(*tables, 0, 2.5 / 3, 0.25) == (0.0, 0.0, 1.0)
    tables = build_texture_table([ImageTexture(img, filter="nearest")])
    assert texture_lookup(*tables, 0, 0.9, 0.0) == (0.0, 0.0, 1.0)  # v = 0: row H-1
    assert texture_lookup(*tables, 0, 0.9, np.nan) == (0.0, 0.0, 0.0)


def test_table_layout_and_multiple_textures():
    rng = np.random.default_rng(4)
    imgs = [rng.random((h, w, 3)).astype(np.float32) for h, w in [(2, 3), (4, 1), (5, 5)]]
    codes = rng.integers(0, 256, (3, 2, 3)).astype(np.uint8)
    texs = [
        ImageTexture(imgs[0]),
        ImageTexture(codes, "nearest", encoding="srgb8"),
        ImageTexture(imgs[1], "nearest"),
        ImageTexture(codes, encoding="linear8"),
        ImageTexture(imgs[2]),
    ]
    tables = build_texture_table(texs)
    texels, texels8, lut, info = tables
    assert texels.dtype == np.float32 and texels8.dtype == np.uint8
    assert lut.dtype == np.float32 and lut.shape == (2, 256)
    assert info.dtype == np.float64 and info.shape == (5, 9)
    # Offsets count values in the table the encoding names.
    np.testing.assert_array_equal(
        info,
        [
            [0, 3, 2, 1, 1, 1, 0, 0, ENCODING_FLOAT32],
            [0, 2, 3, 0, 1, 1, 0, 0, ENCODING_SRGB8],
            [18, 1, 4, 0, 1, 1, 0, 0, ENCODING_FLOAT32],
            [18, 2, 3, 1, 1, 1, 0, 0, ENCODING_LINEAR8],
            [30, 5, 5, 1, 1, 1, 0, 0, ENCODING_FLOAT32],
        ],
    )
    assert texels.shape == (30 + 75,) and texels8.shape == (36,)
    np.testing.assert_array_equal(texels[18:30].reshape(4, 1, 3), imgs[1])  # row 0 = top
    np.testing.assert_array_equal(texels8[18:].reshape(3, 2, 3), codes)
    uv = rng.random((50, 2))
    for k, img in ((0, imgs[0]), (4, imgs[2]), (3, codes / np.float32(255))):
        np.testing.assert_allclose(
            _lookup_all(tables, k, uv), _reference(img, uv, 1), atol=1e-6
        )
    empty = build_texture_table([])
    assert empty[0].shape == (3,)
    assert empty[3].tolist() == [[0, 1, 1, 1, 1, 1, 0, 0, 0]]
    assert texture_lookup(*empty, 0, 0.3, 0.7) == (0.0, 0.0, 0.0)


def test_one_texture_is_its_own_table_without_a_copy():
    """The kernels' table of a single 8-bit texture is that texture's memory (an
    8k texture would otherwise be held twice), typed as every other table (writable)."""
    codes = np.random.default_rng(5).integers(0, 256, (4, 5, 3)).astype(np.uint8)
    tex = ImageTexture(codes, encoding="srgb8")
    texels8 = build_texture_table([tex])[1]
    assert np.shares_memory(texels8, tex.texels) and texels8.flags.writeable
    assert not tex.texels.flags.writeable  # the texture itself stays frozen
    two = build_texture_table([tex, ImageTexture(codes, encoding="linear8")])[1]
    assert not np.shares_memory(two, tex.texels) and two.size == 2 * codes.size
    frozen = codes.copy()
    frozen.setflags(write=False)  # an owner that may not be written: copied instead
    table = build_texture_table([ImageTexture(frozen, encoding="srgb8")])[1]
    assert table.flags.writeable and not np.shares_memory(table, frozen)
    np.testing.assert_array_equal(table, frozen.reshape(-1))


def _previous_decode(path, srgb):
    """luxel's 8-bit decode before textures kept codes (luxel.io.images._read_pil at
    5830867): the whole image in float64, then float32."""
    with PILImage.open(path) as im:
        a = np.asarray(im, dtype=np.float64) / 255.0
    return (srgb_to_linear(a) if srgb else a).astype(np.float32)


@pytest.mark.parametrize("srgb", [True, False])
@pytest.mark.parametrize("filt", ["bilinear", "nearest"])
def test_8_bit_texture_looks_up_what_the_float_decode_did(tmp_path, srgb, filt):
    rng = np.random.default_rng(6)
    codes = rng.integers(0, 256, (17, 19, 3)).astype(np.uint8)
    codes.reshape(-1)[:256] = np.arange(256)  # every code
    PILImage.fromarray(codes, "RGB").save(tmp_path / "t.png")
    tex = ImageTexture.from_file(tmp_path / "t.png", srgb=srgb, filter=filt)
    assert tex.encoding == ("srgb8" if srgb else "linear8")
    assert tex.texels.dtype == np.uint8
    np.testing.assert_array_equal(tex.texels, codes)
    before = _previous_decode(tmp_path / "t.png", srgb)
    np.testing.assert_array_equal(tex.linear(), before)  # bit for bit
    np.testing.assert_array_equal(read_image(tmp_path / "t.png", srgb=srgb), before)
    tables = build_texture_table([tex, ImageTexture(before, filt)])
    uv = rng.uniform(-2.5, 3.5, (600, 2))
    uv[:30] = rng.uniform(-0.05, 0.05, (30, 2))  # across the wrap seam
    uv[30:60] = (np.floor(uv[30:60] * 19) + 0.5) / 19  # texel centres
    np.testing.assert_array_equal(_lookup_all(tables, 0, uv), _lookup_all(tables, 1, uv))


def test_loading_an_8_bit_texture_allocates_no_float_image(tmp_path):
    """numpy's allocations are traced: a float32 or float64 copy of the image, or a
    second copy of its codes, would show in the peak."""
    codes = np.random.default_rng(7).integers(0, 256, (2048, 2048, 3)).astype(np.uint8)
    PILImage.fromarray(codes, "RGB").save(tmp_path / "big.png", compress_level=1)
    tracemalloc.start()
    try:
        tex = ImageTexture.from_file(tmp_path / "big.png")
        tables = build_texture_table([tex])
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert np.shares_memory(tables[1], tex.texels)
    assert peak < 1.5 * codes.nbytes, peak / codes.nbytes  # float32 would be 4x


def test_image_texture_validation_and_from_file(tmp_path):
    with pytest.raises(LuxelError, match="shape"):
        ImageTexture(np.zeros((4, 4)))
    with pytest.raises(LuxelError, match="filter"):
        ImageTexture(np.zeros((1, 1, 3)), filter="cubic")
    with pytest.raises(LuxelError, match="unknown texture encoding 'srgb'"):
        ImageTexture(np.zeros((1, 1, 3), np.uint8), encoding="srgb")
    with pytest.raises(LuxelError, match="must be uint8 codes, got float64"):
        ImageTexture(np.zeros((1, 1, 3)), encoding="linear8")
    tex = ImageTexture(np.zeros((2, 3, 3), np.float64))
    assert tex.texels.dtype == np.float32 and (tex.width, tex.height) == (3, 2)
    assert tex.encoding == "float32" and tex.linear() is tex.texels
    with pytest.raises(ValueError):
        tex.texels[0, 0, 0] = 1.0  # frozen
    codes = ImageTexture(np.full((1, 1, 3), 255, np.uint8), encoding="linear8")
    with pytest.raises(ValueError):
        codes.texels[0, 0, 0] = 1  # frozen too
    PILImage.new("RGB", (2, 1), (255, 0, 0)).save(tmp_path / "t.png")
    tex = ImageTexture.from_file(
        tmp_path / "t.png", srgb=False, filter="nearest", uv_scale=(2, 3)
    )
    assert tex.filter == "nearest" and tex.uv_scale == (2.0, 3.0)
    assert tex.encoding == "linear8"
    np.testing.assert_array_equal(tex.texels[0, 1], [255, 0, 0])
    np.testing.assert_array_equal(tex.linear()[0, 1], [1.0, 0.0, 0.0])
    write_image(tmp_path / "t.exr", np.full((1, 2, 3), 0.25, np.float32))
    tex = ImageTexture.from_file(tmp_path / "t.exr")
    assert tex.encoding == "float32" and tex.texels.dtype == np.float32


def test_uv_mapping_scales_and_offsets_the_lookup():
    """pbrt-v4's UVMapping: lookup (u, v) = plain lookup (su u + du, sv v + dv)."""
    rng = np.random.default_rng(7)
    img = rng.random((5, 7, 3)).astype(np.float32)
    plain = ImageTexture(img)
    mapped = ImageTexture(img, uv_scale=(2.0, -3.0), uv_offset=(0.1, 0.25))
    tables = build_texture_table([plain, mapped])
    uv = rng.uniform(-1.0, 2.0, (200, 2))
    moved = np.stack([2.0 * uv[:, 0] + 0.1, -3.0 * uv[:, 1] + 0.25], axis=1)
    np.testing.assert_allclose(
        _lookup_all(tables, 1, uv), _lookup_all(tables, 0, moved), atol=1e-6
    )
    # The identity mapping is the default and changes nothing.
    assert plain.uv_scale == (1.0, 1.0) and plain.uv_offset == (0.0, 0.0)
    with pytest.raises(LuxelError, match="'uv_scale' must be two finite numbers"):
        ImageTexture(img, uv_scale=(1.0, float("nan")))
    with pytest.raises(LuxelError, match="'uv_offset' must be two finite numbers"):
        ImageTexture(img, uv_offset=(1.0,))
