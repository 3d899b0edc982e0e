"""luxel: a physically based renderer in Python, with compiled Numba kernels.

Quick use::

    import luxel
    scene = luxel.load()                # the bundled Cornell box
    image = luxel.render(scene, spp=64)
    image.save("cornell.png")
"""

from __future__ import annotations

from luxel.api import render
from luxel.errors import LuxelError
from luxel.rendering.image import Image
from luxel.scene.formats.native import scene_from_dict
from luxel.scene.loader import DEFAULT_SCENE, load
from luxel.scene.model import Scene

__all__ = [
    "DEFAULT_SCENE",
    "Image",
    "LuxelError",
    "Scene",
    "load",
    "render",
    "scene_from_dict",
]

__version__ = "0.1.0"
