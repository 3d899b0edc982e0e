"""Smooth dielectric: lobe probabilities, path weights, energy balance, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from luxel.errors import LuxelError
from luxel.materials import MAT_DIELECTRIC, Dielectric
from luxel.materials.dielectric import IOR_TABLE, dielectric_sample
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
