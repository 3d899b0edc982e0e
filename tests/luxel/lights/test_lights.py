"""Light family: registry, compile_lights contract and errors, selection by power."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from luxel.errors import LuxelError
from luxel.kernel.scene_data import empty_geometry, empty_scene_data
from luxel.lights import (
    LIGHT_AREA,
    LIGHT_CONSTANT,
    LIGHT_DIRECTIONAL,
    LIGHT_ENVMAP,
    LIGHT_POINT,
    LIGHT_SPOT,
    LIGHTS,
    AreaLight,
    ConstantEnvironment,
    DirectionalLight,
    ImageEnvironment,
    PointLight,
    SpotLight,
    compile_lights,
)

QUAD = np.array([[-1.0, -1.0, 2.0], [-1.0, 1.0, 2.0], [1.0, 1.0, 2.0], [1.0, -1.0, 2.0]])


def _lum(c):
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2]


def _mixed(lk):
    """A one-sided quad (area 4), a two-sided sphere (r 0.5), a point and a sky."""
    tris = lk.quad_triangles(QUAD)
    geom = lk.mesh_geometry(tris)._replace(
        sph_center=np.array([[0.0, 3.0, 0.0]]),
        sph_radius=np.array([0.5]),
        sph_shape=np.array([1], np.int32),
        sph_world_to_object=np.eye(3)[None].copy(),
    )
    lights = [
        AreaLight(0, (1.0, 2.0, 3.0)),
        PointLight((0.0, 1.0, 0.0), (5.0, 5.0, 5.0)),
        AreaLight(1, (4.0, 1.0, 1.0), twosided=True),
        ConstantEnvironment((0.1, 0.1, 0.2)),
    ]
    radius = 0.7
    power = np.array(
        [
            np.pi * 4.0 * _lum((1.0, 2.0, 3.0)),
            4.0 * np.pi * 5.0,
            2.0 * np.pi * (4.0 * np.pi * 0.25) * _lum((4.0, 1.0, 1.0)),
            np.pi * 4.0 * np.pi * radius**2 * _lum((0.1, 0.1, 0.2)),
        ]
    )
    scene = lk.make_scene(lights, geom, n_shapes=2, radius=radius, light_sampler="power")
    return scene, power


def test_registry_and_tags():
    assert LIGHTS.classes() == {
        "area": AreaLight,
        "point": PointLight,
        "constant": ConstantEnvironment,
        "envmap": ImageEnvironment,
        "directional": DirectionalLight,
        "spot": SpotLight,
    }
    assert (LIGHT_AREA, LIGHT_POINT, LIGHT_CONSTANT, LIGHT_ENVMAP) == (0, 1, 2, 3)
    assert (LIGHT_DIRECTIONAL, LIGHT_SPOT) == (4, 5)


def test_fields_follow_the_scene_contract(lk):
    scene, _ = _mixed(lk)
    ref = empty_scene_data()
    for name in (
        "light_type",
        "light_params",
        "light_iparams",
        "light_cdf",
        "area_tris",
        "area_cdf",
        "env_image",
        "env_marginal_cdf",
        "env_conditional_cdf",
        "env_func_int",
        "shape_light",
    ):
        got, want = getattr(scene, name), getattr(ref, name)
        assert got.dtype == want.dtype and got.ndim == want.ndim, name
    assert scene.light_params.shape == (4, 16) and scene.light_iparams.shape == (4, 4)
    np.testing.assert_array_equal(scene.light_type, [0, 1, 0, 2])
    np.testing.assert_array_equal(scene.shape_light, [0, 2])
    np.testing.assert_array_equal(scene.light_iparams[0], [0, 0, 2, -1])
    np.testing.assert_array_equal(scene.light_iparams[2], [1, 2, 0, 0])
    assert (
        scene.env_light == 3 and scene.light_cdf[0] == 0.0 and scene.light_cdf[-1] == 1.0
    )


def test_selection_proportional_to_power(lk):
    scene, power = _mixed(lk)
    pmf = np.array([lk.pmf(scene, i) for i in range(4)])
    np.testing.assert_allclose(pmf, power / power.sum(), rtol=1e-6)
    assert lk.pmf(scene, -1) == 0.0
    n = 40000
    light, sel_pmf = lk.select_many(scene, np.random.default_rng(1).random(n))
    np.testing.assert_allclose(sel_pmf, pmf[light])
    counts = np.bincount(light, minlength=4)
    assert stats.chisquare(counts, pmf * n).pvalue > 1e-3


def test_zero_power_light_never_selected(lk):
    geom = lk.mesh_geometry(lk.quad_triangles(QUAD))
    scene = lk.make_scene(
        [PointLight((0, 0, 0), (0.0, 0.0, 0.0)), AreaLight(0)], geom, n_shapes=1
    )
    light, pmf = lk.select_many(scene, np.array([0.0, 0.3, 1.0 - 1e-16, 1.0]))
    assert np.all(light == 1) and np.all(pmf == 1.0)


def test_no_lights(lk):
    scene = lk.make_scene([], empty_geometry(), n_shapes=0)
    light, pmf = lk.select_many(scene, np.array([0.0, 0.5]))
    assert np.all(light == -1) and np.all(pmf == 0.0)
    assert lk.pmf(scene, -1) == 0.0


def test_compile_errors(lk):
    geom = lk.mesh_geometry(lk.quad_triangles(QUAD))
    with pytest.raises(LuxelError, match="more than one environment"):
        compile_lights(
            [ConstantEnvironment(), ImageEnvironment(np.ones((2, 2, 3)))],
            geom,
            np.zeros(3),
            1.0,
        )
    with pytest.raises(LuxelError, match="already has an area light"):
        compile_lights([AreaLight(0), AreaLight(0)], geom, np.zeros(3), 1.0)
    with pytest.raises(LuxelError, match="unknown light type"):
        compile_lights([object()], geom, np.zeros(3), 1.0)
    with pytest.raises(LuxelError, match="scene radius"):
        compile_lights([], geom, np.zeros(3), np.nan)


def test_replace_into_scene_data(lk):
    geom = lk.mesh_geometry(lk.quad_triangles(QUAD))
    fields = compile_lights([AreaLight(0)], geom, np.zeros(3), 1.0)
    assert "shape_light" not in fields
    scene = empty_scene_data(geom=geom)._replace(**fields)
    assert scene.env_light == -1 and scene.light_type.tolist() == [0]
