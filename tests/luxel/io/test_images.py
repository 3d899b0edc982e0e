"""Image I/O: round trips through files, row order, atomic writes, the RGBE reader, the
precision images are kept at, and the limits and damaged files readers refuse."""

import io
import math
import os
import struct
import zlib
from pathlib import Path

import numpy as np
import OpenEXR
import pytest
from PIL import Image as PILImage

from luxel.errors import LuxelError
from luxel.io import images
from luxel.io.images import (
    ENCODINGS_8BIT,
    decode_image,
    decode_table,
    decode_tables,
    encode_png,
    read_image,
    read_image_stored,
    stored_to_linear,
    to_srgb8,
    write_image,
)
from luxel.util import limits
from luxel.util.color import srgb_to_linear


def _random_rgb(rng, h=5, w=7, scale=10.0):
    return (rng.random((h, w, 3)) * scale).astype(np.float32)


# ---- EXR ----------------------------------------------------------------------------


def test_exr_round_trip_exact_and_row_order(tmp_path):
    rgb = _random_rgb(np.random.default_rng(0))
    rgb[0] = (1.0, 2.0, 3.0)  # a marked top row
    write_image(tmp_path / "a.exr", rgb)
    back = read_image(tmp_path / "a.exr")
    assert back.dtype == np.float32 and back.shape == (5, 7, 3)
    np.testing.assert_array_equal(back, rgb)
    np.testing.assert_array_equal(back[0], np.tile([1.0, 2.0, 3.0], (7, 1)))
    # Independent check of the stored layout through OpenEXR's own reader.
    with OpenEXR.File(str(tmp_path / "a.exr")) as f:
        assert f.header()["compression"] == OpenEXR.ZIP_COMPRESSION
        np.testing.assert_array_equal(f.channels()["RGB"].pixels, rgb)


def test_exr_exposure_only_when_given(tmp_path):
    rgb = _random_rgb(np.random.default_rng(1))
    write_image(tmp_path / "e.exr", rgb, exposure=1.0)
    np.testing.assert_allclose(read_image(tmp_path / "e.exr"), 2.0 * rgb, rtol=1e-6)


def test_exr_half_channels_and_luminance_only(tmp_path):
    rng = np.random.default_rng(2)
    r, g, b = (rng.random((4, 6)).astype(np.float16) for _ in range(3))
    header = {"compression": OpenEXR.NO_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"R": r, "G": g, "B": b, "A": g}) as f:
        f.write(str(tmp_path / "h.exr"))
    np.testing.assert_array_equal(read_image(tmp_path / "h.exr"), np.stack([r, g, b], -1))
    y = rng.random((3, 2)).astype(np.float32)
    header = {"compression": OpenEXR.NO_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"Y": y}) as f:  # a fresh header: File() fills in sizes
        f.write(str(tmp_path / "y.exr"))
    np.testing.assert_array_equal(
        read_image(tmp_path / "y.exr"), np.repeat(y[..., None], 3, 2)
    )


# ---- PNG and other 8-bit formats -----------------------------------------------------


def test_png_round_trip_is_exact_in_8_bit(tmp_path):
    codes = np.random.default_rng(3).integers(0, 256, (6, 4, 3)).astype(np.uint8)
    linear = srgb_to_linear(codes / 255.0)
    write_image(tmp_path / "a.png", linear)
    with PILImage.open(tmp_path / "a.png") as im:  # independent decoder
        assert im.mode == "RGB"
        np.testing.assert_array_equal(np.asarray(im), codes)  # row 0 = top
    np.testing.assert_allclose(read_image(tmp_path / "a.png"), linear, atol=1e-6)
    np.testing.assert_allclose(
        read_image(tmp_path / "a.png", srgb=False), codes / 255.0, atol=1e-7
    )


def test_png_clamps_nan_and_exposure():
    rgb = np.array([[[np.nan, -1.0, 2.0], [np.inf, 0.25, 0.0]]], np.float32)
    out = to_srgb8(rgb)
    np.testing.assert_array_equal(out, [[[0, 0, 255], [255, 137, 0]]])  # srgb(0.25)=0.537
    assert to_srgb8(rgb, exposure=2.0)[0, 1, 1] == 255  # 0.25 * 4 = 1
    with PILImage.open(io.BytesIO(encode_png(rgb))) as im:
        np.testing.assert_array_equal(np.asarray(im), out)


@pytest.mark.parametrize(
    ("name", "mode"),
    [("g.png", "L"), ("ga.png", "LA"), ("rgba.png", "RGBA"), ("p.png", "P"),
     ("b.bmp", "RGB"), ("t.tga", "RGB")],
)  # fmt: skip
def test_pillow_formats_broadcast_and_drop_alpha(tmp_path, name, mode):
    rng = np.random.default_rng(4)
    rgb8 = rng.integers(0, 256, (3, 5, 3)).astype(np.uint8)
    im = PILImage.fromarray(rgb8, "RGB")
    if mode == "P":
        im = im.quantize(16)
    elif mode != "RGB":
        im = im.convert(mode)
    im.save(tmp_path / name)
    expected = np.asarray(im.convert("RGB"), dtype=np.float64) / 255.0
    np.testing.assert_allclose(
        read_image(tmp_path / name, srgb=False), expected, atol=1e-7
    )


def test_jpeg_and_16_bit_grey(tmp_path):
    PILImage.new("RGB", (8, 8), (200, 100, 50)).save(tmp_path / "c.jpg", quality=95)
    got = read_image(tmp_path / "c.jpg", srgb=False)
    np.testing.assert_allclose(
        got, np.broadcast_to([200, 100, 50], (8, 8, 3)) / 255, atol=0.02
    )
    grey16 = np.array([[0, 1000], [40000, 65535]], np.uint16)
    PILImage.fromarray(grey16).save(tmp_path / "g16.png")
    got = read_image(tmp_path / "g16.png", srgb=False)
    np.testing.assert_allclose(got[..., 1], grey16 / 65535.0, rtol=1e-6)
    got = read_image(tmp_path / "g16.png")
    np.testing.assert_allclose(got[..., 0], srgb_to_linear(grey16 / 65535.0), rtol=1e-5)


def test_decode_image_bytes():
    buf = io.BytesIO()
    PILImage.new("RGB", (2, 1), (255, 0, 128)).save(buf, format="PNG")
    np.testing.assert_allclose(
        decode_image(buf.getvalue(), srgb=False)[0, 0], [1.0, 0.0, 128 / 255], atol=1e-7
    )
    with pytest.raises(LuxelError):
        decode_image(b"not an image")


# ---- atomic writes ---------------------------------------------------------------------


def _fail_midway(tmp, *args):
    Path(tmp).write_bytes(b"half a file")
    raise RuntimeError("encoder exploded")


@pytest.mark.parametrize(
    ("ext", "encoder"), [(".png", "_write_png"), (".exr", "_write_exr")]
)
def test_failed_write_leaves_old_file_and_no_temp(tmp_path, monkeypatch, ext, encoder):
    target = tmp_path / f"out{ext}"
    old = _random_rgb(np.random.default_rng(5), scale=1.0)
    write_image(target, old)
    before = target.read_bytes()
    monkeypatch.setattr(images, encoder, _fail_midway)
    with pytest.raises(RuntimeError, match="exploded"):
        write_image(target, np.zeros((2, 2, 3)))
    assert target.read_bytes() == before
    assert sorted(os.listdir(tmp_path)) == [target.name]


def test_successful_overwrite_and_permissions(tmp_path):
    target = tmp_path / "o.png"
    write_image(target, np.zeros((2, 2, 3)))
    write_image(target, np.ones((3, 1, 3)))
    assert os.listdir(tmp_path) == ["o.png"]
    assert read_image(target).shape == (3, 1, 3)
    umask = os.umask(0)
    os.umask(umask)
    assert target.stat().st_mode & 0o777 == 0o666 & ~umask


def test_write_errors(tmp_path):
    with pytest.raises(LuxelError, match=r"out\.jpg.*supported: \.exr, \.png"):
        write_image(tmp_path / "out.jpg", np.zeros((1, 1, 3)))
    with pytest.raises(LuxelError, match="missing_dir"):
        write_image(tmp_path / "missing_dir" / "a.png", np.zeros((1, 1, 3)))
    with pytest.raises(ValueError):
        write_image(tmp_path / "a.png", np.zeros((4, 4)))


def test_read_errors(tmp_path):
    with pytest.raises(LuxelError, match="nothere.png.*not found"):
        read_image(tmp_path / "nothere.png")
    (tmp_path / "x.webm").write_bytes(b"")
    with pytest.raises(LuxelError, match=r"x\.webm.*unknown image format"):
        read_image(tmp_path / "x.webm")
    for name in ("bad.png", "bad.exr", "bad.hdr"):
        (tmp_path / name).write_bytes(b"garbage" * 10)
        with pytest.raises(LuxelError, match=name):
            read_image(tmp_path / name)


# ---- Radiance RGBE ---------------------------------------------------------------------


def _to_rgbe(rgb):
    """Ward's float -> RGBE (Graphics Gems II): shared exponent of the largest channel."""
    out = np.zeros(rgb.shape[:2] + (4,), np.uint8)
    for idx in np.ndindex(rgb.shape[:2]):
        m = float(rgb[idx].max())
        if m < 1e-32:
            continue
        mant, e = math.frexp(m)
        out[idx] = [*(int(c * mant * 256.0 / m) for c in rgb[idx]), e + 128]
    return out


def _rle_channel(values):
    """Radiance new-style RLE of one channel: runs of >= 3 equal bytes, else literals."""
    out, i, n = bytearray(), 0, len(values)
    while i < n:
        run = 1
        while i + run < n and run < 127 and values[i + run] == values[i]:
            run += 1
        if run >= 3:
            out += bytes([128 + run, values[i]])
            i += run
            continue
        j = i
        while j < n and j - i < 128:
            if j + 2 < n and values[j] == values[j + 1] == values[j + 2]:
                break
            j += 1
        out += bytes([j - i, *values[i:j]])
        i = j
    return bytes(out)


def _write_hdr(path, rgbe, *, rle, resolution=None, extra=b""):
    h, w = rgbe.shape[:2]
    res = resolution or f"-Y {h} +X {w}"
    data = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n" + extra + b"\n" + res.encode() + b"\n"
    for row in rgbe:
        if rle:
            data += bytes([2, 2, w >> 8, w & 255])
            data += b"".join(_rle_channel(list(row[:, c])) for c in range(4))
        else:
            data += row.tobytes()
    path.write_bytes(data)


def _expected(rgbe):
    e = rgbe[..., 3].astype(np.int64)
    return np.where(
        e[..., None] > 0, (rgbe[..., :3] + 0.5) * np.ldexp(1.0, e - 136)[..., None], 0
    )


@pytest.mark.parametrize("rle", [False, True])
def test_hdr_reader_flat_and_rle(tmp_path, rle):
    rng = np.random.default_rng(6)
    rgb = rng.lognormal(0.0, 2.0, (9, 300, 3))
    rgb[:, 20:200] = (0.5, 4.0, 1e-3)  # long runs, so both RLE branches are exercised
    rgb[2, :5] = 0.0
    rgbe = _to_rgbe(rgb)
    _write_hdr(tmp_path / "a.hdr", rgbe, rle=rle)
    if rle:  # the file really is compressed
        assert (tmp_path / "a.hdr").stat().st_size < rgbe.size
    got = read_image(tmp_path / "a.hdr")
    assert got.shape == (9, 300, 3)
    np.testing.assert_allclose(got, _expected(rgbe), rtol=1e-6)
    # RGBE keeps 8 bits of mantissa relative to the pixel's largest channel.
    err = np.abs(got - rgb).max(axis=2) / np.maximum(rgb.max(axis=2), 1e-30)
    assert err.max() < 1.0 / 128


def test_hdr_orientation_exposure_and_errors(tmp_path):
    rgbe = _to_rgbe(np.random.default_rng(7).random((4, 10, 3)) + 0.1)
    _write_hdr(
        tmp_path / "b.hdr", rgbe, rle=True, resolution="+Y 4 +X 10", extra=b"EXPOSURE=2\n"
    )
    np.testing.assert_allclose(
        read_image(tmp_path / "b.hdr"), _expected(rgbe)[::-1] / 2, 1e-6
    )
    _write_hdr(tmp_path / "c.pic", rgbe, rle=False)
    (tmp_path / "c.pic").write_bytes((tmp_path / "c.pic").read_bytes()[:-7])
    with pytest.raises(LuxelError, match=r"c\.pic.*truncated"):
        read_image(tmp_path / "c.pic")


# ---- stored precision -----------------------------------------------------------------


@pytest.mark.parametrize("name", ["a.png", "a.bmp", "a.tga", "a.jpg", "p.png", "g.png"])
@pytest.mark.parametrize("srgb", [True, False])
def test_8_bit_files_keep_their_codes(tmp_path, name, srgb):
    rgb8 = np.random.default_rng(10).integers(0, 256, (9, 13, 3)).astype(np.uint8)
    im = PILImage.fromarray(rgb8, "RGB")
    if name == "p.png":
        im = im.quantize(32)
    elif name == "g.png":
        im = im.convert("L")
    im.save(tmp_path / name)
    pixels, encoding = read_image_stored(tmp_path / name, srgb=srgb)
    assert pixels.dtype == np.uint8 and pixels.shape == (9, 13, 3)
    assert encoding == ("srgb8" if srgb else "linear8")
    with PILImage.open(tmp_path / name) as back:
        np.testing.assert_array_equal(pixels, np.asarray(back.convert("RGB")))
    # The float decode of the same file is the previous one (5830867), bit for bit:
    # the whole image in float64, then float32.
    with PILImage.open(tmp_path / name) as back:
        a = np.asarray(back.convert("RGB"), dtype=np.float64) / 255.0
    before = (srgb_to_linear(a) if srgb else a).astype(np.float32)
    np.testing.assert_array_equal(read_image(tmp_path / name, srgb=srgb), before)
    np.testing.assert_array_equal(stored_to_linear(pixels, encoding), before)


def test_decode_tables_round_each_code_once():
    codes = np.arange(256) / 255.0
    np.testing.assert_array_equal(
        decode_table("srgb8"), srgb_to_linear(codes).astype(np.float32)
    )
    np.testing.assert_array_equal(decode_table("linear8"), codes.astype(np.float32))
    assert decode_table("srgb8")[255] == 1.0 and decode_table("srgb8")[0] == 0.0
    tables = decode_tables()
    assert tables.flags.writeable and tables.shape == (2, 256)
    np.testing.assert_array_equal(
        tables[ENCODINGS_8BIT.index("linear8")], codes.astype(np.float32)
    )
    with pytest.raises(ValueError):
        decode_table("float32")


def test_float_files_are_float32(tmp_path):
    write_image(tmp_path / "a.exr", np.full((2, 3, 3), 0.5, np.float32))
    grey16 = np.array([[0, 1000], [40000, 65535]], np.uint16)
    PILImage.fromarray(grey16).save(tmp_path / "g16.png")
    _write_hdr(tmp_path / "a.hdr", _to_rgbe(np.ones((2, 9, 3))), rle=False)
    for name in ("a.exr", "g16.png", "a.hdr"):
        pixels, encoding = read_image_stored(tmp_path / name)
        assert encoding == "float32" and pixels.dtype == np.float32, name


def test_pillow_images_are_copied_out_in_strips(tmp_path, monkeypatch):
    """A strip of a few rows at a time (here 2: the width is 13 pixels of 4 bytes)
    gives the whole-image conversion, palettes and 16 bits included."""
    monkeypatch.setattr(images, "_STRIP_BYTES", 2 * 13 * 4)
    rng = np.random.default_rng(11)
    rgb8 = rng.integers(0, 256, (9, 13, 3)).astype(np.uint8)
    PILImage.fromarray(rgb8).convert("RGBA").save(tmp_path / "a.tga")
    PILImage.fromarray(rgb8).save(tmp_path / "a.bmp")
    np.testing.assert_array_equal(read_image_stored(tmp_path / "a.tga")[0], rgb8)
    np.testing.assert_array_equal(read_image_stored(tmp_path / "a.bmp")[0], rgb8)
    grey16 = rng.integers(0, 65536, (9, 13)).astype(np.uint16)
    PILImage.fromarray(grey16).save(tmp_path / "g16.png")
    expected = srgb_to_linear(grey16 / 65535.0).astype(np.float32)
    np.testing.assert_array_equal(read_image(tmp_path / "g16.png")[..., 2], expected)


# ---- limits and damaged files ---------------------------------------------------------


def _one_line_error(path, match):
    with pytest.raises(LuxelError, match=match) as info:
        read_image(path)
    assert "\n" not in str(info.value)
    assert str(info.value).startswith(str(path))  # names the file
    return info.value


def _png_header(width, height):
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    crc = zlib.crc32(ihdr, zlib.crc32(b"IHDR"))
    return (
        b"\x89PNG\r\n\x1a\n"
        + struct.pack(">I", 13)
        + b"IHDR"
        + ihdr
        + struct.pack(">I", crc)
    )


def test_a_png_over_the_pixel_limit_is_refused_from_its_header(tmp_path):
    (tmp_path / "bomb.png").write_bytes(_png_header(100_000, 100_000) + b"\0" * 64)
    err = _one_line_error(
        tmp_path / "bomb.png",
        r"bomb\.png: IHDR: image of 100000 x 100000 pixels is over the limit of "
        r"268435456 pixels \(2\^28",
    )
    assert err.element == "IHDR"
    assert limits.MAX_IMAGE_PIXELS == 1 << 28


def test_a_png_declaring_more_than_its_data_holds(tmp_path):
    # 16384 x 16384 is within the limit; 40 bytes of zlib data cannot hold 805 MB.
    idat = zlib.compress(b"\0" * 1000)
    crc = zlib.crc32(idat, zlib.crc32(b"IDAT"))
    body = struct.pack(">I", len(idat)) + b"IDAT" + idat + struct.pack(">I", crc)
    (tmp_path / "thin.png").write_bytes(_png_header(16384, 16384) + body)
    _one_line_error(tmp_path / "thin.png", r"thin\.png: IDAT: .* cannot hold 16384 x")


def test_a_truncated_png_is_one_line(tmp_path):
    rgb8 = np.random.default_rng(12).integers(0, 256, (64, 64, 3)).astype(np.uint8)
    buf = io.BytesIO()
    PILImage.fromarray(rgb8).save(buf, format="PNG")
    (tmp_path / "cut.png").write_bytes(buf.getvalue()[: len(buf.getvalue()) // 2])
    _one_line_error(tmp_path / "cut.png", r"cut\.png: IDAT: truncated")
    with pytest.raises(LuxelError, match="cannot decode image.*truncated"):
        decode_image(buf.getvalue()[:-100])


def test_a_bmp_over_the_limit_is_refused_before_decoding(tmp_path):
    # BITMAPFILEHEADER and BITMAPINFOHEADER of a 20000 x 20000 24-bit image, no pixels.
    info = struct.pack("<IiiHHIIiiII", 40, 20000, 20000, 1, 24, 0, 0, 2835, 2835, 0, 0)
    (tmp_path / "big.bmp").write_bytes(b"BM" + struct.pack("<IHHI", 54, 0, 0, 54) + info)
    _one_line_error(
        tmp_path / "big.bmp", r"big\.bmp: BMP header: image of 20000 x 20000 pixels"
    )


def test_pillows_own_limit_gives_way_to_luxels_and_is_restored(tmp_path, monkeypatch):
    """With Pillow's limit at 10 pixels, Pillow itself refuses an 8 x 8 image; luxel
    reads it (its one limit is MAX_IMAGE_PIXELS) and leaves the user's setting."""
    monkeypatch.setattr(PILImage, "MAX_IMAGE_PIXELS", 10)
    PILImage.new("RGB", (8, 8), (10, 20, 30)).save(tmp_path / "c.jpg")
    with pytest.raises(PILImage.DecompressionBombError):
        PILImage.open(tmp_path / "c.jpg")
    pixels, _ = read_image_stored(tmp_path / "c.jpg")
    assert pixels.shape == (8, 8, 3)
    assert PILImage.MAX_IMAGE_PIXELS == 10


@pytest.mark.parametrize(
    ("name", "element"),
    [("a.png", "IHDR"), ("a.jpg", "JPEG header"), ("a.bmp", "BMP header"),
     ("a.exr", "dataWindow"), ("a.hdr", "resolution line")],
)  # fmt: skip
def test_every_format_checks_the_limit(tmp_path, monkeypatch, name, element):
    rgb = np.full((5, 9, 3), 0.5, np.float32)
    if name == "a.hdr":
        _write_hdr(tmp_path / name, _to_rgbe(rgb), rle=False)
    elif name == "a.exr":
        write_image(tmp_path / name, rgb)
    else:
        PILImage.new("RGB", (9, 5)).save(tmp_path / name)
    monkeypatch.setattr(limits, "MAX_IMAGE_PIXELS", 44)
    err = _one_line_error(tmp_path / name, "of 9 x 5 pixels is over the limit of 44 ")
    assert err.element == element
    monkeypatch.setattr(limits, "MAX_IMAGE_PIXELS", 45)
    assert read_image(tmp_path / name).shape == (5, 9, 3)


def test_hdr_header_claims_are_checked_before_allocating(tmp_path):
    head = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n"
    (tmp_path / "huge.hdr").write_bytes(head + b"-Y 100000 +X 100000\n" + b"\2\2" * 8)
    err = _one_line_error(
        tmp_path / "huge.hdr", "image of 100000 x 100000 pixels is over the limit"
    )
    assert err.element == "resolution line"
    (tmp_path / "thin.hdr").write_bytes(head + b"-Y 8000 +X 8000\n" + b"\2\2" * 8)
    _one_line_error(tmp_path / "thin.hdr", "16 bytes of scanline data cannot hold 8000")
    (tmp_path / "digits.hdr").write_bytes(head + b"-Y " + b"9" * 400 + b" +X 2\n")
    _one_line_error(tmp_path / "digits.hdr", "unsupported Radiance resolution line")
    for value in (b"0", b"-1", b"nan", b"x"):
        (tmp_path / "e.hdr").write_bytes(
            b"#?RADIANCE\nEXPOSURE=" + value + b"\n\n-Y 1 +X 1\n\0\0\0\0"
        )
        _one_line_error(tmp_path / "e.hdr", "EXPOSURE must be a positive number")
