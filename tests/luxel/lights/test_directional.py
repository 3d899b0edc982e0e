"""Directional light: irradiance E cos(theta) on planes, delta pdf, not an environment."""

from __future__ import annotations

import math

import numpy as np
import pytest

from luxel.errors import LuxelError
from luxel.kernel.scene_data import empty_geometry
from luxel.lights import (
    LIGHT_DIRECTIONAL,
    LIGHTS,
    ConstantEnvironment,
    DirectionalLight,
    PointLight,
    SpotLight,
)


def _lum(c):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


def test_registered_with_its_tag(lk):
    assert LIGHTS["directional"].cls is DirectionalLight and LIGHT_DIRECTIONAL == 4
    scene = lk.make_scene([DirectionalLight((0, 0, -1))], empty_geometry(), n_shapes=0)
    assert scene.light_type[0] == LIGHT_DIRECTIONAL


def test_irradiance_on_planes_is_E_cos_theta(lk):
    """Irradiance n.wi * Li / pdf on planes of random normal against E max(0, cos)."""
    rng = np.random.default_rng(7)
    E = np.array([2.0, 4.0, 6.0])
    scale = 0.25
    for _ in range(20):
        travel = rng.normal(size=3) * rng.uniform(0.1, 10.0)  # not unit on purpose
        light = DirectionalLight(tuple(travel), tuple(E), scale=scale)
        scene = lk.make_scene([light], empty_geometry(), n_shapes=0, radius=3.0)
        p = rng.normal(size=3) * 5.0
        wi, Li, pdf, dist, delta = lk.sample_many(scene, 0, p, rng.random((4, 2)))
        to_light = -travel / np.linalg.norm(travel)
        for k in range(4):  # independent of the point and the random numbers
            np.testing.assert_allclose(wi[k], to_light, rtol=0, atol=1e-15)
            np.testing.assert_array_equal(Li[k], E * scale)
        assert np.all(pdf == 1.0) and np.all(delta) and np.all(np.isinf(dist))
        n = rng.normal(size=3)
        n /= np.linalg.norm(n)
        cos_theta = float(n @ to_light)
        irradiance = Li[0] * max(0.0, float(n @ wi[0])) / pdf[0]
        np.testing.assert_allclose(
            irradiance, E * scale * max(0.0, cos_theta), atol=1e-14
        )


def test_plane_facing_light_receives_E_and_grazing_nothing(lk):
    light = DirectionalLight((0.0, -2.0, 0.0), (1.0, 1.0, 1.0), scale=3.0)
    scene = lk.make_scene([light], empty_geometry(), n_shapes=0)
    wi, Li, _, _, _ = lk.sample_many(scene, 0, np.zeros(3), np.zeros((1, 2)))
    np.testing.assert_allclose(wi[0], (0.0, 1.0, 0.0), atol=0)
    floor, wall = np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0])
    assert Li[0] @ np.ones(3) * (floor @ wi[0]) == pytest.approx(9.0)
    assert floor @ wi[0] == 1.0 and wall @ wi[0] == 0.0


def test_not_an_environment_nor_hittable(lk):
    d = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [0.6, 0.8, 0.0]])
    scene = lk.make_scene([DirectionalLight((0, 0, -1))], empty_geometry(), n_shapes=0)
    assert scene.env_light == -1
    Le, pdf = lk.env_many(scene, d)
    assert np.all(Le == 0.0) and np.all(pdf == 0.0)
    assert lk.area_pdf_many(scene, 0, np.zeros(3), d, np.ones(3), -d)[0] == 0.0
    # Beside an environment it stays a separate light; env_Le sees only the sky.
    sky = ConstantEnvironment((0.5, 0.5, 0.5))
    both = lk.make_scene(
        [DirectionalLight((0, 0, -1)), sky], empty_geometry(), n_shapes=0
    )
    assert both.env_light == 1
    Le, _ = lk.env_many(both, d)
    np.testing.assert_array_equal(Le, np.full((3, 3), 0.5))


def test_selection_pmf_follows_power(lk):
    """Directional pi r^2 lum(E), point 4 pi lum(I), spot 2 pi lum(I) (band formula)."""
    radius = 2.5
    lights = [
        DirectionalLight((1, -1, 0), (3.0, 2.0, 1.0), scale=2.0),
        PointLight((0, 1, 0), (1.0, 1.0, 1.0)),
        SpotLight(
            (0, 2, 0), (0, -1, 0), (4.0, 4.0, 8.0), cone_angle=40, falloff_start=10
        ),
    ]
    c_end, c_start = math.cos(math.radians(40)), math.cos(math.radians(10))
    power = np.array(
        [
            math.pi * radius**2 * 2.0 * _lum((3.0, 2.0, 1.0)),
            4.0 * math.pi,
            2.0
            * math.pi
            * _lum((4.0, 4.0, 8.0))
            * ((1 - c_start) + (c_start - c_end) / 2),
        ]
    )
    scene = lk.make_scene(
        lights, empty_geometry(), n_shapes=0, radius=radius, light_sampler="power"
    )
    expected = power / power.sum()
    got = np.array([lk.pmf(scene, i) for i in range(3)])
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    chosen, pmf = lk.select_many(scene, (np.arange(30000) + 0.5) / 30000)
    np.testing.assert_allclose(
        np.bincount(chosen, minlength=3) / 30000, expected, atol=1e-4
    )
    np.testing.assert_allclose(pmf, expected[chosen], rtol=1e-12)


def test_zero_radius_scene_gives_zero_power(lk):
    scene = lk.make_scene(
        [DirectionalLight((0, 0, 1)), PointLight((0, 0, 0))],
        empty_geometry(),
        n_shapes=0,
        radius=0.0,
        light_sampler="power",
    )
    assert lk.pmf(scene, 0) == 0.0 and lk.pmf(scene, 1) == 1.0


def test_direction_is_stored_unit_and_frozen():
    light = DirectionalLight([0, 3, 4], irradiance=[1, 2, 3])
    assert light.direction == pytest.approx((0.0, 0.6, 0.8))
    assert light.irradiance == (1.0, 2.0, 3.0)
    with pytest.raises(AttributeError):
        light.scale = 2.0  # type: ignore[misc]


@pytest.mark.parametrize(
    ("kwargs", "element"),
    [
        ({"direction": (0.0, 0.0, 0.0)}, "directional light.direction"),
        ({"direction": (0.0, np.nan, 1.0)}, "directional light.direction"),
        ({"direction": (0.0, 1.0)}, "directional light.direction"),
        (
            {"direction": (0, 0, 1), "irradiance": (-1, 0, 0)},
            "directional light.irradiance",
        ),
        ({"direction": (0, 0, 1), "irradiance": "white"}, "directional light.irradiance"),
        ({"direction": (0, 0, 1), "scale": -1.0}, "directional light.scale"),
        ({"direction": (0, 0, 1), "scale": math.inf}, "directional light.scale"),
    ],
)
def test_validation(kwargs, element):
    with pytest.raises(LuxelError) as info:
        DirectionalLight(**kwargs)
    assert info.value.element == element
