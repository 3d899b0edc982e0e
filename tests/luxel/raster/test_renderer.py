"""The raster pipeline, headless: it draws what the path tracer sees, where it sees it.

* Every bump method's normals agree with the path tracer's ``normal`` integrator on a
  bumped plane (same camera, pixel-centre samples), where both see the plane.
* The image is aligned with the path tracer's: ``albedo`` of a two-colour scene agrees
  pixel for pixel away from edges.
* A Lambert plane under a directional light is ``kd / pi * E * cos``.
* Vertex memory is 32 bytes per vertex without tangents and 48 with.

Skips, with the reason, where no EGL context can be made (no Mesa, no GPU driver).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import luxel
from luxel.io.images import write_image
from luxel.raster import render_raster, unavailable_reason
from luxel.textures.bump import bake_derivative_map, bake_normal_map

_REASON = unavailable_reason()
pytestmark = pytest.mark.skipif(_REASON is not None, reason=f"no GL here: {_REASON}")

K = 0.05
RES = (64, 48)


@pytest.fixture(scope="module")
def maps(tmp_path_factory, assets):
    from luxel.io.images import read_image

    folder = tmp_path_factory.mktemp("maps")
    height = assets / "heightmap-materialx-plain" / "plain_heightmap.png"
    h = read_image(height, srgb=False).mean(axis=2)
    d = bake_derivative_map(h)
    dpath = folder / "d.exr"
    write_image(dpath, np.concatenate([d, np.zeros((*d.shape[:2], 1), np.float32)], 2))
    npath = folder / "n.exr"
    # One repeat spans the rectangle's 2 x 2 world units.
    write_image(npath, 0.5 * bake_normal_map(h, K, size=(2.0, 2.0)) + 0.5)
    return {"height": str(height), "derivative": str(dpath), "normal_map": str(npath)}


def _plane(material: dict, res=RES, lights=()) -> luxel.Scene:
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 1.6, 2.2], "look_at": [0, 0, 0], "fov": 45},
            "film": {"resolution": list(res), "filter": {"type": "box", "radius": 1e-4}},
            "materials": {"m": {"type": "diffuse", "reflectance": 0.5, **material}},
            "shapes": [
                {
                    "type": "rectangle",
                    "material": "m",
                    "transform": [{"rotate": [1, 0, 0], "angle": -90}],
                }
            ],
            "lights": list(lights),
        }
    )


CASES = {
    "surface": ({"bump_scale": K}, 0.05),
    "bicubic": ({"bump_scale": K, "bump_filter": "bicubic"}, 0.05),
    "samples": ({"bump_scale": K, "bump_method": "samples"}, 0.5),
    "quad_fine": ({"bump_scale": K, "bump_method": "quad_fine"}, 0.5),
    "quad_coarse": ({"bump_scale": K, "bump_method": "quad_coarse"}, 0.5),
    "derivative": ({"bump_scale": K, "bump_source": "derivative"}, 0.05),
    "normal_map": ({"bump_source": "normal_map"}, 0.05),
}


@pytest.mark.parametrize("case", list(CASES))
def test_raster_normals_agree_with_the_path_tracer(maps, case):
    material, mean_limit = CASES[case]
    source = material.get("bump_source", "height")
    scene = _plane({"bump": maps[source], **material})
    traced = luxel.render(scene, spp=1, integrator="normal", options={"raw": True})
    pt = traced.pixels.astype(np.float64)
    raster = render_raster(scene, output="normal")
    rn = raster.pixels.astype(np.float64)
    both = raster.coverage & (np.linalg.norm(pt, axis=-1) > 0.5)
    assert both.mean() > 0.3
    cos = (pt * rn).sum(-1) / np.linalg.norm(rn, axis=-1).clip(1e-12)
    angle = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))[both]
    # Measured (llvmpipe): mean 0.003 deg for exact derivatives, derivative and normal
    # maps; 0.03-0.1 for the screen-space methods, whose neighbours the path tracer
    # extrapolates from ray differentials; a few pixels on the pyramid's ridges differ.
    assert angle.mean() < mean_limit
    assert np.percentile(angle, 95) < 10 * mean_limit
    # The bump is really there: the normals are not the plane's.
    assert np.degrees(np.arccos(np.clip(rn[both][:, 1], -1, 1))).max() > 5.0


def test_image_aligns_with_the_path_tracers():
    scene = luxel.scene_from_dict(
        {
            "camera": {"eye": [0.3, 1.0, 3.0], "look_at": [0, 0.2, 0], "fov": 40},
            "film": {"resolution": [80, 60], "filter": {"type": "box", "radius": 1e-4}},
            "materials": {
                "red": {"type": "diffuse", "reflectance": [0.9, 0.1, 0.1]},
                "blue": {"type": "diffuse", "reflectance": [0.1, 0.1, 0.9]},
            },
            "shapes": [
                {
                    "type": "rectangle",
                    "material": "blue",
                    "transform": [{"rotate": [1, 0, 0], "angle": -90}],
                },
                {
                    "type": "sphere",
                    "center": [0.5, 0.35, 0.0],
                    "radius": 0.35,
                    "material": "red",
                },
            ],
        }
    )
    traced = luxel.render(scene, spp=1, integrator="albedo").pixels
    raster = render_raster(scene, output="albedo").pixels
    # Off by one pixel anywhere would shift the sphere's and the plane's silhouettes.
    differs = np.abs(traced - raster).max(axis=-1) > 1e-3
    assert differs.mean() < 0.01  # silhouette pixels of a 96-segment sphere
    assert traced[..., 0].sum() > 100 and traced[..., 2].sum() > 100


def test_lambert_plane_under_a_directional_light():
    theta = math.radians(30.0)
    light = {
        "type": "directional",
        "irradiance": 2.0,
        "direction": [0.0, -math.cos(theta), -math.sin(theta)],
    }
    scene = _plane({}, lights=[light])
    pixels = render_raster(scene).pixels
    covered = render_raster(scene, output="normal").coverage
    expected = 0.5 / math.pi * 2.0 * math.cos(theta)
    np.testing.assert_allclose(pixels[covered], expected, rtol=1e-5)


def test_vertex_memory_with_and_without_tangents(maps):
    plain = render_raster(
        _plane({"bump": maps["height"], "bump_scale": K}),
        output="normal",
        resolution=(8, 8),
    )
    mapped = render_raster(
        _plane({"bump": maps["normal_map"], "bump_source": "normal_map"}),
        output="normal",
        resolution=(8, 8),
    )
    assert plain.memory["vertex_bytes"] == 32 * plain.memory["vertex_count"]
    assert mapped.memory["vertex_bytes"] == 48 * mapped.memory["vertex_count"]
    assert plain.memory["vertex_count"] == mapped.memory["vertex_count"] == 4
    assert plain.memory["texture_bytes"]["height"] == 512 * 512 * 4
    assert mapped.memory["texture_bytes"]["normal_map"] == 512 * 512 * 12


def test_timing_and_gl_info():
    result = render_raster(_plane({}), frames=3, resolution=(16, 16))
    assert len(result.frame_ms) == 2 and result.ms_per_frame > 0
    assert result.gl.version >= 330
