"""Smooth dielectric: lobe probabilities, path weights, energy balance, validation."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest
from scipy import stats

from luxel.errors import LuxelError
from luxel.materials import MAT_DIELECTRIC, Dielectric, Diffuse, bsdf_eta, make_bsdf
from luxel.materials.dielectric import IOR_TABLE, LAYOUT, dielectric_sample
from luxel.materials.fresnel import fresnel_dielectric

# theta > 90: leaving the glass; 60 and 80 deg from inside are past the critical angle.
ANGLES = [0.0, 30.0, 60.0, 85.0, 120.0, 140.0, 160.0, 180.0]


def lobes(m, wo):
    """(wi, f, pdf) of the reflected (uc = 0) and the refracted (uc -> 1) sample."""
    out = []
    for uc in (0.0, 1.0 - 1e-12):
        p = m.params()
        wi, f, pdf, delta = dielectric_sample(p, tuple(wo), uc, 0.5, 0.5)
        assert delta
        out.append((np.array(wi), np.array(f), pdf))
    return out


@pytest.mark.parametrize("theta", ANGLES)
def test_reflect_plus_transmit_is_one_without_radiance_scaling(bk, theta):
    m = Dielectric(int_ior=1.5, ext_ior=1.0)
    wo = bk.direction(theta)
    (wr, fr, pr), (wt, ft, pt) = lobes(m, wo)
    F = fresnel_dielectric(wo[2], 1.5)
    etap = 1.5 if wo[2] > 0 else 1.0 / 1.5
    # Energy: R + T, with T undone of the 1 / eta'^2 radiance scaling, sums to 1.
    total = fr * abs(wr[2])
    if F < 1.0:
        total = total + ft * abs(wt[2]) * etap**2
        assert pt == pytest.approx(1.0 - F, rel=1e-12)
    np.testing.assert_allclose(total, 1.0, rtol=1e-12)
    assert pr == pytest.approx(F, rel=1e-12)


@pytest.mark.parametrize("theta", ANGLES)
def test_path_weights_and_directions(bk, theta):
    m = Dielectric(
        int_ior=1.5,
        ext_ior=1.0,
        specular_reflectance=(0.9, 0.8, 0.7),
        specular_transmittance=(0.3, 0.6, 0.9),
    )
    wo = bk.direction(theta)
    wi, f, pdf, delta = bk.sample(m, wo, 400, seed=9)
    assert delta.all() and np.all(pdf > 0.0)
    reflected = wi[:, 2] * wo[2] > 0.0
    weight = f * np.abs(wi[:, 2:3]) / pdf[:, None]
    np.testing.assert_allclose(
        weight[reflected], np.tile((0.9, 0.8, 0.7), (reflected.sum(), 1))
    )
    np.testing.assert_allclose(
        wi[reflected], np.tile([-wo[0], -wo[1], wo[2]], (reflected.sum(), 1))
    )
    # Radiance scaling: divided by eta^2 entering the glass, multiplied leaving it.
    etap = 1.5 if wo[2] > 0 else 1.0 / 1.5
    t = ~reflected
    expected = np.array([0.3, 0.6, 0.9]) / etap**2
    np.testing.assert_allclose(weight[t], np.tile(expected, (t.sum(), 1)), rtol=1e-12)
    # Snell's law on the refracted directions.
    n_o, n_i = (1.0, 1.5) if wo[2] > 0 else (1.5, 1.0)
    sin_o = math.hypot(wo[0], wo[1])
    np.testing.assert_allclose(
        n_i * np.hypot(wi[t, 0], wi[t, 1]), n_o * sin_o, atol=1e-12
    )


@pytest.mark.parametrize("theta", [0.0, 45.0, 80.0, 150.0])
def test_reflection_frequency_is_fresnel(bk, theta):
    m = Dielectric(int_ior=1.7)
    wo = bk.direction(theta)
    n = 20_000
    wi, _, pdf, _ = bk.sample(m, wo, n, seed=int(theta))
    k = int(np.sum(wi[:, 2] * wo[2] > 0.0))
    F = fresnel_dielectric(wo[2], 1.7)
    np.testing.assert_allclose(pdf[wi[:, 2] * wo[2] > 0.0], F, rtol=1e-12)
    assert stats.binomtest(k, n, F).pvalue > 1e-3


def test_index_matched_interface_transmits_straight_through(bk):
    m = Dielectric(int_ior=1.33, ext_ior=1.33)
    wo = bk.direction(50.0)
    wi, f, pdf, _ = bk.sample(m, wo, 10, seed=0)
    np.testing.assert_allclose(wi, np.tile(-wo, (10, 1)), atol=1e-15)
    np.testing.assert_allclose(f * np.abs(wi[:, 2:3]) / pdf[:, None], 1.0, rtol=1e-12)


def test_eval_and_pdf_are_zero(bk):
    m = Dielectric()
    wo = bk.direction(30.0)
    wi = bk.uniform_sphere(50, np.random.default_rng(0))
    assert np.all(bk.evaluate(m, wo, wi) == 0.0)
    assert np.all(bk.density(m, wo, wi) == 0.0)


def test_dataclass():
    m = Dielectric(int_ior="BK7", ext_ior="water", specular_transmittance=0.5)
    assert m.tag == MAT_DIELECTRIC
    assert m.int_ior == IOR_TABLE["bk7"] and m.ext_ior == IOR_TABLE["water"]
    row = m.params()
    np.testing.assert_array_equal(row[0:6], [0.5, 0.5, 0.5, 1.0, 1.0, 1.0])
    assert row[6:9].tolist() == [1.5046, 1.333, pytest.approx(1.5046 / 1.333)]
    for bad in (0.0, -1.5, float("inf")):
        with pytest.raises(LuxelError, match="int_ior"):
            Dielectric(int_ior=bad)
    with pytest.raises(LuxelError, match="unknown IOR name 'glas'"):
        Dielectric(ext_ior="glas")
    with pytest.raises(LuxelError, match="specular_reflectance"):
        Dielectric(specular_reflectance=2.0)


@pytest.mark.parametrize("theta", ANGLES)
def test_eta_is_the_relative_ior_crossed(theta):
    # bsdf_eta is eta' of the sampled refraction (IOR on wi's side over wo's), 1 for a
    # reflection: the factor by which the path weight's 1 / eta'^2 is undone for roulette.
    m = Dielectric(int_ior=1.5, ext_ior=1.0)
    bsdf = make_bsdf(m)
    wo = (math.sin(math.radians(theta)), 0.0, math.cos(math.radians(theta)))
    (wr, _, _), (wt, _, _) = lobes(m, wo)
    assert bsdf_eta(bsdf, wo, tuple(wr)) == 1.0
    if wt[2] * wo[2] < 0.0:  # refracted: not past the critical angle
        etap = 1.5 if wo[2] > 0 else 1 / 1.5
        assert bsdf_eta(bsdf, wo, tuple(wt)) == pytest.approx(etap)
        assert _eta_jit(bsdf, wo, tuple(wt)) == bsdf_eta(bsdf, wo, tuple(wt))


def test_materials_that_do_not_refract_have_eta_one():
    bsdf = make_bsdf(Diffuse())
    assert bsdf_eta(bsdf, (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)) == 1.0
    assert _eta_jit(bsdf, (0.0, 0.0, 1.0), (0.0, 0.0, -1.0)) == 1.0


@numba.njit
def _eta_jit(bsdf, wo, wi):
    return bsdf_eta(bsdf, wo, wi)


# ---- rough interface (Walter et al. 2007) ---------------------------------------------

ROUGH = [
    Dielectric(alpha=0.3),
    Dielectric(alpha=0.1, int_ior=1.33),
    Dielectric(alpha_x=0.4, alpha_y=0.1, distribution="ggx"),
    Dielectric(alpha=0.25, distribution="beckmann"),
]


@pytest.mark.parametrize(
    "m", ROUGH, ids=lambda m: f"{m.distribution}-{m.alpha_x}-{m.alpha_y}"
)
def test_rough_passes_the_registry_checks(bk, m):
    # Furnace (<= 1), sample/eval/pdf consistency, chi-square over the whole sphere,
    # two albedo estimates, reciprocity with the radiance scaling of refraction.
    assert not m.smooth
    bk.check_material(m, n=60_000)


@pytest.mark.parametrize("m", ROUGH[:2], ids=["ggx", "ggx-water"])
@pytest.mark.parametrize("theta", [120.0, 150.0])
def test_rough_from_inside_chi_square_and_energy(bk, m, theta):
    # From inside the glass: transmission out, total internal reflection beyond ~42 deg.
    wo = bk.direction(theta)
    assert bk.chi2_pvalue(m, wo, n_samples=60_000) > bk.P_MIN
    bk.assert_sample_consistent(m, wo)
    wi, f, pdf, _ = bk.sample(m, wo, 60_000, seed=3)
    ok = pdf > 0
    w = f[ok] * np.abs(wi[ok, 2:3]) / pdf[ok, None]
    out = wi[ok, 2] > 0  # refracted to the outside: undo 1 / eta'^2 (eta' = 1 / eta)
    w[out] /= m.eta**2
    assert w.sum(axis=0)[0] / len(wi) <= 1.0 + 1e-2


def test_rough_energy_approaches_the_smooth_interface(bk):
    # Narrow lobes lose almost nothing to single scattering: R + T (radiance scaling
    # undone) within 1 % of 1 at alpha 0.01, and less energy as alpha grows.
    wo = bk.direction(30.0)
    kept = []
    for alpha in (0.01, 0.3, 0.8):
        m = Dielectric(alpha=alpha)
        wi, f, pdf, _ = bk.sample(m, wo, 100_000, seed=5)
        ok = pdf > 0
        w = f[ok, 0] * np.abs(wi[ok, 2]) / pdf[ok]
        w[wi[ok, 2] < 0] *= m.eta**2
        kept.append(w.sum() / len(wi))
    assert kept[0] == pytest.approx(1.0, abs=0.01)
    assert kept[0] > kept[1] > kept[2] > 0.8


def test_rough_reflection_fraction_is_fresnel_at_normal_incidence(bk):
    # At small alpha and normal incidence, the reflected share of samples tends to
    # F(0) = ((eta - 1) / (eta + 1))^2 = 0.04.
    m = Dielectric(alpha=0.02)
    wi, _, pdf, _ = bk.sample(m, bk.direction(0.0), 200_000, seed=8)
    frac = np.mean(wi[pdf > 0, 2] > 0)
    assert frac == pytest.approx(0.04, abs=0.003)


def test_rough_parameters_are_checked():
    with pytest.raises(LuxelError, match="distribution"):
        Dielectric(alpha=0.1, distribution="phong")
    with pytest.raises(LuxelError, match="alpha"):
        Dielectric(alpha=-0.1)
    assert Dielectric(alpha=1e-4).smooth and not Dielectric(alpha_x=0.2).smooth
    row = Dielectric(alpha_x=0.2, alpha_y=0.0).params()
    assert row[LAYOUT.offset("alpha_y")] > 0.0  # a rough lobe's thin axis is widened


def test_rough_with_mitsubas_separable_masking(bk):
    bk.check_material(Dielectric(alpha=0.3, distribution="beckmann", masking="separable"),
                      n=60_000)  # fmt: skip
    with pytest.raises(LuxelError, match="masking"):
        Dielectric(alpha=0.3, masking="uncorrelated")
