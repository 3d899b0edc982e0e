"""Spot light: irradiance on a plane against I smoothstep cos / d^2, flux, validation."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from luxel.errors import LuxelError
from luxel.kernel.scene_data import empty_geometry
from luxel.lights import LIGHT_SPOT, LIGHTS, SpotLight, sample_li


@numba.njit
def _plane_irradiance(scene, light, points, normal):
    """Irradiance ``Li max(0, n.wi) / pdf`` at ``points`` (n, 3), through sample_li."""
    out = np.empty((points.shape[0], 3))
    for i in range(points.shape[0]):
        p = (points[i, 0], points[i, 1], points[i, 2])
        wi, Li, pdf, _, _, _ = sample_li(scene, light, p, 0.5, 0.5)
        cos = max(0.0, wi[0] * normal[0] + wi[1] * normal[1] + wi[2] * normal[2])
        for k in range(3):
            out[i, k] = Li[k] * cos / pdf
    return out


def _smoothstep(a, b, x):
    """Independent Hermite smoothstep (pbrt-v4 SmoothStep), vectorised."""
    if a == b:
        return np.where(x < a, 0.0, 1.0)
    t = np.clip((x - a) / (b - a), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def _frame(axis):
    axis = axis / np.linalg.norm(axis)
    helper = (
        np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    )
    s = np.cross(axis, helper)
    s /= np.linalg.norm(s)
    return s, np.cross(axis, s), axis


def test_registered_with_its_tag(lk):
    assert LIGHTS["spot"].cls is SpotLight and LIGHT_SPOT == 5
    scene = lk.make_scene(
        [SpotLight((0, 0, 0), (0, 0, -1))], empty_geometry(), n_shapes=0
    )
    assert scene.light_type[0] == LIGHT_SPOT


@pytest.mark.parametrize(("cone", "start"), [(30.0, 25.0), (60.0, 0.0), (20.0, 20.0)])
def test_irradiance_on_tilted_plane_matches_closed_form(lk, cone, start):
    """Inside the cone I cos / d^2, zero outside, smoothstep in between."""
    rng = np.random.default_rng(int(cone + start))
    pos = np.array([0.5, 3.0, -1.0])
    axis = np.array([0.3, -1.0, 0.2])
    I = np.array([10.0, 20.0, 5.0])
    light = SpotLight(tuple(pos), tuple(axis * 3), tuple(I), cone, start, scale=0.5)
    scene = lk.make_scene([light], empty_geometry(), n_shapes=0)
    # A plane through the origin tilted toward the light; points in and out of the cone.
    normal = np.array([0.1, 1.0, 0.05])
    normal /= np.linalg.norm(normal)
    s, t, _ = _frame(normal)
    uv = rng.uniform(-4.0, 4.0, (2000, 2))
    points = uv[:, :1] * s + uv[:, 1:] * t
    got = _plane_irradiance(scene, 0, points, normal)
    to_light = pos - points
    d = np.linalg.norm(to_light, axis=1)
    cos_plane = np.maximum(0.0, to_light @ normal / d)
    cos_axis = (points - pos) @ (axis / np.linalg.norm(axis)) / d
    ce, cs = math.cos(math.radians(cone)), math.cos(math.radians(start))
    falloff = _smoothstep(ce, cs, cos_axis)
    expected = 0.5 * I * (falloff * cos_plane / d**2)[:, None]
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)
    inside = cos_axis > cs
    outside = cos_axis < ce
    band = ~inside & ~outside
    assert outside.sum() > 50 and (start == 0.0 or inside.sum() > 50)
    np.testing.assert_allclose(
        got[inside], 0.5 * I * (cos_plane / d**2)[inside][:, None], rtol=1e-12
    )
    assert np.all(got[outside] == 0.0)
    if cone != start:
        assert band.sum() > 10
        ratio = got[band, 0] / (0.5 * I[0] * cos_plane[band] / d[band] ** 2)
        assert np.all((ratio > 0.0) & (ratio < 1.0))


def test_flux_through_plane_equals_selection_power(lk):
    """Midpoint quadrature of E over the lit floor = 2 pi I ((1 - cs) + (cs - ce) / 2)."""
    h, cone, start = 2.0, 35.0, 15.0
    light = SpotLight((0.0, h, 0.0), (0.0, -1.0, 0.0), (1.0, 1.0, 1.0), cone, start)
    scene = lk.make_scene([light], empty_geometry(), n_shapes=0)
    half = h * math.tan(math.radians(cone)) * 1.05
    n = 600
    c = (np.arange(n) + 0.5) / n * 2.0 * half - half
    x, z = np.meshgrid(c, c)
    points = np.stack([x.ravel(), np.zeros(n * n), z.ravel()], axis=1)
    E = _plane_irradiance(scene, 0, points, np.array([0.0, 1.0, 0.0]))
    flux = E[:, 1].sum() * (2.0 * half / n) ** 2
    ce, cs = math.cos(math.radians(cone)), math.cos(math.radians(start))
    phi = 2.0 * math.pi * ((1.0 - cs) + (cs - ce) / 2.0)
    assert flux == pytest.approx(phi, rel=2e-4)
    assert scene.light_params[0, 6] == pytest.approx(phi, rel=1e-12)


def test_at_the_light_is_skipped(lk):
    scene = lk.make_scene([SpotLight((1, 2, 3), (0, 0, 1))], empty_geometry(), n_shapes=0)
    _, Li, pdf, _, delta = lk.sample_many(
        scene, 0, np.array([1.0, 2, 3]), np.zeros((1, 2))
    )
    assert pdf[0] == 0.0 and np.all(Li == 0.0) and delta[0]


def test_sample_fields_like_a_point_light(lk):
    pos = np.array([0.0, 4.0, 0.0])
    light = SpotLight(tuple(pos), (0, -1, 0), (3.0, 3.0, 3.0), cone_angle=90.0)
    scene = lk.make_scene([light], empty_geometry(), n_shapes=0)
    p = np.array([0.0, 0.0, 0.0])
    wi, Li, pdf, dist, delta = lk.sample_many(scene, 0, p, np.zeros((1, 2)))
    np.testing.assert_allclose(wi[0], (0.0, 1.0, 0.0), atol=0)
    np.testing.assert_allclose(Li[0], np.full(3, 3.0 / 16.0), rtol=1e-12)
    assert pdf[0] == 1.0 and delta[0] and dist[0] == pytest.approx(4.0)


def test_fields_are_normalised():
    light = SpotLight([0, 0, 0], [0, 0, -5], [1, 2, 3], cone_angle=45, falloff_start=30)
    assert light.direction == (0.0, 0.0, -1.0)
    assert (light.cone_angle, light.falloff_start) == (45.0, 30.0)


@pytest.mark.parametrize(
    ("kwargs", "element"),
    [
        ({"direction": (0, 0, 0)}, "spot light.direction"),
        ({"direction": (0, 0, 1), "cone_angle": 0.0}, "spot light.cone_angle"),
        ({"direction": (0, 0, 1), "cone_angle": 181.0}, "spot light.cone_angle"),
        ({"direction": (0, 0, 1), "cone_angle": math.nan}, "spot light.cone_angle"),
        ({"direction": (0, 0, 1), "falloff_start": 31.0}, "spot light.falloff_start"),
        ({"direction": (0, 0, 1), "falloff_start": -1.0}, "spot light.falloff_start"),
        ({"direction": (0, 0, 1), "intensity": (1, -1, 1)}, "spot light.intensity"),
        ({"direction": (0, 0, 1), "scale": "dim"}, "spot light.scale"),
    ],
)
def test_validation(kwargs, element):
    with pytest.raises(LuxelError) as info:
        SpotLight(position=(0.0, 0.0, 0.0), **kwargs)
    assert info.value.element == element
