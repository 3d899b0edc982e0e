"""luxel: a physically based renderer in Python, with compiled Numba kernels.

Quick use::

    import luxel
    scene = luxel.load()                # the bundled Cornell box
    image = luxel.render(scene, spp=64)
    image.save("cornell.png")
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

# The names below load on first use (PEP 562), so that ``import luxel.cli`` is quick:
# the command line's own handlers (Ctrl-C, bad input) are in place before numpy and
# Numba load, and a Ctrl-C during that second of imports is one line, not a traceback.
if TYPE_CHECKING:
    from luxel.api import render
    from luxel.errors import LuxelError
    from luxel.rendering.image import Image
    from luxel.scene.formats.native import scene_from_dict
    from luxel.scene.loader import DEFAULT_SCENE, load
    from luxel.scene.model import Scene

_WHERE = {
    "DEFAULT_SCENE": "luxel.scene.loader",
    "Image": "luxel.rendering.image",
    "LuxelError": "luxel.errors",
    "Scene": "luxel.scene.model",
    "load": "luxel.scene.loader",
    "render": "luxel.api",
    "scene_from_dict": "luxel.scene.formats.native",
}

__all__ = [
    "DEFAULT_SCENE",
    "Image",
    "LuxelError",
    "Scene",
    "load",
    "render",
    "scene_from_dict",
]


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'luxel' has no attribute {name!r}")
    value = getattr(import_module(_WHERE[name]), name)
    globals()[name] = value  # later lookups skip this function
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])


__version__ = "0.1.0"
