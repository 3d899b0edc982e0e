"""Microfacet helpers: normalisation of D and of the sampling pdfs, Smith's Lambda."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from scipy import integrate

from luxel.materials.microfacet import (
    BECKMANN,
    CORRELATED,
    GGX,
    SEPARABLE,
    beckmann_d,
    beckmann_lambda,
    beckmann_sample,
    ggx_d,
    ggx_g1,
    ggx_g2,
    ggx_lambda,
    ggx_sample_visible,
    ggx_visible_pdf,
    mf_g,
    mf_g2,
    mf_pdf,
)

ALPHAS = [(0.05, 0.05), (0.3, 0.3), (1.0, 1.0), (0.1, 0.5), (0.8, 0.2)]


def _sphere(theta, phi):
    s = math.sin(theta)
    return (s * math.cos(phi), s * math.sin(phi), math.cos(theta))


@pytest.mark.parametrize(("ax", "ay"), ALPHAS)
def test_d_projected_area_is_one(ax, ay):
    def integrand(theta, phi):
        h = _sphere(theta, phi)
        return ggx_d(h, ax, ay) * h[2] * math.sin(theta)

    value, _ = integrate.nquad(
        integrand,
        [[0.0, math.pi / 2], [0.0, 2.0 * math.pi]],
        opts=[{"points": [min(ax, ay), max(ax, ay)], "limit": 200}, {"limit": 200}],
    )
    assert value == pytest.approx(1.0, abs=2e-6)


@pytest.mark.parametrize(("ax", "ay"), ALPHAS)
@pytest.mark.parametrize("theta_o", [0.0, 50.0, 85.0])
def test_visible_normal_density_is_normalised(ax, ay, theta_o):
    t = math.radians(theta_o)
    wo = (math.sin(t) * math.cos(0.7), math.sin(t) * math.sin(0.7), math.cos(t))

    def integrand(theta, phi):
        return ggx_visible_pdf(wo, _sphere(theta, phi), ax, ay) * math.sin(theta)

    value, _ = integrate.nquad(
        integrand,
        [[0.0, math.pi / 2], [0.0, 2.0 * math.pi]],
        opts=[{"points": [min(ax, ay), max(ax, ay)], "limit": 200}, {"limit": 200}],
    )
    # int D_wo(h) dh = 1 is the projected-area identity of Heitz 2014.
    assert value == pytest.approx(1.0, abs=2e-5)


def test_smith_closed_forms():
    for alpha in (0.05, 0.4, 1.3):
        for theta in np.linspace(0.0, math.radians(89.0), 12):
            w = _sphere(theta, 1.1)
            tan2 = math.tan(theta) ** 2
            # Walter et al. 2007, eq. 34: G1 = 2 / (1 + sqrt(1 + alpha^2 tan^2 theta)).
            g1 = 2.0 / (1.0 + math.sqrt(1.0 + alpha * alpha * tan2))
            assert ggx_g1(w, alpha, alpha) == pytest.approx(g1, rel=1e-12)
            wi = _sphere(math.radians(30.0), -0.4)
            assert ggx_g2(w, wi, alpha, alpha) == pytest.approx(
                1.0 / (1.0 + ggx_lambda(w, alpha, alpha) + ggx_lambda(wi, alpha, alpha))
            )
            assert ggx_g2(w, wi, alpha, alpha) <= min(ggx_g1(w, alpha, alpha), 1.0)
    # Anisotropic Lambda only sees the projected alpha in the direction's azimuth.
    w = _sphere(0.9, 0.0)
    assert ggx_lambda(w, 0.2, 0.9) == pytest.approx(ggx_lambda(w, 0.2, 0.2), rel=1e-12)


@numba.njit
def _sample_normals(wo, ax, ay, u):
    out = np.empty((u.shape[0], 3))
    for i in range(u.shape[0]):
        h = ggx_sample_visible((wo[0], wo[1], wo[2]), ax, ay, u[i, 0], u[i, 1])
        out[i, 0] = h[0]
        out[i, 1] = h[1]
        out[i, 2] = h[2]
    return out


@pytest.mark.parametrize(("ax", "ay"), ALPHAS)
@pytest.mark.parametrize("theta_o", [0.0, 60.0, 89.0])
def test_visible_normals_are_visible_unit_normals(ax, ay, theta_o):
    """Their distribution is checked end to end by the conductor's chi-square tests."""
    wo = np.array(_sphere(math.radians(theta_o), 0.3))
    u = np.random.default_rng(0).random((20_000, 2))
    h = _sample_normals(wo, ax, ay, u)
    np.testing.assert_allclose(np.linalg.norm(h, axis=1), 1.0, rtol=1e-12)
    assert np.all(h[:, 2] >= 0.0)
    assert np.all(h @ wo >= -1e-12)


# ---- Beckmann ------------------------------------------------------------------------


def _hemisphere_integral(integrand, ax, ay, tol=1e-9):
    value, _ = integrate.nquad(
        integrand,
        [[0.0, math.pi / 2], [0.0, 2.0 * math.pi]],
        opts=[
            {"points": [min(ax, ay), max(ax, ay)], "limit": 200, "epsabs": tol},
            {"limit": 200, "epsabs": tol},
        ],
    )
    return value


@pytest.mark.parametrize(("ax", "ay"), ALPHAS)
def test_beckmann_d_projected_area_is_one(ax, ay):
    def integrand(theta, phi):
        h = _sphere(theta, phi)
        return beckmann_d(h, ax, ay) * h[2] * math.sin(theta)

    assert _hemisphere_integral(integrand, ax, ay) == pytest.approx(1.0, abs=2e-6)


@pytest.mark.parametrize(("ax", "ay"), ALPHAS)
@pytest.mark.parametrize("theta_o", [0.0, 50.0, 85.0])
def test_beckmann_lambda_matches_its_distribution(ax, ay, theta_o):
    """The projected-area identity int G1(wo) max(0, wo.h) D(h) dh = cos theta_o.

    Heitz 2014, eq. 18: it holds only when Lambda is the Smith Lambda *of this D*, so it
    checks the erf closed form against the distribution independently.
    """
    t = math.radians(theta_o)
    wo = (math.sin(t) * math.cos(0.7), math.sin(t) * math.sin(0.7), math.cos(t))
    g1 = 1.0 / (1.0 + beckmann_lambda(wo, ax, ay))

    def integrand(theta, phi):
        h = _sphere(theta, phi)
        woh = max(0.0, wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2])
        return g1 * woh * beckmann_d(h, ax, ay) * math.sin(theta)

    assert _hemisphere_integral(integrand, ax, ay) == pytest.approx(wo[2], abs=2e-6)


def test_beckmann_lambda_closed_form_and_limits():
    # Walter et al. 2007, eq. 27 with erf, for an isotropic width.
    for alpha in (0.05, 0.4, 1.3):
        for theta in np.linspace(0.01, math.radians(89.0), 12):
            a = 1.0 / (alpha * math.tan(theta))
            ref = 0.5 * (math.erf(a) - 1.0) + math.exp(-a * a) / (
                2 * a * math.sqrt(math.pi)
            )
            w = _sphere(theta, 2.0)
            assert beckmann_lambda(w, alpha, alpha) == pytest.approx(ref, abs=1e-13)
    assert beckmann_lambda((0.0, 0.0, 1.0), 0.3, 0.3) == 0.0
    assert beckmann_lambda((1.0, 0.0, 0.0), 0.3, 0.3) == math.inf
    # Anisotropic Lambda only sees the projected alpha in the direction's azimuth.
    w = _sphere(0.9, math.pi / 2)
    assert beckmann_lambda(w, 0.2, 0.9) == pytest.approx(
        beckmann_lambda(w, 0.9, 0.9), rel=1e-12
    )
    # Near the normal erf(a) - 1 cancels to noise; the erfc form keeps Lambda's tiny
    # value (its asymptotic series exp(-a^2) / (4 a^3 sqrt(pi))) to a few digits.
    w = _sphere(math.radians(12.0), 0.0)
    a = 1.0 / (0.3 * math.tan(math.radians(12.0)))
    asymptotic = math.exp(-a * a) / (4.0 * a**3 * math.sqrt(math.pi))  # erfc series
    assert beckmann_lambda(w, 0.3, 0.3) == pytest.approx(asymptotic, rel=0.02)


def test_g2_dispatch():
    wo, wi = _sphere(0.8, 0.1), _sphere(0.4, 2.9)
    assert mf_g2(GGX, wo, wi, 0.3, 0.3) == ggx_g2(wo, wi, 0.3, 0.3)
    lam = beckmann_lambda(wo, 0.3, 0.3) + beckmann_lambda(wi, 0.3, 0.3)
    assert mf_g2(BECKMANN, wo, wi, 0.3, 0.3) == pytest.approx(1.0 / (1.0 + lam))


@numba.njit
def _beckmann_normals(ax, ay, u):
    out = np.empty((u.shape[0], 3))
    for i in range(u.shape[0]):
        h = beckmann_sample(ax, ay, u[i, 0], u[i, 1])
        out[i, 0] = h[0]
        out[i, 1] = h[1]
        out[i, 2] = h[2]
    return out


@pytest.mark.parametrize(("ax", "ay"), ALPHAS)
def test_beckmann_sampling_follows_d_cos(ax, ay):
    """Histogram of sampled normals in (cos theta_h, phi) against D(h) cos theta_h."""
    from scipy import stats

    n = 200_000
    h = _beckmann_normals(ax, ay, np.random.default_rng(2).random((n, 2)))
    np.testing.assert_allclose(np.linalg.norm(h, axis=1), 1.0, rtol=1e-12)
    assert np.all(h[:, 2] > 0.0)
    # Bins in (cos theta_h, phi), the expected counts by quadrature of D cos.
    wo = (0.0, 0.0, 1.0)
    c_edges = np.quantile(h[:, 2], np.linspace(0.0, 1.0, 11))
    c_edges[0], c_edges[-1] = 0.0, 1.0
    p_edges = np.linspace(0.0, 2.0 * math.pi, 9)
    obs, _, _ = np.histogram2d(
        h[:, 2], np.mod(np.arctan2(h[:, 1], h[:, 0]), 2 * math.pi), (c_edges, p_edges)
    )
    exp = np.empty_like(obs)
    for i in range(10):
        for j in range(8):
            exp[i, j] = (
                n
                * integrate.dblquad(
                    lambda t, p: (
                        mf_pdf(BECKMANN, wo, _sphere(t, p), ax, ay) * math.sin(t)
                    ),
                    p_edges[j],
                    p_edges[j + 1],
                    math.acos(c_edges[i + 1]),
                    math.acos(c_edges[i]),
                    epsabs=1e-10,
                )[0]
            )
    assert exp.sum() == pytest.approx(n, rel=1e-6)
    assert stats.chisquare(obs.ravel(), exp.ravel() * n / exp.sum()).pvalue > 1e-3


def test_beckmann_pdf_rejects_normals_facing_away():
    wo = _sphere(1.2, 0.0)
    h = _sphere(0.6, math.pi)  # wo.h < 0
    assert wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2] < 0.0
    assert mf_pdf(BECKMANN, wo, h, 0.5, 0.5) == 0.0
    assert mf_pdf(GGX, wo, h, 0.5, 0.5) == 0.0


@pytest.mark.parametrize("dist", [GGX, BECKMANN])
def test_separable_masking_is_the_product_and_below_the_correlated(dist):
    # G1(wo) G1(wi) <= 1 / (1 + L(wo) + L(wi)) since (1 + a)(1 + b) >= 1 + a + b
    # (Heitz 2014, section 6); equal where one direction is unmasked.
    rng = np.random.default_rng(3)
    for _ in range(50):
        wo, wi = (tuple(v / np.linalg.norm(v)) for v in np.abs(rng.normal(size=(2, 3))))
        sep = mf_g(dist, SEPARABLE, wo, wi, 0.3, 0.2)
        cor = mf_g(dist, CORRELATED, wo, wi, 0.3, 0.2)
        assert sep <= cor + 1e-15
        g1 = mf_g(dist, SEPARABLE, wo, (0.0, 0.0, 1.0), 0.3, 0.2)
        assert g1 == pytest.approx(mf_g(dist, CORRELATED, wo, (0.0, 0.0, 1.0), 0.3, 0.2))
