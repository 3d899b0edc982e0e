"""Hostile image files: PNG, Radiance HDR, OpenEXR, and JPEG / TGA / BMP through Pillow.

Input classes
    PNG: sizes that lie (0, 2^31 - 1, and real decompression bombs: a 9000 x 9000 or
    20000 x 20000 image of zeros in a few hundred kilobytes), every bit depth and colour
    type and invalid ones, IDAT streams that are truncated, random or too short,
    palettes missing or short, bad CRCs, chunks out of order or missing (IHDR, IEND).
    Radiance HDR: magic, FORMAT and EXPOSURE lines (0, negative, NaN, 400 digits),
    resolution lines that lie (huge, negative, transposed, malformed), flat and
    run-length scanlines that are truncated, overflow their line or have bad markers.
    OpenEXR: headers whose data window is huge, inverted or overflowing, channels with
    bad pixel types or zero sampling, unknown compressions over raw data, offset tables
    and chunk sizes that lie, tiled and long-name flags without the attributes.
    JPEG / TGA / BMP: small valid files from Pillow with the size fields of TGA and BMP
    headers rewritten, and byte mutations. Every format also as random bytes.
"""

from __future__ import annotations

import io
import struct
import zlib
from functools import lru_cache

from hypothesis import strategies as st

from luxel_fuzz.common import knobs, mutate, png_chunk
from luxel_fuzz.sandbox import Case

__all__ = ["png_bytes", "hdr_bytes", "exr_bytes", "pillow_bytes", "image_cases"]

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# (bit depth, colour type) pairs the PNG specification allows, and the bytes a pixel
# holds at 8 bits (palette: 1, grey: 1, grey + alpha: 2, RGB: 3, RGBA: 4).
_PNG_MODES = [(8, 0), (8, 2), (8, 6), (16, 0), (16, 2), (8, 3), (1, 0), (4, 3), (8, 4)]
_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}


def _row_bytes(width: int, depth: int, colour: int) -> int:
    return (width * _CHANNELS.get(colour, 3) * depth + 7) // 8


@lru_cache(maxsize=4)
def _zero_stream(width: int, height: int, depth: int, colour: int) -> bytes:
    """The zlib stream of a ``width`` x ``height`` image of zeros: a few hundred
    kilobytes for hundreds of megabytes of pixels (a decompression bomb)."""
    z = zlib.compressobj(9)
    row = b"\0" * (1 + _row_bytes(width, depth, colour))
    block = row * max(1, (1 << 20) // len(row))
    rows_per_block = len(block) // len(row)
    out = []
    for _ in range(height // rows_per_block):
        out.append(z.compress(block))
    out.append(z.compress(row * (height % rows_per_block)))
    out.append(z.flush())
    return b"".join(out)


def png_bytes(draw) -> bytes:
    k = draw(knobs())
    depth, colour = draw(st.sampled_from(_PNG_MODES))
    if k.numbers:
        depth = draw(st.sampled_from([depth, depth, 3, 32, 0]))
        colour = draw(st.sampled_from([colour, colour, 5, 7, 255]))
    width, height = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    bomb = k.structure and draw(st.integers(0, 3)) == 0
    if bomb:
        width, height, depth, colour = draw(
            st.sampled_from(
                [(9000, 9000, 8, 0), (20000, 20000, 8, 0), (4000, 16000, 8, 2)]
            )
        )
        idat = _zero_stream(width, height, depth, colour)
    else:
        raw = b"".join(
            b"\0" + draw(st.binary(min_size=n, max_size=n))
            for n in [_row_bytes(width, depth, colour)] * height
        )
        idat = zlib.compress(raw)
    shown_w, shown_h = width, height
    if k.numbers and draw(st.booleans()):
        shown_w = draw(st.sampled_from([0, 1, 2**31 - 1, 2**32 - 1, 100000, width + 1]))
        shown_h = draw(st.sampled_from([0, 1, 2**31 - 1, 2**32 - 1, 100000, height + 1]))
    ihdr = struct.pack(">IIBBBBB", shown_w, shown_h, depth, colour, 0, 0, 0)
    crc = not (k.structure and draw(st.integers(0, 4)) == 0)
    chunks = [png_chunk(b"IHDR", ihdr, crc=crc)]
    if colour == 3 and not (k.structure and draw(st.booleans())):
        entries = draw(st.integers(1, 256) if k.numbers else st.just(256))
        chunks.append(png_chunk(b"PLTE", bytes(3 * entries)))
    if k.structure and draw(st.booleans()):
        chunks.append(png_chunk(b"tRNS", draw(st.binary(max_size=8))))
    if k.structure and draw(st.booleans()):
        idat = draw(
            st.sampled_from([idat[: len(idat) // 2], b"", b"\x78\x9c" + idat[2:10]])
        )
    chunks.append(png_chunk(b"IDAT", idat, crc=crc))
    if not (k.structure and draw(st.booleans())):
        chunks.append(png_chunk(b"IEND", b""))
    if k.structure:
        chunks = draw(st.permutations(chunks))
    data = _PNG_SIGNATURE + b"".join(chunks)
    if k.bytes and not bomb:
        data = mutate(draw, data)
    return data


def hdr_bytes(draw) -> bytes:
    k = draw(knobs())
    width, height = draw(st.integers(1, 40)), draw(st.integers(1, 4))
    lines = [
        draw(
            st.sampled_from(
                [b"#?RADIANCE", b"#?RGBE"]
                + ([b"#?XYZE", b"RADIANCE"] if k.structure else [])
            )
        )
    ]
    lines.append(
        b"FORMAT="
        + draw(
            st.sampled_from(
                [b"32-bit_rle_rgbe"] + ([b"32-bit_rle_xyze", b""] if k.structure else [])
            )
        )
    )
    if draw(st.booleans()):
        exposure = draw(
            st.sampled_from(
                ["1", "0.5", "2"]
                + (
                    ["0", "-1", "nan", "inf", "1e400", "1e-400", "1" * 400, "x"]
                    if k.numbers
                    else []
                )
            )
        )
        lines.append(b"EXPOSURE=" + exposure.encode())
    header = b"\n".join(lines) + b"\n\n"
    y, x = str(height), str(width)
    if k.numbers and draw(st.booleans()):
        y = draw(
            st.sampled_from(["0", "-3", "1000000000", "2147483648", "9" * 400, "x", y])
        )
        x = draw(
            st.sampled_from(["0", "-3", "1000000000", "2147483648", "9" * 400, "x", x])
        )
    order = draw(
        st.sampled_from(
            [("-Y", "+X"), ("+Y", "+X"), ("-Y", "-X")]
            + ([("+X", "-Y"), ("-Z", "+X")] if k.structure else [])
        )
    )
    res = f"{order[0]} {y} {order[1]} {x}\n".encode()
    rle = 8 <= width <= 32767 and draw(st.booleans())
    body = b""
    for _ in range(height):
        if rle:
            body += bytes([2, 2, width >> 8, width & 255])
            for _ in range(4):
                left = width
                while left:
                    run = min(left, draw(st.integers(1, 127)))
                    if draw(st.booleans()):
                        count = (
                            run + 128
                            if not k.structure
                            else draw(st.sampled_from([run + 128, 255, 129]))
                        )
                        body += bytes([count, draw(st.integers(0, 255))])
                    else:
                        count = (
                            run
                            if not k.structure
                            else draw(st.sampled_from([run, 0, 128]))
                        )
                        body += bytes([count]) + draw(
                            st.binary(min_size=run, max_size=run)
                        )
                    left -= run
        else:
            body += draw(st.binary(min_size=4 * width, max_size=4 * width))
    data = header + res + body
    if k.structure and draw(st.booleans()):
        data = data[: draw(st.integers(0, len(data)))]
    if k.bytes:
        data = mutate(draw, data)
    return data


def _attr(name: bytes, kind: bytes, value: bytes) -> bytes:
    return name + b"\0" + kind + b"\0" + struct.pack("<i", len(value)) + value


def exr_bytes(draw) -> bytes:
    """A scanline OpenEXR file without compression (or with a lying one)."""
    k = draw(knobs())
    width, height = draw(st.integers(1, 4)), draw(st.integers(1, 4))
    names = draw(
        st.sampled_from([[b"B", b"G", b"R"], [b"A", b"B", b"G", b"R"], [b"Y"], [b"Z"]])
    )
    ptype = draw(st.sampled_from([1, 2, 0]))  # half, float, uint
    size = {0: 4, 1: 2, 2: 4}[ptype]
    chlist = b""
    for name in names:
        t = (
            ptype
            if not k.numbers
            else draw(st.sampled_from([ptype, ptype, 3, -1, 2**31 - 1]))
        )
        xs, ys = (
            (1, 1)
            if not k.numbers
            else draw(
                st.sampled_from(
                    [(1, 1), (1, 1), (0, 1), (2**31 - 1, 1), (-1, -1), (3, 5)]
                )
            )
        )
        chlist += name + b"\0" + struct.pack("<iB3xii", t, 0, xs, ys)
    chlist += b"\0"
    window = (0, 0, width - 1, height - 1)
    if k.numbers and draw(st.booleans()):
        window = draw(
            st.sampled_from(
                [
                    (0, 0, 2**30, 2**30),
                    (0, 0, -5, -5),
                    (-(2**31), -(2**31), 2**31 - 1, 2**31 - 1),
                    (0, 0, 65535, 0),
                    (0, 0, 0, 10**6),
                    (5, 5, 4, 4),
                ]
            )
        )
    compression = (
        0
        if not k.numbers
        else draw(st.sampled_from([0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 200]))
    )
    header = b"".join(
        [
            _attr(b"channels", b"chlist", chlist),
            _attr(b"compression", b"compression", bytes([compression])),
            _attr(b"dataWindow", b"box2i", struct.pack("<4i", *window)),
            _attr(
                b"displayWindow",
                b"box2i",
                struct.pack("<4i", 0, 0, width - 1, height - 1),
            ),
            _attr(b"lineOrder", b"lineOrder", b"\0"),
            _attr(b"pixelAspectRatio", b"float", struct.pack("<f", 1.0)),
            _attr(b"screenWindowCenter", b"v2f", struct.pack("<2f", 0, 0)),
            _attr(b"screenWindowWidth", b"float", struct.pack("<f", 1.0)),
        ]
    )
    if k.structure and draw(st.booleans()):
        parts = header.split(b"\0", 1)
        header = draw(
            st.sampled_from(
                [
                    header[: len(header) // 2],
                    parts[-1],
                    header + _attr(b"tiles", b"tiledesc", b"\1"),
                ]
            )
        )
    flags = 2
    if k.structure and draw(st.booleans()):
        flags |= draw(st.sampled_from([0x200, 0x400, 0x800, 0x1000]))
    start = 8 + len(header) + 1 + 8 * height
    row = size * width * len(names)
    table = b"".join(struct.pack("<Q", start + y * (8 + row)) for y in range(height))
    if k.numbers and draw(st.booleans()):
        table = b"".join(
            struct.pack("<Q", draw(st.sampled_from([0, 2**63, 2**64 - 1, start + 4, 7])))
            for _ in range(height)
        )
    chunks = b""
    for y in range(height):
        n = (
            row
            if not k.numbers
            else draw(st.sampled_from([row, row, 0, -1, 2**31 - 1, row + 4]))
        )
        chunks += struct.pack("<ii", y, n) + draw(st.binary(min_size=row, max_size=row))
    data = struct.pack("<ii", 20000630, flags) + header + b"\0" + table + chunks
    if k.bytes:
        data = mutate(draw, data)
    return data


def pillow_bytes(draw, fmt: str) -> bytes:
    """A small valid JPEG, TGA or BMP written by Pillow, its size fields and bytes
    mutated."""
    from PIL import Image

    k = draw(knobs())
    w, h = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    mode = draw(st.sampled_from(["RGB", "L"] + (["RGBA"] if fmt != "JPEG" else [])))
    img = Image.frombytes(
        mode,
        (w, h),
        draw(st.binary(min_size=w * h * len(mode), max_size=w * h * len(mode))),
    )
    out = io.BytesIO()
    img.save(out, format=fmt)
    data = bytearray(out.getvalue())
    if k.numbers and fmt == "BMP" and len(data) >= 26:
        struct.pack_into(
            "<ii",
            data,
            18,
            draw(st.sampled_from([w, 0, -w, 2**31 - 1, 100000])),
            draw(st.sampled_from([h, 0, -h, -(2**31), 2**31 - 1, 100000])),
        )
    if k.numbers and fmt == "TGA" and len(data) >= 16:
        struct.pack_into(
            "<HH",
            data,
            12,
            draw(st.sampled_from([w, 0, 65535])),
            draw(st.sampled_from([h, 0, 65535])),
        )
    data = bytes(data)
    if k.bytes:
        data = mutate(draw, data)
    return data


_IMAGE_MAKERS = {
    "png": png_bytes,
    "hdr": hdr_bytes,
    "exr": exr_bytes,
    "jpg": lambda draw: pillow_bytes(draw, "JPEG"),
    "tga": lambda draw: pillow_bytes(draw, "TGA"),
    "bmp": lambda draw: pillow_bytes(draw, "BMP"),
}


def image_bytes(draw, ext: str) -> bytes:
    """The bytes of an image file with extension ``ext``, or random bytes."""
    if draw(st.integers(0, 15)) == 0:
        return draw(st.binary(max_size=256))
    return _IMAGE_MAKERS[ext](draw)


@st.composite
def image_cases(draw, exts: tuple[str, ...], reader: str = "image") -> Case:
    """Cases for ``read_image`` (or ``decode_image``) on files of the extensions."""
    ext = draw(st.sampled_from(exts))
    name = f"img.{ext}"
    options = {"srgb": draw(st.booleans())}
    return Case(reader, name, {name: image_bytes(draw, ext)}, options, label=ext)
