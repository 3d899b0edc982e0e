"""``integrators.bounce.roulette``: unbiased (the expected surviving throughput is the
throughput), pbrt-v4/Mitsuba survival probabilities, refractions undone."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from luxel.integrators.bounce import roulette


@numba.njit
def _mean_after_roulette(beta, eta_scale, n):
    total = np.zeros(3)
    alive = 0
    for i in range(n):
        survives, b = roulette(beta, eta_scale, (i + 0.5) / n)  # stratified u
        if survives:
            alive += 1
            total[0] += b[0]
            total[1] += b[1]
            total[2] += b[2]
    return total / n, alive / n


@pytest.mark.parametrize(
    ("beta", "eta_scale", "survival"),
    [
        ((0.5, 0.2, 0.1), 1.0, 0.5),
        ((2.0, 3.0, 1.0), 1.0, 0.95),  # bright paths end 5 % of the time too
        ((0.3, 0.4, 0.44), 2.25, 0.95),  # inside glass: 0.44 * 1.5^2 > 0.95
        ((0.01, 0.0, 0.0), 1.0, 0.01),
        ((0.2, 0.1, 0.1), 1 / 2.25, 0.2 / 2.25),  # came out of a denser medium
    ],
)
def test_unbiased_with_the_survival_probability(beta, eta_scale, survival):
    n = 200_000
    mean, alive = _mean_after_roulette(beta, eta_scale, n)
    assert alive == pytest.approx(survival, abs=2.0 / n)
    np.testing.assert_allclose(mean, beta, rtol=1e-3)


def test_a_path_inside_glass_survives_as_one_outside():
    # Entering glass of IOR 1.5 scales the weight by 1 / 1.5^2 (radiance, pbrt-v4
    # 9.5.2); eta_scale 1.5^2 undoes it, so the survival is the unscaled path's.
    inside = roulette((0.8 / 2.25, 0.8 / 2.25, 0.8 / 2.25), 2.25, 0.5)
    outside = roulette((0.8, 0.8, 0.8), 1.0, 0.5)
    assert inside[0] and outside[0]  # survival 0.8 for both
    assert not roulette((0.8 / 2.25,) * 3, 1.0, 0.5)[0]  # without it: survival 0.36
