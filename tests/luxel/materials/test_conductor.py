"""Rough conductor: chi-square of its sampling (GGX visible normals, Beckmann D cos),
furnace, reciprocity, metal presets."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate

from luxel.errors import LuxelError
from luxel.materials import MAT_CONDUCTOR, Conductor, bsdf_is_delta, make_bsdf
from luxel.materials.conductor import METALS
from luxel.materials.fresnel import fresnel_conductor
from luxel.materials.microfacet import (
    SMOOTH_ALPHA,
    beckmann_d,
    beckmann_lambda,
    ggx_d,
    ggx_g2,
)

# A conductor that reflects (almost) everything at every angle: F ~ 1.
PERFECT = {"eta": 1e-4, "k": 1e4}


def _ggx_dg(h, wo, wi, alpha):
    """D G2 of GGX (Walter et al. 2007, eq. 33; height-correlated Smith)."""
    return ggx_d(h, alpha, alpha) * ggx_g2(wo, wi, alpha, alpha)


def _beckmann_dg(h, wo, wi, alpha):
    """D G2 of Beckmann (eq. 25, 27), height-correlated."""
    lam = beckmann_lambda(wo, alpha, alpha) + beckmann_lambda(wi, alpha, alpha)
    return beckmann_d(h, alpha, alpha) / (1.0 + lam)


@pytest.mark.parametrize(
    ("dist", "dg", "theta"), [("ggx", _ggx_dg, 40.0), ("beckmann", _beckmann_dg, 55.0)]
)
def test_eval_closed_form(bk, dist, dg, theta):
    m = Conductor(
        material="Au",
        alpha=0.25,
        specular_reflectance=(0.9, 0.8, 1.0),
        distribution=dist,
    )
    rng = np.random.default_rng(1)
    wo = bk.direction(theta)
    wi = bk.uniform_sphere(300, rng)
    f = bk.evaluate(m, wo, wi)
    for w, fw in zip(wi, f, strict=True):
        if w[2] <= 0.0:
            assert np.all(fw == 0.0)
            continue
        h = (wo + w) / np.linalg.norm(wo + w)
        s = dg(tuple(h), tuple(wo), tuple(w), 0.25) / (4.0 * wo[2] * w[2])
        F = [fresnel_conductor(float(h @ wo), m.eta[c], m.k[c]) for c in range(3)]
        np.testing.assert_allclose(
            fw, np.array(m.specular_reflectance) * F * s, rtol=1e-10
        )


CHI2_CASES = [
    (0.05, 0.05, 30.0),
    (0.05, 0.05, 80.0),
    (0.3, 0.3, 0.0),
    (0.3, 0.3, 60.0),
    (0.3, 0.3, 89.0),
    (0.8, 0.8, 45.0),
    (0.8, 0.8, 130.0),
    (0.1, 0.5, 40.0),
    (0.6, 0.15, 75.0),
]


@pytest.mark.parametrize("dist", ["ggx", "beckmann"])
@pytest.mark.parametrize(("ax", "ay", "theta"), CHI2_CASES)
def test_chi2_sampling_matches_pdf(bk, ax, ay, theta, dist):
    m = Conductor(material="Cu", alpha_x=ax, alpha_y=ay, distribution=dist)
    assert bk.chi2_pvalue(m, bk.direction(theta)) > bk.P_MIN


@pytest.mark.parametrize("dist", ["ggx", "beckmann"])
@pytest.mark.parametrize(("ax", "ay", "theta"), CHI2_CASES)
def test_sample_returns_eval_and_pdf(bk, ax, ay, theta, dist):
    bk.assert_sample_consistent(
        Conductor(material="Al", alpha_x=ax, alpha_y=ay, distribution=dist),
        bk.direction(theta),
    )


def test_beckmann_is_tighter_than_ggx_away_from_the_highlight(bk):
    """Same alpha: Beckmann's Gaussian tail is far below GGX's power-law tail."""
    wo = bk.direction(30.0, 0.0)
    far = np.array([[np.sin(np.radians(80.0)), 0.0, np.cos(np.radians(80.0))]])
    ggx = bk.evaluate(Conductor(alpha=0.05), wo, far)
    beck = bk.evaluate(Conductor(alpha=0.05, distribution="beckmann"), wo, far)
    assert np.all(beck < 1e-6 * ggx)


def reference_albedo_at_normal_incidence(alpha: float, dist: str = "ggx") -> float:
    """int D G2 / (4 cos theta_o) dwi for wo = +z and F = 1, by 1D quadrature.

    At normal incidence theta_h = theta_i / 2; isotropic D and Smith Lambda written out
    here (Walter et al. 2007, eq. 33 and 34 for GGX, 25 and 27 for Beckmann;
    height-correlated G2 of Heitz 2014).
    """

    def integrand(theta_i):
        t = theta_i / 2.0
        if dist == "ggx":
            d = 1.0 / (
                math.pi
                * alpha**2
                * math.cos(t) ** 4
                * (1 + math.tan(t) ** 2 / alpha**2) ** 2
            )
            lam = 0.5 * (math.sqrt(1.0 + alpha**2 * math.tan(theta_i) ** 2) - 1.0)
        else:
            d = math.exp(-(math.tan(t) ** 2) / alpha**2) / (
                math.pi * alpha**2 * math.cos(t) ** 4
            )
            a = 1.0 / (alpha * math.tan(theta_i)) if theta_i > 0.0 else math.inf
            lam = (
                0.0
                if a == math.inf
                else 0.5 * (math.erf(a) - 1.0)
                + math.exp(-a * a) / (2.0 * a * math.sqrt(math.pi))
            )
        return 2.0 * math.pi * d / (4.0 * (1.0 + lam)) * math.sin(theta_i)

    value, _ = integrate.quad(
        integrand, 0.0, math.pi / 2, points=[alpha, 2 * alpha], limit=200, epsabs=1e-12
    )
    return value


@pytest.mark.parametrize("dist", ["ggx", "beckmann"])
@pytest.mark.parametrize("alpha", [0.01, 0.1, 0.3, 0.6, 1.0])
def test_white_furnace(bk, alpha, dist):
    m = Conductor(alpha=alpha, distribution=dist, **PERFECT)
    for theta in (0.0, 20.0, 40.0, 60.0, 75.0, 85.0, 89.0, 120.0):
        mean, err = bk.albedo_sampled(m, bk.direction(theta), 100_000, seed=int(theta))
        assert np.all(mean <= 1.0 + 4.0 * err)
        if theta == 0.0:
            # Single scattering loses energy, more with roughness: 0.988 at alpha 0.1,
            # 0.307 at alpha 1.
            ref = reference_albedo_at_normal_incidence(alpha, dist)
            assert np.all(np.abs(mean - ref) < 4.0 * err + 1e-6)


@pytest.mark.parametrize("dist", ["ggx", "beckmann"])
@pytest.mark.parametrize("alpha", [0.3, 0.7])
@pytest.mark.parametrize("theta", [0.0, 50.0, 80.0])
def test_albedo_sampling_agrees_with_uniform_integration(bk, alpha, theta, dist):
    m = Conductor(material="Au", alpha=alpha, distribution=dist)
    wo = bk.direction(theta)
    a, ea = bk.albedo_sampled(m, wo, 100_000, seed=3)
    b, eb = bk.albedo_uniform(m, wo, 400_000, seed=4)
    assert np.all(np.abs(a - b) < 4.0 * np.hypot(ea, eb))


@pytest.mark.parametrize("dist", ["ggx", "beckmann"])
@pytest.mark.parametrize(("ax", "ay"), [(0.2, 0.2), (0.1, 0.6)])
def test_reciprocity(bk, ax, ay, dist):
    rng = np.random.default_rng(5)
    m = Conductor(material="Ag", alpha_x=ax, alpha_y=ay, distribution=dist)
    a = bk.uniform_sphere(200, rng)
    b = bk.uniform_sphere(200, rng)
    for wo, wi in zip(a, b, strict=True):
        np.testing.assert_allclose(
            bk.evaluate(m, wo, wi[None]), bk.evaluate(m, wi, wo[None]), rtol=1e-10
        )


@pytest.mark.parametrize("theta", [0.0, 45.0, 80.0, 135.0])
def test_smooth_conductor_is_a_fresnel_mirror(bk, theta):
    m = Conductor(material="Au", alpha=0.0)
    assert bsdf_is_delta(make_bsdf(m))
    wo = bk.direction(theta)
    wi, f, pdf, delta = bk.sample(m, wo, 10, seed=0)
    assert delta.all()
    np.testing.assert_array_equal(pdf, 1.0)
    np.testing.assert_allclose(wi, np.tile([-wo[0], -wo[1], wo[2]], (10, 1)), atol=1e-15)
    F = [fresnel_conductor(abs(wo[2]), m.eta[c], m.k[c]) for c in range(3)]
    np.testing.assert_allclose(f * np.abs(wi[:, 2:3]), np.tile(F, (10, 1)), rtol=1e-12)
    assert np.all(bk.evaluate(m, wo, wi) == 0.0)


def test_delta_threshold():
    just_rough = Conductor(alpha=SMOOTH_ALPHA)
    assert not bsdf_is_delta(make_bsdf(just_rough))
    smooth = Conductor(alpha_x=0.5 * SMOOTH_ALPHA, alpha_y=0.9 * SMOOTH_ALPHA)
    assert bsdf_is_delta(make_bsdf(smooth))
    aniso = Conductor(alpha_x=0.5 * SMOOTH_ALPHA, alpha_y=0.2)
    assert not bsdf_is_delta(make_bsdf(aniso))


def test_one_zero_axis_of_a_rough_lobe_stays_finite(bk):
    m = Conductor(alpha_x=0.3, alpha_y=0.0)
    assert m.params()[10] > 0.0
    wo = bk.direction(40.0)
    f = bk.evaluate(m, wo, bk.uniform_sphere(100, np.random.default_rng(0)))
    assert np.all(np.isfinite(f))
    bk.assert_sample_consistent(m, wo)


def test_presets_and_overrides():
    for name in ("Au", "Ag", "Cu", "Al"):
        m = Conductor(material=name.lower())
        assert m.material == name
        assert (m.eta, m.k) == METALS[name]
    # Gold reflects red more than blue at normal incidence.
    gold = Conductor(material="Au")
    F = [fresnel_conductor(1.0, gold.eta[c], gold.k[c]) for c in range(3)]
    assert F[0] > F[1] > F[2]
    m = Conductor(material="Au", eta=2.0)
    assert m.eta == (2.0, 2.0, 2.0) and m.k == METALS["Au"][1]


def test_dataclass():
    m = Conductor(eta=(0.2, 0.3, 0.4), k=(3.0, 2.5, 2.0), alpha=0.2, alpha_y=0.4)
    assert m.tag == MAT_CONDUCTOR
    row = m.params()
    assert row.shape == (16,)
    np.testing.assert_array_equal(
        row[0:12], [1, 1, 1, 0.2, 0.3, 0.4, 3.0, 2.5, 2.0, 0.2, 0.4, 0]
    )
    assert Conductor(distribution="beckmann").params()[11] == 1
    with pytest.raises(LuxelError, match="unknown 'distribution' 'phong'"):
        Conductor(distribution="phong")
    with pytest.raises(LuxelError, match="unknown metal 'Unobtainium'"):
        Conductor(material="Unobtainium")
    with pytest.raises(LuxelError, match="'alpha' must be >= 0"):
        Conductor(alpha=-0.1)
    with pytest.raises(LuxelError, match="'eta' must be > 0"):
        Conductor(eta=0.0)
    with pytest.raises(LuxelError, match="'k'"):
        Conductor(k=(1.0, -1.0, 1.0))
    assert math.isfinite(Conductor(alpha=5.0).params()[9])


@pytest.mark.parametrize("distribution", ["ggx", "beckmann"])
def test_separable_masking_passes_the_registry_checks(bk, distribution):
    # Mitsuba 3's masking (G1 G1): furnace, chi-square, consistency, reciprocity.
    bk.check_material(
        Conductor(alpha=0.4, distribution=distribution, masking="separable"), n=60_000
    )


def test_separable_masking_is_darker_at_grazing_angles(bk):
    wo = bk.direction(80.0)
    sep = bk.albedo_sampled(Conductor(alpha=0.5, masking="separable"), wo, 60_000, seed=1)
    cor = bk.albedo_sampled(Conductor(alpha=0.5), wo, 60_000, seed=1)
    assert np.all(sep[0] < cor[0])
