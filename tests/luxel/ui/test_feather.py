"""Feathering geometry: counts, ring positions, winding, miter clamp, coverage sums."""

from __future__ import annotations

import math

import numpy as np
import pytest

from luxel.tools.ui_bench import draw_alpha, measure, polygon_shape
from luxel.ui.drawlist import DrawList
from luxel.ui.feather import (
    edge_normals,
    feather_convex,
    make_clockwise,
    signed_area,
    stroke_polyline,
)
from luxel.ui.raster import render
from luxel.ui.reference import coverage

WHITE = (1.0, 1.0, 1.0, 1.0)


def regular_polygon(n, cx=20.0, cy=20.0, r=10.0, phase=0.3):
    a = phase + 2 * math.pi * np.arange(n) / n
    return np.stack([cx + r * np.cos(a), cy + r * np.sin(a)], axis=1)


def edge_distances(v, p):
    """Signed distances of point v from each edge line of clockwise polygon p."""
    n = edge_normals(p, closed=True)
    return np.array([(v - p[i]) @ n[i] for i in range(len(p))])


@pytest.mark.parametrize("mode", ["centered", "outward"])
def test_counts_of_a_square(mode):
    square = [(2, 2), (12, 2), (12, 12), (2, 12)]
    v, i = feather_convex(square, WHITE, width=1.0, mode=mode)
    # 4 inner + 4 outer (90 degree miters, length sqrt 2, are under the limit).
    assert v.shape == (8, 8) and v.dtype == np.float32
    assert i.shape == (3 * 2 + 6 * 4,) and i.dtype == np.uint32
    assert (v[:4, 7] == 1).all() and (v[4:, 7] == 0).all()  # opaque inside, clear ring
    assert (v[:, 4:7] == 1).all()  # one colour
    v0, i0 = feather_convex(square, WHITE, width=0.0)
    assert v0.shape == (4, 8) and i0.shape == (6,)


@pytest.mark.parametrize(
    "mode,inner,outer", [("centered", 0.5, 0.5), ("outward", 0.0, 1.0)]
)
@pytest.mark.parametrize("width", [0.5, 1.0, 1.5])
def test_rings_lie_at_the_feather_width_along_both_normals(mode, inner, outer, width):
    p = make_clockwise(regular_polygon(7))
    v, _ = feather_convex(p, WHITE, width=width, mode=mode)
    n = len(p)
    assert len(v) == 2 * n  # 7-gon corners are far from the miter limit
    for k in range(n):
        d_in = edge_distances(v[k, :2].astype(np.float64), p)
        d_out = edge_distances(v[n + k, :2].astype(np.float64), p)
        # Corner k touches edges k - 1 and k: both at exactly the ring's offset.
        for e in (k - 1, k):
            assert d_in[e] == pytest.approx(-inner * width, abs=1e-5)
            assert d_out[e] == pytest.approx(outer * width, abs=1e-5)


def test_winding_is_made_clockwise_whatever_the_input():
    p = regular_polygon(6)
    assert (
        signed_area(p) > 0
    )  # counter-clockwise in maths is clockwise on a y-down screen
    cw, cw_idx = feather_convex(p, WHITE)
    ccw, ccw_idx = feather_convex(p[::-1], WHITE)
    assert signed_area(cw[:6, :2]) > 0 and signed_area(ccw[:6, :2]) > 0
    # The same ring, whatever the order (starting vertex may differ).
    assert sorted(map(tuple, cw.round(5))) == sorted(map(tuple, ccw.round(5)))
    np.testing.assert_array_equal(
        render(_list(cw, cw_idx), 40, 40), render(_list(ccw, ccw_idx), 40, 40)
    )
    # Every outer vertex is outside every edge it borders.
    pc = make_clockwise(p)
    for k in range(6):
        assert edge_distances(ccw[6 + k, :2].astype(np.float64), pc).max() > 0.4


def _list(v, i):
    dl = DrawList()
    dl.add_triangles(v, i)
    return dl


def test_sharp_corners_are_bevelled_beyond_the_miter_limit():
    # A 10 degree wedge: miter length at the apex 1 / sin(5 deg) = 11.5 > 4.
    apex = np.array([2.0, 10.0])
    tip = [
        apex,
        apex + 30 * np.array([math.cos(0.0873), math.sin(0.0873)]),
        apex + 30 * np.array([math.cos(-0.0873), math.sin(-0.0873)]),
    ]
    v, i = feather_convex(tip, WHITE, width=1.0, mode="outward")
    assert len(v) == 3 + 4  # the apex has two ring vertices
    assert len(i) == 3 + 6 * 3 + 3  # fan, three edge quads, one bevel triangle
    p = make_clockwise(np.array(tip))
    k = int(np.argmin(np.hypot(*(p - apex).T)))
    ring = v[3:, :2].astype(np.float64)
    near = ring[np.hypot(*(ring - apex).T) < 2]
    assert len(near) == 2
    # Each bevel vertex is exactly the feather width from the apex, along one normal.
    np.testing.assert_allclose(np.hypot(*(near - apex).T), 1.0, atol=1e-5)
    normals = edge_normals(p, closed=True)
    got = sorted(map(tuple, (near - apex).round(4)))
    want = sorted(map(tuple, np.array([normals[k - 1], normals[k]]).round(4)))
    assert got == want
    # With a higher limit the apex keeps one miter vertex, 11.5 widths out.
    v2, _ = feather_convex(tip, WHITE, width=1.0, mode="outward", miter_limit=20)
    assert len(v2) == 6
    far = np.hypot(*(v2[3:, :2].astype(np.float64) - apex).T).min()
    assert far == pytest.approx(1 / math.sin(0.0873), rel=1e-3)


@pytest.mark.parametrize("offset", [0.0, 0.25, 0.5, 0.8])
@pytest.mark.parametrize("height", [1.0, 2.0, 3.7])
def test_column_sums_equal_the_height_for_centered_and_height_plus_width_outward(
    offset, height
):
    # A centered ring of width 1 is a unit box filter across a straight edge, and a unit
    # box sampled at unit spacing sums to its integral: each column sums to the height.
    y0 = 5 + offset
    for mode, extra in (("centered", 0.0), ("outward", 1.0)):
        dl = DrawList(feather=1.0, feather_mode=mode)
        dl.rect(2, y0, 30, y0 + height, WHITE)
        a = render(dl, 32, 16)[..., 3].astype(np.float64)
        # To the 1/256 px grid that vertices snap to.
        np.testing.assert_allclose(a[:, 10:22].sum(axis=0), height + extra, atol=1 / 256)


@pytest.mark.parametrize("thickness", [0.25, 0.5, 1.0, 2.0, 3.5])
def test_stroke_column_sums_equal_the_thickness(thickness):
    dl = DrawList(feather=1.0, feather_mode="centered")
    dl.line((2, 7.3), (30, 7.3), WHITE, thickness)
    a = render(dl, 32, 16)[..., 3].astype(np.float64)
    np.testing.assert_allclose(a[:, 10:22].sum(axis=0), thickness, atol=1 / 256)


def test_thin_strokes_are_one_pixel_wide_with_scaled_alpha():
    v, _ = stroke_polyline([(2, 5), (12, 5)], WHITE, 0.4, width=1.0, mode="centered")
    assert v[:, 7].max() == pytest.approx(0.4)
    # Fringe at half the 1 px width plus half the feather: 1 px from the centre line.
    assert np.abs(v[:, 1] - 5).max() == pytest.approx(1.0)


def test_joins_add_cross_sections():
    pts = [(2, 2), (12, 2), (12, 12)]
    counts = {
        j: len(stroke_polyline(pts, WHITE, 2.0, joins=j)[0])
        for j in ("miter", "bevel", "round")
    }
    # Three points and two cap sections, 4 vertices each; a bevel adds one section,
    # a round join several.
    assert counts["miter"] == 4 * 5
    assert counts["bevel"] == 4 * 6
    assert counts["round"] > counts["bevel"]
    v, _ = stroke_polyline(pts, WHITE, 2.0, joins="miter", width=0.0, mode="none")
    corner = v[4:8, :2].astype(np.float64)  # the join's section: outer core at (13, 1)
    assert np.isclose(corner, [13, 1], atol=1e-5).all(axis=1).any()
    assert np.isclose(corner, [11, 3], atol=1e-5).all(axis=1).any()


@pytest.mark.parametrize("y0", [5.0, 5.3, 5.75, 6.9])
@pytest.mark.parametrize("height", [0.2, 0.6, 0.95])
def test_a_strip_thinner_than_the_feather_gets_its_exact_coverage(y0, height):
    # Box(height) convolved with the 1 px box, sampled at the pixel centre, is the
    # exact coverage of each pixel by an axis-aligned strip.
    dl = DrawList(feather=1.0, feather_mode="centered")
    dl.rect(2, y0, 30, y0 + height, WHITE)
    a = render(dl, 32, 12)[..., 3].astype(np.float64)
    rows = np.arange(12)
    exact = np.clip(np.minimum(rows + 1, y0 + height) - np.maximum(rows, y0), 0, None)
    np.testing.assert_allclose(a[:, 15], exact, atol=1 / 256)  # to the snapping grid


def test_slivers_follow_their_tapering_coverage():
    rng = np.random.default_rng(5)
    for _ in range(6):
        w, length, angle = (
            rng.uniform(0.3, 0.95),
            rng.uniform(15, 35),
            rng.uniform(-0.4, 0.4),
        )
        x0, y0 = rng.uniform(2, 4), rng.uniform(8, 10)
        c, s = math.cos(angle), math.sin(angle)
        wedge = [(x0, y0), (x0 + length * c, y0 + length * s), (x0 - w * s, y0 + w * c)]
        v, _ = feather_convex(wedge, WHITE, width=1.0, mode="centered")
        assert 0 < v[:3, 7].max() < 1  # thinner than the feather: alpha below 1
        shape = polygon_shape("wedge", (44, 28), wedge)
        ref = coverage(shape.reference, 44, 28)
        feathered = measure(shape, draw_alpha(shape, "centered 1"), ref)
        bare = measure(shape, draw_alpha(shape, "none"), ref)
        # Measured 0.006-0.018 (cairo: 0.001-0.005); the bare triangle 0.03 and more.
        assert feathered["mean"] < 0.025 and feathered["mean"] < 0.5 * bare["mean"]
        assert abs(feathered["bias"]) < 0.02


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="mode"):
        feather_convex([(0, 0), (1, 0), (0, 1)], WHITE, mode="inward")
    with pytest.raises(ValueError, match="width"):
        feather_convex([(0, 0), (1, 0), (0, 1)], WHITE, width=-1)
    with pytest.raises(ValueError, match="joins"):
        stroke_polyline([(0, 0), (1, 0)], WHITE, joins="square")
    assert len(feather_convex([(0, 0), (1, 1), (2, 2)], WHITE)[0]) == 0  # degenerate


def test_round_joins_keep_the_outer_side_at_the_stroke_radius():
    corner = np.array([12.0, 2.0])
    pts = [(2, 2), tuple(corner), (12, 12)]
    v, _ = stroke_polyline(pts, WHITE, 2.0, joins="round", width=1.0, mode="centered")
    # Centered: core at half width - 1/2 = 0.5, fringe at half width + 1/2 = 1.5.
    xy = v[:, :2].astype(np.float64)
    d = np.hypot(*(xy - corner).T)
    outer = (xy[:, 0] > corner[0] + 1e-6) & (xy[:, 1] < corner[1] - 1e-6)
    assert outer.sum() >= 4  # the arc's vertices, past both edges' offset lines
    assert set(np.round(d[outer], 5)) <= {0.5, 1.5}


@pytest.mark.parametrize(
    "pts", [[(2, 2), (12, 2), (12, 12)], [(12, 12), (12, 2), (2, 2)]]
)
def test_bevel_joins_cut_the_outer_corner(pts):
    corner = np.array([12.0, 2.0])
    v, _ = stroke_polyline(pts, WHITE, 2.0, joins="bevel", width=1.0, mode="centered")
    xy = np.round(v[:, :2].astype(np.float64), 5)
    rows = set(map(tuple, xy))
    # The outer corner (up-right) gets the two edge offsets, not the miter point
    # (13.5, 0.5); the inner corner gets its miter point (10.5, 3.5).
    assert {(12.0, 0.5), (13.5, 2.0)} <= rows and (13.5, 0.5) not in rows
    assert (10.5, 3.5) in rows
    near = np.hypot(*(xy - corner).T) < 4
    assert np.hypot(*(xy[near] - corner).T).max() <= 1.5 * math.sqrt(2) + 1e-9


def test_strokes_cover_their_area_whatever_the_join():
    for joins in ("miter", "bevel", "round"):
        dl = DrawList(feather=1.0)
        dl.polyline([(4, 4), (24, 4), (24, 24)], WHITE, 3.0, joins=joins)
        # The integral of the alpha field (supersampled: pixel-centre sums are exact
        # only across straight edges, not at a 45 degree bevel).
        total = render(dl, 32, 32, samples=4)[..., 3].astype(np.float64).sum()
        # Two 20 x 3 arms minus the doubled inner square, plus the outer corner: a
        # 1.5 x 1.5 mitre square, a bevel's half of it, or a quarter disc of radius 1.5.
        corner = {"miter": 2.25, "bevel": 1.125, "round": math.pi * 2.25 / 4}[joins]
        assert total == pytest.approx(2 * 20 * 3 - 2.25 + corner, abs=0.08)
