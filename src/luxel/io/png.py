"""A streaming reader of 8-bit PNG files: straight to ``(H, W, 3) uint8``.

Why
    Pillow decodes an RGB image into 4 bytes a pixel, and ``np.asarray`` of it is a
    packed copy of 3 bytes a pixel: loading an 8192 x 8192 RGB texture (201 MB of
    texels) held 470 MB at its peak before luxel saw a pixel. This reader inflates the
    zlib stream (RFC 1950/1951) in blocks of about 1 MiB and un-filters each block into
    the result, so a load holds the result, two scanlines and one block.

What (W3C, *Portable Network Graphics (PNG) Specification*, Third Edition, 2025)
    Chunks (section 5.3) are length, type, data and a CRC-32 of type and data; every CRC
    this reader reads is checked. IHDR (11.2.1) comes first; PLTE (11.2.2) is required
    for colour type 3; the IDAT chunks (11.2.4) together hold one zlib stream; IEND ends
    the file. Ancillary chunks are skipped, gAMA, iCCP and sRGB included (8-bit colour
    is decoded as sRGB by the caller, as luxel did through Pillow); an unknown critical
    chunk is an error (section 5.4). Scanlines are un-filtered in order (section 9:
    None, Sub, Up, Average, Paeth), each against the previous one.

    Supported: bit depth 8, not interlaced, colour types 0 (grey, broadcast to RGB), 2
    (RGB), 3 (palette; indices past the palette are black), 4 (grey and alpha) and 6
    (RGBA); alpha and tRNS are dropped, as luxel's textures are RGB. :func:`supported`
    says whether a header is one of these; the others (1, 2, 4 and 16 bits, Adam7
    interlacing) are left to Pillow by :mod:`luxel.io.images`.

Limits
    :func:`read_header` checks the IHDR fields the specification allows; the caller
    checks the size against ``luxel.util.limits.MAX_IMAGE_PIXELS``. Before allocating
    the result :func:`read_rgb8` checks that the IDAT chunks can hold the image at all:
    deflate expands at most 1032:1 (zlib's technical details, "Maximum Compression
    Factor": one length/distance pair of at least two bits gives at most 258 bytes), so
    a 1 MB file cannot declare 20000 x 20000 pixels. Data that is truncated or corrupt
    (a bad CRC, an unknown filter type, a zlib error, data ending before the last row)
    is a :class:`~luxel.errors.LuxelError` naming the chunk.
"""

from __future__ import annotations

import struct
import zlib
from typing import BinaryIO, NamedTuple

import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError
from luxel.util.jit import device

__all__ = ["SIGNATURE", "PngHeader", "read_header", "read_rgb8", "supported"]

#: The eight bytes every PNG file starts with (section 5.2).
SIGNATURE = b"\x89PNG\r\n\x1a\n"

# Channels of each colour type, and the bit depths section 11.2.1 allows for it.
_CHANNELS = {0: 1, 2: 3, 3: 1, 4: 2, 6: 4}
_DEPTHS = {0: (1, 2, 4, 8, 16), 2: (8, 16), 3: (1, 2, 4, 8), 4: (8, 16), 6: (8, 16)}
# Chunk lengths and image sides are at most 2^31 - 1 (section 7.1, "PNG four-byte
# unsigned integer").
_MAX_UINT31 = (1 << 31) - 1
# Deflate's largest expansion (module docstring).
_MAX_INFLATE_RATIO = 1032
# Bytes inflated per step: large enough that the per-call cost vanishes, small enough
# that the block is noise beside any texture worth streaming.
_BLOCK_BYTES = 1 << 20


class PngHeader(NamedTuple):
    """The fields of IHDR that decoding needs (section 11.2.1)."""

    width: int
    height: int
    bit_depth: int
    color_type: int
    interlace: int


def read_header(f: BinaryIO) -> PngHeader:
    """The signature and IHDR at the start of ``f``, checked; ``f`` is left after IHDR.

    Raises
    ------
    LuxelError
        Not a PNG file, or an IHDR the specification does not allow.
    """
    if f.read(8) != SIGNATURE:
        raise LuxelError("not a PNG file (bad signature)")
    head = f.read(8)
    if len(head) < 8:
        raise LuxelError("truncated PNG file (no IHDR chunk)")
    length, ctype = struct.unpack(">I4s", head)
    if ctype != b"IHDR" or length != 13:
        raise LuxelError("the first chunk is not a 13-byte IHDR", element="IHDR")
    data = _read_exact(f, 13, "IHDR")
    _check_crc(ctype, data, _read_exact(f, 4, "IHDR"), "IHDR")
    width, height, depth, color, compression, filtering, interlace = struct.unpack(
        ">IIBBBBB", data
    )
    if not (1 <= width <= _MAX_UINT31 and 1 <= height <= _MAX_UINT31):
        raise LuxelError(f"bad image size {width} x {height}", element="IHDR")
    if color not in _CHANNELS or depth not in _DEPTHS[color]:
        raise LuxelError(
            f"bit depth {depth} is not allowed for colour type {color}", element="IHDR"
        )
    if compression != 0 or filtering != 0 or interlace not in (0, 1):
        raise LuxelError(
            f"unknown compression, filter or interlace method "
            f"({compression}, {filtering}, {interlace})",
            element="IHDR",
        )
    return PngHeader(width, height, depth, color, interlace)


def supported(header: PngHeader) -> bool:
    """Whether :func:`read_rgb8` decodes this image (8 bits, not interlaced)."""
    return header.bit_depth == 8 and header.interlace == 0


def read_rgb8(f: BinaryIO, header: PngHeader) -> NDArray[np.uint8]:
    """Decode the image whose IHDR :func:`read_header` just read from ``f``.

    Parameters
    ----------
    f : binary file, seekable
        Positioned after IHDR.
    header : PngHeader
        A :func:`supported` one.

    Returns
    -------
    (H, W, 3) uint8, row 0 = top of the image: the file's 8-bit codes, grey broadcast,
    palettes expanded, alpha dropped.

    Raises
    ------
    LuxelError
        Truncated or corrupt data (module docstring).
    """
    if not supported(header):
        raise ValueError("read_rgb8 decodes 8-bit, non-interlaced PNG files only")
    width, height, color = header.width, header.height, header.color_type
    bpp = _CHANNELS[color]
    palette, idat = _scan_chunks(f, color)
    compressed = sum(length for _, length in idat)
    stride = width * bpp
    rowbytes = stride + 1  # each scanline starts with its filter type
    if height * rowbytes > _MAX_INFLATE_RATIO * compressed:
        raise LuxelError(
            f"{compressed} bytes of compressed data cannot hold {width} x {height} "
            "pixels (deflate expands at most 1032:1): truncated or corrupt",
            element="IDAT",
        )
    out = np.empty((height, width, 3), np.uint8)
    lines = np.zeros((2, stride), np.uint8)  # this and the previous scanline
    cap = max(1, _BLOCK_BYTES // rowbytes) * rowbytes
    block = np.empty(cap, np.uint8)
    fill = 0  # inflated bytes in ``block`` not yet un-filtered
    y = 0  # rows done
    z = zlib.decompressobj()
    for start, length in idat:
        f.seek(start)
        crc = zlib.crc32(b"IDAT")
        left = length
        while left and y < height:
            data = _read_exact(f, min(left, _BLOCK_BYTES), "IDAT")
            crc = zlib.crc32(data, crc)
            left -= len(data)
            while y < height:
                try:
                    piece = z.decompress(data, cap - fill)
                except zlib.error as e:
                    raise LuxelError(
                        f"corrupt compressed data (zlib: {e})", element="IDAT"
                    ) from None
                data = z.unconsumed_tail
                if not piece and not data:
                    break  # this input is used up and nothing is pending
                block[fill : fill + len(piece)] = np.frombuffer(piece, np.uint8)
                fill += len(piece)
                rows = min(fill // rowbytes, height - y)
                if rows:
                    bad = _unfilter_rows(block, rows, rowbytes, bpp, color, palette,
                                         lines, out, y)  # fmt: skip
                    if bad >= 0:
                        raise LuxelError(
                            f"unknown filter type {bad} in row {y}", element="IDAT"
                        )
                    y += rows
                    used = rows * rowbytes
                    block[: fill - used] = block[used:fill]
                    fill -= used
        if y == height:
            break  # trailing data after the last row is ignored, as Pillow does
        _check_crc(b"IDAT", None, _read_exact(f, 4, "IDAT"), "IDAT", crc)
    if y < height:
        raise LuxelError(
            f"the image data ends after {y} of {height} rows: truncated or corrupt",
            element="IDAT",
        )
    return out


def _scan_chunks(
    f: BinaryIO, color: int
) -> tuple[NDArray[np.uint8], list[tuple[int, int]]]:
    """The palette (padded to 256 black entries) and the ``(offset, length)`` of each
    IDAT chunk's data, reading only chunk headers (and PLTE) up to IEND or the end."""
    palette = np.zeros((256, 3), np.uint8)
    have_palette = False
    idat: list[tuple[int, int]] = []
    while True:
        head = f.read(8)
        if len(head) < 8:
            break  # no IEND: whatever data there is is decoded, and checked there
        length, ctype = struct.unpack(">I4s", head)
        name = ctype.decode("latin-1")
        if length > _MAX_UINT31:
            raise LuxelError(f"chunk length {length} is over 2^31 - 1", element=name)
        if ctype == b"IDAT":
            idat.append((f.tell(), length))
            f.seek(length + 4, 1)
        elif ctype == b"PLTE":
            if length % 3 or not 3 <= length <= 768:
                raise LuxelError(f"palette of {length} bytes", element="PLTE")
            data = _read_exact(f, length, "PLTE")
            _check_crc(ctype, data, _read_exact(f, 4, "PLTE"), "PLTE")
            palette[: length // 3] = np.frombuffer(data, np.uint8).reshape(-1, 3)
            have_palette = True
        elif ctype == b"IEND":
            break
        elif not ctype[0] & 0x20:  # bit 5 of the first byte clear: critical (5.4)
            raise LuxelError(f"unknown critical chunk {name!r}", element=name)
        else:
            f.seek(length + 4, 1)
    if color == 3 and not have_palette:
        raise LuxelError("a palette image without a palette", element="PLTE")
    if not idat:
        raise LuxelError("no image data: the file is truncated or has no IDAT chunk",
                         element="IDAT")  # fmt: skip
    return palette, idat


def _read_exact(f: BinaryIO, n: int, chunk: str) -> bytes:
    data = f.read(n)
    if len(data) < n:
        raise LuxelError("truncated PNG file", element=chunk)
    return data


def _check_crc(
    ctype: bytes, data: bytes | None, stored: bytes, chunk: str, crc: int | None = None
) -> None:
    """Compare a chunk's stored CRC with ``crc32(type + data)`` (or ``crc``, computed
    while streaming)."""
    if crc is None:
        crc = zlib.crc32(data or b"", zlib.crc32(ctype))
    if struct.unpack(">I", stored)[0] != crc:
        raise LuxelError("CRC mismatch: the file is corrupt", element=chunk)


@device
def _unfilter_rows(block, rows, rowbytes, bpp, color, palette, lines, out, y0):
    """Un-filter ``rows`` scanlines of ``block`` into ``out[y0:y0 + rows]``.

    ``lines[y % 2]`` holds scanline ``y`` un-filtered; row ``y0 - 1``'s is kept there
    from the previous call (zeros before row 0, as section 9.2 asks). Returns -1, or
    the filter type of a scanline that has an unknown one.
    """
    stride = rowbytes - 1
    width = out.shape[1]
    for r in range(rows):
        y = y0 + r
        cur = lines[y % 2]
        prev = lines[(y + 1) % 2]
        src = r * rowbytes + 1
        kind = int(block[src - 1])
        # Section 9.2: x the byte, a the byte bpp to the left, b the byte above, c the
        # byte above a; all arithmetic modulo 256.
        if kind == 0:
            for i in range(stride):
                cur[i] = block[src + i]
        elif kind == 1:
            for i in range(stride):
                a = int(cur[i - bpp]) if i >= bpp else 0
                cur[i] = (int(block[src + i]) + a) & 0xFF
        elif kind == 2:
            for i in range(stride):
                cur[i] = (int(block[src + i]) + int(prev[i])) & 0xFF
        elif kind == 3:
            for i in range(stride):
                a = int(cur[i - bpp]) if i >= bpp else 0
                cur[i] = (int(block[src + i]) + ((a + int(prev[i])) >> 1)) & 0xFF
        elif kind == 4:
            for i in range(stride):
                a = int(cur[i - bpp]) if i >= bpp else 0
                b = int(prev[i])
                c = int(prev[i - bpp]) if i >= bpp else 0
                # The Paeth predictor (section 9.4), ties broken in the order a, b, c.
                p = a + b - c
                pa = abs(p - a)
                pb = abs(p - b)
                pc = abs(p - c)
                if pa <= pb and pa <= pc:
                    pred = a
                elif pb <= pc:
                    pred = b
                else:
                    pred = c
                cur[i] = (int(block[src + i]) + pred) & 0xFF
        else:
            return kind
        for x in range(width):
            if color == 2:
                out[y, x, 0] = cur[3 * x]
                out[y, x, 1] = cur[3 * x + 1]
                out[y, x, 2] = cur[3 * x + 2]
            elif color == 6:
                out[y, x, 0] = cur[4 * x]
                out[y, x, 1] = cur[4 * x + 1]
                out[y, x, 2] = cur[4 * x + 2]
            elif color == 3:
                k = int(cur[x])
                out[y, x, 0] = palette[k, 0]
                out[y, x, 1] = palette[k, 1]
                out[y, x, 2] = palette[k, 2]
            else:  # grey (0) or grey and alpha (4): the grey byte comes first
                g = cur[x * bpp]
                out[y, x, 0] = g
                out[y, x, 1] = g
                out[y, x, 2] = g
    return -1
