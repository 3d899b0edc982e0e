"""``depth``: distance from the camera to the first hit (0 where the ray escapes).

Distance along the ray, like Mitsuba's ``depth`` integrator (not the z-buffer value).

Options: none.
"""

from __future__ import annotations

import numpy as np

from luxel.accel.traverse import intersect_closest
from luxel.integrators.options import Options
from luxel.util.jit import device

TAG = 2
OPTIONS = Options(integrator="depth")


def furnace(albedo: float, Le: float, radius: float) -> float:
    """This integrator's value at every pixel of the furnace, a closed sphere of
    ``radius`` with Lambertian walls of ``albedo`` that emit ``Le``, seen from its
    centre (``None``: not one number). Here: the distance to the wall."""
    del albedo, Le
    return radius


@device(inline="always")
def li(scene, opts, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp):
    t, prim, b1, b2 = intersect_closest(scene, o, d, 0.0, np.inf)
    if prim < 0:
        return (0.0, 0.0, 0.0)
    return (t, t, t)
