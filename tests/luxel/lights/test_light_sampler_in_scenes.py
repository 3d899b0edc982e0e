"""The light samplers through whole renders: ``bvh`` and ``power`` estimate the same
image (paired z-test over pixels, ``luxel_testing.paired_agree``), and the scene
setting reaches the compiled scene from the native and pbrt-v4 formats."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from luxel_testing import paired_agree

import luxel
from luxel.errors import LuxelError
from luxel.scene.compile import compile_scene

FLOOR = {
    "type": "rectangle",
    "material": "white",
    "transform": [{"scale": 6.0}, {"rotate": [1, 0, 0], "angle": -90}],
}
CAMERA = {"eye": [0.0, 3.0, 4.0], "look_at": [0.0, 0.3, 0.0], "fov": 50}


def _scene(shapes: list[dict], lights: list[dict], sampler: str | None = None):
    integrator: dict = {"type": "path", "max_depth": 3}
    if sampler is not None:
        integrator["light_sampler"] = sampler
    return luxel.scene_from_dict(
        {
            "camera": CAMERA,
            "film": {"resolution": [24, 18], "filter": {"type": "box", "radius": 0.5}},
            "materials": {
                "white": {"type": "diffuse", "reflectance": 0.7},
                "glossy": {"type": "conductor", "material": "Au", "alpha": 0.3},
            },
            "shapes": [FLOOR, *shapes],
            "lights": lights,
            "integrator": integrator,
        }
    )


def _emitting_sphere(center, radius, emission) -> dict:
    return {"type": "sphere", "center": list(center), "radius": radius,
            "material": "white", "emission": list(emission)}  # fmt: skip


def env_and_small_lights():
    shapes = [
        _emitting_sphere((0.8, 1.5, 0.3), 0.08, (80.0, 70.0, 60.0)),
        _emitting_sphere((-1.0, 0.8, -0.5), 0.05, (40.0, 60.0, 90.0)),
        {
            "type": "sphere",
            "center": [0.0, 0.5, 0.0],
            "radius": 0.5,
            "material": "glossy",
        },
    ]
    return _scene(shapes, [{"type": "constant", "radiance": 0.2},
                           {"type": "point", "position": [-0.5, 2.0, 1.0],
                            "intensity": 2.0}])  # fmt: skip


def many_lights():
    rng = np.random.default_rng(4)
    shapes = [
        _emitting_sphere((rng.uniform(-3, 3), rng.uniform(0.1, 1.0), rng.uniform(-3, 3)),
                         0.04, rng.uniform(5.0, 60.0, 3))
        for _ in range(120)
    ]  # fmt: skip
    shapes.append(
        {"type": "sphere", "center": [0.3, 0.4, 0.2], "radius": 0.4, "material": "white"}
    )
    lights = [
        {"type": "spot", "position": [1.0, 2.0, 1.0], "direction": [0, -1, 0],
         "intensity": 5.0, "cone_angle": 25},
        {"type": "directional", "direction": [0.3, -1.0, 0.2], "irradiance": 0.3},
    ]  # fmt: skip
    return _scene(shapes, lights)


@pytest.mark.parametrize("make", [env_and_small_lights, many_lights])
def test_bvh_and_power_render_the_same_image(make):
    scene = make()
    images = {
        s: luxel.render(scene, spp=64, seed=3, light_sampler=s).pixels
        for s in ("bvh", "power")
    }
    paired_agree(images["bvh"], images["power"])
    assert np.all(np.isfinite(images["bvh"]))


def test_setting_reaches_the_compiled_scene():
    shapes = [_emitting_sphere((0, 1, 0), 0.1, (1, 1, 1))]
    assert _scene(shapes, []).settings.light_sampler == "bvh"
    assert compile_scene(_scene(shapes, [])).light_sampler == 1
    power = _scene(shapes, [], sampler="power")
    assert compile_scene(power).light_sampler == 0
    with pytest.raises(LuxelError, match="light sampler"):
        _scene(shapes, [], sampler="uniform")
    with pytest.raises(LuxelError, match="light sampler"):
        luxel.render(power, spp=1, light_sampler="nearest")


@pytest.mark.parametrize(("given", "want"), [("bvh", "bvh"), ("power", "power"),
                                             ("uniform", "power")])  # fmt: skip
def test_pbrt_lightsampler(tmp_path, given, want):
    path = tmp_path / "s.pbrt"
    path.write_text(
        'LookAt 0 0 5  0 0 0  0 1 0\nCamera "perspective"\n'
        f'Integrator "path" "string lightsampler" "{given}"\n'
        'WorldBegin\nLightSource "point" "rgb I" [1 1 1]\n'
        'Shape "sphere" "float radius" 1\n'
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        scene = luxel.load(path)  # also warns of the mirrored camera
    said_uniform = any("uniform" in str(w.message) for w in caught)
    assert said_uniform == (given == "uniform")
    assert scene.settings.light_sampler == want
