"""Reading and writing images: linear float RGB in memory, the file's encoding on disk.

In memory an image is an ``(H, W, 3) float32`` array of linear RGB, row 0 at the top
(:func:`read_image`), or, read with :func:`read_image_stored`, the pixels at the
precision the file stores them: ``(H, W, 3) uint8`` codes for 8-bit files, with their
encoding (``"srgb8"``: sRGB-encoded, ``"linear8"``: ``code / 255``), which
:func:`stored_to_linear` and :func:`decode_table` turn into linear values. Textures keep
8-bit images so, a quarter of the memory (``luxel.textures.image``).

Reading (:func:`read_image`, by extension, case-insensitive)
    ``.exr``
        OpenEXR through the ``OpenEXR`` package (3.x API). Channels RGB, RGBA (alpha
        dropped) or Y (broadcast to grey); half or float, returned as float32. Values
        are linear; ``srgb`` is ignored.
    ``.hdr``, ``.pic``
        Radiance RGBE (Ward, "Real Pixels", Graphics Gems II, 1991), own reader: the text
        header (``FORMAT=32-bit_rle_rgbe``; ``EXPOSURE=`` values are divided out, as the
        Radiance file format documents them as multipliers already applied), the
        resolution string (``-Y H +X W`` and the other three non-transposed orders), and
        scanlines either flat or new-style run-length encoded. Old-style (1, 1, 1, n)
        repeat pixels and the XYZE format are not supported. Decoded as Radiance's
        ``colr_color`` does: ``(m + 0.5) * 2**(e - 136)``, and 0 where ``e == 0``.
    ``.png``
        8-bit images that are not interlaced through luxel's streaming reader
        (:mod:`luxel.io.png`, no full-size temporary); the others through Pillow.
    ``.jpg``, ``.jpeg``, ``.tga``, ``.bmp``
        Through Pillow (only its PNG, JPEG, TGA and BMP decoders are used, whatever the
        file's extension). 8- and 16-bit integers are decoded from sRGB to linear when
        ``srgb=True`` (colour images) or divided by 255 (65535) as plain data when
        ``srgb=False`` (normal maps, roughness maps). Grey is broadcast to 3 channels,
        alpha is dropped, palettes are expanded.

    8-bit codes decode through a 256-entry float32 table (:func:`decode_table`): each
    code decoded in float64 and rounded once, so the values are those of decoding every
    pixel in float64, without a float64 image. Pillow's images are copied out in strips
    of a few MiB, so no full-size temporary exists beside Pillow's own.

Limits (before any pixel is allocated)
    The size the header declares (PNG IHDR, Pillow's header, EXR ``dataWindow``, the
    Radiance resolution line) is checked against
    :data:`luxel.util.limits.MAX_IMAGE_PIXELS` (2^28). Pillow's own decompression-bomb
    check is set aside while it reads a header, so that this one limit applies (see
    :func:`_pillow_header`). PNG and Radiance data too short to hold the declared size
    is refused before the image is allocated. Truncated or corrupt data, or an absurd
    header value, is one :class:`~luxel.errors.LuxelError` naming the file and, where
    there is one, the element (``IHDR``, ``IDAT``, ``dataWindow``, ``resolution line``).

Writing (:func:`write_image`, by extension)
    ``.exr``
        Linear float32 RGB, ZIP compression; ``exposure`` scales by ``2**exposure`` only
        when it is not 0.
    ``.png``
        8-bit sRGB of ``rgb * 2**exposure`` clamped to [0, 1]; NaN becomes 0.

    Writes are atomic: the file is written to a temporary name in the destination
    directory and moved over the destination with :func:`os.replace`, so a reader never
    sees a half-written image and a failed write leaves the old file untouched (the
    temporary file is removed).

Bad input (a missing or unreadable file, an unknown extension) raises
:class:`luxel.errors.LuxelError` naming the file.
"""

from __future__ import annotations

import io
import math
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from os import PathLike
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np
from numpy.typing import ArrayLike, NDArray

from luxel.errors import LuxelError
from luxel.io import png
from luxel.util.atomic import atomic_path
from luxel.util.color import linear_to_srgb, srgb_to_linear
from luxel.util.jit import device
from luxel.util.limits import check_image_size

__all__ = [
    "READ_EXTENSIONS",
    "WRITE_EXTENSIONS",
    "ENCODINGS",
    "ENCODINGS_8BIT",
    "read_image",
    "read_image_stored",
    "decode_image",
    "decode_image_stored",
    "decode_table",
    "decode_tables",
    "stored_to_linear",
    "write_image",
    "encode_png",
    "to_srgb8",
]

_PIL_EXTENSIONS = (".png", ".jpg", ".jpeg", ".tga", ".bmp")
# The Pillow decoders luxel uses: the formats of its extensions. Pillow picks a decoder
# by the file's contents; limiting it keeps the others (TIFF, GIF, ICO, PSD, ...), with
# their own size fields, away from files luxel reads.
_PIL_FORMATS = ("PNG", "JPEG", "TGA", "BMP")
#: Extensions :func:`read_image` understands.
READ_EXTENSIONS = (".exr", ".hdr", ".pic", *_PIL_EXTENSIONS)
#: Extensions :func:`write_image` understands.
WRITE_EXTENSIONS = (".exr", ".png")
#: The 8-bit encodings, in the order of the rows of :func:`decode_tables`.
ENCODINGS_8BIT = ("srgb8", "linear8")
#: How :func:`read_image_stored`'s pixels encode linear values: ``"float32"`` (linear
#: float32) or one of :data:`ENCODINGS_8BIT` (uint8 codes).
ENCODINGS = ("float32", *ENCODINGS_8BIT)

# Each 8-bit code decoded in float64 and rounded to float32 once: exactly what decoding
# every pixel in float64 gave (read_image's way before textures kept 8-bit codes).
_CODES = np.arange(256, dtype=np.float64) / 255.0
_DECODE = {
    "srgb8": srgb_to_linear(_CODES).astype(np.float32),
    "linear8": _CODES.astype(np.float32),
}
for _lut in _DECODE.values():
    _lut.setflags(write=False)
# Strips copied out of Pillow at a time (bytes of Pillow's 4-byte pixels).
_STRIP_BYTES = 4 << 20

# ---------------------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------------------


def decode_table(encoding: str) -> NDArray[np.float32]:
    """The linear value of each code of an 8-bit encoding.

    Parameters
    ----------
    encoding : {"srgb8", "linear8"}

    Returns
    -------
    (256,) float32, read-only: entry ``c`` is ``srgb_to_linear(c / 255)`` or ``c / 255``
    computed in float64 and rounded to float32.
    """
    if encoding not in _DECODE:
        raise ValueError(f"not an 8-bit encoding: {encoding!r}")
    return _DECODE[encoding]


def decode_tables() -> NDArray[np.float32]:
    """Every 8-bit encoding's :func:`decode_table`, one row each in the order of
    :data:`ENCODINGS_8BIT`: ``(2, 256) float32``, a new (writable) array."""
    return np.stack([_DECODE[e] for e in ENCODINGS_8BIT])


def stored_to_linear(pixels: NDArray[Any], encoding: str) -> NDArray[np.float32]:
    """Linear float32 values of pixels as :func:`read_image_stored` returns them.

    Parameters
    ----------
    pixels : (..., 3) uint8 codes, or float32 for ``"float32"``
    encoding : one of :data:`ENCODINGS`

    Returns
    -------
    float32 array of the same shape: a new array for 8-bit codes (4 bytes a value),
    ``pixels`` itself for ``"float32"``.
    """
    if encoding == "float32":
        return np.asarray(pixels, np.float32)
    return decode_table(encoding)[pixels]


def read_image(path: str | PathLike[str], *, srgb: bool = True) -> NDArray[np.float32]:
    """Read an image file as linear RGB.

    Parameters
    ----------
    path : path-like
        File to read; the extension picks the format (see the module documentation).
    srgb : bool, default True
        For 8/16-bit formats: decode the sRGB curve (colour) or only normalise (data).

    Returns
    -------
    (H, W, 3) float32, row 0 = top of the image.

    Raises
    ------
    LuxelError
        The file is missing, unreadable, corrupt, over the size limit or has an unknown
        extension.
    """
    pixels, encoding = read_image_stored(path, srgb=srgb)
    return stored_to_linear(pixels, encoding)


def read_image_stored(
    path: str | PathLike[str], *, srgb: bool = True
) -> tuple[NDArray[Any], str]:
    """Read an image file at the precision it stores its pixels in.

    Parameters
    ----------
    path : path-like
        As for :func:`read_image`.
    srgb : bool, default True
        As for :func:`read_image`: the encoding 8-bit codes are given.

    Returns
    -------
    pixels : (H, W, 3) uint8 or float32
        Row 0 = top. uint8 codes for 8-bit files (PNG, JPEG, TGA, BMP); linear float32
        for the others (EXR, Radiance HDR, 16-bit and float PNG).
    encoding : str
        ``"srgb8"`` or ``"linear8"`` (``srgb``) for codes, ``"float32"`` otherwise.

    Raises
    ------
    LuxelError
        As for :func:`read_image`.
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in READ_EXTENSIONS:
        raise LuxelError(
            f"unknown image format '{ext}' (supported: {', '.join(READ_EXTENSIONS)})",
            file=p,
        )
    if not p.is_file():
        raise LuxelError("image file not found", file=p)
    try:
        if ext == ".exr":
            return _read_exr(p), "float32"
        if ext in (".hdr", ".pic"):
            return _read_hdr(p.read_bytes()), "float32"
        with p.open("rb") as f:
            return _read_raster(f, srgb)
    except LuxelError as e:
        raise LuxelError(e.problem, file=p, element=e.element) from None
    except MemoryError:
        raise LuxelError("not enough memory to decode the image", file=p) from None
    except Exception as e:  # any decoder failure is a bad file from the user's view
        raise LuxelError(f"cannot read image ({type(e).__name__}: {e})", file=p) from e


def decode_image_stored(data: bytes, *, srgb: bool = True) -> tuple[NDArray[Any], str]:
    """:func:`decode_image` at the precision the file stores its pixels in, as
    :func:`read_image_stored` returns them (uint8 codes and their encoding for 8-bit
    images): an image embedded in a glTF asset kept as it is stored."""
    try:
        return _read_raster(io.BytesIO(data), srgb)
    except LuxelError as e:
        raise LuxelError(f"cannot decode image ({e})") from None
    except Exception as e:
        raise LuxelError(f"cannot decode image ({type(e).__name__}: {e})") from e


def decode_image(data: bytes, *, srgb: bool = True) -> NDArray[np.float32]:
    """Decode an in-memory PNG/JPEG/TGA/BMP (e.g. an image embedded in a .glb).

    Parameters
    ----------
    data : bytes
        The encoded file.
    srgb : bool, default True
        As for :func:`read_image`.

    Returns
    -------
    (H, W, 3) float32 linear RGB, row 0 = top.
    """
    return stored_to_linear(*decode_image_stored(data, srgb=srgb))


def _read_raster(f: BinaryIO, srgb: bool) -> tuple[NDArray[Any], str]:
    """A PNG, JPEG, TGA or BMP file: luxel's PNG reader where it applies, else Pillow."""
    codes = "srgb8" if srgb else "linear8"
    if f.read(8) == png.SIGNATURE:
        f.seek(0)
        header = png.read_header(f)
        check_image_size(header.width, header.height, element="IHDR")
        if png.supported(header):
            return png.read_rgb8(f, header), codes
    f.seek(0)
    return _read_pil(f, srgb)


# Pillow's limit is one module-wide number; this lock keeps luxel's own threads from
# restoring it while another is still reading a header.
_PIL_LIMIT_LOCK = threading.Lock()


@contextmanager
def _pillow_header() -> Iterator[None]:
    """Pillow's decompression-bomb check set aside while :func:`PIL.Image.open` reads
    a header, then restored.

    Pillow warns above 89M pixels and refuses above 179M; luxel's one limit is
    ``MAX_IMAGE_PIXELS`` (2^28), checked on ``im.size`` right after the header and
    before any pixel is decoded, so that a legitimate 13000 x 13000 texture loads (and
    Pillow's warning, an error where warnings are errors, never fires). Code outside
    luxel that opens an image in another thread during this call gets no check from
    Pillow; none of the decoders luxel uses (``_PIL_FORMATS``) checks sizes after open.
    """
    from PIL import Image as PILImage

    with _PIL_LIMIT_LOCK:
        saved = PILImage.MAX_IMAGE_PIXELS
        PILImage.MAX_IMAGE_PIXELS = None
        try:
            yield
        finally:
            PILImage.MAX_IMAGE_PIXELS = saved


def _read_pil(f: BinaryIO, srgb: bool) -> tuple[NDArray[Any], str]:
    from PIL import Image as PILImage

    with _pillow_header():
        im = PILImage.open(f, formats=_PIL_FORMATS)
    with im:
        width, height = im.size
        check_image_size(width, height, element=f"{im.format} header")
        im.load()
        mode = im.mode
        if mode.startswith("I;16") or mode == "I":
            # 16-bit grey (Pillow has no 16-bit RGB mode; such PNGs arrive as RGB 8-bit).
            return _float_strips(im, 65535.0, srgb), "float32"
        if mode == "F":
            return _float_strips(im, 1.0, False), "float32"  # float data is linear
        return _code_strips(im), "srgb8" if srgb else "linear8"


def _strips(im: Any) -> Iterator[tuple[int, int, Any]]:
    """``(y0, y1, strip)``: ``im`` cut into Pillow images of a few MiB, top first."""
    width, height = im.size
    rows = max(1, _STRIP_BYTES // (4 * width))
    for y0 in range(0, height, rows):
        y1 = min(height, y0 + rows)
        yield y0, y1, im.crop((0, y0, width, y1))


def _code_strips(im: Any) -> NDArray[np.uint8]:
    """An 8-bit Pillow image as ``(H, W, 3)`` uint8 codes (grey broadcast, palettes
    expanded, alpha dropped), converted strip by strip."""
    mode = im.mode
    target = None
    if mode not in ("L", "RGB", "RGBA"):
        target = "RGBA" if "A" in mode or "transparency" in im.info else "RGB"
    width, height = im.size
    out = np.empty((height, width, 3), np.uint8)
    for y0, y1, strip in _strips(im):
        a = np.asarray(strip if target is None else strip.convert(target))
        out[y0:y1] = a[:, :, None] if a.ndim == 2 else a[:, :, :3]
    return out


def _float_strips(im: Any, divisor: float, srgb: bool) -> NDArray[np.float32]:
    """A 16-bit or float grey Pillow image as ``(H, W, 3)`` linear float32, each strip
    decoded in float64 as a whole image was (``value / divisor``, then sRGB)."""
    width, height = im.size
    out = np.empty((height, width, 3), np.float32)
    for y0, y1, strip in _strips(im):
        a = np.asarray(strip, dtype=np.float64)
        if divisor != 1.0:
            a = a / divisor
        if srgb:
            a = srgb_to_linear(a)
        out[y0:y1] = a[:, :, None]
    return out


def _read_exr(p: Path) -> NDArray[np.float32]:
    # Half channels become float32: Numba's CPU target has no float16 arithmetic (even
    # float(a[i]) of a float16 array fails to type in Numba 0.68), so half texels would
    # need their bits and a 65536-entry table, as 8-bit codes have a 256-entry one.
    import OpenEXR

    with OpenEXR.File(str(p), header_only=True) as f:
        lo, hi = f.header()["dataWindow"]
    width, height = int(hi[0]) - int(lo[0]) + 1, int(hi[1]) - int(lo[1]) + 1
    check_image_size(width, height, element="dataWindow")
    with OpenEXR.File(str(p)) as f:
        channels = {name: ch.pixels for name, ch in f.channels().items()}
    shape = (height, width, 3)
    if "RGB" in channels or "RGBA" in channels:
        a = np.asarray(channels.get("RGB", channels.get("RGBA")))
        if a.dtype == np.float32 and a.shape == shape and a.flags.c_contiguous:
            return a  # already what luxel keeps: no copy
        return np.ascontiguousarray(a[:, :, :3], dtype=np.float32)
    out = np.empty(shape, np.float32)
    if all(c in channels for c in "RGB"):
        for i, c in enumerate("RGB"):
            out[:, :, i] = channels[c]
    elif "Y" in channels:
        out[...] = np.asarray(channels["Y"])[:, :, None]
    else:
        raise LuxelError(f"no RGB or Y channels (found: {', '.join(sorted(channels))})")
    return out


# ---- Radiance RGBE ---------------------------------------------------------------------


def _read_hdr(data: bytes) -> NDArray[np.float32]:
    # Header: text lines up to an empty line, then the resolution line.
    if not (data.startswith(b"#?RADIANCE") or data.startswith(b"#?RGBE")):
        raise LuxelError("not a Radiance HDR file (missing '#?RADIANCE')")
    end = data.find(b"\n\n")
    if end < 0:
        raise LuxelError("truncated Radiance header")
    exposure = 1.0
    for line in data[:end].split(b"\n")[1:]:
        line = line.strip()
        if line.startswith(b"FORMAT="):
            fmt = line[7:].decode("ascii", "replace")
            if fmt != "32-bit_rle_rgbe":
                raise LuxelError(f"unsupported Radiance format '{fmt}'")
        elif line.startswith(b"EXPOSURE="):
            try:
                value = float(line[9:])
            except ValueError:
                value = math.nan
            if not (math.isfinite(value) and value > 0.0):
                text = line[9:].decode("ascii", "replace")[:24]
                raise LuxelError(
                    f"EXPOSURE must be a positive number, got '{text}'", element="header"
                )
            exposure *= value
    res_end = data.find(b"\n", end + 2)
    if res_end < 0:
        raise LuxelError("missing Radiance resolution line")
    res = data[end + 2 : res_end].decode("ascii", "replace").split()
    if (
        len(res) != 4
        or res[0] not in ("-Y", "+Y")
        or res[2] not in ("+X", "-X")
        or not (res[1].isdigit() and res[3].isdigit())
        or max(len(res[1]), len(res[3])) > 12
    ):
        shown = " ".join(res)[:60]
        raise LuxelError(
            f"unsupported Radiance resolution line '{shown}'", element="resolution line"
        )
    height, width = int(res[1]), int(res[3])
    check_image_size(width, height, element="resolution line")
    # Each scanline takes at least 4 bytes a pixel flat, or, run-length encoded, its
    # 4-byte marker and per channel one 2-byte run for every 127 pixels.
    least = 4 + 8 * -(-width // 127) if 8 <= width <= 32767 else 4 * width
    body = len(data) - (res_end + 1)
    if body < height * least:
        raise LuxelError(
            f"{body} bytes of scanline data cannot hold {width} x {height} pixels: "
            "truncated",
            element="scanlines",
        )
    buf = np.frombuffer(data, dtype=np.uint8, offset=res_end + 1)
    rgb = np.empty((height, width, 3), np.float32)
    status = _decode_rgbe_scanlines(
        buf, rgb, exposure, res[0][0] == "+", res[2][0] == "-"
    )
    if status != 0:
        raise LuxelError("truncated or corrupt Radiance scanline data")
    return rgb


@device(fastmath=False)  # (m + 0.5) * 2^(e-136) / exposure, rounded once, as float64
def _decode_rgbe_scanlines(buf, out, exposure, bottom_up, right_to_left):
    """Decode all scanlines of an RGBE file body into ``out`` (H, W, 3) float32.

    ``bottom_up`` / ``right_to_left``: the file stores rows from the bottom (``+Y``) or
    columns from the right (``-X``); ``out`` is always row 0 = top, column 0 = left.
    Returns 0 on success, 1 when the data ends early or a run overflows its scanline.
    """
    height, width = out.shape[0], out.shape[1]
    line = np.empty((width, 4), np.uint8)
    n = buf.shape[0]
    pos = 0
    for y in range(height):
        if pos + 4 > n:
            return 1
        # New-style RLE marker: 2, 2, then the width as 16 bits (top bit clear); only
        # widths in [8, 32767] may be encoded this way (Radiance's color.c).
        is_rle = (
            8 <= width <= 32767
            and buf[pos] == 2
            and buf[pos + 1] == 2
            and (buf[pos + 2] & 0x80) == 0
        )
        if is_rle:
            if int(buf[pos + 2]) * 256 + int(buf[pos + 3]) != width:
                return 1
            pos += 4
            for c in range(4):
                x = 0
                while x < width:
                    if pos >= n:
                        return 1
                    count = int(buf[pos])
                    pos += 1
                    if count > 128:  # a run of one byte
                        count -= 128
                        if x + count > width or pos >= n:
                            return 1
                        value = buf[pos]
                        pos += 1
                        for i in range(count):
                            line[x + i, c] = value
                    else:  # literal bytes
                        if count == 0 or x + count > width or pos + count > n:
                            return 1
                        for i in range(count):
                            line[x + i, c] = buf[pos + i]
                        pos += count
                    x += count
        else:
            if pos + 4 * width > n:
                return 1
            for x in range(width):
                for c in range(4):
                    line[x, c] = buf[pos + 4 * x + c]
            pos += 4 * width
        row = height - 1 - y if bottom_up else y
        for x in range(width):
            col = width - 1 - x if right_to_left else x
            e = int(line[x, 3])
            for c in range(3):
                if e == 0:
                    out[row, col, c] = 0.0
                else:  # 136 = 128 bias + 8 bits of mantissa
                    value = (float(line[x, c]) + 0.5) * math.ldexp(1.0, e - 136)
                    out[row, col, c] = value / exposure
    return 0


# ---------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------


def _check_rgb(rgb: ArrayLike) -> NDArray[np.float32]:
    a = np.asarray(rgb, dtype=np.float32)
    if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] == 0 or a.shape[1] == 0:
        raise ValueError(f"expected an (H, W, 3) RGB array, got shape {a.shape}")
    return a


def to_srgb8(rgb: ArrayLike, *, exposure: float = 0.0) -> NDArray[np.uint8]:
    """Quantise linear RGB to 8-bit sRGB for display.

    Parameters
    ----------
    rgb : (H, W, 3) array_like of float
        Linear RGB.
    exposure : float, default 0.0
        Stops: the image is scaled by ``2**exposure`` first.

    Returns
    -------
    (H, W, 3) uint8: ``round(255 * srgb(clamp(rgb * 2**exposure, 0, 1)))``, NaN -> 0.
    """
    a = np.asarray(rgb, dtype=np.float64) * (2.0**exposure)
    a = np.clip(np.nan_to_num(a, nan=0.0), 0.0, 1.0)  # clip turns +-inf into 1 / 0
    return np.floor(linear_to_srgb(a) * 255.0 + 0.5).astype(np.uint8)


def encode_png(rgb: ArrayLike, *, exposure: float = 0.0) -> bytes:
    """Encode linear RGB as an 8-bit sRGB PNG file in memory (see :func:`to_srgb8`).

    Parameters
    ----------
    rgb : (H, W, 3) array_like of float
    exposure : float, default 0.0

    Returns
    -------
    bytes of a complete PNG file.
    """
    from PIL import Image as PILImage

    out = io.BytesIO()
    PILImage.fromarray(to_srgb8(_check_rgb(rgb), exposure=exposure), "RGB").save(
        out, format="PNG"
    )
    return out.getvalue()


def write_image(
    path: str | PathLike[str],
    rgb: ArrayLike,
    *,
    exposure: float = 0.0,
    srgb: bool = True,
) -> None:
    """Write linear RGB to a file, atomically.

    Parameters
    ----------
    path : path-like
        Destination; ``.exr`` or ``.png`` (case-insensitive).
    rgb : (H, W, 3) array_like of float
        Linear RGB, row 0 = top.
    exposure : float, default 0.0
        Stops; the image is scaled by ``2**exposure`` before writing.
    srgb : bool, default True
        PNG only: encode to sRGB (colour images); ``False`` stores ``round(255 v)`` of
        the clamped values as plain data (normal maps), the inverse of
        ``read_image(..., srgb=False)``.

    Raises
    ------
    LuxelError
        Unknown extension, or the file system refused the write (missing directory,
        permissions, disk full).
    ValueError
        ``rgb`` is not (H, W, 3).
    """
    p = Path(path)
    ext = p.suffix.lower()
    if ext not in WRITE_EXTENSIONS:
        raise LuxelError(
            f"cannot write image format '{ext}' "
            f"(supported: {', '.join(WRITE_EXTENSIONS)})",
            file=p,
        )
    a = _check_rgb(rgb)
    with atomic_path(p, "image") as tmp:
        if ext == ".exr":
            _write_exr(tmp, a if exposure == 0.0 else a * np.float32(2.0**exposure))
        else:
            _write_png(tmp, a, exposure, srgb)


def _write_png(tmp: Path, rgb: NDArray[np.float32], exposure: float, srgb: bool) -> None:
    if srgb:
        tmp.write_bytes(encode_png(rgb, exposure=exposure))
        return
    from PIL import Image as PILImage

    a = np.nan_to_num(rgb * np.float32(2.0**exposure), nan=0.0)
    data = np.floor(np.clip(a, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)
    PILImage.fromarray(data, "RGB").save(tmp, format="PNG")


def _write_exr(tmp: Path, rgb: NDArray[np.float32]) -> None:
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    channels = {"RGB": np.ascontiguousarray(rgb, dtype=np.float32)}
    with OpenEXR.File(header, channels) as f:
        f.write(str(tmp))
