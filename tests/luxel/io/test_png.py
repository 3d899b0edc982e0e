"""luxel's streaming PNG reader against pixels filtered by the specification's own
formulas (a small encoder here) and against Pillow's decoder, and its refusals."""

import io
import struct
import zlib

import numpy as np
import pytest
from PIL import Image as PILImage

from luxel.errors import LuxelError
from luxel.io import png

_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}


def _chunk(ctype: bytes, data: bytes) -> bytes:
    crc = zlib.crc32(data, zlib.crc32(ctype))
    return struct.pack(">I", len(data)) + ctype + data + struct.pack(">I", crc)


def _filter_row(kind: int, cur: np.ndarray, prev: np.ndarray, bpp: int) -> bytes:
    """PNG section 9.2, forward: Filt(x) = Orig(x) - predictor, modulo 256."""
    x = cur.astype(np.int64)
    b = prev.astype(np.int64)
    a = np.concatenate([np.zeros(bpp, np.int64), x[:-bpp]])
    c = np.concatenate([np.zeros(bpp, np.int64), b[:-bpp]])
    if kind == 0:
        pred = np.zeros_like(x)
    elif kind == 1:
        pred = a
    elif kind == 2:
        pred = b
    elif kind == 3:
        pred = (a + b) // 2
    else:
        p = a + b - c
        pa, pb, pc = np.abs(p - a), np.abs(p - b), np.abs(p - c)
        pred = np.where((pa <= pb) & (pa <= pc), a, np.where(pb <= pc, b, c))
    return bytes([kind]) + ((x - pred) % 256).astype(np.uint8).tobytes()


def encode(samples, color, filters, *, palette=None, idat_size=1 << 16, size=None):
    """A PNG of ``samples`` ((H, W, channels) uint8), row y filtered with
    ``filters[y % len(filters)]``, the zlib stream split into IDAT chunks of
    ``idat_size`` bytes, with ancillary chunks around them."""
    h, w = samples.shape[:2]
    bpp = _CHANNELS[color]
    rows = samples.reshape(h, w * bpp)
    raw = bytearray()
    prev = np.zeros(w * bpp, np.uint8)
    for y in range(h):
        raw += _filter_row(filters[y % len(filters)], rows[y], prev, bpp)
        prev = rows[y]
    z = zlib.compress(bytes(raw), 9)
    width, height = size or (w, h)
    out = png.SIGNATURE + _chunk(
        b"IHDR", struct.pack(">IIBBBBB", width, height, 8, color, 0, 0, 0)
    )
    out += _chunk(b"gAMA", struct.pack(">I", 45455))  # skipped: decoded as sRGB
    if palette is not None:
        out += _chunk(b"PLTE", palette.tobytes())
    for i in range(0, len(z), idat_size):
        out += _chunk(b"IDAT", z[i : i + idat_size])
    out += _chunk(b"tEXt", b"Comment\x00after the data")
    return out + _chunk(b"IEND", b"")


def decode(data: bytes) -> np.ndarray:
    f = io.BytesIO(data)
    header = png.read_header(f)
    assert png.supported(header)
    return png.read_rgb8(f, header)


def pillow_rgb(data: bytes) -> np.ndarray:
    with PILImage.open(io.BytesIO(data)) as im:
        return np.asarray(im.convert("RGBA").convert("RGB"))


def _samples(rng, h, w, color):
    if color == 3:
        return rng.integers(0, 20, (h, w, 1)).astype(np.uint8)
    # Smooth ramps plus noise, so that every predictor has something to predict.
    ramp = np.add.outer(np.arange(h) * 3, np.arange(w) * 5)[:, :, None]
    noise = rng.integers(0, 8, (h, w, _CHANNELS[color]))
    return ((ramp + noise * np.arange(1, _CHANNELS[color] + 1)) % 256).astype(np.uint8)


def _expected_rgb(samples, color, palette):
    if color == 3:
        return palette[samples[:, :, 0]]
    if color in (0, 4):
        return np.repeat(samples[:, :, :1], 3, axis=2)
    return samples[:, :, :3]


@pytest.mark.parametrize("color", [0, 2, 3, 4, 6])
@pytest.mark.parametrize("filters", [[0], [1], [2], [3], [4], [4, 0, 3, 1, 2]])
def test_every_filter_and_colour_type(color, filters):
    rng = np.random.default_rng(color * 10 + len(filters) + filters[0])
    samples = _samples(rng, 23, 17, color)
    palette = rng.integers(0, 256, (20, 3)).astype(np.uint8) if color == 3 else None
    data = encode(samples, color, filters, palette=palette, idat_size=37)
    got = decode(data)
    assert got.dtype == np.uint8 and got.shape == (23, 17, 3)
    np.testing.assert_array_equal(got, _expected_rgb(samples, color, palette))
    np.testing.assert_array_equal(got, pillow_rgb(data))  # an independent decoder


@pytest.mark.parametrize(
    ("h", "w"), [(1, 1), (3, 400_000), (3000, 500), (700, 1)]
)  # rows longer than a block, many blocks, one-pixel rows
def test_sizes_across_block_boundaries(h, w):
    rng = np.random.default_rng(h + w)
    samples = rng.integers(0, 256, (h, w, 3)).astype(np.uint8)
    data = encode(samples, 2, [4, 1, 2, 3, 0], idat_size=100_003)
    np.testing.assert_array_equal(decode(data), samples)


@pytest.mark.parametrize("mode", ["RGB", "RGBA", "L", "LA", "P"])
def test_files_pillow_writes(mode):
    rng = np.random.default_rng(len(mode))
    for trial in range(6):
        h, w = rng.integers(1, 60, 2)
        rgb = rng.integers(0, 256, (h, w, 3)).astype(np.uint8)
        if trial % 2:
            rgb = np.cumsum(rgb, axis=1, dtype=np.uint8)  # smoother: other filters
        im = PILImage.fromarray(rgb, "RGB")
        im = im.quantize(40) if mode == "P" else im.convert(mode)
        buf = io.BytesIO()
        im.save(buf, format="PNG", optimize=bool(trial % 3), compress_level=trial)
        np.testing.assert_array_equal(decode(buf.getvalue()), pillow_rgb(buf.getvalue()))


def test_supported_leaves_the_rest_to_pillow():
    buf = io.BytesIO()
    PILImage.fromarray(np.zeros((2, 2), np.uint16)).save(buf, format="PNG")
    buf.seek(0)
    header = png.read_header(buf)
    assert header.bit_depth == 16 and not png.supported(header)
    buf = io.BytesIO()
    PILImage.new("1", (3, 2)).save(buf, format="PNG")
    buf.seek(0)
    assert not png.supported(png.read_header(buf))


def _refused(data: bytes, match: str) -> LuxelError:
    with pytest.raises(LuxelError, match=match) as info:
        decode(data)
    assert "\n" not in str(info.value)  # one line
    return info.value


def test_truncated_or_corrupt_data_is_one_line():
    rng = np.random.default_rng(9)
    samples = rng.integers(0, 256, (40, 30, 3)).astype(np.uint8)
    data = encode(samples, 2, [0, 1, 2, 3, 4], idat_size=1000)
    ihdr_end = 8 + 25
    data_end = data.index(b"tEXt") - 4  # the end of the last IDAT chunk
    for cut in (ihdr_end + 4, ihdr_end + 40, len(data) // 2, data_end - 10):
        err = _refused(data[:cut], "truncated")
        assert err.element == "IDAT"
    # A flipped bit in the compressed data: the chunk's CRC no longer matches.
    first_idat = data.index(b"IDAT") + 4
    np.testing.assert_array_equal(decode(data[: data_end + 4]), samples)  # no IEND: ok
    bad = bytearray(data)
    bad[first_idat + 20] ^= 0x10
    _refused(bytes(bad), "CRC mismatch")
    # An unknown filter type (the first byte of the first scanline).
    rows = [bytes([5 if y == 0 else 0]) + r.tobytes() for y, r in enumerate(samples)]
    z = zlib.compress(b"".join(rows))
    head = data[:ihdr_end]
    _refused(head + _chunk(b"IDAT", z) + _chunk(b"IEND", b""), "unknown filter type 5")
    _refused(head + _chunk(b"IDAT", b"\x78\x9cnot zlib at all"), "corrupt compressed")


def test_a_huge_size_with_tiny_data_is_refused_before_allocating():
    samples = np.zeros((2, 2, 3), np.uint8)
    data = encode(samples, 2, [0], size=(16000, 16000))  # 768 MB declared, ~50 bytes
    err = _refused(data, r"cannot hold 16000 x 16000 pixels \(deflate expands at most")
    assert err.element == "IDAT"


def test_bad_headers_and_chunks():
    samples = np.zeros((2, 2, 1), np.uint8)
    good = encode(samples, 0, [0])
    with pytest.raises(LuxelError, match="bad signature"):
        png.read_header(io.BytesIO(b"\x89PNG\r\n\x1a\x00" + good[8:]))
    bad_depth = png.SIGNATURE + _chunk(
        b"IHDR", struct.pack(">IIBBBBB", 2, 2, 3, 2, 0, 0, 0)
    )
    with pytest.raises(LuxelError, match="bit depth 3 is not allowed for colour type 2"):
        png.read_header(io.BytesIO(bad_depth))
    zero = png.SIGNATURE + _chunk(b"IHDR", struct.pack(">IIBBBBB", 0, 2, 8, 2, 0, 0, 0))
    with pytest.raises(LuxelError, match="bad image size 0 x 2"):
        png.read_header(io.BytesIO(zero))
    ihdr = bytearray(good[:33])
    ihdr[20] ^= 1  # a changed IHDR byte (the height) fails its CRC
    with pytest.raises(LuxelError, match="CRC mismatch"):
        png.read_header(io.BytesIO(bytes(ihdr)))
    # A palette image without PLTE, and a critical chunk luxel does not know.
    pal = encode(np.zeros((2, 2, 1), np.uint8), 3, [0], palette=None)
    _refused(pal, "a palette image without a palette")
    unknown = good[:33] + _chunk(b"ZZZZ", b"x") + good[33:]
    _refused(unknown, "unknown critical chunk 'ZZZZ'")
    huge = good[:33] + struct.pack(">I", 1 << 31) + b"IDAT"
    _refused(huge, "chunk length 2147483648 is over 2")
