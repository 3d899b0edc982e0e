"""The BVH light sampler: a light chosen by how much it may light the shading point.

Conty Estevez & Kulla 2018, "Importance sampling of many lights with adaptive tree
splitting", as the pbrt-v4 book presents it (Pharr, Jakob & Humphreys, 4th ed.,
section 12.6.3 "BVH Light Sampling"). It is luxel's default (``light_sampler = "bvh"``,
:mod:`luxel.lights.light`); the power sampler stays as ``"power"``.

Light bounds
    Every light with a position gets a :class:`LightBounds`: a box around its emitting
    points, ``phi`` (``4 pi`` times a bound on its luminance radiant intensity, so that
    a point light of intensity ``I`` has ``4 pi I`` and a flat emitter of area ``A`` and
    radiance ``L`` has ``4 pi L A``: points and surfaces compare on one scale), a cone
    of emission directions (axis ``w``, half-angle ``theta_o`` around which its normals
    lie, and ``theta_e``, how far past them it still emits: ``pi / 2`` for a diffuse
    surface, the falloff width for a spot) and whether it emits on both sides.

Importance (pbrt-v4 12.6.3, ``LightBounds::Importance``)
    An upper-bound-like estimate of what a cluster may contribute at ``p`` with normal
    ``n`` (``n = 0``: no surface, no cosine term)::

        I(p, n) = phi * cos(theta') * cos(theta_i') / d^2
        theta'  = max(0, theta_w - theta_o - theta_b)   (0 when theta' > theta_e)
        theta_i' = max(0, theta_i - theta_b)

    with ``d`` the distance from ``p`` to the box centre (at least the box's half
    diagonal, so that points inside a cluster do not blow it up), ``theta_w`` the angle
    between ``w`` and the direction from the centre to ``p`` (its absolute cosine for
    two-sided clusters), ``theta_b`` the half-angle of the box's bounding sphere seen
    from ``p`` (``pi`` inside it) and ``theta_i`` the angle between ``n`` and the
    direction to the centre (absolute cosine: transmission). The emission factor is
    floored at ``MIN_COS`` while ``theta' <= theta_e`` (a spot's falloff may reach past
    90 degrees, where the cosine is no bound), so that only clusters that cannot emit
    toward ``p`` get importance 0.

The tree (pbrt-v4 12.6.3, ``BuildBVH`` and ``EvaluateCost``)
    Built top-down over the lights' bounds, splitting at the bucket boundary (12
    buckets over the centroids, each axis) that minimises the summed cost
    ``phi * M_Omega * Kr * area(box)`` of the two sides, where ``M_Omega`` is the
    solid-angle measure of the orientation cone (Conty Estevez & Kulla 2018, eq. 1) and
    ``Kr`` the box's longest extent over its extent along the axis (favouring cubes).
    One light per leaf. Past a depth where a light's bit trail would not fit in 63 bits
    the split is by count instead, which bounds the depth.

Sampling
    Lights at infinity (environments, directional lights, and any light without
    bounds) are chosen apart, uniformly, with probability ``n_inf / (n_inf + 1)`` when
    the tree has lights that may light ``p`` (pbrt-v4 12.6.3, ``pInfinite``) and 1 when
    none may. Otherwise the traversal descends from the root, choosing each child with
    probability proportional to its importance and rescaling ``u`` at every step.
    :func:`bvh_light_pmf` recomputes the same products in the same order along the
    light's bit trail (one bit per level, root first), so that it returns exactly the
    probability :func:`bvh_select_light` chose the light with.

Arrays (fields of :class:`~luxel.kernel.scene_data.SceneData`)
    ``light_bvh_nodes`` (N, NODE_FLOATS) float64, ``light_bvh_inodes`` (N, 2) int32,
    ``light_bvh_bits`` (L,) int64 and ``light_infinite`` (I,) int32, as
    :func:`build_light_bvh` describes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from luxel.kernel.scene_data import LIGHT_BVH_FLOATS
from luxel.util.distribution import ONE_MINUS_EPSILON
from luxel.util.jit import device

__all__ = [
    "INFINITE",
    "NEVER",
    "NODE_FLOATS",
    "LightBounds",
    "build_light_bvh",
    "bvh_light_pmf",
    "bvh_select_light",
    "cone_union",
    "importance",
    "orientation_measure",
]

# ---- Layout of a node row ------------------------------------------------------------
LO = 0  # box minimum corner (3)
HI = 3  # box maximum corner (3)
W = 6  # cone axis, unit (3)
PHI = 9  # 4 pi times the summed luminance intensity bound
THETA_O = 10  # half-angle of the cone of normals
THETA_E = 11  # how far past theta_o emission reaches
TWOSIDED = 12  # 1.0 if any light below emits on both sides
NODE_FLOATS = LIGHT_BVH_FLOATS
# light_bvh_inodes columns: 0 the second child (interior; the first is the next row) or
# the light (leaf); 1 is 1 for a leaf, 0 for an interior node.
CHILD = 0
LEAF = 1

#: ``light_bvh_bits`` of a light chosen among the lights at infinity.
INFINITE = -1
#: ``light_bvh_bits`` of a light never chosen (zero power: it cannot light anything).
NEVER = -2

#: Floor of the emission and incidence factors of a cluster that can light ``p``.
MIN_COS = 1e-4
#: Buckets per axis of the split search (pbrt-v4 12.6.3 uses 12).
BUCKETS = 12
#: Bit trails are int64: the depth stays below this.
MAX_DEPTH = 62


@dataclass(frozen=True)
class LightBounds:
    """Where a light is, how bright it is and where it emits (module docstring).

    Attributes
    ----------
    lo, hi : (3,) float
        Corners of a box around its emitting points.
    phi : float
        ``4 pi`` times a bound on its luminance radiant intensity.
    w : (3,) float
        Unit axis of its cone of normals.
    theta_o : float
        Half-angle of that cone, in radians (``pi``: every direction).
    theta_e : float
        How far past ``theta_o`` it still emits (``pi / 2`` for a diffuse surface).
    twosided : bool
        It emits on both sides of its normals.
    """

    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    phi: float
    w: tuple[float, float, float] = (0.0, 0.0, 1.0)
    theta_o: float = math.pi
    theta_e: float = 0.5 * math.pi
    twosided: bool = False


# ---- Building (Python) ---------------------------------------------------------------


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.acos(min(1.0, max(-1.0, float(np.dot(a, b)))))


def cone_union(
    w_a: np.ndarray, theta_a: float, w_b: np.ndarray, theta_b: float
) -> tuple[np.ndarray, float]:
    """The smallest cone containing two cones (axis unit, half-angles in radians).

    The union's half-angle is the mean of the two far edges' angles, its axis the first
    axis turned toward the second by the difference (pbrt-v4 3.8.4, ``Union``).
    """
    w_a = np.asarray(w_a, np.float64)
    w_b = np.asarray(w_b, np.float64)
    theta_d = _angle(w_a, w_b)
    if min(theta_d + theta_b, math.pi) <= theta_a:
        return w_a, theta_a
    if min(theta_d + theta_a, math.pi) <= theta_b:
        return w_b, theta_b
    theta_o = 0.5 * (theta_a + theta_d + theta_b)
    if theta_o >= math.pi:
        return w_a, math.pi
    theta_r = theta_o - theta_a
    axis = np.cross(w_a, w_b)
    norm = float(np.linalg.norm(axis))
    if norm < 1e-12:  # opposite axes (equal ones returned above): no unique plane
        return w_a, math.pi
    axis /= norm
    # Rodrigues' rotation of w_a about axis by theta_r.
    w = (
        w_a * math.cos(theta_r)
        + np.cross(axis, w_a) * math.sin(theta_r)
        + axis * float(np.dot(axis, w_a)) * (1.0 - math.cos(theta_r))
    )
    return w / np.linalg.norm(w), theta_o


def orientation_measure(theta_o: float, theta_e: float) -> float:
    """``M_Omega``: the solid angle a cone of normals emits into, weighted by the
    cosine falloff (Conty Estevez & Kulla 2018, eq. 1; pbrt-v4 12.6.3)."""
    theta_w = min(theta_o + theta_e, math.pi)
    sin_o, cos_o = math.sin(theta_o), math.cos(theta_o)
    return 2.0 * math.pi * (1.0 - cos_o) + 0.5 * math.pi * (
        2.0 * theta_w * sin_o - math.cos(theta_o - 2.0 * theta_w) - 2.0 * theta_o * sin_o
        + cos_o
    )  # fmt: skip


class _Cluster:
    """Union of the bounds of some lights (build time only)."""

    __slots__ = ("lo", "hi", "phi", "w", "theta_o", "theta_e", "twosided")

    def __init__(self) -> None:
        self.lo = np.full(3, np.inf)
        self.hi = np.full(3, -np.inf)
        self.phi = 0.0
        self.w = np.array([0.0, 0.0, 1.0])
        self.theta_o = -1.0  # empty
        self.theta_e = 0.0
        self.twosided = False

    def add(self, b: _Cluster | LightBounds) -> None:
        self.lo = np.minimum(self.lo, b.lo)
        self.hi = np.maximum(self.hi, b.hi)
        self.phi += b.phi
        if self.theta_o < 0.0:
            self.w, self.theta_o = np.asarray(b.w, np.float64), b.theta_o
        else:
            self.w, self.theta_o = cone_union(self.w, self.theta_o, b.w, b.theta_o)
        self.theta_e = max(self.theta_e, b.theta_e)
        self.twosided = self.twosided or b.twosided

    def cost(self, kr: float) -> float:
        d = self.hi - self.lo
        area = 2.0 * float(d[0] * d[1] + d[1] * d[2] + d[2] * d[0])
        return self.phi * orientation_measure(self.theta_o, self.theta_e) * kr * area

    def row(self) -> np.ndarray:
        out = np.zeros(NODE_FLOATS)
        out[LO : LO + 3] = self.lo
        out[HI : HI + 3] = self.hi
        out[W : W + 3] = self.w
        out[PHI] = self.phi
        out[THETA_O] = self.theta_o
        out[THETA_E] = self.theta_e
        out[TWOSIDED] = 1.0 if self.twosided else 0.0
        return out


def _cluster(bounds: list[LightBounds], items: list[int]) -> _Cluster:
    c = _Cluster()
    for i in items:
        c.add(bounds[i])
    return c


def _split(bounds: list[LightBounds], items: list[int], node: _Cluster, depth: int):
    """The two sides of the cheapest bucket split of ``items`` (pbrt-v4 12.6.3)."""
    centroids = np.array([0.5 * (np.asarray(bounds[i].lo) + bounds[i].hi) for i in items])
    c_lo, c_hi = centroids.min(axis=0), centroids.max(axis=0)
    by_count = depth + math.ceil(math.log2(len(items))) >= MAX_DEPTH
    extent = node.hi - node.lo
    best = (math.inf, -1, 0)
    if not by_count:
        for axis in range(3):
            if c_hi[axis] <= c_lo[axis]:
                continue
            kr = float(extent.max() / extent[axis])
            b = (centroids[:, axis] - c_lo[axis]) / (c_hi[axis] - c_lo[axis]) * BUCKETS
            b = np.minimum(b.astype(np.int64), BUCKETS - 1)
            buckets = [_Cluster() for _ in range(BUCKETS)]
            for k, i in zip(b, items, strict=True):
                buckets[k].add(bounds[i])
            for s in range(1, BUCKETS):
                left, right = _Cluster(), _Cluster()
                for k in range(s):
                    if buckets[k].theta_o >= 0.0:
                        left.add(buckets[k])
                for k in range(s, BUCKETS):
                    if buckets[k].theta_o >= 0.0:
                        right.add(buckets[k])
                if left.theta_o < 0.0 or right.theta_o < 0.0:
                    continue
                cost = left.cost(kr) + right.cost(kr)
                if cost < best[0]:
                    best = (cost, axis, s)
    if best[1] < 0:
        # Coincident centroids or too deep: halves by count along the widest axis.
        axis = int(np.argmax(c_hi - c_lo))
        order = np.argsort(centroids[:, axis], kind="stable")
        half = len(items) // 2
        return [items[k] for k in order[:half]], [items[k] for k in order[half:]]
    _, axis, s = best
    b = (centroids[:, axis] - c_lo[axis]) / (c_hi[axis] - c_lo[axis]) * BUCKETS
    b = np.minimum(b.astype(np.int64), BUCKETS - 1)
    left = [i for k, i in zip(b, items, strict=True) if k < s]
    right = [i for k, i in zip(b, items, strict=True) if k >= s]
    return left, right


def build_light_bvh(
    bounds: list[LightBounds | None], power: np.ndarray
) -> dict[str, np.ndarray]:
    """The BVH light sampler's arrays for a scene's lights.

    Parameters
    ----------
    bounds : list of LightBounds or None
        Per light; ``None`` for a light at infinity (sampled apart).
    power : (L,) float
        The lights' powers; a light of power 0 is never chosen.

    Returns
    -------
    dict
        ``light_bvh_nodes`` : (N, NODE_FLOATS) float64, per node its bounds (columns
        ``LO``, ``HI``, ``W``, ``PHI``, ``THETA_O``, ``THETA_E``, ``TWOSIDED``), depth
        first from the root (row 0); no rows when no light is bounded.
        ``light_bvh_inodes`` : (N, 2) int32, per node the second child (interior) or
        the light (leaf), and 1 for a leaf.
        ``light_bvh_bits`` : (L,) int64, per light its trail from the root (bit ``k``:
        the second child was taken at depth ``k``), ``INFINITE`` or ``NEVER``.
        ``light_infinite`` : (I,) int32, the lights chosen apart.
    """
    n = len(bounds)
    bits = np.full(n, NEVER, np.int64)
    infinite = []
    bounded = []
    for i, b in enumerate(bounds):
        if not power[i] > 0.0:
            continue
        if b is None:
            infinite.append(i)
            bits[i] = INFINITE
        elif b.phi > 0.0:
            bounded.append(i)
    rows: list[np.ndarray] = []
    irows: list[list[int]] = []
    # Depth first: the first child is the next row, the second is patched in when it is
    # emitted. Stack entries: (lights, depth, trail, node whose second child this is).
    stack: list[tuple[list[int], int, int, int]] = (
        [(bounded, 0, 0, -1)] if bounded else []
    )
    while stack:
        items, depth, trail, parent = stack.pop()
        idx = len(rows)
        if parent >= 0:
            irows[parent][CHILD] = idx
        node = _cluster(bounds, items)
        rows.append(node.row())
        if len(items) == 1:
            irows.append([items[0], 1])
            bits[items[0]] = trail
            continue
        irows.append([-1, 0])
        left, right = _split(bounds, items, node, depth)
        stack.append((right, depth + 1, trail | (1 << depth), idx))
        stack.append((left, depth + 1, trail, -1))
    return {
        "light_bvh_nodes": np.array(rows, np.float64).reshape(-1, NODE_FLOATS),
        "light_bvh_inodes": np.array(irows, np.int32).reshape(-1, 2),
        "light_bvh_bits": bits,
        "light_infinite": np.array(infinite, np.int32),
    }


# ---- Kernel side ---------------------------------------------------------------------


@device
def importance(nodes, node, p, n):
    """Importance of node ``node``'s lights at point ``p`` with normal ``n`` (module
    docstring; pbrt-v4 12.6.3). ``n = (0, 0, 0)`` leaves out the incidence factor."""
    row = nodes[node]
    phi = row[PHI]
    if phi == 0.0:
        return 0.0
    pc = (
        0.5 * (row[LO] + row[HI]),
        0.5 * (row[LO + 1] + row[HI + 1]),
        0.5 * (row[LO + 2] + row[HI + 2]),
    )
    hx, hy, hz = row[HI] - row[LO], row[HI + 1] - row[LO + 1], row[HI + 2] - row[LO + 2]
    r2 = 0.25 * (hx * hx + hy * hy + hz * hz)  # bounding sphere radius^2
    dx, dy, dz = p[0] - pc[0], p[1] - pc[1], p[2] - pc[2]
    d2 = dx * dx + dy * dy + dz * dz
    # Direction from the centre to p (any unit vector when p is the centre).
    if d2 > 0.0:
        inv = 1.0 / math.sqrt(d2)
        ux, uy, uz = dx * inv, dy * inv, dz * inv
    else:
        ux, uy, uz = row[W], row[W + 1], row[W + 2]
    cos_w = row[W] * ux + row[W + 1] * uy + row[W + 2] * uz
    if row[TWOSIDED] != 0.0:
        cos_w = abs(cos_w)
    theta_w = math.acos(min(1.0, max(-1.0, cos_w)))
    # Half-angle of the bounding sphere seen from p: pi from inside it.
    theta_b = math.pi if d2 <= r2 else math.asin(math.sqrt(r2 / d2))
    theta_p = max(0.0, theta_w - row[THETA_O] - theta_b)
    if theta_p > row[THETA_E]:
        return 0.0
    k = max(math.cos(theta_p), MIN_COS) / max(d2, r2, 1e-30)
    if n[0] != 0.0 or n[1] != 0.0 or n[2] != 0.0:
        cos_i = abs(n[0] * ux + n[1] * uy + n[2] * uz)
        theta_i = math.acos(min(1.0, cos_i))
        k *= max(math.cos(max(0.0, theta_i - theta_b)), MIN_COS)
    return phi * k


@device
def _infinite_probability(n_inf, tree_lights_p):
    """Probability of choosing among the lights at infinity (pbrt-v4 12.6.3)."""
    if n_inf == 0:
        return 0.0
    if not tree_lights_p:
        return 1.0
    return n_inf / (n_inf + 1.0)


@device
def _children(nodes, inodes, node, p, n):
    """The children of interior ``node`` and the probability ``q`` of taking the first
    at ``p`` (``q < 0`` when neither may light it): the one step that sampling and
    :func:`bvh_light_pmf` share, so that both multiply the same numbers."""
    c0 = node + 1
    c1 = inodes[node, CHILD]
    i0 = importance(nodes, c0, p, n)
    i1 = importance(nodes, c1, p, n)
    if i0 == 0.0 and i1 == 0.0:
        return c0, c1, -1.0
    return c0, c1, i0 / (i0 + i1)


@device
def bvh_select_light(nodes, inodes, infinite, p, n, u):
    """A light for point ``p`` (normal ``n``) from the uniform number ``u``:
    ``(light, pmf)``, ``(-1, 0.0)`` when no light can light ``p``."""
    n_inf = infinite.shape[0]
    root = importance(nodes, 0, p, n) if nodes.shape[0] > 0 else 0.0
    p_inf = _infinite_probability(n_inf, root > 0.0)
    if u < p_inf:
        k = min(int(u / p_inf * n_inf), n_inf - 1)
        return infinite[k], p_inf / n_inf
    if root == 0.0:
        return -1, 0.0
    u = min((u - p_inf) / (1.0 - p_inf), ONE_MINUS_EPSILON)
    pmf = 1.0 - p_inf
    node = 0
    while inodes[node, LEAF] == 0:
        c0, c1, q = _children(nodes, inodes, node, p, n)
        if q < 0.0:
            return -1, 0.0
        if u < q:
            u = min(u / q, ONE_MINUS_EPSILON)
            pmf *= q
            node = c0
        else:
            u = min((u - q) / (1.0 - q), ONE_MINUS_EPSILON)
            pmf *= 1.0 - q
            node = c1
    return inodes[node, CHILD], pmf


@device
def bvh_light_pmf(nodes, inodes, infinite, bits, p, n, light):
    """Probability that :func:`bvh_select_light` returns ``light`` at ``p`` (0 for -1),
    computed along the light's bit trail with the sampler's own products."""
    if light < 0:
        return 0.0
    trail = bits[light]
    if trail == NEVER:
        return 0.0
    n_inf = infinite.shape[0]
    root = importance(nodes, 0, p, n) if nodes.shape[0] > 0 else 0.0
    p_inf = _infinite_probability(n_inf, root > 0.0)
    if trail == INFINITE:
        return p_inf / n_inf
    if root == 0.0:
        return 0.0
    pmf = 1.0 - p_inf
    node = 0
    while inodes[node, LEAF] == 0:
        c0, c1, q = _children(nodes, inodes, node, p, n)
        if q < 0.0:
            return 0.0
        if trail & 1:
            pmf *= 1.0 - q
            node = c1
        else:
            pmf *= q
            node = c0
        trail >>= 1
    return pmf
