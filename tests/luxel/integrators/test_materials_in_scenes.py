"""Materials and textures through the scene format, against independent answers.

* Textures: the ``albedo`` integrator shows, at each pixel centre, the texture's
  bilinear value at the uv the centre ray lands on, computed here in numpy from the
  documented conventions (rectangle uv, OpenGL texture lookup, the sRGB curve).
* Specular closed forms: a smooth dielectric sphere in a uniform environment only
  redirects light, so it shows the environment's radiance exactly (unlimited depth); a
  mirror sphere shows ``reflectance * L``.
* A scene with every material: ``path`` (NEE, MIS, Russian roulette) and ``randomwalk``
  (uniform sphere sampling) converge to the same image; their per-pixel differences
  average to zero within 4.5 standard errors (a paired test), and no sample is NaN/inf.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from luxel_testing import paired_agree, pixel_rays
from PIL import Image as PILImage

import luxel

POINT_FILTER = {"type": "box", "radius": 1e-4}  # every sample at its pixel's centre


TEXELS = np.array(  # 4 x 4 distinct colours, row 0 = top of the image
    [
        [[255, 0, 0], [0, 255, 0], [0, 0, 255], [255, 255, 0]],
        [[0, 255, 255], [255, 0, 255], [128, 128, 128], [255, 255, 255]],
        [[40, 80, 160], [200, 100, 20], [10, 10, 10], [90, 230, 60]],
        [[0, 0, 0], [250, 170, 120], [60, 20, 200], [180, 220, 250]],
    ],
    np.uint8,
)


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    """IEC 61966-2-1."""
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def bilinear(tex: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """OpenGL GL_LINEAR + GL_REPEAT: v = 0 at the image bottom, texel centres at +0.5."""
    h, w, _ = tex.shape
    x = u * w - 0.5
    y = v * h - 0.5
    x0 = np.floor(x).astype(int)
    y0 = np.floor(y).astype(int)
    fx = (x - x0)[..., None]
    fy = (y - y0)[..., None]

    def at(i, j):  # column i, row j counted from the bottom
        return tex[h - 1 - j % h, i % w]

    return (
        (1 - fx) * (1 - fy) * at(x0, y0)
        + fx * (1 - fy) * at(x0 + 1, y0)
        + (1 - fx) * fy * at(x0, y0 + 1)
        + fx * fy * at(x0 + 1, y0 + 1)
    )


@pytest.mark.parametrize(
    ("srgb", "uv_scale", "uv_offset"),
    [(True, None, None), (False, None, None), (True, [3.0, -2.0], [0.3, 0.15])],
)
def test_texture_on_rectangle_under_albedo(srgb, uv_scale, uv_offset, tmp_path):
    PILImage.fromarray(TEXELS, "RGB").save(tmp_path / "tex.png")
    angle, scale, shift = 20.0, 1.5, np.array([0.1, -0.2, 0.0])
    camera = {"eye": [0.2, -0.1, 3.0], "look_at": [0.0, 0.0, 0.0], "fov": 26}
    res = (20, 16)
    scene = luxel.scene_from_dict(
        {
            "camera": camera,
            "film": {"resolution": list(res), "filter": POINT_FILTER},
            "materials": {
                "tex": {
                    "type": "diffuse",
                    "texture": "tex.png",
                    "texture_srgb": srgb,
                    **({"texture_scale": uv_scale} if uv_scale else {}),
                    **({"texture_offset": uv_offset} if uv_offset else {}),
                }
            },
            "shapes": [
                {
                    "type": "rectangle",
                    "material": "tex",
                    "transform": [
                        {"scale": scale},
                        {"rotate": [0, 0, 1], "angle": angle},
                        {"translate": shift.tolist()},
                    ],
                }
            ],
        },
        base_dir=tmp_path,
    )
    image = luxel.render(scene, spp=1, integrator="albedo", seed=0)
    # Centre rays meet the plane z = 0; undo the transform to reach the [-1, 1]^2 square,
    # whose uv is ((x + 1) / 2, (y + 1) / 2).
    eye = np.asarray(camera["eye"], float)
    d = pixel_rays(camera, *res)
    p = eye + (-eye[2] / d[..., 2])[..., None] * d - shift
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    x = (c * p[..., 0] + s * p[..., 1]) / scale
    y = (-s * p[..., 0] + c * p[..., 1]) / scale
    assert np.all(np.abs(x) < 1.0) and np.all(np.abs(y) < 1.0)  # the square fills it
    texels = TEXELS / 255.0
    if srgb:
        texels = srgb_to_linear(texels)
    u, v = (x + 1.0) / 2.0, (y + 1.0) / 2.0
    if uv_scale:
        # The texture's uv mapping (docs/scene-format.md): scale * (u, v) + offset.
        u = uv_scale[0] * u + uv_offset[0]
        v = uv_scale[1] * v + uv_offset[1]
    expected = bilinear(texels, u, v)
    # Samples lie within 1e-4 pixels of the centre: the texture moves by < 2e-5 there
    # (by < 6e-5 with the 3x mapping).
    np.testing.assert_allclose(image.pixels, expected, atol=2e-4 if uv_scale else 5e-5)


def test_texture_mean_over_pixel_footprint(tmp_path):
    """With the one-pixel box filter a pixel is the texture averaged over its area."""
    PILImage.fromarray(TEXELS, "RGB").save(tmp_path / "tex.png")
    camera = {"eye": [0.0, 0.0, 2.0], "look_at": [0.0, 0.0, 0.0], "fov": 50}
    res = (10, 10)  # 2.5 texels across 2.33 units: pixel edges straddle texel centres
    scene = luxel.scene_from_dict(
        {
            "camera": camera,
            "film": {"resolution": list(res), "filter": "box"},
            "materials": {"tex": {"type": "diffuse", "texture": "tex.png"}},
            "shapes": [{"type": "rectangle", "material": "tex"}],
        },
        base_dir=tmp_path,
    )
    image = luxel.render(scene, spp=64, integrator="albedo", sampler="stratified", seed=1)
    n = 16  # reference: n x n midpoint rule in each pixel
    d = pixel_rays(camera, n * res[0], n * res[1])
    p = np.asarray(camera["eye"]) + (-camera["eye"][2] / d[..., 2])[..., None] * d
    u, v = (p[..., 0] + 1.0) / 2.0, (p[..., 1] + 1.0) / 2.0
    fine = bilinear(srgb_to_linear(TEXELS / 255.0), u, v)
    expected = fine.reshape(res[1], n, res[0], n, 3).mean(axis=(1, 3))
    np.testing.assert_allclose(image.pixels, expected, atol=5e-3)


# ---- Specular spheres in a uniform environment ---------------------------------------


def sphere_in_sky(material: dict, L, res=(12, 12)) -> luxel.Scene:
    """A unit sphere that fills the whole view, inside a constant environment ``L``."""
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "fov": 8},
            "film": {"resolution": list(res), "filter": "box"},
            "materials": {"m": material},
            "shapes": [{"type": "sphere", "radius": 1.0, "material": "m"}],
            "lights": [{"type": "constant", "radiance": L}],
        }
    )


@pytest.mark.parametrize("integrator", ["path", "randomwalk"])
def test_glass_sphere_in_uniform_sky_shows_the_sky(integrator, stats):
    # Reflection and refraction only redirect light (F + (1 - F) = 1, and the 1 / eta^2
    # of entering is undone on leaving), so with no depth limit every path brings L.
    L = np.array([0.7, 1.0, 1.4])
    scene = sphere_in_sky({"type": "dielectric", "int_ior": 1.5}, L.tolist())
    image = luxel.render(scene, spp=64, integrator=integrator, max_depth=-1, seed=8)
    assert image.metadata["invalid_samples"] == 0
    mean, err = stats(image.pixels)
    # Only Russian roulette (path) adds noise; a floor for float32 rounding.
    assert np.all(np.abs(mean - L) <= 4.5 * err + 1e-4 * L), (mean, err)
    if integrator == "randomwalk":  # no roulette: each path is exactly L
        np.testing.assert_allclose(image.pixels, np.broadcast_to(L, (12, 12, 3)), 1e-4)


def test_glass_sphere_loses_light_at_limited_depth(stats):
    # The counterpart: paths cut at 2 segments cannot leave the sphere after entering
    # (camera-entry-exit-sky needs 3), so only the Fresnel reflection brings light.
    scene = sphere_in_sky({"type": "dielectric", "int_ior": 1.5}, 1.0)
    mean, _ = stats(luxel.render(scene, spp=32, integrator="path", max_depth=2).pixels)
    assert np.all((mean > 0.02) & (mean < 0.2)), mean  # F is 4-6 % at these angles


@pytest.mark.parametrize("integrator", ["path", "direct", "randomwalk"])
def test_mirror_sphere_shows_reflectance_times_sky(integrator):
    rho = np.array([0.9, 0.7, 0.5])
    L = np.array([1.2, 0.8, 2.0])
    scene = sphere_in_sky({"type": "mirror", "reflectance": rho.tolist()}, L.tolist())
    image = luxel.render(scene, spp=4, integrator=integrator, seed=9)
    expected = np.broadcast_to(rho * L, (12, 12, 3))
    np.testing.assert_allclose(image.pixels, expected, rtol=1e-5)


# ---- Every material in one lit scene: path vs randomwalk -----------------------------


def gallery(res=(16, 12)) -> luxel.Scene:
    spheres = ["mirror", "glass", "gold", "phong"]
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 1.6, 4.5], "look_at": [0, 0.45, 0], "fov": 40},
            "film": {"resolution": list(res), "filter": "box"},
            "materials": {
                "floor": {"type": "diffuse", "reflectance": [0.6, 0.5, 0.4]},
                "black": {"type": "diffuse", "reflectance": 0.0},
                "mirror": {"type": "mirror", "reflectance": 0.9},
                "glass": {"type": "dielectric", "int_ior": 1.5},
                "gold": {"type": "conductor", "material": "Au", "alpha": 0.2},
                "phong": {
                    "type": "blinn_phong",
                    "diffuse": [0.2, 0.5, 0.3],
                    "specular": 0.3,
                    "exponent": 20,
                },
            },
            "shapes": [
                {
                    "name": "floor",
                    "type": "rectangle",
                    "material": "floor",
                    "transform": [{"scale": 4.0}, {"rotate": [1, 0, 0], "angle": -90}],
                },
                {
                    "name": "lamp",
                    "type": "rectangle",
                    "material": "black",
                    "emission": [3.0, 2.6, 2.0],
                    "transform": [
                        {"scale": 1.5},
                        {"rotate": [1, 0, 0], "angle": 90},
                        {"translate": [0.5, 3.0, 0.5]},
                    ],
                },
            ]
            + [
                {"type": "sphere", "center": [x, 0.45, 0], "radius": 0.45, "material": m}
                for x, m in zip([-1.5, -0.5, 0.5, 1.5], spheres, strict=True)
            ],
            "lights": [{"type": "constant", "radiance": [0.3, 0.35, 0.45]}],
        }
    )


def test_path_and_randomwalk_agree_on_every_material():
    scene = gallery()
    path = luxel.render(scene, spp=128, integrator="path", max_depth=6, seed=10)
    walk = luxel.render(scene, spp=1024, integrator="randomwalk", max_depth=6, seed=11)
    for image in (path, walk):
        assert np.all(np.isfinite(image.pixels))
        assert image.metadata["invalid_samples"] == 0
    assert path.pixels.mean() > 0.05
    paired_agree(path.pixels, walk.pixels)


def test_direct_equals_path_depth_two_on_every_material():
    """``direct`` and ``path`` at max_depth 2 estimate the same one-bounce image."""
    scene = gallery()
    direct = luxel.render(scene, spp=64, integrator="direct", seed=12)
    path = luxel.render(scene, spp=64, integrator="path", max_depth=2, seed=13)
    assert np.all(np.isfinite(direct.pixels)) and np.all(np.isfinite(path.pixels))
    paired_agree(direct.pixels, path.pixels)


# ---- mix: one of two materials per hit ---------------------------------------------


@pytest.mark.parametrize("amount", [0.0, 0.3, 1.0])
def test_mix_shows_the_blend_of_its_two_materials(amount):
    # A mix of two mirrors: each camera sample shows rho_a L or rho_b L exactly, the
    # second with probability `amount` (pbrt-v4's MixMaterial), so the image mean is
    # the blend within its binomial error, and each sample is one of the two values.
    rho_a, rho_b = np.array([0.9, 0.2, 0.1]), np.array([0.1, 0.3, 0.8])
    L = np.array([1.0, 1.0, 1.0])
    scene = luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0], "fov": 8},
            "film": {"resolution": [12, 12], "filter": "box"},
            "materials": {
                "a": {"type": "mirror", "reflectance": rho_a.tolist()},
                "b": {"type": "mirror", "reflectance": rho_b.tolist()},
                "m": {"type": "mix", "materials": ["a", "b"], "amount": amount},
            },
            "shapes": [{"type": "sphere", "radius": 1.0, "material": "m"}],
            "lights": [{"type": "constant", "radiance": L.tolist()}],
        }
    )
    spp = 64
    image = luxel.render(scene, spp=spp, integrator="path", seed=3)
    share = (image.pixels[..., 2].mean() - rho_a[2]) / (rho_b[2] - rho_a[2])
    n = 12 * 12 * spp
    assert abs(share - amount) <= 4.5 * math.sqrt(amount * (1 - amount) / n) + 1e-5
    if amount in (0.0, 1.0):
        expect = rho_b if amount else rho_a
        np.testing.assert_allclose(image.pixels, np.broadcast_to(expect * L, (12, 12, 3)),
                                   rtol=1e-5)  # fmt: skip
    # The choice hashes the hit and the ray: the same image for the same seed.
    again = luxel.render(scene, spp=spp, integrator="path", seed=3, threads=1)
    assert again.pixels.tobytes() == image.pixels.tobytes()


def test_mix_errors_name_the_material():
    def scene(materials):
        return {
            "camera": {"eye": [0, 0, 5], "look_at": [0, 0, 0]},
            "materials": materials,
            "shapes": [{"type": "sphere", "radius": 1.0, "material": "m"}],
        }

    d = {"type": "diffuse"}
    cycle = {"m": {"type": "mix", "materials": ["a", "n"]}, "a": d,
             "n": {"type": "mix", "materials": ["m", "a"]}}  # fmt: skip
    with pytest.raises(luxel.LuxelError, match=r"cycle: m -> n -> m"):
        luxel.render(luxel.scene_from_dict(scene(cycle)), spp=1, resolution=(2, 2))
    unknown = {"m": {"type": "mix", "materials": ["a", "zz"]}, "a": d}
    with pytest.raises(luxel.LuxelError, match=r"material 'm'.*undefined material 'zz'"):
        luxel.render(luxel.scene_from_dict(scene(unknown)), spp=1, resolution=(2, 2))


# ---- plastic against a real slab -----------------------------------------------------


def test_plastic_is_a_diffuse_base_under_a_real_glass_slab(stats):
    # Ground truth from geometry (issue 17): a glass slab with a Lambertian plane inside
    # it, under a uniform sky, path traced through every internal reflection, reflects
    # F + (1 - F) rho (1 - F_dr) / (1 - rho F_dr) of the sky at each angle: the albedo
    # of the nonlinear plastic (which is what pbrt-v4's coateddiffuse with a smooth coat
    # estimates). The plastic on a bare plane must give the same image.
    from luxel.materials.fresnel import fresnel_dielectric
    from luxel.materials.plastic import diffuse_fresnel_reflectance

    rho, eta = 0.6, 1.5
    camera = {"eye": [0, 2, 2], "look_at": [0, 0, 0], "fov": 6}
    res = (8, 8)
    sky = [{"type": "constant", "radiance": 1.0}]
    slab = luxel.scene_from_dict(
        {
            "camera": camera,
            "film": {"resolution": list(res), "filter": POINT_FILTER},
            "materials": {
                "glass": {"type": "dielectric", "int_ior": eta},
                "base": {"type": "diffuse", "reflectance": rho},
            },
            "shapes": [
                {
                    "type": "cube",
                    "material": "glass",
                    "transform": [{"scale": [30, 0.05, 30]}],
                },
                {
                    "type": "rectangle",
                    "material": "base",
                    "transform": [
                        {"scale": 30},
                        {"rotate": [1, 0, 0], "angle": -90},
                        {"translate": [0, -0.04, 0]},
                    ],
                },
            ],  # fmt: skip
            "lights": sky,
        }
    )
    coated = luxel.scene_from_dict(
        {
            "camera": camera,
            "film": {"resolution": list(res), "filter": POINT_FILTER},
            "materials": {
                "p": {
                    "type": "plastic",
                    "diffuse_reflectance": rho,
                    "int_ior": eta,
                    "nonlinear": True,
                },
            },
            "shapes": [
                {
                    "type": "rectangle",
                    "material": "p",
                    "transform": [{"scale": 30}, {"rotate": [1, 0, 0], "angle": -90}],
                },
            ],  # fmt: skip
            "lights": sky,
        }
    )
    cos_o = -pixel_rays(camera, *res)[..., 1]  # the normal is +y
    F = np.vectorize(lambda c: fresnel_dielectric(c, eta))(cos_o)
    fdr = diffuse_fresnel_reflectance(1.0 / eta)
    expect = F + (1.0 - F) * rho * (1.0 - fdr) / (1.0 - rho * fdr)
    for scene, spp in ((slab, 2048), (coated, 256)):
        image = luxel.render(scene, spp=spp, integrator="path", max_depth=200, seed=5)
        mean, err = stats(image.pixels - expect[..., None])
        assert np.all(np.abs(mean) <= 4.5 * err + 2e-3), (mean, err)
