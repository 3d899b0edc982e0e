"""Image textures: an RGB image looked up by (u, v) with repeat wrapping.

Parameters of :class:`ImageTexture`
    =========  ===========================  ==========  ==================================
    name       type                         default     meaning
    =========  ===========================  ==========  ==================================
    texels     (H, W, 3) float32 or uint8   required    row 0 = image top; as ``encoding``
    filter     ``"bilinear" | "nearest"``   bilinear    reconstruction filter
    uv_scale   (float, float)               (1, 1)      ``(su, sv)`` of the uv mapping
    uv_offset  (float, float)               (0, 0)      ``(du, dv)`` of the uv mapping
    encoding   ``"float32" | "srgb8" |``    float32     linear float32 texels, or uint8
               ``"linear8"``                            codes: sRGB or ``code / 255``
    =========  ===========================  ==========  ==================================

Precision
    :meth:`ImageTexture.from_file` keeps an 8-bit file's codes (3 bytes a texel, not
    the 12 of float32 RGB): an 8192 x 8192 PNG costs its 201 MB, not 805 MB. The lookup
    decodes them through the scene's 256-entry table (``luxel.textures.texture``), whose
    entries are those of the float decode, so it returns what a float32 texture of the
    same file returns, bit for bit. Float files (EXR, HDR, 16-bit PNG) stay float32:
    Numba's CPU target cannot compute with float16 (``luxel.io.images._read_exr``).
    :meth:`ImageTexture.linear` gives the float32 texels of either kind.

uv mapping (pbrt-v4 ``UVMapping``)
    The image is looked up at ``(su u + du, sv v + dv)``: ``uv_scale = (4, 4)`` repeats it
    four times across the surface, ``uv_offset`` shifts it.

Lookup convention (the same as OpenGL's ``GL_REPEAT`` with ``GL_LINEAR`` / ``GL_NEAREST``)
    ``u`` runs left to right, ``v`` bottom to top: ``v = 0`` is the bottom edge of the
    image (row ``H - 1``), ``v = 1`` the top edge. Texel ``(column i, row-from-bottom j)``
    has its centre at ``u = (i + 0.5) / W``, ``v = (j + 0.5) / H``. Coordinates repeat
    with period 1 in both directions. *Nearest* returns the texel containing the point
    (``floor(u W) mod W``); *bilinear* blends the four texels whose centres surround it,
    wrapping across the edges (Heckbert, "Survey of Texture Mapping", IEEE CG&A 1986,
    section 5; pbrt-v4 ``Image::Bilerp``).

Kernel-side layout (``SceneData.tex_texels``, ``tex_texels8``, ``tex_lut``,
``tex_info``, see ``luxel.kernel.scene_data``; registered as the texture plugin
``"image"``)
    :func:`build_texture_table` concatenates all textures' texels, row 0 = top, into
    the flat float32 table (float textures) and the flat uint8 table (8-bit ones);
    ``tex_info[k]`` is ``LAYOUT``: ``OFFSET`` (in values, into the table ``ENCODING``
    names), ``WIDTH``, ``HEIGHT``, ``FILTER`` (0 nearest, 1 bilinear), ``UV_SCALE``
    (su, sv), ``UV_OFFSET`` (du, dv) and ``ENCODING`` (``luxel.textures.texture``'s
    ``ENCODING_*``) (float64; the integers are exact). An empty texture list gives a
    1-texel black table so kernels always have valid arrays. :func:`texture_lookup`
    (``@device``) evaluates one texture from those tables and returns an ``(r, g, b)``
    tuple.

Example
-------
>>> tex = ImageTexture.from_file("wood.png")          # 8-bit sRGB codes
>>> tables = build_texture_table([tex])               # the arguments of the lookup
>>> r, g, b = texture_lookup(*tables, 0, 0.25, 0.75)  # linear RGB
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from os import PathLike
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError
from luxel.io.images import read_image_stored, stored_to_linear
from luxel.kernel.registry import Layout, Param
from luxel.textures.texture import (
    ENCODING_FLOAT32,
    ENCODINGS,
    TEX_INFO,
    build_textures,
    register_texture,
    texel_rgb,
)
from luxel.util.jit import device

__all__ = [
    "LAYOUT",
    "TEX_IMAGE",
    "TEX_INFO",
    "FILTER_NEAREST",
    "FILTER_BILINEAR",
    "ImageTexture",
    "build_texture_table",
    "texture_lookup",
]

OFFSET = 0
WIDTH = 1
HEIGHT = 2
FILTER = 3
UV_SCALE = 4
UV_OFFSET = 6
ENCODING = 8
LAYOUT = Layout(
    TEX_INFO,
    [
        Param("offset", OFFSET),
        Param("width", WIDTH),
        Param("height", HEIGHT),
        Param("filter", FILTER),
        Param("uv_scale", UV_SCALE, 2),
        Param("uv_offset", UV_OFFSET, 2),
        Param("encoding", ENCODING),
    ],
)
#: ``tex_info`` filter codes.
FILTER_NEAREST = 0
FILTER_BILINEAR = 1
_FILTERS = {"nearest": FILTER_NEAREST, "bilinear": FILTER_BILINEAR}

# |u|, |v| beyond this carry no fractional bits at float64 texture sizes; treating them
# (and NaN, which fails every comparison) as invalid also keeps int(floor()) defined.
_MAX_COORD = 1e15


@dataclass(frozen=True, eq=False)
class ImageTexture:
    """An RGB image texture.

    Parameters
    ----------
    texels : (H, W, 3) array_like
        Row 0 = top of the image. For ``encoding="float32"`` linear RGB of any float
        type, stored as C-contiguous float32; otherwise uint8 codes. The texture keeps a
        read-only view and does not copy an array that is already C-contiguous of that
        dtype, so do not write to such an array afterwards.
    filter : {"bilinear", "nearest"}, default "bilinear"
    uv_scale, uv_offset : (float, float), default (1, 1) and (0, 0)
        The uv mapping: the image is looked up at ``uv_scale * uv + uv_offset``.
    encoding : {"float32", "srgb8", "linear8"}, default "float32"
        How the texels encode linear values (:data:`luxel.io.images.ENCODINGS`).
    """

    texels: NDArray[np.float32] | NDArray[np.uint8]
    filter: Literal["bilinear", "nearest"] = "bilinear"
    uv_scale: tuple[float, float] = (1.0, 1.0)
    uv_offset: tuple[float, float] = (0.0, 0.0)
    encoding: Literal["float32", "srgb8", "linear8"] = "float32"

    def __post_init__(self) -> None:
        if self.encoding not in ENCODINGS:
            raise LuxelError(
                f"unknown texture encoding '{self.encoding}' "
                f"(use {', '.join(repr(e) for e in ENCODINGS)})"
            )
        if self.encoding == "float32":
            a = np.ascontiguousarray(self.texels, dtype=np.float32)
        else:
            a = np.asarray(self.texels)
            if a.dtype != np.uint8:  # codes are never rounded from other numbers here
                raise LuxelError(
                    f"an '{self.encoding}' texture's texels must be uint8 codes, "
                    f"got {a.dtype}"
                )
            a = np.ascontiguousarray(a)
        if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] < 1 or a.shape[1] < 1:
            raise LuxelError(
                f"texture must be an (H, W, 3) RGB image, got shape {a.shape}"
            )
        if self.filter not in _FILTERS:
            raise LuxelError(
                f"unknown texture filter '{self.filter}' (use 'bilinear' or 'nearest')"
            )
        # Frozen means the pixels too. A read-only view, not the array itself, so that
        # the memory's owner stays writable and one texture's pixels can be the scene's
        # texel table without a copy (luxel.textures.texture.build_textures).
        a = a.view()
        a.setflags(write=False)
        object.__setattr__(self, "texels", a)
        for name in ("uv_scale", "uv_offset"):
            value = getattr(self, name)
            try:
                pair = tuple(float(x) for x in value)
            except (TypeError, ValueError):
                pair = ()
            if len(pair) != 2 or not all(math.isfinite(x) for x in pair):
                raise LuxelError(f"texture '{name}' must be two finite numbers")
            object.__setattr__(self, name, pair)

    @classmethod
    def from_file(
        cls,
        path: str | PathLike[str],
        *,
        srgb: bool = True,
        filter: Literal["bilinear", "nearest"] = "bilinear",
        uv_scale: tuple[float, float] = (1.0, 1.0),
        uv_offset: tuple[float, float] = (0.0, 0.0),
    ) -> ImageTexture:
        """Load with :func:`luxel.io.images.read_image_stored`: 8-bit files keep their
        codes (``srgb=False`` for data maps), float files are linear float32."""
        texels, encoding = read_image_stored(path, srgb=srgb)
        return cls(texels, filter, uv_scale, uv_offset, encoding)  # type: ignore[arg-type]

    @property
    def width(self) -> int:
        return int(self.texels.shape[1])

    @property
    def height(self) -> int:
        return int(self.texels.shape[0])

    def linear(self) -> NDArray[np.float32]:
        """``(H, W, 3) float32`` linear RGB: the texels of a float texture, a new array
        (12 bytes a texel) decoded from an 8-bit one's codes."""
        return stored_to_linear(self.texels, self.encoding)


def build_texture_table(textures: list[ImageTexture]) -> tuple[np.ndarray, ...]:
    """Flatten textures into the kernel-side tables: the arguments of
    :func:`texture_lookup` before the texture id.

    Parameters
    ----------
    textures : list of ImageTexture
        Texture id ``k`` is ``textures[k]``.

    Returns
    -------
    tex_texels : (N,) float32
        Float textures' texels, each texture row 0 = top, concatenated.
    tex_texels8 : (N8,) uint8
        8-bit textures' codes, likewise.
    tex_lut : (2, 256) float32
        The decode tables of the 8-bit encodings.
    tex_info : (X, TEX_INFO) float64
        Per texture its ``LAYOUT`` row ``(offset, width, height, filter, su, sv, du,
        dv, encoding)``; for an empty list one row describing a single black float
        texel (``tex_texels`` then has 3 zeros).
    """
    tables = build_textures(list(textures))
    return tables.tex_texels, tables.tex_texels8, tables.tex_lut, tables.tex_info


def _pack(t: ImageTexture, offset: int, offset8: int) -> tuple[np.ndarray, np.ndarray]:
    """Its ``tex_info`` row (texels starting at ``offset`` in the float table or at
    ``offset8`` in the uint8 one, as its encoding says) and its texels."""
    encoding = ENCODINGS[t.encoding]
    row = LAYOUT.pack(
        offset=offset if encoding == ENCODING_FLOAT32 else offset8,
        width=t.width,
        height=t.height,
        filter=_FILTERS[t.filter],
        uv_scale=t.uv_scale,
        uv_offset=t.uv_offset,
        encoding=encoding,
    )
    return row, t.texels


@device
def _texel(tex_texels, tex_texels8, tex_lut, encoding, offset, width, row, col):
    i = offset + (row * width + col) * 3
    return texel_rgb(tex_texels, tex_texels8, tex_lut, encoding, i)


@device
def texture_lookup(tex_texels, tex_texels8, tex_lut, tex_info, tex_id, u, v):
    """Evaluate texture ``tex_id`` at ``(u, v)`` (repeat wrapping, v = 0 at the bottom).

    Parameters
    ----------
    tex_texels : (N,) float32
    tex_texels8 : (N8,) uint8
    tex_lut : (2, 256) float32
    tex_info : (X, TEX_INFO) float64
    tex_id : int
    u, v : float
        Surface coordinates; the texture's uv mapping is applied here.

    Returns
    -------
    (r, g, b) tuple of float; black for non-finite coordinates or an empty texture.
    """
    info = tex_info[tex_id]
    offset = int(info[OFFSET])
    width = int(info[WIDTH])
    height = int(info[HEIGHT])
    encoding = int(info[ENCODING])
    u = info[UV_SCALE] * u + info[UV_OFFSET]
    v = info[UV_SCALE + 1] * v + info[UV_OFFSET + 1]
    if width <= 0 or height <= 0 or not (abs(u) < _MAX_COORD and abs(v) < _MAX_COORD):
        return (0.0, 0.0, 0.0)
    x = u * width
    y = v * height  # measured from the bottom edge; row from the top is height-1-j
    if int(info[FILTER]) == FILTER_NEAREST:
        col = int(math.floor(x)) % width
        row = height - 1 - int(math.floor(y)) % height
        r, g, b = _texel(tex_texels, tex_texels8, tex_lut, encoding, offset, width,
                         row, col)  # fmt: skip
        return (float(r), float(g), float(b))
    # Bilinear: texel centres sit at half-integers, so shift by half a texel.
    x -= 0.5
    y -= 0.5
    x0 = math.floor(x)
    y0 = math.floor(y)
    fx = x - x0
    fy = y - y0
    c0 = int(x0) % width
    c1 = (c0 + 1) % width
    j0 = int(y0) % height
    j1 = (j0 + 1) % height
    r0 = height - 1 - j0
    r1 = height - 1 - j1
    a = _texel(tex_texels, tex_texels8, tex_lut, encoding, offset, width, r0, c0)
    b = _texel(tex_texels, tex_texels8, tex_lut, encoding, offset, width, r0, c1)
    c = _texel(tex_texels, tex_texels8, tex_lut, encoding, offset, width, r1, c0)
    d = _texel(tex_texels, tex_texels8, tex_lut, encoding, offset, width, r1, c1)
    w00 = (1.0 - fx) * (1.0 - fy)
    w10 = fx * (1.0 - fy)
    w01 = (1.0 - fx) * fy
    w11 = fx * fy
    return (
        w00 * a[0] + w10 * b[0] + w01 * c[0] + w11 * d[0],
        w00 * a[1] + w10 * b[1] + w01 * c[1] + w11 * d[1],
        w00 * a[2] + w10 * b[2] + w01 * c[2] + w11 * d[2],
    )


TEX_IMAGE = register_texture(
    "image", ImageTexture, layout=LAYOUT, pack=_pack, eval=texture_lookup, tag=0
)
