"""``plastic`` (Mitsuba 3's smooth plastic): albedo F + (1 - F) rho, F_dr against its
closed forms, the nonlinear variant, the coat lobe."""

from __future__ import annotations

import math

import numpy as np
import pytest

from luxel.materials import Plastic
from luxel.materials.fresnel import fresnel_dielectric
from luxel.materials.plastic import diffuse_fresnel_reflectance


def test_diffuse_fresnel_reflectance():
    # Exact at eta = 1 (no interface); the reciprocity identity between the two sides,
    # 1 - F_dr(eta) = eta^2 (1 - F_dr(1 / eta)); and d'Eon & Irving's (2011) fit, good
    # to 0.1 % for eta in 1 ... 2, at 1.5.
    assert diffuse_fresnel_reflectance(1.0) == pytest.approx(0.0, abs=1e-12)
    for eta in (1.2, 1.5, 2.4):
        lhs = 1.0 - diffuse_fresnel_reflectance(eta)
        rhs = eta**2 * (1.0 - diffuse_fresnel_reflectance(1.0 / eta))
        assert lhs == pytest.approx(rhs, rel=1e-6)
    x = 1.0 / 1.5
    fit = 0.919317 - 3.4793 * x + 6.75335 * x**2 - 7.80989 * x**3 + 4.98554 * x**4
    fit -= 1.36881 * x**5
    assert diffuse_fresnel_reflectance(1.5) == pytest.approx(fit, rel=2e-3)


@pytest.mark.parametrize("theta", [0.0, 45.0, 80.0])
@pytest.mark.parametrize("nonlinear", [False, True])
def test_albedo_is_coat_plus_base(bk, theta, nonlinear):
    rho = np.array([0.8, 0.4, 0.1])
    m = Plastic(diffuse_reflectance=tuple(rho), int_ior=1.5, nonlinear=nonlinear)
    wo = bk.direction(theta)
    mean, err = bk.albedo_sampled(m, wo, 200_000, seed=3)
    F = fresnel_dielectric(math.cos(math.radians(theta)), 1.5)
    fdr = diffuse_fresnel_reflectance(1 / 1.5)
    # Linear: exactly rho under the coat; nonlinear: rho (1 - F_dr) / (1 - rho F_dr).
    base = rho * (1 - fdr) / (1 - rho * fdr) if nonlinear else rho
    np.testing.assert_allclose(mean, F + (1 - F) * base, atol=5 * err.max() + 1e-4)


def test_coat_lobe_and_sampling_weight(bk):
    m = Plastic(diffuse_reflectance=0.25, specular_reflectance=(1.0, 0.5, 0.25))
    wo = bk.direction(60.0)
    wi, f, pdf, delta = bk.sample(m, wo, 50_000, seed=9)
    F = fresnel_dielectric(0.5, 1.49)
    w = np.mean([1.0, 0.5, 0.25]) / (0.25 + np.mean([1.0, 0.5, 0.25]))
    ps = F * w / (F * w + (1 - F) * (1 - w))
    assert delta.mean() == pytest.approx(ps, abs=0.01)
    np.testing.assert_allclose(wi[delta], np.broadcast_to([-wo[0], -wo[1], wo[2]],
                                                          wi[delta].shape))  # fmt: skip
    weight = f[delta] * np.abs(wi[delta, 2:3]) / pdf[delta, None]
    expect = np.broadcast_to(np.array([1.0, 0.5, 0.25]) * F / ps, weight.shape)
    np.testing.assert_allclose(weight, expect)
