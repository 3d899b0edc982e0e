"""``diffuse_transmission``: Lambert on both sides, the side chosen by the largest
channels, energy R + T, validated parameters."""

from __future__ import annotations

import numpy as np
import pytest

from luxel.errors import LuxelError
from luxel.materials import DiffuseTransmission


@pytest.mark.parametrize("theta", [10.0, 60.0, 130.0])
def test_albedo_of_each_side(bk, theta):
    m = DiffuseTransmission(reflectance=(0.3, 0.2, 0.1), transmittance=(0.6, 0.5, 0.2))
    wo = bk.direction(theta)
    wi, f, pdf, _ = bk.sample(m, wo, 50_000, seed=2)
    w = f * np.abs(wi[:, 2:3]) / pdf[:, None]
    same = wi[:, 2] * wo[2] > 0
    # Side probabilities: max(R) / (max(R) + max(T)) = 0.3 / 0.9.
    assert same.mean() == pytest.approx(1 / 3, abs=0.01)
    n = len(wi)
    np.testing.assert_allclose(w[same].sum(axis=0) / n, [0.3, 0.2, 0.1], rtol=0.03)
    np.testing.assert_allclose(w[~same].sum(axis=0) / n, [0.6, 0.5, 0.2], rtol=0.03)


def test_each_lobe_is_lambertian(bk):
    m = DiffuseTransmission(reflectance=0.2, transmittance=0.7)
    wo = bk.direction(40.0)
    up = bk.direction(70.0, 200.0)
    down = -bk.direction(20.0, 10.0)
    np.testing.assert_allclose(bk.evaluate(m, wo, up[None])[0], 0.2 / np.pi)
    np.testing.assert_allclose(bk.evaluate(m, wo, down[None])[0], 0.7 / np.pi)


def test_each_albedo_is_at_most_one_but_not_their_sum():
    # As pbrt-v4, which clamps each to [0, 1]: its scenes render as there.
    with pytest.raises(LuxelError, match="reflectance"):
        DiffuseTransmission(reflectance=1.2)
    assert DiffuseTransmission(reflectance=0.6, transmittance=0.5).transmittance[0] == 0.5
