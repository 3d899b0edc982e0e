"""Bump maps through the scene format: the shading normal and the light it receives.

A height ramp ``h = u`` on luxel's rectangle (the square [-1, 1]^2 at z = 0, ``dp/du =
(2, 0, 0)``, ``dp/dv = (0, 2, 0)``) with bump scale ``k`` displaces the plane to
``z = k u``, whose normal is ``normalize(-k / 2, 0, 1)`` everywhere: the bumped shading
normal must be exactly that, for a height map (bilinear and bicubic reconstruct a ramp
exactly away from its wrap-around), for its baked derivative map and for its baked
tangent-space normal map (MikkTSpace tangents of the rectangle: +x), and a directional
light must shade the plane with the cosine to that normal.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import luxel
from luxel.errors import LuxelError
from luxel.io.images import write_image
from luxel.textures.bump import bake_derivative_map, bake_normal_map

K = 0.3
W = 64


def _ramp(tmp_path):
    heights = np.tile((np.arange(W) + 0.5) / W, (8, 1))
    path = tmp_path / "ramp.exr"
    write_image(path, np.repeat(heights[..., None], 3, axis=2))
    deriv = bake_derivative_map(heights)
    # Central differences across the wrap see the ramp's jump: the maps's first and last
    # columns are not the ramp's derivative, and the camera below never looks there.
    dpath = tmp_path / "ramp-d.exr"
    write_image(dpath, np.concatenate([deriv, np.zeros((8, W, 1), np.float32)], axis=2))
    # One repeat spans the rectangle's 2 x 2 world units; stored as 0.5 n + 0.5 (float).
    npath = tmp_path / "ramp-n.exr"
    write_image(npath, 0.5 * bake_normal_map(heights, K, size=(2.0, 2.0)) + 0.5)
    return path, dpath, npath


def _scene(bump: dict, lights=(), res=(8, 8)) -> luxel.Scene:
    return luxel.scene_from_dict(
        {
            # Looking straight down at the middle of the plane: u in [0.35, 0.65].
            "camera": {
                "eye": [0, 0, 3],
                "look_at": [0, 0, 0],
                "up": [0, 1, 0],
                "fov": 10,
            },
            "film": {"resolution": list(res), "filter": {"type": "box", "radius": 1e-4}},
            "materials": {"bumpy": {"type": "diffuse", "reflectance": 0.5, **bump}},
            "shapes": [{"type": "rectangle", "material": "bumpy"}],
            "lights": list(lights),
        }
    )


EXPECTED = np.array([-K / 2, 0.0, 1.0]) / math.hypot(K / 2, 1.0)


@pytest.mark.parametrize(
    "bump",
    [
        {"bump_filter": "bilinear"},
        {"bump_filter": "bicubic"},
        {"bump_source": "derivative"},
        {"bump_source": "normal_map"},
        # Screen-space methods: heights one pixel away, through the ray differentials.
        {"bump_method": "samples"},
        {"bump_method": "quad_fine"},
        {"bump_method": "quad_coarse", "bump_filter": "bicubic"},
    ],
)
def test_bumped_normal_is_the_displaced_planes(tmp_path, bump):
    height, deriv, normal = _ramp(tmp_path)
    source = bump.get("bump_source", "height")
    file = {"height": height, "derivative": deriv, "normal_map": normal}[source]
    # A normal map has its scale baked in: its bump_scale (default 1) leaves it so.
    scale = {} if source == "normal_map" else {"bump_scale": K}
    scene = _scene({"bump": str(file), **scale, **bump})
    image = luxel.render(scene, spp=1, integrator="normal", options={"raw": True})
    np.testing.assert_allclose(image.pixels.reshape(-1, 3), np.tile(EXPECTED, (64, 1)),
                               atol=2e-5)  # fmt: skip


def test_no_bump_leaves_the_normal(tmp_path):
    image = luxel.render(_scene({}), spp=1, integrator="normal", options={"raw": True})
    np.testing.assert_allclose(image.pixels.reshape(-1, 3), [[0, 0, 1]] * 64, atol=1e-6)


# Every integrator that shades surfaces goes through the one surface step, so each sees
# the bump (the irradiance cache ignored it before the step was shared). The plane is
# alone under a directional light: no indirect light, the cache's records are black.
@pytest.mark.parametrize("integrator", ["direct", "path", "irradiance_cache"])
def test_directional_light_sees_the_bumped_cosine(tmp_path, integrator):
    height, _, _ = _ramp(tmp_path)
    light_dir = np.array([0.6, 0.0, -0.8])  # travels down and to +x
    lights = [{"type": "directional", "direction": light_dir.tolist(), "irradiance": 2.0}]
    depth = {"max_depth": 2} if integrator != "direct" else {}
    flat = luxel.render(_scene({}, lights), spp=1, integrator=integrator, **depth)
    scene = _scene({"bump": str(height), "bump_scale": K}, lights)
    bumped = luxel.render(scene, spp=1, integrator=integrator, **depth)
    wi = -light_dir
    # Lambert: (rho / pi) E cos, with the cosine to the shading normal.
    np.testing.assert_allclose(flat.pixels, 0.5 / math.pi * 2.0 * wi[2], rtol=1e-5)
    np.testing.assert_allclose(bumped.pixels, 0.5 / math.pi * 2.0 * (EXPECTED @ wi),
                               rtol=1e-5)  # fmt: skip


def test_bad_bump_settings_name_the_material(tmp_path):
    height, _, _ = _ramp(tmp_path)
    with pytest.raises(LuxelError, match="bump_source"):
        _scene({"bump": str(height), "bump_source": "normal"})
    with pytest.raises(LuxelError, match="bicubic"):
        _scene({"bump": str(height), "bump_filter": "cubic"})
    with pytest.raises(LuxelError, match="quad_fine"):
        _scene({"bump": str(height), "bump_method": "ddx"})
    with pytest.raises(LuxelError, match="ramp.exr"):
        _scene({"bump": str(tmp_path / "ramp.exr.missing")})


@pytest.mark.parametrize("sampling", ["cosine", "uniform"])
def test_ambient_occlusion_sees_the_bumped_normal(tmp_path, sampling):
    # The hemisphere turns with the bumped normal, tilted by alpha from the plane's; the
    # part of it below the plane is occluded by the plane itself. What stays visible is
    # a tilted surface's view factor to the sky, (1 + cos alpha) / 2, not 1: the
    # occlusion shows the relief (ao used the geometric normal before the surface step).
    height, _, _ = _ramp(tmp_path)
    cosine = sampling == "cosine"
    spp, samples = (16, 256) if cosine else (32, 1024)
    options = {"samples": samples, "sampling": sampling}
    rays = 64 * spp * samples
    # Per ray the estimate is V (cosine: Bernoulli) or 2 V cos(theta) (uniform, whose
    # second moment is at most 4/3).
    expected = 0.5 * (1.0 + EXPECTED[2])
    var = expected * (1 - expected) if cosine else 4.0 / 3.0 - expected**2
    sigma = math.sqrt(var / rays)
    flat = luxel.render(_scene({}), spp=spp, integrator="ao", options=options)
    if cosine:
        np.testing.assert_array_equal(flat.pixels, 1.0)
    else:
        assert abs(flat.pixels.mean() - 1.0) < 5 * math.sqrt((1 / 3) / rays)
    scene = _scene({"bump": str(height), "bump_scale": K})
    image = luxel.render(scene, spp=spp, integrator="ao", options=options)
    assert abs(image.pixels[..., 0].mean() - expected) < 5 * sigma
    assert 1.0 - expected > 10 * sigma  # the test tells the two normals apart
