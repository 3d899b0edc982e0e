"""build_geometry: edges, defaults, bounds, primitive ids, and input validation."""

from __future__ import annotations

import numpy as np
import pytest

from luxel.accel.bvh import build_bvh, unpack_nodes
from luxel.accel.geometry import (
    attach,
    backend,
    build_geometry,
    has_bvh,
    primitive_bounds,
)
from luxel.errors import LuxelError

NO_SPHERES = (np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int32))


def tris(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(-100, 100, (n, 1, 3)) + rng.normal(size=(n, 3, 3))


def test_edges_and_no_default_normals_or_uvs_stored():
    rng = np.random.default_rng(1)
    pos = tris(rng, 200)
    g = build_geometry(pos, None, None, np.zeros(200, np.int32), *NO_SPHERES)
    assert g.tri_p0.dtype == g.tri_e1.dtype == np.float32
    # Nothing given, nothing stored: the hit code supplies the defaults
    # (tests/luxel/shapes/test_interaction.py).
    assert g.tri_n.shape == (0, 3, 3) and g.tri_uv.shape == (0, 3, 2)
    p0 = g.tri_p0.astype(float)
    # Edges from the rounded p0 reproduce p1, p2 to float32 precision of the edge.
    for k, e in ((1, g.tri_e1), (2, g.tri_e2)):
        err = np.abs(p0 + e - pos[:, k])
        assert (err <= 2 * np.spacing(np.abs(e).astype(np.float32)).astype(float)).all()


def test_given_normals_are_normalised_and_zero_ones_replaced():
    rng = np.random.default_rng(2)
    pos = tris(rng, 10)
    normals = rng.normal(size=(10, 3, 3)) * 5
    normals[3, 1] = 0.0
    uvs = rng.random((10, 3, 2))
    g = build_geometry(pos, normals, uvs, np.zeros(10, np.int32), *NO_SPHERES)
    assert g.tri_n.dtype == g.tri_uv.dtype == np.float32
    assert np.allclose(np.linalg.norm(g.tri_n, axis=2), 1.0, atol=1e-6)
    assert np.allclose(
        g.tri_n[0], normals[0] / np.linalg.norm(normals[0], axis=1)[:, None]
    )
    ng = np.cross(pos[3, 1] - pos[3, 0], pos[3, 2] - pos[3, 0])
    assert np.allclose(g.tri_n[3, 1], ng / np.linalg.norm(ng), atol=1e-5)
    assert np.allclose(g.tri_uv, uvs.astype(np.float32))


def test_primitive_ids_and_bounds():
    rng = np.random.default_rng(3)
    pos = tris(rng, 50)
    center = rng.normal(size=(4, 3)) * 50
    radius = rng.uniform(0.1, 3, 4)
    g = build_geometry(
        pos, None, None, np.arange(50) % 3, center, radius, np.array([3, 4, 4, 5]),
        accel="bvh",
    )  # fmt: skip
    assert np.array_equal(np.sort(g.prims), np.arange(54))
    assert g.tri_shape.dtype == g.sph_shape.dtype == np.int32
    assert np.array_equal(g.sph_world_to_object, np.broadcast_to(np.eye(3), (4, 3, 3)))
    lo, hi = primitive_bounds(g)
    p0 = g.tri_p0.astype(float)
    v = np.stack([p0, p0 + g.tri_e1, p0 + g.tri_e2], 1)
    assert (lo[:50, None] <= v).all() and (hi[:50, None] >= v).all()
    assert (lo[50:] < center - radius[:, None]).all()
    assert (hi[50:] > center + radius[:, None]).all()
    bvh = unpack_nodes(g.node_data, g.prims)
    assert (bvh.node_bmin[0] <= lo.min(0)).all() and (bvh.node_bmax[0] >= hi.max(0)).all()
    # The packed rows are the builder's tree, field for field.
    ref = build_bvh(lo, hi)
    for a, b in zip(ref, bvh, strict=True):
        assert np.array_equal(a, b)
    assert np.shares_memory(g.node_data, g.node_idata)
    # The spheres' own BVH holds their primitive ids.
    assert np.array_equal(np.sort(g.sph_prims), np.arange(50, 54))


def test_bvh_built_only_where_it_traces():
    """Where Embree traces the triangles, luxel's BVH is the root's box alone (the
    scene's bounds); asking for the BVH backend builds it."""
    from luxel.accel import embree

    if not embree.available():
        pytest.skip(f"Embree not loaded: {embree.unavailable_reason()}")
    rng = np.random.default_rng(7)
    pos = tris(rng, 40)
    center = rng.normal(size=(2, 3))
    radius = np.array([0.5, 1.0])
    shapes = np.zeros(40, np.int32)
    args = (pos, None, None, shapes, center, radius, np.zeros(2, np.int32))
    g = build_geometry(*args, accel="embree")
    assert backend(g) == "embree" and not has_bvh(g)
    assert g.node_data.shape == (1, 8) and g.prims.shape == (0,)
    lo, hi = primitive_bounds(g)
    assert np.array_equal(g.node_data[0, 0:3], lo.min(0))
    assert np.array_equal(g.node_data[0, 3:6], hi.max(0))
    b = attach(g, "bvh")
    assert backend(b) == "bvh" and has_bvh(b)
    ref = build_geometry(*args, accel="bvh")
    # The same scene bounds either way (the compiler reads them: same camera, lights).
    assert np.array_equal(ref.node_data[0, 0:6], g.node_data[0, 0:6])
    for name in ("node_data", "prims"):
        assert np.array_equal(getattr(b, name), getattr(ref, name))


def test_empty_input():
    g = build_geometry(
        np.zeros((0, 3, 3)), None, None, np.zeros(0, np.int32), *NO_SPHERES
    )
    assert g.prims.shape == (0,) and g.node_data.shape == (1, 8)
    assert np.isinf(g.node_data[:, 0:6]).all()


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (np.nan, "triangle 1 has a NaN vertex"),
        (np.inf, "triangle 1 has an infinite vertex"),
    ],
)
def test_bad_vertices_name_the_shape(bad, message):
    pos = tris(np.random.default_rng(4), 6)
    pos[4, 2, 1] = bad
    shape = np.array([0, 0, 0, 1, 1, 1], np.int32)
    with pytest.raises(LuxelError, match=message) as err:
        build_geometry(
            pos, None, None, shape, *NO_SPHERES, names=["a", "floor"], file="s.json"
        )
    assert err.value.element == "shape 'floor'" and err.value.file == "s.json"
    assert str(err.value) == f"s.json: shape 'floor': {message}"


def test_bad_normals_and_spheres():
    pos = tris(np.random.default_rng(5), 2)
    normals = np.ones((2, 3, 3))
    normals[0, 0, 0] = np.nan
    with pytest.raises(LuxelError, match="NaN normal"):
        build_geometry(pos, normals, None, np.zeros(2, np.int32), *NO_SPHERES)
    for r in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(LuxelError, match="radius") as err:
            build_geometry(
                pos, None, None, np.zeros(2, np.int32),
                np.zeros((1, 3)), np.array([r]), np.array([1]), names={1: "ball"},
            )  # fmt: skip
        assert err.value.element == "shape 'ball'"
    with pytest.raises(LuxelError, match="NaN centre"):
        build_geometry(
            pos, None, None, np.zeros(2, np.int32),
            np.full((1, 3), np.nan), np.ones(1), np.array([0]),
        )  # fmt: skip
