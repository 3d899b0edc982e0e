"""Point light: inverse-square radiance, delta pdf, validation."""

from __future__ import annotations

import numpy as np
import pytest

from luxel.errors import LuxelError
from luxel.kernel.scene_data import empty_geometry
from luxel.lights import PointLight


def test_point_inverse_square(lk):
    pos = np.array([1.0, 4.0, -2.0])
    scene = lk.make_scene(
        [PointLight(tuple(pos), (2.0, 4.0, 6.0), scale=0.5)], empty_geometry(), n_shapes=0
    )
    rng = np.random.default_rng(1)
    for p in rng.normal(size=(10, 3)) * 3.0:
        wi, Li, pdf, dist, delta = lk.sample_many(scene, 0, p, rng.random((1, 2)))
        d = np.linalg.norm(pos - p)
        np.testing.assert_allclose(wi[0], (pos - p) / d, rtol=1e-12)
        np.testing.assert_allclose(Li[0], np.array([1.0, 2.0, 3.0]) / d**2, rtol=1e-12)
        assert pdf[0] == 1.0 and delta[0] and dist[0] == pytest.approx(d)
    _, Li, pdf, _, _ = lk.sample_many(scene, 0, pos, rng.random((1, 2)))
    assert pdf[0] == 0.0 and np.all(Li == 0.0)


def test_point_is_never_hit(lk):
    scene = lk.make_scene([PointLight((0.0, 0.0, 0.0))], empty_geometry(), n_shapes=0)
    one = np.ones(1)
    p = lk.area_pdf_many(
        scene,
        0,
        np.zeros(3),
        np.array([[0.0, 0.0, 1.0]]),
        one,
        np.array([[0.0, 0.0, -1.0]]),
    )
    assert p[0] == 0.0
    assert lk.area_Le(scene, 0, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, 1.0])) == (
        0.0,
        0.0,
        0.0,
    )


@pytest.mark.parametrize(
    "kwargs",
    [
        {"position": (0.0, np.nan, 0.0)},
        {"position": (0.0, 1.0)},
        {"position": (0, 0, 0), "intensity": (-1.0, 0.0, 0.0)},
        {"position": (0, 0, 0), "scale": "bright"},
    ],
)
def test_validation(kwargs):
    with pytest.raises(LuxelError):
        PointLight(**kwargs)
