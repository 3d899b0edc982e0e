"""The BVH light sampler (``luxel.lights.light_bvh``): its PMF against its sampling,
zero probability only where a light cannot contribute, and the tree it builds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from luxel.kernel.scene_data import empty_geometry
from luxel.lights import (
    AreaLight,
    ConstantEnvironment,
    DirectionalLight,
    PointLight,
    SpotLight,
)
from luxel.lights.light_bvh import (
    INFINITE,
    LEAF,
    NEVER,
    LightBounds,
    build_light_bvh,
    cone_union,
    orientation_measure,
)


def _quad(center, half, normal_up=True):
    """Two triangles of a square of side ``2 half`` in the plane y = center[1], facing
    +y (``normal_up``) or -y."""
    x, y, z = center
    c = np.array(
        [[x - half, y, z - half], [x - half, y, z + half], [x + half, y, z + half],
         [x + half, y, z - half]]
    )  # fmt: skip
    tris = np.array([[c[0], c[1], c[2]], [c[0], c[2], c[3]]])
    return tris if normal_up else tris[:, ::-1]


def _many_lights(lk, seed, *, twosided, env=True, n_quads=12, n_points=10, n_spheres=6):
    """Random small quads (one- or two-sided), points, spots, spheres, a directional
    light and optionally a constant environment."""
    rng = np.random.default_rng(seed)
    tris, shapes, lights = [], [], []
    for s in range(n_quads):
        up = bool(rng.random() < 0.5)
        tris.append(_quad(rng.uniform(-3, 3, 3), rng.uniform(0.05, 0.4), up))
        shapes += [s, s]
        lights.append(AreaLight(s, tuple(rng.uniform(0.5, 5, 3)), twosided=twosided))
    geom = lk.mesh_geometry(np.concatenate(tris), shapes)
    centers = rng.uniform(-3, 3, (n_spheres, 3))
    geom = geom._replace(
        sph_center=centers,
        sph_radius=rng.uniform(0.05, 0.3, n_spheres),
        sph_shape=np.arange(n_quads, n_quads + n_spheres, dtype=np.int32),
        sph_world_to_object=np.repeat(np.eye(3)[None], n_spheres, axis=0),
    )
    for k in range(n_spheres):
        lights.append(AreaLight(n_quads + k, tuple(rng.uniform(0.5, 5, 3))))
    for _ in range(n_points):
        lights.append(
            PointLight(tuple(rng.uniform(-3, 3, 3)), tuple(rng.uniform(0, 3, 3)))
        )
    if not twosided:
        lights.append(SpotLight((0.0, 2.0, 0.0), (0.3, -1.0, 0.1), (4.0, 4.0, 4.0)))
    lights.append(DirectionalLight((0.2, -1.0, 0.3), (1.0, 1.0, 1.0)))
    if env:
        lights.append(ConstantEnvironment((0.05, 0.05, 0.05)))
    n_shapes = n_quads + n_spheres
    return lk.make_scene(lights, geom, n_shapes=n_shapes, radius=6.0), lights


def _pmfs(lk, scene, p, n):
    return np.array([lk.pmf(scene, i, p, n) for i in range(scene.light_type.shape[0])])


def _unit(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v)


# ---- PMF against sampling ------------------------------------------------------------

_POINT = st.tuples(*[st.floats(-4.0, 4.0)] * 3)
_NORMAL = st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(
    lambda v: sum(c * c for c in v) > 1e-3
)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 3), p=_POINT, n=_NORMAL, surface=st.booleans())
def test_pmf_sums_to_one_where_every_light_can_contribute(lk, seed, p, n, surface):
    """Two-sided quads, spheres and points light every point: the PMF is a
    distribution over the lights, the environment and the directional light included."""
    scene, _ = _many_lights(lk, seed, twosided=True)
    normal = _unit(n) if surface else np.zeros(3)
    pmf = _pmfs(lk, scene, p, normal)
    assert np.all(pmf > 0.0)
    assert pmf.sum() == pytest.approx(1.0, abs=1e-12)
    # The infinite lights share n_inf / (n_inf + 1) (environment and directional).
    assert pmf[-2:].sum() == pytest.approx(2.0 / 3.0, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 3), p=_POINT, n=_NORMAL)
def test_pmf_is_the_probability_select_light_reports(lk, seed, p, n):
    """One-sided lights too: whatever is selected comes with exactly the PMF, and the
    PMF never sums past 1."""
    scene, _ = _many_lights(lk, seed, twosided=False)
    normal = _unit(n)
    pmf = _pmfs(lk, scene, p, normal)
    assert pmf.sum() <= 1.0 + 1e-12
    u = (np.arange(512) + 0.5) / 512
    light, sel = lk.select_many(scene, u, p, normal)
    ok = light >= 0
    np.testing.assert_array_equal(sel[ok], pmf[light[ok]])
    assert np.all(sel[~ok] == 0.0)


@pytest.mark.parametrize(
    ("p", "n"),
    [((0.1, -0.5, 0.2), (0.0, 1.0, 0.0)), ((2.0, 1.0, -1.0), (0.0, 0.0, 0.0)),
     ((-1.5, 0.3, 2.5), (0.6, 0.8, 0.0))],
)  # fmt: skip
def test_select_light_frequencies_match_the_pmf(lk, p, n):
    """Chi-square of 60000 selections at a shading point against ``light_pmf`` there."""
    scene, _ = _many_lights(lk, 7, twosided=False)
    pmf = _pmfs(lk, scene, p, n)
    m = 60000
    light, _ = lk.select_many(scene, np.random.default_rng(3).random(m), p, n)
    failed = np.count_nonzero(light < 0)
    counts = np.bincount(light[light >= 0], minlength=pmf.size)
    # No selection lands on a light of PMF 0, and failures match the missing mass.
    assert np.all(counts[pmf == 0.0] == 0)
    keep = pmf > 0.0
    observed = np.append(counts[keep], failed)
    expected = np.append(pmf[keep], max(0.0, 1.0 - pmf.sum())) * m
    if expected[-1] == 0.0:
        assert failed == 0
        observed, expected = observed[:-1], expected[:-1]
    # Pool the rare bins so that every expected count is at least 5.
    order = np.argsort(expected)
    cut = np.searchsorted(np.cumsum(expected[order]), 5.0) + 1
    obs = np.append(observed[order][cut:], observed[order][:cut].sum())
    exp = np.append(expected[order][cut:], expected[order][:cut].sum())
    assert stats.chisquare(obs, exp * obs.sum() / exp.sum()).pvalue > 1e-4


# ---- Zero probability exactly where a light cannot contribute ------------------------


def test_one_sided_quad_is_never_chosen_from_behind(lk):
    geom = lk.mesh_geometry(_quad((0.0, 1.0, 0.0), 0.5, normal_up=False))
    scene = lk.make_scene([AreaLight(0, (2.0, 2.0, 2.0))], geom)
    below = (0.3, 0.0, -0.2)
    above = (0.3, 2.0, -0.2)
    up = (0.0, 1.0, 0.0)
    assert lk.pmf(scene, 0, below, up) == 1.0
    assert lk.pmf(scene, 0, above, up) == 0.0
    light, pmf = lk.select_many(scene, np.array([0.1, 0.9]), above, up)
    assert np.all(light == -1) and np.all(pmf == 0.0)


def test_spot_is_not_chosen_outside_its_cone(lk):
    spot = SpotLight((0.0, 2.0, 0.0), (0.0, -1.0, 0.0), cone_angle=30, falloff_start=20)
    scene = lk.make_scene([spot, PointLight((5.0, 5.0, 5.0))], empty_geometry(),
                          n_shapes=0)  # fmt: skip
    inside = (0.0, 0.0, 0.5)  # 14 degrees off the axis
    outside = (2.0, 0.0, 0.0)  # 45 degrees off
    assert lk.pmf(scene, 0, inside) > 0.0
    assert lk.pmf(scene, 0, outside) == 0.0
    assert lk.pmf(scene, 1, outside) == 1.0


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_zero_pmf_only_for_lights_that_cannot_contribute(lk, seed):
    """Wherever a light gets PMF 0, none of 256 of its own samples brings light to the
    point (from any direction: the normal term never zeroes a light), and lights that
    do bring light there get PMF > 0."""
    scene, _ = _many_lights(lk, seed, twosided=False, env=False)
    rng = np.random.default_rng(100 + seed)
    u = rng.random((256, 2))
    zero_seen = 0
    for _ in range(25):
        p = rng.uniform(-4, 4, 3)
        n = _unit(rng.normal(size=3))
        pmf = _pmfs(lk, scene, p, n)
        for i in range(pmf.size):
            _, Li, pdf, _, _ = lk.sample_many(scene, i, p, u)
            contributes = bool(np.any((pdf > 0.0) & np.any(Li > 0.0, axis=1)))
            if pmf[i] == 0.0:
                zero_seen += 1
                assert not contributes, (p, n, i)
            elif contributes:
                assert pmf[i] > 0.0
    assert zero_seen > 0  # one-sided quads and the spot face away from some points


def test_zero_power_lights_are_never_chosen(lk):
    scene = lk.make_scene(
        [PointLight((0, 0, 0), (0.0, 0.0, 0.0)), PointLight((1, 0, 0))],
        empty_geometry(), n_shapes=0,
    )  # fmt: skip
    assert scene.light_bvh_bits[0] == NEVER
    assert lk.pmf(scene, 0, (0.5, 1.0, 0.0)) == 0.0
    assert lk.pmf(scene, 1, (0.5, 1.0, 0.0)) == 1.0


def test_only_infinite_lights(lk):
    scene = lk.make_scene(
        [DirectionalLight((0, -1, 0)), ConstantEnvironment(0.5)], empty_geometry(),
        n_shapes=0, radius=2.0,
    )  # fmt: skip
    assert list(scene.light_bvh_bits) == [INFINITE, INFINITE]
    assert scene.light_bvh_nodes.shape[0] == 0
    assert _pmfs(lk, scene, (1, 2, 3), (0, 1, 0)).tolist() == [0.5, 0.5]


def test_environment_takes_everything_where_no_bounded_light_can_contribute(lk):
    geom = lk.mesh_geometry(_quad((0.0, 1.0, 0.0), 0.5, normal_up=True))
    lights = [AreaLight(0), ConstantEnvironment(0.1)]
    scene = lk.make_scene(lights, geom, radius=3.0)
    below = (0.0, 0.0, 0.0)  # behind the upward-facing quad
    assert _pmfs(lk, scene, below, (0, 1, 0)).tolist() == [0.0, 1.0]
    assert _pmfs(lk, scene, (0, 2, 0), (0, 1, 0)).tolist() == [0.5, 0.5]


# ---- The tree ------------------------------------------------------------------------


def _descend(inodes, trail):
    node = 0
    while inodes[node, LEAF] == 0:
        node = inodes[node, 0] if trail & 1 else node + 1
        trail >>= 1
    return node


@pytest.mark.parametrize("seed", [0, 5])
def test_every_bounded_light_has_one_leaf_its_trail_leads_to(lk, seed):
    scene, lights = _many_lights(lk, seed, twosided=False)
    nodes, inodes, bits = (
        scene.light_bvh_nodes,
        scene.light_bvh_inodes,
        scene.light_bvh_bits,
    )
    leaves = inodes[inodes[:, LEAF] == 1, 0]
    bounded = [i for i, b in enumerate(bits) if b >= 0]
    assert sorted(leaves.tolist()) == bounded
    assert nodes.shape[0] == 2 * len(bounded) - 1
    for i in bounded:
        assert inodes[_descend(inodes, int(bits[i])), 0] == i
    # Each interior node's box holds its children's and its power is their sum.
    for k in np.flatnonzero(inodes[:, LEAF] == 0):
        for c in (k + 1, inodes[k, 0]):
            assert np.all(nodes[k, 0:3] <= nodes[c, 0:3])
            assert np.all(nodes[k, 3:6] >= nodes[c, 3:6])
        assert nodes[k, 9] == pytest.approx(nodes[k + 1, 9] + nodes[inodes[k, 0], 9])
    assert [bits[i] for i, light in enumerate(lights) if light.__class__ in
            (DirectionalLight, ConstantEnvironment)] == [INFINITE, INFINITE]  # fmt: skip


def test_depth_stays_within_the_bit_trail(lk):
    """Lights at 2^k along a line: a cost-driven split may peel them one by one; the
    tree still fits 63-bit trails and its PMF still sums to 1."""
    lights = [PointLight((2.0**k, 0.0, 0.0)) for k in range(80)]
    scene = lk.make_scene(lights, empty_geometry(), n_shapes=0)
    assert int(scene.light_bvh_bits.max()).bit_length() <= 62
    pmf = _pmfs(lk, scene, (3.0, 1.0, 0.0), (0.0, 0.0, 0.0))
    assert pmf.sum() == pytest.approx(1.0, abs=1e-12) and np.all(pmf > 0.0)


def test_coincident_lights_split_by_count():
    bounds = [LightBounds((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0) for _ in range(9)]
    out = build_light_bvh(bounds, np.ones(9))
    assert out["light_bvh_nodes"].shape[0] == 17
    assert max(int(b).bit_length() for b in out["light_bvh_bits"]) <= 4


def test_cone_union_holds_both_cones():
    rng = np.random.default_rng(11)
    for _ in range(300):
        wa, wb = _unit(rng.normal(size=3)), _unit(rng.normal(size=3))
        ta, tb = rng.uniform(0, math.pi, 2)
        w, t = cone_union(wa, ta, wb, tb)
        assert abs(np.linalg.norm(w) - 1.0) < 1e-9
        for axis, theta in ((wa, ta), (wb, tb)):
            # Directions on the cone's rim, the farthest from any other axis.
            s = _unit(np.cross(axis, rng.normal(size=3)))
            for phi in np.linspace(0, 2 * math.pi, 16):
                rim_dir = math.cos(phi) * s + math.sin(phi) * np.cross(axis, s)
                d = math.cos(theta) * axis + math.sin(theta) * rim_dir
                assert math.acos(np.clip(d @ w, -1, 1)) <= t + 1e-7


def test_orientation_measure_closed_forms():
    # A diffuse emitter (normals in one direction, theta_e = pi/2) emits over a
    # hemisphere weighted by the cosine: pi. Every direction with falloff: 4 pi.
    assert orientation_measure(0.0, 0.5 * math.pi) == pytest.approx(math.pi)
    assert orientation_measure(math.pi, 0.5 * math.pi) == pytest.approx(4.0 * math.pi)
