"""BVH queries agree with brute force on random soups, including the awkward rays.

These test luxel's own BVH (``accel="bvh"``), which must agree with brute force on every
ray, the ones aimed exactly at edges and vertices included; Embree's backend is tested
against it in ``test_embree.py``.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from luxel_soups import rays, soup

from luxel.accel.geometry import build_geometry
from luxel.accel.traverse import (
    brute_force_any,
    brute_force_closest,
    trace_any,
    trace_closest,
)
from luxel.kernel.scene_data import Geometry, empty_geometry
from luxel.shapes.sphere import intersect_sphere

F32 = np.float32


def assert_agree(geom: Geometry, o: np.ndarray, d: np.ndarray) -> int:
    tmax = np.full(o.shape[0], np.inf)
    t, prim = trace_closest(geom, o, d, tmax)
    t_ref, prim_ref = brute_force_closest(geom, o, d, tmax)
    assert np.array_equal(prim >= 0, prim_ref >= 0)
    assert np.array_equal(np.isinf(t), prim < 0)
    hit = prim >= 0
    assert np.allclose(t[hit], t_ref[hit], rtol=1e-12, atol=0.0)
    # Different primitives only where both lie at the same distance (coincident ones).
    differ = hit & (prim != prim_ref)
    assert np.allclose(t[differ], t_ref[differ], rtol=1e-12, atol=0.0)
    anyhit = trace_any(geom, o, d, tmax)
    assert np.array_equal(anyhit, hit)
    assert np.array_equal(brute_force_any(geom, o, d, tmax), hit)
    # Nothing is closer than the closest hit; it is found once tmax passes it.
    assert not trace_any(geom, o[hit], d[hit], t[hit] * (1 - 1e-9)).any()
    assert trace_any(geom, o[hit], d[hit], t[hit] * (1 + 1e-9)).all()
    return int(hit.sum())


def test_seeded_large_soup():
    rng = np.random.default_rng(2024)
    geom = soup(rng, 3000, 40)
    o, d = rays(geom, rng, 30000)
    hits = assert_agree(geom, o, d)
    assert 0.2 * o.shape[0] < hits < 0.95 * o.shape[0]


@settings(max_examples=25, deadline=None)
@given(
    n_tri=st.integers(0, 120),
    n_sph=st.integers(0, 6),
    seed=st.integers(0, 2**32 - 1),
)
def test_agrees_with_brute_force(n_tri, n_sph, seed):
    rng = np.random.default_rng(seed)
    geom = soup(rng, n_tri, n_sph)
    o, d = rays(geom, rng, 400)
    assert_agree(geom, o, d)


def test_origins_inside_spheres_hit_far_side():
    rng = np.random.default_rng(8)
    geom = soup(rng, 0, 5, degenerate=False)
    n = 500
    sph = rng.integers(0, 5, n)
    o = geom.sph_center[sph] + rng.uniform(-0.3, 0.3, (n, 3)) * geom.sph_radius[sph, None]
    d = rng.normal(size=(n, 3))
    # Spheres may overlap: the answer is then the nearest of the hits, not sph's far side.
    t, prim = trace_closest(geom, o, d, np.full(n, np.inf))
    assert (prim >= 0).all()
    for i in range(n):
        own = intersect_sphere(
            tuple(o[i]), tuple(d[i]), tuple(geom.sph_center[sph[i]]),
            geom.sph_radius[sph[i]], 0.0, np.inf,
        )  # fmt: skip
        assert t[i] <= own * (1 + 1e-12)
    assert_agree(geom, o, d)


def test_empty_geometry_misses():
    geom = empty_geometry()
    o = np.zeros((4, 3))
    d = np.eye(4, 3) + 0.1
    t, prim = trace_closest(geom, o, d, np.full(4, np.inf))
    assert (prim == -1).all() and np.isinf(t).all()
    assert not trace_any(geom, o, d, np.full(4, np.inf)).any()


def test_axis_parallel_rays_on_box_faces():
    """Rays with zero direction components lying exactly in node-box faces."""
    # A unit grid of axis-aligned squares at z = 0 (two triangles each).
    tris = []
    for i in range(8):
        for j in range(8):
            a, b, c, e = (i, j, 0), (i + 1, j, 0), (i + 1, j + 1, 0), (i, j + 1, 0)
            tris += [(a, b, c), (a, c, e)]
    pos = np.array(tris, float)
    geom = build_geometry(
        pos, None, None, np.zeros(len(pos), np.int32),
        np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int32), accel="bvh",
    )  # fmt: skip
    g = np.arange(0, 8.5, 0.5)
    x, y = np.meshgrid(g, g)
    o = np.stack([x.ravel(), y.ravel(), np.full(x.size, 3.0)], 1)  # on edges and vertices
    d = np.broadcast_to([0.0, 0.0, -1.0], o.shape).copy()
    t, prim = trace_closest(geom, o, d, np.full(len(o), np.inf))
    assert (t == 3.0).all()
    assert_agree(geom, o, d)
    # Grazing along the plane z = 0 and along grid lines: never a hit.
    o2 = np.stack([np.full(g.size, -1.0), g, np.zeros(g.size)], 1)
    d2 = np.broadcast_to([1.0, 0.0, 0.0], o2.shape).copy()
    t2, _ = trace_closest(geom, o2, d2, np.full(len(o2), np.inf))
    assert np.isinf(t2).all()
