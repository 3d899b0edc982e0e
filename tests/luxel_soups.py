"""Random triangle-and-sphere soups and the awkward rays through them, for the tests of
ray queries (luxel's BVH against brute force, Embree against luxel's BVH)."""

from __future__ import annotations

import numpy as np

from luxel.accel.geometry import build_geometry
from luxel.kernel.scene_data import Geometry

__all__ = ["soup", "vertices", "rays", "RANDOM", "AT_VERTEX", "AT_EDGE", "AT_INTERIOR",
           "IN_PLANE", "IN_SPHERE"]  # fmt: skip


def soup(
    rng: np.random.Generator,
    n_tri: int,
    n_sph: int,
    *,
    degenerate: bool = True,
    accel: str = "bvh",
):
    """Random triangles (with degenerate and coincident ones) and spheres."""
    c = rng.uniform(-2, 2, (n_tri, 1, 3))
    pos = c + rng.normal(size=(n_tri, 3, 3)) * rng.uniform(0.05, 1.0, (n_tri, 1, 1))
    if degenerate and n_tri >= 4:
        k = n_tri // 4
        pos[:k, 2] = pos[:k, 0] + 2.0 * (pos[:k, 1] - pos[:k, 0])  # collinear
        pos[k : 2 * k] = pos[2 * k : 3 * k]  # coincident pairs
    # Some axis-aligned triangles on the plane y = 0, for rays along it.
    m = n_tri // 8
    pos[n_tri - m :, :, 1] = 0.0
    center = rng.uniform(-2, 2, (n_sph, 3))
    radius = rng.uniform(0.05, 0.8, n_sph)
    return build_geometry(
        pos,
        None,
        None,
        np.zeros(n_tri, np.int32),
        center,
        radius,
        np.zeros(n_sph, np.int32),
        accel=accel,
    )


def vertices(geom: Geometry) -> np.ndarray:
    """(T, 3, 3) float64 vertices as the kernels see them."""
    p0 = geom.tri_p0.astype(float)
    return np.stack([p0, p0 + geom.tri_e1, p0 + geom.tri_e2], axis=1)


#: The kinds of ray :func:`rays` makes.
RANDOM, AT_VERTEX, AT_EDGE, AT_INTERIOR, IN_PLANE, IN_SPHERE = range(6)


def rays(geom: Geometry, rng: np.random.Generator, n: int, kinds=None):
    """A mix: random rays, rays aimed at vertices, edges and interiors, rays along the
    plane y = 0, rays from inside spheres; ``kinds`` restricts the mix."""
    kinds = rng.integers(0, 6, n) if kinds is None else rng.choice(np.asarray(kinds), n)
    o = rng.uniform(-4, 4, (n, 3))
    d = rng.normal(size=(n, 3))
    v = vertices(geom)
    t_count = v.shape[0]
    if t_count:
        tri = rng.integers(0, t_count, n)
        w = rng.dirichlet([1, 1, 1], n)
        corner = rng.integers(0, 3, n)
        vert = v[tri, corner]
        edge = v[tri, corner] * 0.5 + v[tri, (corner + 1) % 3] * 0.5
        inner = np.einsum("nk,nkc->nc", w, v[tri])
        d = np.where((kinds == AT_VERTEX)[:, None], vert - o, d)
        d = np.where((kinds == AT_EDGE)[:, None], edge - o, d)
        d = np.where((kinds == AT_INTERIOR)[:, None], inner - o, d)
    along = kinds == IN_PLANE
    o[along, 1] = 0.0
    d[along, 1] = 0.0
    d[along] += (np.abs(d[along]).sum(1) == 0)[:, None]
    s_count = geom.sph_radius.shape[0]
    if s_count:
        sph = rng.integers(0, s_count, n)
        inside = kinds == IN_SPHERE
        offset = rng.normal(size=(n, 3))
        offset *= (0.9 * geom.sph_radius[sph] / np.linalg.norm(offset, axis=1))[:, None]
        o[inside] = geom.sph_center[sph[inside]] + offset[inside] * rng.random((1,))
    return o, d
