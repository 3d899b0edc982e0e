"""Textures: values looked up by (u, v) inside kernels, one plugin module per kind.

:mod:`luxel.textures.texture` holds the registry and the kernel entry point
``texture_eval``; :mod:`luxel.textures.image` is the image texture (its lookup
convention and its row); :mod:`luxel.textures.procedural` bakes procedural patterns into
images; :mod:`luxel.textures.bump` holds the bump, derivative and normal maps.
"""

from luxel.textures.image import (
    FILTER_BILINEAR,
    FILTER_NEAREST,
    TEX_IMAGE,
    ImageTexture,
    build_texture_table,
    texture_lookup,
)
from luxel.textures.texture import (
    TEXTURES,
    build_textures,
    register_texture,
    texture_eval,
)

__all__ = [
    "FILTER_BILINEAR",
    "FILTER_NEAREST",
    "TEX_IMAGE",
    "TEXTURES",
    "ImageTexture",
    "build_texture_table",
    "build_textures",
    "register_texture",
    "texture_eval",
    "texture_lookup",
]
