"""Surface-gradient bump mapping against analytic normals, and its height sources."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from luxel.textures.bump import (
    HEIGHT_BICUBIC,
    HEIGHT_BILINEAR,
    QUAD_COARSE,
    QUAD_FINE,
    bake_derivative_map,
    bake_normal_map,
    chain_rule,
    derivative_uv,
    height_uv,
    perturb_normal,
    quad_derivatives,
    quad_uv,
    surface_gradient,
)

finite = st.floats(-3.0, 3.0, allow_nan=False)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


@settings(max_examples=60, deadline=None)
@given(
    gx=finite, gy=finite, a=st.tuples(finite, finite), b=st.tuples(finite, finite),
    flip=st.booleans(),
)  # fmt: skip
def test_plane_gives_the_displaced_surface_normal(gx, gy, a, b, flip):
    """On the plane z = 0, n' of height H is exactly normalize(-Hx, -Hy, 1)."""
    sigma_s = np.array([a[0], a[1], 0.0])
    sigma_t = np.array([b[0], b[1], 0.0])
    det = sigma_s[0] * sigma_t[1] - sigma_s[1] * sigma_t[0]
    if abs(det) < 1e-3:
        return  # (nearly) parallel directions carry no gradient
    n = np.array([0.0, 0.0, -1.0 if flip else 1.0])
    grad_h = np.array([gx, gy, 0.0])
    beta_s, beta_t = grad_h @ sigma_s, grad_h @ sigma_t
    grad = np.array(
        surface_gradient(tuple(n), tuple(sigma_s), tuple(sigma_t), beta_s, beta_t)
    )
    np.testing.assert_allclose(grad, grad_h, atol=1e-9)
    bumped = perturb_normal(tuple(n), tuple(grad))
    np.testing.assert_allclose(bumped, _unit(n - grad_h), atol=1e-12)


def test_parallel_directions_give_no_gradient():
    g = surface_gradient((0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (2.0, 0.0, 0.0), 0.3, 0.4)
    assert g == (0.0, 0.0, 0.0)


def test_sphere_normal_matches_the_displaced_sphere():
    """A small bump on a sphere: n' within the dropped curvature term of the truth."""
    R, eps = 1.0, 1e-3

    def height(theta, phi):
        return eps * math.sin(7 * theta) * math.cos(5 * phi)

    def point(theta, phi):
        n = np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi),
                      math.cos(theta)])  # fmt: skip
        return (R + height(theta, phi)) * n, n

    worst, deflection = 0.0, 0.0
    rng = np.random.default_rng(5)
    for theta, phi in rng.uniform([0.4, 0.0], [2.7, 6.2], (40, 2)):
        k = 1e-6
        p, n = point(theta, phi)
        # The exact normal of the displaced surface, by central differences.
        ps = (point(theta + k, phi)[0] - point(theta - k, phi)[0]) / (2 * k)
        pt = (point(theta, phi + k)[0] - point(theta, phi - k)[0]) / (2 * k)
        exact = _unit(np.cross(ps, pt))
        # The surface gradient from the undisplaced sphere's tangents and dh.
        ct, st_, cp, sp = math.cos(theta), math.sin(theta), math.cos(phi), math.sin(phi)
        sigma_s = R * np.array([ct * cp, ct * sp, -st_])
        sigma_t = R * np.array([-st_ * sp, st_ * cp, 0.0])
        beta_s = (height(theta + k, phi) - height(theta - k, phi)) / (2 * k)
        beta_t = (height(theta, phi + k) - height(theta, phi - k)) / (2 * k)
        g = surface_gradient(tuple(n), tuple(sigma_s), tuple(sigma_t), beta_s, beta_t)
        bumped = np.array(perturb_normal(tuple(n), g))
        worst = max(worst, math.acos(min(1.0, bumped @ exact)))
        deflection = max(deflection, math.acos(min(1.0, n @ exact)))
    assert deflection > 5e-3  # the bump is visible...
    assert worst < 2e-3 * deflection  # ...and the surface gradient follows it


@pytest.mark.parametrize("mode", [HEIGHT_BILINEAR, HEIGHT_BICUBIC])
def test_height_derivatives_are_those_of_the_reconstruction(mode):
    rng = np.random.default_rng(2)
    heights = rng.random((9, 13))
    k = 1e-7
    for u, v in rng.random((50, 2)):
        h, dhdu, dhdv = height_uv(heights, u, v, mode)
        hu = height_uv(heights, u + k, v, mode)[0] - height_uv(heights, u - k, v, mode)[0]
        hv = height_uv(heights, u, v + k, mode)[0] - height_uv(heights, u, v - k, mode)[0]
        assert dhdu == pytest.approx(hu / (2 * k), rel=1e-5, abs=1e-5)
        assert dhdv == pytest.approx(hv / (2 * k), rel=1e-5, abs=1e-5)


def test_bilinear_interpolates_texels_and_bicubic_smooths_them():
    heights = np.zeros((4, 4))
    heights[0, 1] = 1.0  # row 0 = top: texel (i=1, j=3 from the bottom)
    u, v = 1.5 / 4, 3.5 / 4
    assert height_uv(heights, u, v, HEIGHT_BILINEAR)[0] == pytest.approx(1.0)
    # The B-spline's centre weight is (2/3)^2: a smoothing, not interpolating, filter.
    assert height_uv(heights, u, v, HEIGHT_BICUBIC)[0] == pytest.approx(4.0 / 9.0)
    # Both wrap: the texel's copy one period away reads the same.
    assert height_uv(heights, u + 1.0, v - 1.0, HEIGHT_BICUBIC)[0] == pytest.approx(
        4.0 / 9.0
    )


def test_bicubic_derivatives_are_continuous_across_texel_edges():
    rng = np.random.default_rng(3)
    heights = rng.random((8, 8))
    edge = 3.5 / 8  # a texel-centre line, where both reconstructions' cells meet
    for v in rng.random(10):
        left = height_uv(heights, edge - 1e-9, v, HEIGHT_BICUBIC)[1]
        right = height_uv(heights, edge + 1e-9, v, HEIGHT_BICUBIC)[1]
        assert left == pytest.approx(right, abs=1e-5)
    jumps = [
        abs(height_uv(heights, edge - 1e-9, v, HEIGHT_BILINEAR)[1]
            - height_uv(heights, edge + 1e-9, v, HEIGHT_BILINEAR)[1])
        for v in rng.random(10)
    ]  # fmt: skip
    assert max(jumps) > 0.1  # bilinear: piecewise constant derivatives (blocky)


def test_derivative_map_approximates_the_analytic_gradient():
    n = 256
    j, i = np.mgrid[0:n, 0:n]
    u = (i + 0.5) / n
    v = (n - 1 - j + 0.5) / n  # row 0 at the top
    heights = np.sin(2 * np.pi * u) * np.cos(4 * np.pi * v)
    deriv = bake_derivative_map(heights)
    assert deriv.shape == (n, n, 2) and deriv.dtype == np.float32
    rng = np.random.default_rng(4)
    for uu, vv in rng.random((40, 2)):
        dhdu, dhdv = derivative_uv(deriv, uu, vv)
        exact_u = 2 * np.pi * np.cos(2 * np.pi * uu) * np.cos(4 * np.pi * vv)
        exact_v = -4 * np.pi * np.sin(2 * np.pi * uu) * np.sin(4 * np.pi * vv)
        assert dhdu == pytest.approx(exact_u, abs=0.01 * 2 * np.pi)
        assert dhdv == pytest.approx(exact_v, abs=0.01 * 4 * np.pi)


@settings(max_examples=40, deadline=None)
@given(
    angle=st.floats(0.0, 2 * math.pi), su=st.floats(0.2, 5.0), sv=st.floats(0.2, 5.0),
    hu=finite, hv=finite,
)  # fmt: skip
def test_normals_do_not_depend_on_the_uv_parameterisation(angle, su, sv, hu, hv):
    """Rotating and scaling the uvs (and the height with them) leaves n' unchanged."""
    n = (0.0, 0.0, 1.0)
    dpdx, dpdy = (0.7, 0.1, 0.0), (-0.2, 0.9, 0.0)
    duv_dx, duv_dy = np.array([0.3, -0.1]), np.array([0.05, 0.4])
    grad_a = np.array([hu, hv])  # dh/d(u, v) in parameterisation A
    c, s = math.cos(angle), math.sin(angle)
    m = np.array([[c, -s], [s, c]]) @ np.diag([su, sv])  # uv_B = M uv_A
    grad_b = np.linalg.solve(m.T, grad_a)  # h_B(uv_B) = h_A(M^-1 uv_B)
    normals = []
    for g, dx, dy in ((grad_a, duv_dx, duv_dy), (grad_b, m @ duv_dx, m @ duv_dy)):
        beta_s = chain_rule(g[0], g[1], dx[0], dx[1])
        beta_t = chain_rule(g[0], g[1], dy[0], dy[1])
        normals.append(perturb_normal(n, surface_gradient(n, dpdx, dpdy, beta_s, beta_t)))
    np.testing.assert_allclose(normals[0], normals[1], atol=1e-9)


def test_baked_normal_map_shows_the_same_surface_as_the_derivative_map():
    rng = np.random.default_rng(6)
    heights = rng.random((16, 24))
    scale, size = 0.05, (2.0, 1.5)
    normals = bake_normal_map(heights, scale, size)
    deriv = bake_derivative_map(heights)
    h, w = heights.shape
    dpdu, dpdv = (size[0], 0.0, 0.0), (0.0, size[1], 0.0)
    for row, col in rng.integers(0, [h, w], (30, 2)):
        u, v = (col + 0.5) / w, (h - 1 - row + 0.5) / h
        dhdu, dhdv = derivative_uv(deriv, u, v)
        g = surface_gradient((0.0, 0.0, 1.0), dpdu, dpdv, scale * dhdu, scale * dhdv)
        np.testing.assert_allclose(perturb_normal((0.0, 0.0, 1.0), g), normals[row, col],
                                   atol=1e-6)  # fmt: skip


def test_bad_inputs():
    with pytest.raises(ValueError, match="height image"):
        bake_derivative_map(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        bake_normal_map(np.zeros((2, 2)), float("nan"))


def test_quad_derivatives_follow_the_gpu_rules():
    # Values at (x0, y0), (x0 + 1, y0), (x0, y0 + 1), (x0 + 1, y0 + 1) of f = x^2 + 3 y^2.
    f = {(x, y): x * x + 3 * y * y for x in (4, 5) for y in (6, 7)}
    h = (f[4, 6], f[5, 6], f[4, 7], f[5, 7])
    for qx in (0, 1):
        for qy in (0, 1):
            fine = quad_derivatives(*h, qx, qy, QUAD_FINE)
            coarse = quad_derivatives(*h, qx, qy, QUAD_COARSE)
            x, y = 4 + qx, 6 + qy
            # Fine: the asking pixel's own row and column.
            assert fine == (f[5, y] - f[4, y], f[x, 7] - f[x, 6])
            # Coarse: the top row and the left column for all four pixels.
            assert coarse == (f[5, 6] - f[4, 6], f[4, 7] - f[4, 6])


def test_quad_uv_extrapolates_the_neighbours():
    u, v = 0.3, 0.6
    dudx, dvdx, dudy, dvdy = 0.01, 0.002, -0.003, 0.02
    for px, py in ((10, 20), (11, 20), (10, 21), (11, 21)):
        out = quad_uv(u, v, dudx, dvdx, dudy, dvdy, px, py)
        qx, qy = out[8], out[9]
        assert (qx, qy) == (px % 2, py % 2)
        for k in range(4):
            ox, oy = (k & 1) - qx, (k >> 1) - qy
            assert out[2 * k] == pytest.approx(u + ox * dudx + oy * dudy)
            assert out[2 * k + 1] == pytest.approx(v + ox * dvdx + oy * dvdy)
        # The asking pixel's own entry is its own uv.
        k = qx + 2 * qy
        assert (out[2 * k], out[2 * k + 1]) == pytest.approx((u, v))
