"""The rendered image: what :func:`luxel.render` returns.

An :class:`Image` holds linear radiance and a metadata dictionary describing how it was
made. It saves itself (``.exr`` linear float, ``.png`` 8-bit sRGB) and shows itself in
Jupyter through ``_repr_png_``.

Attributes
    ``pixels``   (H, W, 3) float32, linear RGB radiance, row 0 = top of the image
    ``metadata`` dict, e.g. ``{"spp": 64, "integrator": "path", "seed": 0, "time": 1.2,
                 "scene": "cornell-box"}``; free-form, never interpreted here
"""

from __future__ import annotations

from os import PathLike
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from luxel.io.images import encode_png, to_srgb8, write_image

__all__ = ["Image"]


class Image:
    """A rendered image.

    Parameters
    ----------
    pixels : (H, W, 3) array_like of float
        Linear RGB radiance, row 0 = top; stored as C-contiguous float32.
    metadata : dict, optional
        How the image was made (spp, integrator, seed, time, scene, ...).
    """

    def __init__(self, pixels: ArrayLike, metadata: dict[str, Any] | None = None) -> None:
        a = np.ascontiguousarray(pixels, dtype=np.float32)
        if a.ndim != 3 or a.shape[2] != 3:
            raise ValueError(f"pixels must be (H, W, 3), got shape {a.shape}")
        self.pixels: NDArray[np.float32] = a
        self.metadata: dict[str, Any] = dict(metadata or {})

    @property
    def width(self) -> int:
        """Number of columns W."""
        return int(self.pixels.shape[1])

    @property
    def height(self) -> int:
        """Number of rows H."""
        return int(self.pixels.shape[0])

    def mean(self) -> NDArray[np.float64]:
        """Mean RGB over all pixels, accumulated in float64: (3,) float64."""
        return self.pixels.reshape(-1, 3).mean(axis=0, dtype=np.float64)

    def to_srgb8(self, *, exposure: float = 0.0) -> NDArray[np.uint8]:
        """Display-referred copy: (H, W, 3) uint8 sRGB of the clamped, exposed pixels."""
        return to_srgb8(self.pixels, exposure=exposure)

    def save(self, path: str | PathLike[str], *, exposure: float = 0.0) -> None:
        """Write the image (atomically) to ``.exr`` (linear) or ``.png`` (8-bit sRGB).

        Parameters
        ----------
        path : path-like
            Destination; the extension picks the format. Exactly one file is written.
        exposure : float, default 0.0
            Stops: pixels are scaled by ``2**exposure`` first.
        """
        write_image(path, self.pixels, exposure=exposure)

    def _repr_png_(self) -> bytes:
        return encode_png(self.pixels)

    def __repr__(self) -> str:
        keys = ("integrator", "spp", "seed", "time")
        parts = [f"{self.width}x{self.height}"]
        for k in keys:
            if k in self.metadata:
                value = self.metadata[k]
                parts.append(
                    f"{k}={value:.3g}" if isinstance(value, float) else f"{k}={value!r}"
                )
        r, g, b = self.mean()
        parts.append(f"mean=({r:.4g}, {g:.4g}, {b:.4g})")
        return f"Image({', '.join(parts)})"
