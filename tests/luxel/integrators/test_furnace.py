"""Closed-form scenes every light-transport integrator must reproduce ("not too dark").

Each test renders a small image whose every pixel has the same expected value and checks
the image mean against the closed form within 4.5 standard errors (pixels are
independent estimates, so their spread gives the error).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import luxel

RES = [12, 12]


def furnace_scene(
    albedo: float, Le: float, max_depth: int, integrator: str, twosided: bool = False
) -> luxel.Scene:
    """The camera inside a closed Lambertian sphere that emits Le and reflects albedo."""
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 0, 0], "look_at": [0, 0, -1], "fov": 90},
            "film": {"resolution": RES, "filter": "box"},
            "integrator": {"type": integrator}
            | ({"max_depth": max_depth} if integrator != "direct" else {}),
            "materials": {"wall": {"type": "diffuse", "reflectance": albedo}},
            "shapes": [
                {
                    "type": "sphere",
                    "radius": 2.0,
                    "material": "wall",
                    "emission": Le,
                    # Seen from inside: flipped one-sided, or two-sided as it is.
                    "flip_normals": not twosided,
                    "twosided": twosided,
                }
            ],
        }
    )


def assert_close(image: luxel.Image, expected, stats, *, k: float = 4.5) -> None:
    mean, err = stats(image.pixels)
    expected = np.broadcast_to(np.asarray(expected, dtype=np.float64), (3,))
    # Floor: float32 pixels and ray offsets perturb a noise-free estimate by ~1e-5.
    tol = k * err + 2e-5 * np.abs(expected)
    assert np.all(np.abs(mean - expected) <= tol), (mean, expected, err)


@pytest.mark.parametrize("twosided", [False, True])
@pytest.mark.parametrize("integrator", ["path", "randomwalk"])
def test_white_furnace_infinite_depth(integrator, twosided, stats):
    # L = Le + a L  =>  L = Le / (1 - a)
    a, Le = 0.5, 1.0
    image = luxel.render(furnace_scene(a, Le, -1, integrator, twosided), spp=64, seed=3)
    assert_close(image, Le / (1.0 - a), stats)


@pytest.mark.parametrize("integrator", ["path", "randomwalk"])
@pytest.mark.parametrize("depth", [1, 2, 4])
def test_furnace_truncated_series(integrator, depth, stats):
    # A path of at most `depth` segments collects Le (1 + a + ... + a^(depth-1)).
    a, Le = 0.8, 0.5
    expected = Le * sum(a**k for k in range(depth))
    image = luxel.render(furnace_scene(a, Le, depth, integrator), spp=32, seed=1)
    assert_close(image, expected, stats)


@pytest.mark.parametrize("min_depth", [2, 3, 5])
def test_furnace_min_depth_drops_short_paths(min_depth, stats):
    # Paths of >= k segments collect Le (a^(k-1) + a^k + ...) = Le a^(k-1) / (1 - a).
    a, Le = 0.6, 1.0
    scene = furnace_scene(a, Le, -1, "path")
    image = luxel.render(scene, spp=64, seed=4, options={"min_depth": min_depth})
    assert_close(image, Le * a ** (min_depth - 1) / (1.0 - a), stats)


def test_direct_furnace_is_one_bounce(stats):
    a, Le = 0.7, 2.0
    image = luxel.render(furnace_scene(a, Le, -1, "direct"), spp=32, seed=5)
    assert_close(image, Le * (1.0 + a), stats)


def test_furnace_white_albedo_one_bounce_per_depth_is_exact():
    # With albedo 0 the walls only emit: every integrator sees exactly Le, no noise.
    for integrator in ("path", "direct", "randomwalk"):
        image = luxel.render(furnace_scene(0.0, 1.5, -1, integrator), spp=4)
        np.testing.assert_allclose(image.pixels, 1.5, rtol=1e-6)


def convex_in_environment(integrator: str, albedo: float, L: float) -> luxel.Scene:
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "fov": 8},
            "film": {"resolution": RES, "filter": "box"},
            "integrator": {"type": integrator},
            "materials": {"m": {"type": "diffuse", "reflectance": albedo}},
            "shapes": [{"type": "sphere", "radius": 1.0, "material": "m"}],
            "lights": [{"type": "constant", "radiance": L}],
        }
    )


@pytest.mark.parametrize("integrator", ["path", "direct", "randomwalk"])
def test_convex_object_in_uniform_environment(integrator, stats):
    # A convex Lambertian object sees only the sky: L = albedo * L_env everywhere on it.
    a, L = 0.6, 1.25
    image = luxel.render(convex_in_environment(integrator, a, L), spp=32, seed=2)
    assert_close(image, a * L, stats)


def test_irradiance_from_spherical_light(stats):
    """E = pi Le (r/d)^2 below a sphere light; a white Lambert plane shows E / pi."""
    r, d, Le = 0.25, 2.0, 8.0
    # The camera looks straight down past the light's side at the point below its centre.
    scene = luxel.scene_from_dict(
        {
            "camera": {
                "eye": [3.0, 3.0, 0.0],
                "look_at": [0.0, 0.0, 0.0],
                "up": [0, 0, 1],
                "fov": 0.2,
            },
            "film": {"resolution": [8, 8], "filter": "box"},
            "integrator": {"type": "direct"},
            "materials": {
                "white": {"type": "diffuse", "reflectance": 1.0},
                "black": {"type": "diffuse", "reflectance": 0.0},
            },
            "shapes": [
                {
                    "type": "rectangle",
                    "material": "white",
                    "transform": [{"scale": 50.0}, {"rotate": [1, 0, 0], "angle": -90}],
                },
                {
                    "type": "sphere",
                    "center": [0, d, 0],
                    "radius": r,
                    "material": "black",
                    "emission": Le,
                },
            ],
        }
    )
    image = luxel.render(scene, spp=64, seed=7)
    expected = math.pi * Le * (r / d) ** 2 / math.pi
    assert_close(image, expected, stats)
