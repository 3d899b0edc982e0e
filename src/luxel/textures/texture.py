"""The texture registry: each kind of texture is one module and one registration.

A kernel evaluates texture ``k`` of a scene as ``texture_eval(scene, k, u, v) -> (r, g,
b)``; the ``if kind == ...`` chain over ``SceneData.tex_kind`` is generated from
:data:`TEXTURES` (:mod:`luxel.kernel.registry`). A texture plugin registers

* its Python class,
* its row ``LAYOUT`` in ``SceneData.tex_info`` (``TEX_INFO`` float64 cells),
* ``pack(texture, offset, offset8) -> (row, texels)``: its row, given where its texels
  would start in each of the scene's two texel tables, and those texels (possibly none):
  float32 ones go to ``tex_texels``, uint8 codes to ``tex_texels8`` (their dtype picks
  the table, so the row uses ``offset`` or ``offset8``),
* ``eval(texels, texels8, lut, info, k, u, v)``: the device function that evaluates row
  ``k``; :func:`texel_rgb` reads one RGB texel of either table.

Texel storage
    A texture's texels are stored as their file stores them where that suffices: 8-bit
    images as their codes, in ``tex_texels8`` (uint8), decoded at each lookup through a
    256-entry float32 table, a row of ``tex_lut`` (``ENCODING_SRGB8``: the sRGB curve,
    ``ENCODING_LINEAR8``: ``code / 255``; :func:`luxel.io.images.decode_table`); float
    images (EXR, HDR, 16-bit PNG, procedural) as linear float32 in ``tex_texels``
    (``ENCODING_FLOAT32``). The table's entries are the float64 decode of each code
    rounded once, so a lookup returns exactly what decoding the whole image to float32
    gave, at a quarter of the memory. One texture of a kind is not copied into the
    table: the table is that texture's own pixels (see :func:`build_textures`).

Image textures (:mod:`luxel.textures.image`) are luxel's own; procedural patterns from
the scene formats are baked into images on import (:mod:`luxel.textures.procedural`),
so the raster preview draws them too.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import numba
import numpy as np
from numba.extending import overload

from luxel.io.images import ENCODINGS_8BIT, decode_tables
from luxel.kernel.registry import Layout, Registry
from luxel.util.jit import FASTMATH, device

__all__ = [
    "TEXTURES",
    "TEX_INFO",
    "ENCODINGS",
    "ENCODING_FLOAT32",
    "ENCODING_SRGB8",
    "ENCODING_LINEAR8",
    "TextureTables",
    "build_textures",
    "register_texture",
    "texel_rgb",
    "texture_eval",
]

#: Width of one row of ``SceneData.tex_info``.
TEX_INFO = 9

#: Texel encodings (module docstring): linear float32 in ``tex_texels``, or 8-bit codes
#: in ``tex_texels8`` decoded by row ``encoding - 1`` of ``tex_lut``.
ENCODING_FLOAT32 = 0
ENCODING_SRGB8 = 1 + ENCODINGS_8BIT.index("srgb8")
ENCODING_LINEAR8 = 1 + ENCODINGS_8BIT.index("linear8")
#: Each encoding's code, by the name :mod:`luxel.io.images` gives it.
ENCODINGS = {
    "float32": ENCODING_FLOAT32,
    "srgb8": ENCODING_SRGB8,
    "linear8": ENCODING_LINEAR8,
}

#: Every texture plugin, by name.
TEXTURES = Registry("texture", width=TEX_INFO, slots=("eval",), required=("eval",))


def register_texture(
    name: str,
    cls: type,
    *,
    layout: Layout,
    pack: Callable[[Any, int, int], tuple[np.ndarray, np.ndarray]],
    eval: Callable[..., Any],
    tag: int | None = None,
) -> int:
    """Register a texture plugin (its one registration call); returns its tag."""
    plugin = TEXTURES.register(
        name, cls, layout=layout, tag=tag, traits={"pack": pack}, eval=eval
    )
    return plugin.tag


class TextureTables(NamedTuple):
    """The scene's texture tables, named as their ``SceneData`` fields.

    Attributes
    ----------
    tex_texels : (N,) float32
        Float textures' texels, concatenated (3 zeros when there are none).
    tex_texels8 : (N8,) uint8
        8-bit textures' codes, concatenated (3 zeros when there are none).
    tex_lut : (2, 256) float32
        The decode table of each 8-bit encoding (row ``encoding - 1``).
    tex_info : (X, TEX_INFO) float64
        One row per texture, laid out as its plugin's ``LAYOUT``; one row of a black
        1x1 image when there are none.
    tex_kind : (X,) int32
        Each texture's registry tag.
    """

    tex_texels: np.ndarray
    tex_texels8: np.ndarray
    tex_lut: np.ndarray
    tex_info: np.ndarray
    tex_kind: np.ndarray


def build_textures(textures: list) -> TextureTables:
    """The scene's texture tables.

    Parameters
    ----------
    textures : list of registered texture objects
        Texture id ``k`` is ``textures[k]``.

    Returns
    -------
    TextureTables
        Where only one texture's texels go into a table, the table *is* those texels (a
        view, flagged writable so that kernels see the same array type in every scene,
        which Numba compiles once; kernels never write it). Otherwise the table is one
        new array: the scene then holds its textures' pixels twice.
    """
    if not textures:
        # Kernels always get valid tables: one black texel of the image plugin.
        image = TEXTURES["image"]
        textures = [image.cls(np.zeros((1, 1, 3), np.float32))]
    rows, kinds = [], []
    parts: dict[type, list[np.ndarray]] = {np.float32: [], np.uint8: []}
    sizes = {np.float32: 0, np.uint8: 0}
    for t in textures:
        plugin = TEXTURES.of(t)
        row, data = plugin.traits["pack"](t, sizes[np.float32], sizes[np.uint8])
        data = np.asarray(data)
        dtype = np.uint8 if data.dtype == np.uint8 else np.float32
        parts[dtype].append(np.asarray(data, dtype).reshape(-1))
        sizes[dtype] += parts[dtype][-1].size
        rows.append(row)
        kinds.append(plugin.tag)
    return TextureTables(
        tex_texels=_table(parts[np.float32], np.float32),
        tex_texels8=_table(parts[np.uint8], np.uint8),
        tex_lut=decode_tables(),
        tex_info=np.stack(rows).astype(np.float64),
        tex_kind=np.asarray(kinds, np.int32),
    )


def _table(parts: list[np.ndarray], dtype: type) -> np.ndarray:
    """``parts`` concatenated, with one part not copied (:func:`build_textures`)."""
    parts = [p for p in parts if p.size]
    if not parts:
        return np.zeros(3, dtype)
    if len(parts) == 1:
        alias = parts[0].view()
        try:
            alias.setflags(write=True)  # allowed when the memory's owner is writable
            return alias
        except ValueError:
            return parts[0].copy()  # a read-only owner (a caller's frozen array)
    return np.concatenate(parts)


@device
def texel_rgb(tex_texels, tex_texels8, tex_lut, encoding, i):
    """The linear RGB texel whose red value is entry ``i`` of the table ``encoding``
    says: ``(r, g, b)`` float32."""
    if encoding == ENCODING_FLOAT32:
        return (tex_texels[i], tex_texels[i + 1], tex_texels[i + 2])
    e = encoding - 1
    return (
        tex_lut[e, tex_texels8[i]],
        tex_lut[e, tex_texels8[i + 1]],
        tex_lut[e, tex_texels8[i + 2]],
    )


def texture_eval(scene, k, u, v):
    """Texture ``k`` of ``scene`` at surface coordinates ``(u, v)``: ``(r, g, b)``."""
    fn = TEXTURES.kernel(scene.tex_kind[k], "eval")
    if fn is None:
        return (0.0, 0.0, 0.0)
    return fn(scene.tex_texels, scene.tex_texels8, scene.tex_lut, scene.tex_info, k, u, v)


_JIT = {"fastmath": FASTMATH, "error_model": "numpy", "forceinline": True}

if not numba.config.DISABLE_JIT:

    @overload(texture_eval, jit_options=_JIT)
    def _texture_eval(scene, k, u, v):
        return TEXTURES.dispatch_impl(
            "eval", "scene, k, u, v", "scene.tex_kind[k]",
            "scene.tex_texels, scene.tex_texels8, scene.tex_lut, scene.tex_info, k, u, v",
            "(0.0, 0.0, 0.0)",
            scene.types[scene.fields.index("plugins")],
        )  # fmt: skip
