"""Image textures: an RGB image looked up by (u, v) with repeat wrapping.

Parameters of :class:`ImageTexture`
    =========  ===========================  ==========  ==================================
    name       type                         default     meaning
    =========  ===========================  ==========  ==================================
    texels     (H, W, 3) float32            required    linear RGB, row 0 = image top
    filter     ``"bilinear" | "nearest"``   bilinear    reconstruction filter
    uv_scale   (float, float)               (1, 1)      ``(su, sv)`` of the uv mapping
    uv_offset  (float, float)               (0, 0)      ``(du, dv)`` of the uv mapping
    =========  ===========================  ==========  ==================================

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

Kernel-side layout (``SceneData.tex_texels`` / ``tex_info``, see
``luxel.kernel.scene_data``; registered as the texture plugin ``"image"``)
    :func:`build_texture_table` concatenates all textures' texels, row 0 = top, as one
    flat float32 array; ``tex_info[k]`` is ``LAYOUT``: ``OFFSET`` in floats, ``WIDTH``,
    ``HEIGHT``, ``FILTER`` (0 nearest, 1 bilinear), ``UV_SCALE`` (su, sv) and
    ``UV_OFFSET`` (du, dv) (float64; the integers are exact). An
    empty texture list gives a 1-texel black table so kernels always have valid arrays.
    :func:`texture_lookup` (``@device``) evaluates one texture from that table and
    returns an ``(r, g, b)`` tuple.

Example
-------
>>> tex = ImageTexture.from_file("wood.png")          # sRGB decoded to linear
>>> tex_texels, tex_info = build_texture_table([tex])
>>> r, g, b = texture_lookup(tex_texels, tex_info, 0, 0.25, 0.75)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from os import PathLike
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError
from luxel.io.images import read_image
from luxel.kernel.registry import Layout, Param
from luxel.textures.texture import TEX_INFO, register_texture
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
LAYOUT = Layout(
    TEX_INFO,
    [
        Param("offset", OFFSET),
        Param("width", WIDTH),
        Param("height", HEIGHT),
        Param("filter", FILTER),
        Param("uv_scale", UV_SCALE, 2),
        Param("uv_offset", UV_OFFSET, 2),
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
    texels : (H, W, 3) array_like of float
        Linear RGB, row 0 = top of the image; stored as C-contiguous float32.
    filter : {"bilinear", "nearest"}, default "bilinear"
    uv_scale, uv_offset : (float, float), default (1, 1) and (0, 0)
        The uv mapping: the image is looked up at ``uv_scale * uv + uv_offset``.
    """

    texels: NDArray[np.float32]
    filter: Literal["bilinear", "nearest"] = "bilinear"
    uv_scale: tuple[float, float] = (1.0, 1.0)
    uv_offset: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        a = np.ascontiguousarray(self.texels, dtype=np.float32)
        if a.ndim != 3 or a.shape[2] != 3 or a.shape[0] < 1 or a.shape[1] < 1:
            raise LuxelError(
                f"texture must be an (H, W, 3) RGB image, got shape {a.shape}"
            )
        if self.filter not in _FILTERS:
            raise LuxelError(
                f"unknown texture filter '{self.filter}' (use 'bilinear' or 'nearest')"
            )
        a.setflags(write=False)  # frozen means the pixels too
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
    ) -> ImageTexture:
        """Load with :func:`luxel.io.read_image` (``srgb=False`` for data maps)."""
        return cls(read_image(path, srgb=srgb), filter)

    @property
    def width(self) -> int:
        return int(self.texels.shape[1])

    @property
    def height(self) -> int:
        return int(self.texels.shape[0])


def build_texture_table(
    textures: list[ImageTexture],
) -> tuple[NDArray[np.float32], NDArray[np.float64]]:
    """Flatten textures into the kernel-side table.

    Parameters
    ----------
    textures : list of ImageTexture
        Texture id ``k`` is ``textures[k]``.

    Returns
    -------
    tex_texels : (sum of W*H*3,) float32
        All texels, each texture row 0 = top, concatenated.
    tex_info : (X, TEX_INFO) float64
        Per texture ``(offset in floats, width, height, filter, su, sv, du, dv)``; for an
        empty list one row describing a single black texel (``tex_texels`` then has 3
        zeros).
    """
    if not textures:
        return np.zeros(3, np.float32), np.array(
            [[0, 1, 1, FILTER_BILINEAR, 1, 1, 0, 0]], np.float64
        )
    info = np.zeros((len(textures), TEX_INFO), np.float64)
    offset = 0
    for k, t in enumerate(textures):
        info[k], _ = _pack(t, offset)
        offset += t.texels.size
    texels = np.concatenate([t.texels.reshape(-1) for t in textures]).astype(np.float32)
    return texels, info


def _pack(t: ImageTexture, offset: int) -> tuple[np.ndarray, np.ndarray]:
    """Its ``tex_info`` row (texels starting at ``offset``) and its texels."""
    row = np.zeros(TEX_INFO)
    row[OFFSET], row[WIDTH], row[HEIGHT] = offset, t.width, t.height
    row[FILTER] = _FILTERS[t.filter]
    row[UV_SCALE : UV_SCALE + 2] = t.uv_scale
    row[UV_OFFSET : UV_OFFSET + 2] = t.uv_offset
    return row, t.texels


@device
def _texel(tex_texels, offset, width, row, col):
    i = offset + (row * width + col) * 3
    return (tex_texels[i], tex_texels[i + 1], tex_texels[i + 2])


@device
def texture_lookup(tex_texels, tex_info, tex_id, u, v):
    """Evaluate texture ``tex_id`` at ``(u, v)`` (repeat wrapping, v = 0 at the bottom).

    Parameters
    ----------
    tex_texels : (N,) float32
    tex_info : (X, TEX_INFO) float64
    tex_id : int
    u, v : float
        Surface coordinates; the texture's uv mapping is applied here.

    Returns
    -------
    (r, g, b) tuple of float; black for non-finite coordinates or an empty texture.
    """
    row = tex_info[tex_id]
    offset = int(row[OFFSET])
    width = int(row[WIDTH])
    height = int(row[HEIGHT])
    u = row[UV_SCALE] * u + row[UV_OFFSET]
    v = row[UV_SCALE + 1] * v + row[UV_OFFSET + 1]
    if width <= 0 or height <= 0 or not (abs(u) < _MAX_COORD and abs(v) < _MAX_COORD):
        return (0.0, 0.0, 0.0)
    x = u * width
    y = v * height  # measured from the bottom edge; row from the top is height-1-j
    if int(row[FILTER]) == FILTER_NEAREST:
        col = int(math.floor(x)) % width
        row = height - 1 - int(math.floor(y)) % height
        r, g, b = _texel(tex_texels, offset, width, row, col)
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
    a = _texel(tex_texels, offset, width, r0, c0)
    b = _texel(tex_texels, offset, width, r0, c1)
    c = _texel(tex_texels, offset, width, r1, c0)
    d = _texel(tex_texels, offset, width, r1, c1)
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
