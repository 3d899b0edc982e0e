"""``thin_dielectric``: mirror and straight-through lobes with the inner reflections
summed (R = 2F / (1 + F)), tints, no refraction."""

from __future__ import annotations

import math

import numpy as np
import pytest

from luxel.errors import LuxelError
from luxel.materials import ThinDielectric, bsdf_eta, bsdf_is_delta, make_bsdf
from luxel.materials.fresnel import fresnel_dielectric


def _reflectance_by_series(cos_theta: float, eta: float, bounces: int = 200) -> float:
    # Light reflected after 0, 2, 4, ... passes through the slab: F + T^2 F (1 + F^2 +
    # F^4 + ...), summed term by term (independently of the closed form).
    F = fresnel_dielectric(cos_theta, eta)
    T = 1.0 - F
    return F + sum(T * T * F ** (2 * k + 1) for k in range(bounces))


@pytest.mark.parametrize("theta", [0.0, 30.0, 60.0, 85.0, 150.0])
def test_lobes_and_probabilities(bk, theta):
    m = ThinDielectric(int_ior=1.5, specular_transmittance=(0.9, 0.5, 0.2))
    wo = bk.direction(theta)
    wi, f, pdf, delta = bk.sample(m, wo, 20_000, seed=4)
    assert delta.all() and (pdf > 0).all()
    reflected = np.isclose(wi, [-wo[0], -wo[1], wo[2]]).all(axis=1)
    through = np.isclose(wi, -wo).all(axis=1)
    assert (reflected | through).all()
    R = _reflectance_by_series(abs(wo[2]), 1.5)
    assert reflected.mean() == pytest.approx(R, abs=0.012)
    np.testing.assert_allclose(pdf[reflected], R, rtol=1e-12)
    # Path weights: the tints.
    weight = f * np.abs(wi[:, 2:3]) / pdf[:, None]
    np.testing.assert_allclose(weight[reflected], 1.0, rtol=1e-12)
    tint = np.broadcast_to([0.9, 0.5, 0.2], weight[through].shape)
    np.testing.assert_allclose(weight[through], tint, rtol=1e-12)


def test_nothing_is_refracted():
    bsdf = make_bsdf(ThinDielectric())
    assert bsdf_is_delta(bsdf)
    assert bsdf_eta(bsdf, (0.0, 0.6, 0.8), (0.0, -0.6, -0.8)) == 1.0


def test_reflectance_at_normal_incidence():
    # F(0) = 0.04 for eta 1.5: R = 0.08 / 1.04.
    assert _reflectance_by_series(1.0, 1.5) == pytest.approx(0.08 / 1.04, rel=1e-12)
    assert math.isclose(ThinDielectric(int_ior="bk7", ext_ior=1.0).eta, 1.5046)
    with pytest.raises(LuxelError, match="IOR"):
        ThinDielectric(int_ior="unobtainium")
