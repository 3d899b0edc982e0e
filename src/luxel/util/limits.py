"""Documented limits on the numbers a scene, an option or the Python API may give.

Every entry point checks the values it reads against these before anything is allocated
or compiled, so that an absurd number (``spp = 99999999999999999999``, a 1e9 x 1e9
film) is a one-line :class:`~luxel.errors.LuxelError` naming the value and the limit,
not an overflow deep inside numpy or Numba. The limits are far above what a render on
one machine can use and far below what would overflow the kernels' integer types.
"""

from __future__ import annotations

import operator

from luxel.errors import LuxelError, shorten

__all__ = [
    "MAX_SIDE",
    "MAX_PIXELS",
    "MAX_IMAGE_PIXELS",
    "MAX_SPP",
    "SEED_RANGE",
    "MAX_SCENE_TRIANGLES",
    "MAX_NESTING",
    "MAX_INCLUDES",
    "MAX_MESH_VERTICES",
    "MAX_MESH_TRIANGLES",
    "MAX_MESH_TEXELS",
    "check_image_size",
    "integer",
]

#: Longest side of a film in pixels.
MAX_SIDE = 65536
#: Most pixels in one film: 2^28 (16384 x 16384); the film's running sums take
#: 32 bytes a pixel, 8 GiB at this size.
MAX_PIXELS = 1 << 28
#: Most pixels in one image file luxel reads (textures, bump and environment maps), 2^28
#: (16384 x 16384), checked on the file's header before any pixel is decoded. At the
#: limit an 8-bit RGB texture keeps 768 MiB (3 bytes a pixel, as stored) and a float
#: one (EXR, HDR, 16-bit PNG) 3 GiB (linear float32 RGB, 12 bytes a pixel).
MAX_IMAGE_PIXELS = 1 << 28
#: Most samples per pixel: sample indices are 32-bit inside the samplers' hashes.
MAX_SPP = (1 << 31) - 1
#: Seeds are 64-bit signed integers in the kernels.
SEED_RANGE = (-(1 << 63), (1 << 63) - 1)
#: Most triangles in a scene, instanced copies included: the kernels index vertices
#: with int32 (3 per triangle). The memory budget (luxel.util.memory) usually binds
#: first: a triangle costs about 768 bytes while the scene is built.
MAX_SCENE_TRIANGLES = 1 << 28
#: Deepest nesting a scene file may have: TOML arrays and inline tables, Mitsuba XML
#: elements. Real scenes nest a handful deep; the readers recurse per level, so the
#: bound keeps them far from Python's recursion limit.
MAX_NESTING = 64
#: Most files a pbrt or Mitsuba scene may include in all, repeats counted: eight files
#: of seven Includes each would otherwise read 7^8 = 5.8 million files. Large published
#: scenes include hundreds; 4096 tiny includes read in about a second.
MAX_INCLUDES = 1 << 12

#: Most vertices one mesh file may give (all its parts and instances together): 2^28,
#: 6 GiB of float64 positions; counts a file declares (a PLY element, a glTF accessor)
#: are checked against this and against the bytes present before anything is read.
MAX_MESH_VERTICES = 1 << 28
#: Most triangles one mesh file may give (all its parts and instances together): 2^28.
#: The BVH numbers its primitives and nodes (up to twice the primitives) with 32-bit
#: integers, so this stays a factor of 4 below their overflow.
MAX_MESH_TRIANGLES = 1 << 28
#: Most texels the textures of one mesh file may hold once its materials' colour
#: factors are applied (glTF multiplies a texture by each material's factor, so every
#: factor makes a copy): 2^28, 3 GiB of float32 RGB.
MAX_MESH_TEXELS = 1 << 28


def check_image_size(
    width: int, height: int, *, file: object = None, element: str | None = None
) -> None:
    """A one-line LuxelError unless an image of ``width`` x ``height`` may be decoded:
    both sides at least 1 and at most :data:`MAX_IMAGE_PIXELS` pixels in all."""
    if width < 1 or height < 1:
        raise LuxelError(f"image size {width} x {height} is empty", file=file,
                         element=element)  # fmt: skip
    if width * height > MAX_IMAGE_PIXELS:
        raise LuxelError(
            f"image of {width} x {height} pixels is over the limit of "
            f"{MAX_IMAGE_PIXELS} pixels (2^28, luxel.util.limits.MAX_IMAGE_PIXELS)",
            file=file,
            element=element,
        )


def integer(
    value: object,
    name: str,
    lo: int,
    hi: int,
    *,
    file: object = None,
    element: str | None = None,
) -> int:
    """``value`` as an int in ``[lo, hi]``, or a one-line LuxelError naming ``name``.

    Accepts Python and numpy integers, not bools or floats (``spp=2.5`` is an error,
    not 2 samples).
    """
    if isinstance(value, bool):
        raise LuxelError(f"{name} must be an integer, got {value!r}", file=file,
                         element=element)  # fmt: skip
    try:
        n = operator.index(value)  # type: ignore[arg-type]
    except TypeError:
        raise LuxelError(
            f"{name} must be an integer, got {value!r}", file=file, element=element
        ) from None
    if not lo <= n <= hi:
        shown = shorten(str(n), unit="digits")
        raise LuxelError(
            f"{name} must be in [{lo}, {hi}], got {shown}", file=file, element=element
        )
    return n
