"""Binned SAH bounding volume hierarchy: build, flatten, and measure quality.

Input is one axis-aligned box per primitive; output is the flattened depth-first node
arrays of :class:`luxel.kernel.scene_data.Geometry` (``node_*`` and ``prims``), which
:mod:`luxel.accel.traverse` walks with a fixed-size stack.

Algorithm
    Top-down binned surface area heuristic (SAH): Wald, "On fast Construction of SAH-based
    Bounding Volume Hierarchies", IEEE Symposium on Interactive Ray Tracing 2007. At each
    node the centroids are binned into ``N_BINS`` slots along each axis of their bounds;
    every bin boundary is a candidate plane, evaluated with

        cost(split) = C_TRAV + C_ISECT (A_L N_L + A_R N_R) / A

    (``A`` surface areas, ``N`` primitive counts; MacDonald & Booth, "Heuristics for ray
    tracing using space subdivision", The Visual Computer 6(3), 1990). A node becomes a
    leaf when it holds at most ``MAX_LEAF`` primitives and ``C_ISECT N`` is no dearer
    than the best split. Nodes whose centroids all coincide are halved by index, and below
    depth ``MAX_SAH_DEPTH`` nodes are split at the centroid median, so every leaf holds at
    most
    ``MAX_LEAF`` primitives and the tree is at most 64 levels deep (the traversal stack).

Parallel build
    The top of the tree is built serially until nodes have at most ``P / (8 threads)``
    primitives; those subtrees are then built in parallel (``prange``, one task at a time
    per thread) into disjoint scratch ranges and stitched into one depth-first array. The
    split decisions do not depend on where the top ends, so the tree is the same for any
    thread count.

Layout (as documented in ``Geometry``)
    Node 0 is the root. A leaf has ``node_count > 0`` and its primitives are
    ``prims[node_offset : node_offset + node_count]``. An interior node has
    ``node_count == 0``; its first child is the next node and its second child is
    ``node_offset``; ``node_axis`` is the split axis. With no primitives the tree is one
    empty node with inverted bounds (``+inf`` / ``-inf``), which no ray enters.

Parameters (module constants)
    ``N_BINS = 16``, ``MAX_LEAF = 8``, ``C_TRAV = 2``, ``C_ISECT = 1``,
    ``MAX_SAH_DEPTH = 32``. :func:`sah_cost` reports quality with the textbook costs
    (1 and 1) whatever the build used.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np

from luxel.util.jit import device, kernel

__all__ = [
    "BVHArrays",
    "build_bvh",
    "pack_nodes",
    "unpack_nodes",
    "sah_cost",
    "N_BINS",
    "MAX_LEAF",
]

#: Candidate split planes per axis are the boundaries of this many bins (Wald 2007 finds
#: 16-32 bins within a few percent of the full sweep).
N_BINS = 16
#: Largest number of primitives in a leaf.
MAX_LEAF = 8
#: Relative costs of one node visit and one primitive test in the build's SAH. Measured
#: on a 1.3M-triangle mesh: C_TRAV = 2 traces as fast as 1 (within noise) with 58% of
#: the nodes (2.9 instead of 1.7 primitives per leaf); 4 is 5% slower on primary rays.
C_TRAV = 2.0
C_ISECT = 1.0
#: Below this depth, nodes are split at the centroid median: 32 levels plus at most 31
#: halvings of a 2^31-primitive input stay within the traversal's 64-entry stack.
MAX_SAH_DEPTH = 32
#: Subtrees at most this large are parallel tasks (unless P / (8 threads) is larger).
_MIN_TASK = 4096
#: Most parallel tasks the serial top of the tree may hand out.
_MAX_TASKS = 1024


class BVHArrays(NamedTuple):
    """A flattened BVH (see the module docstring for the layout).

    Attributes
    ----------
    node_bmin, node_bmax : (N, 3) float32
    node_offset : (N,) int32
    node_count : (N,) int32
    node_axis : (N,) int32
    prims : (P,) int32
    """

    node_bmin: np.ndarray
    node_bmax: np.ndarray
    node_offset: np.ndarray
    node_count: np.ndarray
    node_axis: np.ndarray
    prims: np.ndarray


# ---- Kernels: one node's bounds, bins, split and partition -------------------------


@device
def _box_area(x0, y0, z0, x1, y1, z1):
    dx = x1 - x0
    dy = y1 - y0
    dz = z1 - z0
    return 2.0 * (dx * dy + dy * dz + dz * dx)


@device
def _range_bounds(bmin, bmax, cent, start, end):
    """Bounds of the boxes and of the centroids of primitives ``start .. end-1``."""
    lo0 = lo1 = lo2 = math.inf
    hi0 = hi1 = hi2 = -math.inf
    clo0 = clo1 = clo2 = math.inf
    chi0 = chi1 = chi2 = -math.inf
    for i in range(start, end):
        lo0 = min(lo0, bmin[i, 0])
        lo1 = min(lo1, bmin[i, 1])
        lo2 = min(lo2, bmin[i, 2])
        hi0 = max(hi0, bmax[i, 0])
        hi1 = max(hi1, bmax[i, 1])
        hi2 = max(hi2, bmax[i, 2])
        clo0 = min(clo0, cent[i, 0])
        clo1 = min(clo1, cent[i, 1])
        clo2 = min(clo2, cent[i, 2])
        chi0 = max(chi0, cent[i, 0])
        chi1 = max(chi1, cent[i, 1])
        chi2 = max(chi2, cent[i, 2])
    return (lo0, lo1, lo2), (hi0, hi1, hi2), (clo0, clo1, clo2), (chi0, chi1, chi2)


@device
def _bin_of(c, cmin, scale):
    """Bin of a centroid coordinate; the same expression in binning and partitioning."""
    k = int((np.float64(c) - cmin) * scale)
    return min(max(k, 0), N_BINS - 1)


@device
def _find_split(bmin, bmax, cent, start, end, clo, chi, counts, bin_lo, bin_hi, r_cost):
    """Best SAH plane among the bin boundaries of all three axes.

    Returns ``(axis, bin, cost)``: primitives in bins ``<= bin`` go left; ``cost`` is
    ``A_L N_L + A_R N_R`` (not yet divided by the node area). ``axis = -1`` when the
    centroids coincide on every axis.
    """
    scales = (
        N_BINS / (chi[0] - clo[0]) if chi[0] > clo[0] else 0.0,
        N_BINS / (chi[1] - clo[1]) if chi[1] > clo[1] else 0.0,
        N_BINS / (chi[2] - clo[2]) if chi[2] > clo[2] else 0.0,
    )
    counts[:, :] = 0
    bin_lo[:, :, :] = math.inf
    bin_hi[:, :, :] = -math.inf
    for i in range(start, end):
        for a in range(3):
            k = _bin_of(cent[i, a], clo[a], scales[a])
            counts[a, k] += 1
            for j in range(3):
                bin_lo[a, k, j] = min(bin_lo[a, k, j], bmin[i, j])
                bin_hi[a, k, j] = max(bin_hi[a, k, j], bmax[i, j])

    best_axis = -1
    best_bin = 0
    best_cost = math.inf
    for a in range(3):
        if chi[a] <= clo[a]:
            continue
        # Sweep right to left: r_cost[k] = A N of bins k .. N_BINS-1 together.
        x0 = y0 = z0 = math.inf
        x1 = y1 = z1 = -math.inf
        n = 0
        for k in range(N_BINS - 1, 0, -1):
            n += counts[a, k]
            x0 = min(x0, bin_lo[a, k, 0])
            y0 = min(y0, bin_lo[a, k, 1])
            z0 = min(z0, bin_lo[a, k, 2])
            x1 = max(x1, bin_hi[a, k, 0])
            y1 = max(y1, bin_hi[a, k, 1])
            z1 = max(z1, bin_hi[a, k, 2])
            r_cost[k] = _box_area(x0, y0, z0, x1, y1, z1) * n if n > 0 else -1.0
        # Sweep left to right, pairing with the right sides.
        x0 = y0 = z0 = math.inf
        x1 = y1 = z1 = -math.inf
        n = 0
        for k in range(N_BINS - 1):
            n += counts[a, k]
            x0 = min(x0, bin_lo[a, k, 0])
            y0 = min(y0, bin_lo[a, k, 1])
            z0 = min(z0, bin_lo[a, k, 2])
            x1 = max(x1, bin_hi[a, k, 0])
            y1 = max(y1, bin_hi[a, k, 1])
            z1 = max(z1, bin_hi[a, k, 2])
            if n == 0 or r_cost[k + 1] < 0.0:
                continue
            cost = _box_area(x0, y0, z0, x1, y1, z1) * n + r_cost[k + 1]
            if cost < best_cost:
                best_cost = cost
                best_axis = a
                best_bin = k
    return best_axis, best_bin, best_cost


@device
def _swap(bmin, bmax, cent, ids, i, j):
    for c in range(3):
        bmin[i, c], bmin[j, c] = bmin[j, c], bmin[i, c]
        bmax[i, c], bmax[j, c] = bmax[j, c], bmax[i, c]
        cent[i, c], cent[j, c] = cent[j, c], cent[i, c]
    ids[i], ids[j] = ids[j], ids[i]


@device
def _partition(bmin, bmax, cent, ids, start, end, axis, split_bin, cmin, scale):
    """Reorder ``start .. end-1``, bins ``<= split_bin`` first; return the split."""
    i = start
    j = end - 1
    while i <= j:
        if _bin_of(cent[i, axis], cmin, scale) <= split_bin:
            i += 1
        else:
            _swap(bmin, bmax, cent, ids, i, j)
            j -= 1
    return i


@device
def _median_split(bmin, bmax, cent, ids, start, end, axis):
    """Sort ``start .. end-1`` by centroid along ``axis``; return the middle index."""
    order = np.argsort(cent[start:end, axis], kind="mergesort")
    tmp_lo = bmin[start:end].copy()
    tmp_hi = bmax[start:end].copy()
    tmp_c = cent[start:end].copy()
    tmp_id = ids[start:end].copy()
    for k in range(end - start):
        src = order[k]
        bmin[start + k] = tmp_lo[src]
        bmax[start + k] = tmp_hi[src]
        cent[start + k] = tmp_c[src]
        ids[start + k] = tmp_id[src]
    return (start + end) // 2


# ---- Kernels: build one subtree -----------------------------------------------------


@device
def _build_range(
    bmin,
    bmax,
    cent,
    ids,
    start,
    end,
    depth0,
    task_size,
    node_base,
    n_bmin,
    n_bmax,
    n_off,
    n_cnt,
    n_axis,
    task_start,
    task_end,
    task_depth,
):
    """Build the subtree over ``start .. end-1`` into nodes ``node_base, ..``.

    Nodes are written depth-first (first child next); a second child's index goes into
    its parent's ``n_off``. Nodes of at most ``task_size`` primitives are not built but
    recorded in ``task_*`` and written as placeholders with ``n_cnt = -(task + 1)``
    (``task_size = -1`` builds everything). Returns ``(node_count, task_count)``.
    """
    counts = np.zeros((3, N_BINS), np.int64)
    bin_lo = np.empty((3, N_BINS, 3), np.float32)
    bin_hi = np.empty((3, N_BINS, 3), np.float32)
    r_cost = np.empty(N_BINS, np.float64)
    # Pending second children: at most one per level of the tree.
    cap = end - start + 2
    s_start = np.empty(cap, np.int64)
    s_end = np.empty(cap, np.int64)
    s_parent = np.empty(cap, np.int64)
    s_depth = np.empty(cap, np.int64)
    s_start[0] = start
    s_end[0] = end
    s_parent[0] = -1
    s_depth[0] = depth0
    sp = 1
    n_nodes = 0
    n_tasks = 0
    max_tasks = task_start.shape[0]
    while sp > 0:
        sp -= 1
        s = s_start[sp]
        e = s_end[sp]
        depth = s_depth[sp]
        node = node_base + n_nodes
        n_nodes += 1
        if s_parent[sp] >= 0:
            n_off[s_parent[sp]] = node
        n = e - s

        # A task for the parallel phase: leave a placeholder. Each pending stack entry
        # becomes at least one more node and at most one more task, so splitting only
        # while both fit keeps the top tree within its arrays.
        full = n_tasks + sp + 2 > max_tasks or n_nodes + sp + 2 > n_cnt.shape[0]
        if task_size >= 0 and (n <= task_size or full):
            task_start[n_tasks] = s
            task_end[n_tasks] = e
            task_depth[n_tasks] = depth
            n_cnt[node] = -(n_tasks + 1)
            n_off[node] = 0
            n_axis[node] = 0
            n_tasks += 1
            continue

        lo, hi, clo, chi = _range_bounds(bmin, bmax, cent, s, e)
        for c in range(3):
            n_bmin[node, c] = lo[c]
            n_bmax[node, c] = hi[c]

        # ---- Choose: leaf, SAH split, or a fallback split ----
        make_leaf = n == 1
        mid = s
        axis = 0
        if not make_leaf:
            ext0 = chi[0] - clo[0]
            ext1 = chi[1] - clo[1]
            ext2 = chi[2] - clo[2]
            widest = 0
            if ext1 > ext0 and ext1 >= ext2:
                widest = 1
            elif ext2 > ext0 and ext2 > ext1:
                widest = 2
            if depth >= MAX_SAH_DEPTH:
                axis = widest
                mid = _median_split(bmin, bmax, cent, ids, s, e, axis)
            else:
                axis, split_bin, cost = _find_split(
                    bmin, bmax, cent, s, e, clo, chi, counts, bin_lo, bin_hi, r_cost
                )
                if axis < 0:
                    # All centroids coincide: no plane separates them.
                    if n <= MAX_LEAF:
                        make_leaf = True
                    else:
                        axis = widest
                        mid = (s + e) // 2
                else:
                    area = _box_area(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2])
                    leaf_cost = C_ISECT * n * area
                    split_cost = C_TRAV * area + C_ISECT * cost
                    if n <= MAX_LEAF and leaf_cost <= split_cost:
                        make_leaf = True
                    else:
                        scale = N_BINS / (chi[axis] - clo[axis])
                        mid = _partition(
                            bmin, bmax, cent, ids, s, e, axis, split_bin, clo[axis], scale
                        )
                        if mid == s or mid == e:
                            mid = (s + e) // 2

        if make_leaf:
            n_off[node] = s
            n_cnt[node] = n
            n_axis[node] = 0
            continue
        n_off[node] = -1  # set when the second child is emitted
        n_cnt[node] = 0
        n_axis[node] = axis
        # Second child below the first on the stack: the first is emitted next.
        s_start[sp] = mid
        s_end[sp] = e
        s_parent[sp] = node
        s_depth[sp] = depth + 1
        s_start[sp + 1] = s
        s_end[sp + 1] = mid
        s_parent[sp + 1] = -1
        s_depth[sp + 1] = depth + 1
        sp += 2
    return n_nodes, n_tasks


@kernel
def _build_tasks(
    bmin, bmax, cent, ids, order, task_start, task_end, task_depth,
    s_bmin, s_bmax, s_off, s_cnt, s_axis, task_nodes,
):  # fmt: skip
    """Build all task subtrees in parallel; task ``k`` uses nodes ``2 start ..``."""
    for i in numba.prange(order.shape[0]):
        k = order[i]
        task_nodes[k] = _build_subtree(
            bmin, bmax, cent, ids, task_start[k], task_end[k], task_depth[k],
            2 * task_start[k], s_bmin, s_bmax, s_off, s_cnt, s_axis,
        )  # fmt: skip


@device
def _build_subtree(bmin, bmax, cent, ids, start, end, depth, node_base,
                   n_bmin, n_bmax, n_off, n_cnt, n_axis):  # fmt: skip
    """Build the whole subtree over ``start .. end-1``; returns its node count."""
    no_task = np.zeros(1, np.int64)
    n_nodes, _ = _build_range(
        bmin, bmax, cent, ids, start, end, depth, -1, node_base,
        n_bmin, n_bmax, n_off, n_cnt, n_axis, no_task, no_task, no_task,
    )  # fmt: skip
    return n_nodes


@device
def _stitch(
    t_bmin, t_bmax, t_off, t_cnt, t_axis, n_top,
    s_bmin, s_bmax, s_off, s_cnt, s_axis, task_start, task_nodes, total,
):  # fmt: skip
    """Splice the task subtrees into the top tree, depth-first, into fresh arrays."""
    bmin = np.empty((total, 3), np.float32)
    bmax = np.empty((total, 3), np.float32)
    off = np.empty(total, np.int32)
    cnt = np.empty(total, np.int32)
    axis = np.empty(total, np.int32)
    st_node = np.empty(n_top + 1, np.int64)
    st_parent = np.empty(n_top + 1, np.int64)
    st_node[0] = 0
    st_parent[0] = -1
    sp = 1
    out = 0
    while sp > 0:
        sp -= 1
        ti = st_node[sp]
        if st_parent[sp] >= 0:
            off[st_parent[sp]] = out
        if t_cnt[ti] < 0:
            k = -t_cnt[ti] - 1
            base = 2 * task_start[k]
            shift = out - base
            for j in range(task_nodes[k]):
                src = base + j
                for c in range(3):
                    bmin[out + j, c] = s_bmin[src, c]
                    bmax[out + j, c] = s_bmax[src, c]
                cnt[out + j] = s_cnt[src]
                axis[out + j] = s_axis[src]
                off[out + j] = s_off[src] + shift if s_cnt[src] == 0 else s_off[src]
            out += task_nodes[k]
            continue
        for c in range(3):
            bmin[out, c] = t_bmin[ti, c]
            bmax[out, c] = t_bmax[ti, c]
        cnt[out] = t_cnt[ti]
        axis[out] = t_axis[ti]
        off[out] = t_off[ti]
        if t_cnt[ti] == 0:
            st_node[sp] = t_off[ti]
            st_parent[sp] = out
            st_node[sp + 1] = ti + 1
            st_parent[sp + 1] = -1
            sp += 2
        out += 1
    return bmin, bmax, off, cnt, axis


@device
def _build_top(bmin, bmax, cent, ids, task_size, t_bmin, t_bmax, t_off, t_cnt, t_axis,
               task_start, task_end, task_depth):  # fmt: skip
    return _build_range(
        bmin, bmax, cent, ids, 0, ids.shape[0], 0, task_size, 0,
        t_bmin, t_bmax, t_off, t_cnt, t_axis, task_start, task_end, task_depth,
    )  # fmt: skip


# ---- Python API ---------------------------------------------------------------------


def _empty_bvh() -> BVHArrays:
    return BVHArrays(
        node_bmin=np.full((1, 3), np.inf, np.float32),
        node_bmax=np.full((1, 3), -np.inf, np.float32),
        node_offset=np.zeros(1, np.int32),
        node_count=np.zeros(1, np.int32),
        node_axis=np.zeros(1, np.int32),
        prims=np.zeros(0, np.int32),
    )


def build_bvh(
    bmin: np.ndarray,
    bmax: np.ndarray,
    centroids: np.ndarray | None = None,
    *,
    task_size: int | None = None,
) -> BVHArrays:
    """Build a binned-SAH BVH over primitive boxes.

    Parameters
    ----------
    bmin, bmax : (P, 3) float32
        Box of each primitive (finite, ``bmin <= bmax``).
    centroids : (P, 3) float32, optional
        Point that places each primitive in the bins; defaults to the box centres.
    task_size : int, optional
        Subtrees of at most this many primitives are built in parallel; by default
        ``max(4096, P // (8 * threads))``. It changes only the speed, not the tree.

    Returns
    -------
    BVHArrays
        ``prims`` holds the indices ``0 .. P-1`` in leaf order.
    """
    bmin = np.ascontiguousarray(bmin, np.float32)
    bmax = np.ascontiguousarray(bmax, np.float32)
    if bmin.ndim != 2 or bmin.shape[1] != 3 or bmin.shape != bmax.shape:
        raise ValueError(f"expected two (P, 3) arrays, got {bmin.shape} and {bmax.shape}")
    n_prims = bmin.shape[0]
    if n_prims == 0:
        return _empty_bvh()
    if centroids is None:
        cent = 0.5 * bmin + 0.5 * bmax
    else:
        cent = np.array(centroids, np.float32, copy=True)
    # The build reorders its own copies, so that each node's primitives are contiguous.
    bmin = bmin.copy()
    bmax = bmax.copy()
    ids = np.arange(n_prims, dtype=np.int32)
    if task_size is None:
        task_size = max(_MIN_TASK, n_prims // (8 * numba.get_num_threads()))

    if n_prims <= task_size:
        # One task: build it here, without the top tree, the parallel kernel and the
        # stitch (the same tree; small scenes, and less for a cold start to compile).
        n_max = 2 * n_prims
        nodes = (
            np.empty((n_max, 3), np.float32), np.empty((n_max, 3), np.float32),
            np.empty(n_max, np.int32), np.empty(n_max, np.int32),
            np.empty(n_max, np.int32),
        )  # fmt: skip
        n_nodes = _build_subtree(bmin, bmax, cent, ids, 0, n_prims, 0, 0, *nodes)
        return BVHArrays(*(a[:n_nodes].copy() for a in nodes), ids)

    # ---- Serial top of the tree ----
    n_top_max = 2 * _MAX_TASKS
    t_bmin = np.empty((n_top_max, 3), np.float32)
    t_bmax = np.empty((n_top_max, 3), np.float32)
    t_off = np.empty(n_top_max, np.int32)
    t_cnt = np.empty(n_top_max, np.int32)
    t_axis = np.empty(n_top_max, np.int32)
    task_start = np.empty(_MAX_TASKS, np.int64)
    task_end = np.empty(_MAX_TASKS, np.int64)
    task_depth = np.empty(_MAX_TASKS, np.int64)
    n_top, n_tasks = _build_top(
        bmin, bmax, cent, ids, task_size, t_bmin, t_bmax, t_off, t_cnt, t_axis,
        task_start, task_end, task_depth,
    )  # fmt: skip
    task_start = task_start[:n_tasks]
    task_end = task_end[:n_tasks]
    task_depth = task_depth[:n_tasks]

    # ---- Parallel subtrees, largest first for load balance ----
    n_scratch = 2 * n_prims
    s_bmin = np.empty((n_scratch, 3), np.float32)
    s_bmax = np.empty((n_scratch, 3), np.float32)
    s_off = np.empty(n_scratch, np.int32)
    s_cnt = np.empty(n_scratch, np.int32)
    s_axis = np.empty(n_scratch, np.int32)
    task_nodes = np.zeros(n_tasks, np.int64)
    order = np.argsort(task_start - task_end, kind="stable")
    with numba.parallel_chunksize(1):
        _build_tasks(
            bmin, bmax, cent, ids, order, task_start, task_end, task_depth,
            s_bmin, s_bmax, s_off, s_cnt, s_axis, task_nodes,
        )  # fmt: skip

    # ---- Stitch ----
    total = int(n_top - n_tasks + task_nodes.sum())
    node_bmin, node_bmax, node_offset, node_count, node_axis = _stitch(
        t_bmin, t_bmax, t_off, t_cnt, t_axis, n_top,
        s_bmin, s_bmax, s_off, s_cnt, s_axis, task_start, task_nodes, total,
    )  # fmt: skip
    return BVHArrays(node_bmin, node_bmax, node_offset, node_count, node_axis, ids)


def pack_nodes(bvh: BVHArrays) -> tuple[np.ndarray, np.ndarray]:
    """The traversal's layout: one 32-byte row per node (``Geometry.node_data``).

    A node visit then reads one cache line instead of five arrays: on a 1.3M-triangle
    mesh the walk was 1.11-1.18x faster (``benchmarks/bench_bvh.py``).

    Returns
    -------
    node_data : (N, 8) float32
        Columns 0-2 ``node_bmin``, 3-5 ``node_bmax``.
    node_idata : (N, 8) int32
        The same memory as int32: column 6 ``node_offset``, column 7
        ``4 * node_count + node_axis``.
    """
    n = bvh.node_count.shape[0]
    if n and (bvh.node_count.max() > MAX_LEAF or bvh.node_axis.max() > 2):
        raise ValueError("node counts or axes out of range for the packed layout")
    data = np.zeros((n, 8), np.float32)
    data[:, 0:3] = bvh.node_bmin
    data[:, 3:6] = bvh.node_bmax
    idata = data.view(np.int32)
    idata[:, 6] = bvh.node_offset
    idata[:, 7] = 4 * bvh.node_count + bvh.node_axis
    return data, idata


def unpack_nodes(node_data: np.ndarray, prims: np.ndarray) -> BVHArrays:
    """Separate node arrays from the packed rows of :func:`pack_nodes` (tools, tests)."""
    idata = np.ascontiguousarray(node_data).view(np.int32)
    return BVHArrays(
        node_bmin=node_data[:, 0:3].copy(),
        node_bmax=node_data[:, 3:6].copy(),
        node_offset=idata[:, 6].copy(),
        node_count=idata[:, 7] >> 2,
        node_axis=idata[:, 7] & 3,
        prims=prims,
    )


def _areas(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    ext = np.maximum(hi.astype(np.float64) - lo.astype(np.float64), 0.0)
    return 2.0 * (ext[:, 0] * ext[:, 1] + ext[:, 1] * ext[:, 2] + ext[:, 2] * ext[:, 0])


def sah_cost(bvh: BVHArrays) -> float:
    """SAH cost of a built tree, relative to the root's area.

    ``sum over interior nodes of A / A_root + sum over leaves of N A / A_root``
    (traversal and intersection costs 1). A single leaf of ``P`` primitives costs ``P``.

    Parameters
    ----------
    bvh : BVHArrays

    Returns
    -------
    float
        0 for an empty tree; when the root has zero area (all primitives are one point)
        every ratio is taken as 1.
    """
    if bvh.prims.shape[0] == 0:
        return 0.0
    area = _areas(bvh.node_bmin, bvh.node_bmax)
    leaf = bvh.node_count > 0
    if area[0] <= 0.0:
        return float((~leaf).sum() + bvh.node_count[leaf].sum())
    cost = area[~leaf].sum() + (area[leaf] * bvh.node_count[leaf]).sum()
    return float(cost / area[0])
