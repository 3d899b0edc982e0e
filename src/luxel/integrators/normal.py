"""``normal``: the shading normal at the first hit, as a colour.

Options
-------
raw : bool, default false
    Write the world-space normal's components as they are (in [-1, 1]; for EXR output).
    By default they are mapped to ``0.5 * (n + 1)`` so a PNG shows them.
"""

from __future__ import annotations

import numpy as np

from luxel.accel.traverse import intersect_closest
from luxel.integrators.options import Option, Options
from luxel.integrators.surface import camera_surface_step
from luxel.shapes.interaction import surface_interaction
from luxel.util.jit import device

TAG = 1
OPTIONS = Options(
    Option("raw", bool, False, "write normals in [-1, 1] instead of 0.5 * (n + 1)"),
    integrator="normal",
)
RAW = OPTIONS.offset("raw")


def furnace(albedo: float, Le: float, radius: float) -> float | None:
    """This integrator's value at every pixel of the furnace, a closed sphere of
    ``radius`` with Lambertian walls of ``albedo`` that emit ``Le``, seen from its
    centre (``None``: not one number). Here: the normal varies over the image."""
    del albedo, Le, radius
    return None


@device(inline="always")
def li(scene, opts, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp):
    t, prim, b1, b2 = intersect_closest(scene, o, d, 0.0, np.inf)
    if prim < 0:
        return (0.0, 0.0, 0.0)
    p, ng, ns, u, v, dpdu, dpdv, shape = surface_interaction(
        scene, scene.shape_flags, o, d, t, prim, b1, b2
    )
    ns = camera_surface_step(scene, shape, p, d, ns, dpdu, dpdv, u, v, prim, b1, b2,
                             rx_o, rx_d, ry_o, ry_d, pixel).ns  # fmt: skip
    if opts[RAW] != 0.0:
        return ns
    return (0.5 * (ns[0] + 1.0), 0.5 * (ns[1] + 1.0), 0.5 * (ns[2] + 1.0))
