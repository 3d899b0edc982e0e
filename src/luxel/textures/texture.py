"""The texture registry: each kind of texture is one module and one registration.

A kernel evaluates texture ``k`` of a scene as ``texture_eval(scene, k, u, v) -> (r, g,
b)``; the ``if kind == ...`` chain over ``SceneData.tex_kind`` is generated from
:data:`TEXTURES` (:mod:`luxel.kernel.registry`). A texture plugin registers

* its Python class,
* its row ``LAYOUT`` in ``SceneData.tex_info`` (``TEX_INFO`` float64 cells),
* ``pack(texture, offset) -> (row, texels)``: its row, given where its texels start in
  the scene's flat ``tex_texels`` (float32), and those texels (possibly none),
* ``eval(texels, info, k, u, v)``: the device function that evaluates row ``k``.

Image textures (:mod:`luxel.textures.image`) are luxel's own; procedural patterns from
the scene formats are baked into images on import (:mod:`luxel.textures.procedural`),
so the raster preview draws them too.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numba.extending import overload

from luxel.kernel.registry import Layout, Registry
from luxel.util.jit import FASTMATH

__all__ = ["TEXTURES", "TEX_INFO", "build_textures", "register_texture", "texture_eval"]

#: Width of one row of ``SceneData.tex_info``.
TEX_INFO = 8

#: Every texture plugin, by name.
TEXTURES = Registry("texture", width=TEX_INFO, slots=("eval",), required=("eval",))


def register_texture(
    name: str,
    cls: type,
    *,
    layout: Layout,
    pack: Callable[[Any, int], tuple[np.ndarray, np.ndarray]],
    eval: Callable[..., Any],
    tag: int | None = None,
) -> int:
    """Register a texture plugin (its one registration call); returns its tag."""
    plugin = TEXTURES.register(
        name, cls, layout=layout, tag=tag, traits={"pack": pack}, eval=eval
    )
    return plugin.tag


def build_textures(textures: list) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The scene's texture tables.

    Parameters
    ----------
    textures : list of registered texture objects
        Texture id ``k`` is ``textures[k]``.

    Returns
    -------
    tex_texels : (N,) float32
        Every texture's texels, concatenated (3 zeros when there are none).
    tex_info : (X, TEX_INFO) float64
        One row per texture, laid out as its plugin's ``LAYOUT``; one row of a black
        1x1 image when there are none.
    tex_kind : (X,) int32
        Each texture's registry tag.
    """
    if not textures:
        # Kernels always get valid tables: one black texel of the image plugin.
        image = TEXTURES["image"]
        row, texels = image.traits["pack"](image.cls(np.zeros((1, 1, 3), np.float32)), 0)
        return texels.reshape(-1), row[None, :], np.full(1, image.tag, np.int32)
    rows, parts, kinds = [], [], []
    offset = 0
    for t in textures:
        plugin = TEXTURES.of(t)
        row, data = plugin.traits["pack"](t, offset)
        rows.append(row)
        parts.append(np.asarray(data, np.float32).reshape(-1))
        kinds.append(plugin.tag)
        offset += parts[-1].size
    texels = np.concatenate(parts) if offset else np.zeros(3, np.float32)
    return texels, np.stack(rows).astype(np.float64), np.asarray(kinds, np.int32)


def texture_eval(scene, k, u, v):
    """Texture ``k`` of ``scene`` at surface coordinates ``(u, v)``: ``(r, g, b)``."""
    fn = TEXTURES.kernel(scene.tex_kind[k], "eval")
    if fn is None:
        return (0.0, 0.0, 0.0)
    return fn(scene.tex_texels, scene.tex_info, k, u, v)


_JIT = {"fastmath": FASTMATH, "error_model": "numpy", "forceinline": True}

if not numba.config.DISABLE_JIT:

    @overload(texture_eval, jit_options=_JIT)
    def _texture_eval(scene, k, u, v):
        return TEXTURES.dispatch_impl(
            "eval", "scene, k, u, v", "scene.tex_kind[k]",
            "scene.tex_texels, scene.tex_info, k, u, v", "(0.0, 0.0, 0.0)",
            scene.types[scene.fields.index("plugins")],
        )  # fmt: skip
