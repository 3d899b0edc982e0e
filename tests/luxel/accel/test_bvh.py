"""BVH build: structural invariants, determinism, degenerate inputs, SAH quality."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from luxel.accel.bvh import (
    MAX_LEAF,
    BVHArrays,
    build_bvh,
    pack_nodes,
    sah_cost,
    unpack_nodes,
)
from luxel.accel.traverse import STACK_SIZE
from luxel.kernel.scene_data import empty_geometry

F32 = np.float32


def random_boxes(rng: np.random.Generator, n: int, size: float = 0.05):
    c = rng.random((n, 3))
    h = rng.random((n, 3)) * size
    return (c - h).astype(F32), (c + h).astype(F32)


def check_invariants(bvh: BVHArrays, bmin: np.ndarray, bmax: np.ndarray) -> int:
    """Assert the documented layout and containment; return the depth."""
    n_nodes = bvh.node_count.shape[0]
    n_prims = bmin.shape[0]
    for a in bvh:
        assert a.flags.c_contiguous
    assert bvh.node_bmin.dtype == F32 and bvh.node_bmax.dtype == F32
    for a in (bvh.node_offset, bvh.node_count, bvh.node_axis, bvh.prims):
        assert a.dtype == np.int32
    # Every primitive exactly once.
    assert np.array_equal(np.sort(bvh.prims), np.arange(n_prims))
    depth = np.zeros(n_nodes, np.int64)
    parent = np.full(n_nodes, -1)
    covered = np.zeros(n_prims, np.int64)
    for i in range(n_nodes):
        lo, hi = bvh.node_bmin[i], bvh.node_bmax[i]
        if bvh.node_count[i] > 0:
            assert bvh.node_count[i] <= MAX_LEAF
            first = bvh.node_offset[i]
            ids = bvh.prims[first : first + bvh.node_count[i]]
            covered[first : first + bvh.node_count[i]] += 1
            assert (bmin[ids] >= lo).all() and (bmax[ids] <= hi).all()
            # Tight: the leaf box is the union of its primitives' boxes.
            assert np.array_equal(bmin[ids].min(0), lo)
            assert np.array_equal(bmax[ids].max(0), hi)
        else:
            assert bvh.node_count[i] == 0 and 0 <= bvh.node_axis[i] < 3
            second = bvh.node_offset[i]
            assert i + 1 < second < n_nodes
            for child in (i + 1, second):
                assert parent[child] == -1
                parent[child] = i
                depth[child] = depth[i] + 1
                assert (bvh.node_bmin[child] >= lo).all()
                assert (bvh.node_bmax[child] <= hi).all()
    assert (parent[1:] >= 0).all()  # every node but the root has one parent
    assert (covered == 1).all()  # leaves tile the prims array
    assert np.array_equal(bvh.node_bmin[0], bmin.min(0))
    assert np.array_equal(bvh.node_bmax[0], bmax.max(0))
    return int(depth.max())


@settings(max_examples=40, deadline=None)
@given(
    n=st.integers(1, 400),
    seed=st.integers(0, 2**32 - 1),
    size=st.sampled_from([0.0, 1e-4, 0.05, 0.5]),
    dup=st.booleans(),
)
def test_invariants_random(n, seed, size, dup):
    rng = np.random.default_rng(seed)
    bmin, bmax = random_boxes(rng, n, size)
    if dup:  # coincident primitives
        pick = rng.integers(0, n, n)
        bmin, bmax = bmin[pick], bmax[pick]
    bvh = build_bvh(bmin, bmax)
    assert check_invariants(bvh, bmin, bmax) < STACK_SIZE


def test_empty_is_one_empty_leaf():
    bvh = build_bvh(np.zeros((0, 3), F32), np.zeros((0, 3), F32))
    ref = empty_geometry()
    packed = pack_nodes(bvh)
    assert np.array_equal(packed[0], ref.node_data, equal_nan=False)
    assert np.array_equal(packed[1], ref.node_idata)
    for a, b in zip(bvh, unpack_nodes(ref.node_data, ref.prims), strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    assert sah_cost(bvh) == 0.0


def test_packed_nodes_round_trip():
    rng = np.random.default_rng(7)
    bmin, bmax = random_boxes(rng, 3000, 0.02)
    bvh = build_bvh(bmin, bmax)
    data, idata = pack_nodes(bvh)
    assert data.shape == (bvh.node_count.shape[0], 8) and data.dtype == F32
    assert np.shares_memory(data, idata) and idata.dtype == np.int32
    assert data.nbytes == 32 * bvh.node_count.shape[0]
    for a, b in zip(bvh, unpack_nodes(data, bvh.prims), strict=True):
        assert a.dtype == b.dtype and np.array_equal(a, b)


def test_coincident_centroids_respect_leaf_cap():
    bmin = np.zeros((100, 3), F32)
    bmax = np.ones((100, 3), F32)
    bvh = build_bvh(bmin, bmax)
    check_invariants(bvh, bmin, bmax)
    assert bvh.node_count.max() <= MAX_LEAF


def test_depth_bounded_on_pathological_input():
    """Geometrically spaced primitives peel off one at a time under SAH binning."""
    n = 3000
    x = 2.0 ** -np.linspace(0, 120, n)
    c = np.stack([x, np.zeros(n), np.zeros(n)], 1)
    bmin, bmax = (c - 1e-38).astype(F32), (c + 1e-38).astype(F32)
    bvh = build_bvh(bmin, bmax)
    assert check_invariants(bvh, bmin, bmax) < STACK_SIZE


def test_tree_independent_of_task_size():
    rng = np.random.default_rng(4)
    bmin, bmax = random_boxes(rng, 20000, 0.01)
    ref = build_bvh(bmin, bmax, task_size=10**9)  # one serial task
    for task_size in (0, 64, 5000):
        other = build_bvh(bmin, bmax, task_size=task_size)
        for a, b in zip(ref, other, strict=True):
            assert np.array_equal(a, b)
    check_invariants(ref, bmin, bmax)


def test_sah_cost_by_hand():
    # Root [0,4]^3 (area 96) over two unit boxes (area 6 each): 1 + 6/96 + 6/96.
    bvh = BVHArrays(
        node_bmin=np.array([[0, 0, 0], [0, 0, 0], [3, 3, 3]], F32),
        node_bmax=np.array([[4, 4, 4], [1, 1, 1], [4, 4, 4]], F32),
        node_offset=np.array([2, 0, 1], np.int32),
        node_count=np.array([0, 1, 1], np.int32),
        node_axis=np.zeros(3, np.int32),
        prims=np.array([0, 1], np.int32),
    )
    assert sah_cost(bvh) == pytest.approx(1.125)
    one = build_bvh(np.zeros((1, 3), F32), np.ones((1, 3), F32))
    assert sah_cost(one) == 1.0


def median_tree_cost(bmin: np.ndarray, bmax: np.ndarray) -> float:
    """SAH cost of a reference object-median tree (leaves of 1), computed recursively."""

    def area(lo, hi):
        e = (hi - lo).astype(float)
        return 2 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])

    def cost(ids):
        lo, hi = bmin[ids].min(0), bmax[ids].max(0)
        if len(ids) == 1:
            return area(lo, hi)
        c = bmin[ids] + bmax[ids]
        axis = int(np.argmax(c.max(0) - c.min(0)))
        ids = ids[np.argsort(c[:, axis], kind="stable")]
        half = len(ids) // 2
        return area(lo, hi) + cost(ids[:half]) + cost(ids[half:])

    ids = np.arange(bmin.shape[0])
    return cost(ids) / area(bmin.min(0), bmax.max(0))


def test_sah_beats_median_split():
    """Clustered primitives: SAH must find the empty space that the median ignores."""
    rng = np.random.default_rng(9)
    centers = rng.random((8, 3)) * 10
    c = centers[rng.integers(0, 8, 2000)] + rng.normal(size=(2000, 3)) * 0.1
    bmin, bmax = (c - 0.02).astype(F32), (c + 0.02).astype(F32)
    bvh = build_bvh(bmin, bmax)
    check_invariants(bvh, bmin, bmax)
    assert sah_cost(bvh) < 0.9 * median_tree_cost(bmin, bmax)
