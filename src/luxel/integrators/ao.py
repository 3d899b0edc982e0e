"""``ao``: ambient occlusion, with the seed's three ways of choosing directions.

The estimated quantity is the cosine-weighted visibility over the hemisphere around the
shading normal (facing the viewer)::

    AO(p) = 1/pi * integral over H of V(p, w) cos(theta) dw

which is 1 for an unoccluded surface. The normal is the one surface step's
(:mod:`luxel.integrators.surface`): interpolated, then bumped by the material's bump,
normal or derivative map, so occlusion shows the same relief as the shaded image (as
Mitsuba 3's ``ao`` integrator works in the shading frame). A direction above the
shading hemisphere but below the geometric surface counts as occluded: the surface
itself is in the way. On flat geometry without maps the two normals agree and nothing
differs from a geometric-normal estimate.

Each sampling mode divides by its own pdf, so all three converge to the same image and
differ only in noise (the seed's *Better Sampling*):

* ``uniform``: uniform hemisphere, pdf 1/(2 pi); estimator 2 V cos(theta).
* ``cosine``: cosine-weighted (Malley), pdf cos(theta)/pi; estimator V.
* ``stratified``: cosine-weighted with the ``samples`` rays of one camera sample jittered
  over an ``n x n`` grid of the unit square (when ``samples`` is a square; otherwise
  ``samples`` strata along the first coordinate, the second independent).

Options
-------
samples : int, default 16
    Occlusion rays per camera sample.
sampling : {"uniform", "cosine", "stratified"}, default "cosine"
max_distance : float, default inf
    Occluders farther than this do not count (world units).
"""

from __future__ import annotations

import math

import numpy as np

from luxel.accel.traverse import intersect_any, intersect_closest
from luxel.integrators.common import DIM_FIRST, spawn_origin
from luxel.integrators.options import Choice, Option, Options, above, at_least
from luxel.integrators.surface import camera_surface_step
from luxel.samplers import sample_2d
from luxel.shapes.interaction import surface_interaction
from luxel.util.jit import device
from luxel.util.sampling import sample_cosine_hemisphere, sample_uniform_hemisphere
from luxel.util.vecmath import coordinate_system, dot, face_forward, neg, to_world

TAG = 3
OPTIONS = Options(
    Option("samples", int, 16, "occlusion rays per camera sample", check=at_least(1),
           panel=(1, 256)),
    # The codes are the ``mode`` values ``li`` branches on.
    Option("sampling", Choice(uniform=0, cosine=1, stratified=2), "cosine",
           "how occlusion directions are chosen"),
    Option("max_distance", float, math.inf, "ignore occluders farther than this",
           check=above(0.0)),
    integrator="ao",
)  # fmt: skip
SAMPLES = OPTIONS.offset("samples")
SAMPLING = OPTIONS.offset("sampling")
MAX_DISTANCE = OPTIONS.offset("max_distance")


def furnace(albedo: float, Le: float, radius: float) -> float:
    """This integrator's value at every pixel of the furnace, a closed sphere of
    ``radius`` with Lambertian walls of ``albedo`` that emit ``Le``, seen from its
    centre (``None``: not one number). Here: every occlusion ray meets the wall."""
    del albedo, Le, radius
    return 0.0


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
    n = face_forward(ns, neg(d))
    ngf = face_forward(ng, neg(d))
    s, tt = coordinate_system(n)
    count = int(opts[SAMPLES])
    mode = int(opts[SAMPLING])
    tmax = opts[MAX_DISTANCE]
    side = int(math.sqrt(count))
    square = side * side == count
    total = 0.0
    for k in range(count):
        u1, u2 = sample_2d(skind, seed, pixel, index, DIM_FIRST + 2 * k, spp)
        if mode == 2:
            # ---- Jitter within this ray's stratum --------------------------------
            if square:
                u1 = ((k % side) + u1) / side
                u2 = ((k // side) + u2) / side
            else:
                u1 = (k + u1) / count
            w = sample_cosine_hemisphere(u1, u2)
            weight = 1.0
        elif mode == 1:
            w = sample_cosine_hemisphere(u1, u2)
            weight = 1.0
        else:
            w = sample_uniform_hemisphere(u1, u2)
            # V cos / (pi * pdf) with pdf = 1 / (2 pi)
            weight = 2.0 * w[2]
        if w[2] <= 0.0:
            continue
        wi = to_world(w, s, tt, n)
        if dot(wi, ngf) <= 0.0:
            continue  # into the surface: occluded by it
        origin = spawn_origin(p, ngf, wi)
        if not intersect_any(scene, origin, wi, 0.0, tmax):
            total += weight
    a = total / count
    return (a, a, a)
