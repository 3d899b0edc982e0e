"""Constant environment: uniform sampling, pdf 1/4pi, Le, power."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from luxel.errors import LuxelError
from luxel.kernel.scene_data import empty_geometry
from luxel.lights import ConstantEnvironment, compile_lights


def test_constant_sampling_and_pdf(lk):
    scene = lk.make_scene(
        [ConstantEnvironment((1.0, 0.5, 0.25), scale=4.0)], empty_geometry(), n_shapes=0
    )
    u = np.random.default_rng(1).random((20000, 2))
    wi, Li, pdf, dist, delta = lk.sample_many(scene, 0, np.array([3.0, -1.0, 2.0]), u)
    np.testing.assert_allclose(pdf, 1.0 / (4.0 * np.pi))
    assert np.all(np.isinf(dist)) and not delta.any()
    np.testing.assert_allclose(Li, np.tile([4.0, 2.0, 1.0], (u.shape[0], 1)))
    np.testing.assert_allclose(np.linalg.norm(wi, axis=1), 1.0)
    # Uniform on the sphere: z and the azimuth are both uniform (Archimedes).
    assert stats.kstest((wi[:, 2] + 1.0) / 2.0, "uniform").pvalue > 1e-3
    phi = (np.arctan2(wi[:, 1], wi[:, 0]) + np.pi) / (2 * np.pi)
    assert stats.kstest(phi, "uniform").pvalue > 1e-3
    d = np.random.default_rng(2).normal(size=(50, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    Le, p = lk.env_many(scene, d)
    np.testing.assert_allclose(p, 1.0 / (4.0 * np.pi))
    np.testing.assert_allclose(Le, np.tile([4.0, 2.0, 1.0], (50, 1)))


def test_no_environment(lk):
    scene = lk.make_scene([], empty_geometry(), n_shapes=0)
    Le, p = lk.env_many(scene, np.array([[0.0, 0.0, 1.0]]))
    assert np.all(Le == 0.0) and np.all(p == 0.0)


def test_constant_power():
    fields = compile_lights(
        [ConstantEnvironment((1.0, 1.0, 1.0), 2.0)], empty_geometry(), np.zeros(3), 3.0
    )
    assert fields["light_params"][0, 3] == pytest.approx(np.pi * 4.0 * np.pi * 9.0 * 2.0)


@pytest.mark.parametrize(
    "kwargs", [{"radiance": (1, -1, 1)}, {"radiance": "red"}, {"scale": np.inf}]
)
def test_validation(kwargs):
    with pytest.raises(LuxelError):
        ConstantEnvironment(**kwargs)
