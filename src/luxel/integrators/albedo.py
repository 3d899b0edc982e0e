"""``albedo``: the surface colour at the first hit (the seed's "simple integrator").

Shows each material's base colour (its texture where it has one), unlit; background and
emitters without reflectance are black. Useful to check geometry, uvs and textures.

Options: none.
"""

from __future__ import annotations

import numpy as np

from luxel.accel.traverse import intersect_closest
from luxel.integrators.options import Options
from luxel.integrators.surface import surface_step
from luxel.materials import bsdf_base
from luxel.shapes.interaction import surface_interaction
from luxel.util.jit import device

TAG = 0
OPTIONS = Options(integrator="albedo")


def furnace(albedo: float, Le: float, radius: float) -> float:
    """This integrator's value at every pixel of the furnace, a closed sphere of
    ``radius`` with Lambertian walls of ``albedo`` that emit ``Le``, seen from its
    centre (``None``: not one number). Here: the base colour of the walls."""
    del Le, radius
    return albedo


@device(inline="always")
def li(scene, opts, o, d, rx_o, rx_d, ry_o, ry_d, skind, seed, pixel, index, spp):
    t, prim, b1, b2 = intersect_closest(scene, o, d, 0.0, np.inf)
    if prim < 0:
        return (0.0, 0.0, 0.0)
    p, ng, ns, u, v, dpdu, dpdv, shape = surface_interaction(
        scene, scene.shape_flags, o, d, t, prim, b1, b2
    )
    shading = surface_step(scene, shape, d, ns, dpdu, dpdv, u, v, prim, b1, b2)
    return bsdf_base(shading.bsdf)
