"""Point and environment lights through the scene format, against closed forms.

Pixel values are compared with answers computed here in numpy from the documented camera
convention (``luxel.cameras.perspective``) and the documented light models: the
irradiance of a point light, ``a L`` on a convex diffuse object in a uniform environment,
and the equirectangular lookup of ``luxel.lights.envmap``. Where an estimator has noise,
two integrators are compared pixel by pixel, within 4.5 standard errors of the mean of
their per-pixel differences (a paired test: pixels are independent estimates).

A box filter of radius 1e-4 pixels puts every sample at its pixel's centre, so a pixel
is a point sample of the image and the numpy answer needs only the centre ray.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from luxel_testing import paired_agree, pixel_rays

import luxel
from luxel.io.images import write_image

POINT_FILTER = {"type": "box", "radius": 1e-4}


FLOOR_CAMERA = {"eye": [0.3, 4.0, -0.2], "look_at": [0.0, 0.0, 0.0], "fov": 50}
FLOOR = {
    "type": "rectangle",
    "material": "white",
    "transform": [{"scale": 10.0}, {"rotate": [1, 0, 0], "angle": -90}],
}


def floor_scene(lights: list[dict], res=(16, 12), filt=POINT_FILTER) -> luxel.Scene:
    return luxel.scene_from_dict(
        {
            "camera": FLOOR_CAMERA,
            "film": {"resolution": list(res), "filter": filt},
            "materials": {"white": {"type": "diffuse", "reflectance": 1.0}},
            "shapes": [FLOOR],
            "lights": lights,
        }
    )


def floor_hits(res=(16, 12)) -> np.ndarray:
    """World points (height, width, 3) where pixel-centre rays meet the floor y = 0."""
    d = pixel_rays(FLOOR_CAMERA, *res)
    eye = np.asarray(FLOOR_CAMERA["eye"], float)
    t = -eye[1] / d[..., 1]
    return eye + t[..., None] * d


def point_radiance(points: np.ndarray, position, intensity) -> np.ndarray:
    """L = E / pi with E = I cos(theta) / d^2 on the white floor (normal +y)."""
    to_light = np.asarray(position, float) - points
    d2 = np.sum(to_light**2, axis=-1)
    cos = to_light[..., 1] / np.sqrt(d2)
    E = np.broadcast_to(np.asarray(intensity, float), (3,)) * (cos / d2)[..., None]
    return E / math.pi


@pytest.mark.parametrize(
    ("integrator", "max_depth"), [("direct", None), ("path", 2), ("path", -1)]
)
def test_point_light_irradiance_on_lambert_floor(integrator, max_depth):
    position, intensity = [0.7, 1.3, -0.4], [3.0, 2.0, 5.0]
    scene = floor_scene([{"type": "point", "position": position, "intensity": intensity}])
    image = luxel.render(scene, spp=2, integrator=integrator, max_depth=max_depth, seed=1)
    expected = point_radiance(floor_hits(), position, intensity)
    # One light and no other emitter: every sample is the closed form, without noise.
    np.testing.assert_allclose(image.pixels, expected, rtol=2e-4)


def test_point_light_over_pixel_footprint(stats):
    """With the one-pixel box filter each pixel is E / pi averaged over its footprint."""
    position, intensity = [-0.2, 0.8, 0.3], 4.0
    res = (12, 12)
    scene = floor_scene(
        [{"type": "point", "position": position, "intensity": intensity}],
        res=res,
        filt="box",
    )
    image = luxel.render(scene, spp=64, integrator="direct", sampler="stratified", seed=4)
    # Reference: a 16 x 16 midpoint rule over each pixel (an 16x finer grid of centres).
    fine = point_radiance(floor_hits((16 * res[0], 16 * res[1])), position, intensity)
    expected = fine.reshape(res[1], 16, res[0], 16, 3).mean(axis=(1, 3))
    # 64 jittered samples of a smooth function: error far below the 1 % tolerance, while
    # a missing cosine or a wrong distance power is off by tens of percent.
    np.testing.assert_allclose(image.pixels, expected, rtol=1e-2)


def luminance(rgb) -> float:
    return float(np.dot(np.broadcast_to(rgb, (3,)), [0.2126, 0.7152, 0.0722]))


def test_two_point_lights_are_chosen_by_power():
    """One light is sampled per vertex: unbiased for E1 + E2, with the power sampler's
    documented pmf.

    Each sample picks light i with pmf p_i proportional to its power 4 pi lum(I_i) and
    returns E_i / (pi p_i): a two-valued estimator whose variance is known exactly, so
    both the mean and the spread of every pixel are checked against closed forms.
    """
    lights = [
        {"type": "point", "position": [0.7, 1.3, -0.4], "intensity": [3.0, 2.0, 5.0]},
        {"type": "point", "position": [-1.0, 0.6, 0.5], "intensity": 0.5, "scale": 2.0},
    ]
    n = 256
    image = luxel.render(
        floor_scene(lights), spp=n, integrator="direct", seed=2, light_sampler="power"
    )
    points = floor_hits()
    L1 = point_radiance(points, [0.7, 1.3, -0.4], [3.0, 2.0, 5.0])
    L2 = point_radiance(points, [-1.0, 0.6, 0.5], [1.0, 1.0, 1.0])
    p1 = luminance([3.0, 2.0, 5.0]) / (luminance([3.0, 2.0, 5.0]) + luminance(1.0))
    p2 = 1.0 - p1
    expected = L1 + L2
    variance = L1**2 / p1 + L2**2 / p2 - expected**2
    z = (image.pixels - expected) / np.sqrt(variance / n + 1e-30)
    npix = z.shape[0] * z.shape[1]
    # Sum of z per channel ~ N(0, npix); mean of z^2 ~ 1 +- 0.1 (chi-square, npix dof).
    z_sum, z2_mean = z.sum(axis=(0, 1)), (z**2).mean(axis=(0, 1))
    assert np.all(np.abs(z_sum) <= 4.5 * math.sqrt(npix)), z_sum
    assert np.all(np.abs(z2_mean - 1.0) < 0.45), z2_mean


def test_randomwalk_cannot_see_point_lights():
    light = {"type": "point", "position": [0.0, 1.0, 0.0], "intensity": 9.0}
    scene = floor_scene([light])
    image = luxel.render(scene, spp=8, integrator="randomwalk", max_depth=4, seed=3)
    assert np.all(image.pixels == 0.0)


def residual_within_noise(image: np.ndarray, expected: np.ndarray, k: float = 4.5):
    """Per-pixel residuals of an unbiased estimate average to zero within k errors."""
    r = (image.astype(np.float64) - expected).reshape(-1, 3)
    mean, err = r.mean(axis=0), r.std(axis=0, ddof=1) / math.sqrt(r.shape[0])
    assert np.all(np.abs(mean) <= k * err + 1e-5 * np.abs(expected).mean()), (mean, err)


def test_point_light_and_sky_are_both_sampled():
    """Light selection between a point light and an environment (its power uses the
    scene's bounding sphere): the floor shows E / pi + L_sky, as it sees only the sky."""
    position, intensity, sky = [0.7, 1.3, -0.4], [3.0, 2.0, 5.0], [0.5, 0.4, 0.3]
    lights = [
        {"type": "point", "position": position, "intensity": intensity},
        {"type": "constant", "radiance": sky},
    ]
    for integrator, max_depth in (("direct", None), ("path", 2)):
        image = luxel.render(
            floor_scene(lights),
            spp=1024,  # the sky outweighs the point light ~100:1 in selection
            integrator=integrator,
            max_depth=max_depth,
            seed=12,
        )
        expected = point_radiance(floor_hits(), position, intensity) + np.asarray(sky)
        residual_within_noise(image.pixels, expected)


# ---- Rectangular area light over the floor -------------------------------------------


def polygon_irradiance(points: np.ndarray, normal, polygon: np.ndarray) -> np.ndarray:
    """Irradiance per unit radiance from a polygon, Lambert's formula (Arvo 1995, eq. 9).

    E / L = 1/2 sum_i theta_i (n . g_i): theta_i the angle the edge i subtends at the
    point, g_i the unit normal of the plane through the point and that edge. ``points``
    (..., 3), ``polygon`` (K, 3) vertices in order; returns (...) float64.
    """
    u = polygon[None, :, :] - points.reshape(-1, 1, 3)
    u /= np.linalg.norm(u, axis=-1, keepdims=True)
    w = np.roll(u, -1, axis=1)
    theta = np.arccos(np.clip(np.sum(u * w, axis=-1), -1.0, 1.0))
    g = np.cross(u, w)
    g /= np.linalg.norm(g, axis=-1, keepdims=True)
    e = 0.5 * np.sum(theta * (g @ np.asarray(normal, float)), axis=-1)
    return np.abs(e).reshape(points.shape[:-1])


LAMP_HALF, LAMP_CENTRE = 0.5, np.array([0.3, 1.2, -0.2])


def lamp_scene(**flags: bool) -> luxel.Scene:
    lamp = {
        "type": "rectangle",
        "material": "black",
        "emission": [2.0, 3.0, 4.0],
        "emission_scale": 1.5,
        # [-1, 1]^2 facing +z -> half-size 0.5 facing -y (down), at LAMP_CENTRE.
        "transform": [
            {"scale": LAMP_HALF},
            {"rotate": [1, 0, 0], "angle": 90},
            {"translate": LAMP_CENTRE.tolist()},
        ],
    } | flags
    return luxel.scene_from_dict(
        {
            "camera": FLOOR_CAMERA,
            "film": {"resolution": [16, 12], "filter": POINT_FILTER},
            "materials": {
                "white": {"type": "diffuse", "reflectance": 1.0},
                "black": {"type": "diffuse", "reflectance": 0.0},
            },
            "shapes": [FLOOR, lamp],
        }
    )


def lamp_blocked() -> np.ndarray:
    """(12, 16) bool: pixels whose centre ray meets the lamp before the floor."""
    d = pixel_rays(FLOOR_CAMERA, 16, 12)
    eye = np.asarray(FLOOR_CAMERA["eye"], float)
    q = eye + ((LAMP_CENTRE[1] - eye[1]) / d[..., 1])[..., None] * d
    return np.all(np.abs(q[..., [0, 2]] - LAMP_CENTRE[[0, 2]]) < LAMP_HALF, axis=-1)


@pytest.mark.parametrize(
    ("integrator", "max_depth"), [("direct", None), ("path", 2), ("path", -1)]
)
def test_rectangle_light_irradiance_on_lambert_floor(integrator, max_depth):
    Le = np.array([2.0, 3.0, 4.0]) * 1.5
    image = luxel.render(
        lamp_scene(), spp=64, integrator=integrator, max_depth=max_depth, seed=13
    )
    corners = LAMP_CENTRE + LAMP_HALF * np.array(
        [[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]]
    )
    expected = polygon_irradiance(floor_hits(), [0, 1, 0], corners)[..., None] * Le
    expected /= math.pi
    # Pixels whose centre ray meets the lamp's dark back first show black.
    blocked = lamp_blocked()
    assert 0 < blocked.sum() < 60
    expected[blocked] = 0.0
    assert np.all(image.pixels[blocked] == 0.0)
    residual_within_noise(image.pixels, expected)
    # And pixel by pixel, loosely (64 samples of the lamp leave up to ~15 % noise): a
    # misplaced, mis-oriented or mis-scaled lamp moves pixels by far more.
    np.testing.assert_allclose(image.pixels, expected, rtol=0.3, atol=2e-3)


def test_flipped_and_twosided_rectangle_lights():
    """flip_normals turns the lamp to face the camera (the floor goes dark); twosided
    emits on both sides (the floor as before, and the camera sees Le on the back)."""
    Le = np.array([2.0, 3.0, 4.0]) * 1.5
    blocked = lamp_blocked()
    down = luxel.render(lamp_scene(), spp=16, integrator="direct", seed=14).pixels
    flipped = luxel.render(
        lamp_scene(flip_normals=True), spp=16, integrator="direct", seed=14
    ).pixels
    np.testing.assert_allclose(flipped[blocked], np.broadcast_to(Le, (blocked.sum(), 3)))
    assert np.all(flipped[~blocked] == 0.0)
    both = luxel.render(
        lamp_scene(twosided=True), spp=16, integrator="direct", seed=14
    ).pixels
    np.testing.assert_allclose(both[blocked], np.broadcast_to(Le, (blocked.sum(), 3)))
    assert np.all(both[~blocked] > 0.0)
    # A two-sided lamp has twice the power, which only changes the selection pmf when
    # there are other lights; here its one-sided estimate of the floor is unchanged.
    residual_within_noise(both[~blocked][None], down[~blocked][None])


# ---- Image environments --------------------------------------------------------------

SPHERE_CAMERA = {"eye": [0, 0, 5], "look_at": [0, 0, 0], "fov": 8}


def sphere_in_env(env: dict, albedo: float = 0.6, res=(12, 12)) -> luxel.Scene:
    """A diffuse unit sphere filling the whole view, inside environment ``env``."""
    return luxel.scene_from_dict(
        {
            "camera": SPHERE_CAMERA,
            "film": {"resolution": list(res), "filter": "box"},
            "materials": {"m": {"type": "diffuse", "reflectance": albedo}},
            "shapes": [{"type": "sphere", "radius": 1.0, "material": "m"}],
            "lights": [env],
        }
    )


def band_image() -> np.ndarray:
    """An 8 x 16 map: dim sky, a bright warm band below the horizon, a hot spot."""
    img = np.full((8, 16, 3), 0.2, np.float32)
    img[5, :] = (6.0, 3.0, 1.0)
    img[1, 11] = (4.0, 8.0, 12.0)
    return img


@pytest.mark.parametrize("integrator", ["path", "direct", "randomwalk"])
def test_constant_envmap_on_convex_diffuse_sphere(integrator, tmp_path, stats):
    # A convex Lambertian object sees only the sky: L = a * L_env, whatever the sampling.
    c = np.array([0.8, 1.0, 1.3], np.float32)
    write_image(tmp_path / "env.exr", np.broadcast_to(c, (4, 8, 3)))
    a = 0.6
    scene = sphere_in_env({"type": "envmap", "file": str(tmp_path / "env.exr")}, a)
    image = luxel.render(scene, spp=32, integrator=integrator, seed=5)
    mean, err = stats(image.pixels)
    expected = a * c.astype(np.float64)
    assert np.all(np.abs(mean - expected) <= 4.5 * err + 2e-5 * expected), (mean, err)


def test_nonconstant_envmap_direct_matches_randomwalk(tmp_path):
    """Importance-sampled env light (direct) vs uniform sphere sampling (randomwalk)."""
    write_image(tmp_path / "band.exr", band_image())
    env = {
        "type": "envmap",
        "file": str(tmp_path / "band.exr"),
        "transform": {"rotate": [1, 0, 0], "angle": 60},
    }
    scene = sphere_in_env(env, res=(16, 16))
    direct = luxel.render(scene, spp=256, integrator="direct", seed=6)
    path = luxel.render(scene, spp=256, integrator="path", max_depth=2, seed=8)
    walk = luxel.render(scene, spp=2048, integrator="randomwalk", max_depth=2, seed=7)
    for image in (direct, path, walk):
        assert np.all(np.isfinite(image.pixels))
    assert direct.pixels.mean() > 0.1  # the band and the spot do light the sphere
    paired_agree(direct.pixels, walk.pixels)
    paired_agree(path.pixels, walk.pixels)


def envmap_uv(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Documented mapping: u = atan2(x, -z) / 2 pi in [0, 1), v = acos(y) / pi."""
    phi = np.arctan2(d[..., 0], -d[..., 2]) % (2.0 * math.pi)
    return phi / (2.0 * math.pi), np.arccos(np.clip(d[..., 1], -1.0, 1.0)) / math.pi


def rotation(axis, degrees) -> np.ndarray:
    """Right-handed rotation about ``axis`` (Rodrigues)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    s, c = math.sin(math.radians(degrees)), math.cos(math.radians(degrees))
    return np.eye(3) + s * k + (1.0 - c) * k @ k


@pytest.mark.parametrize(
    ("look", "rotate", "scale"),
    [
        ([0.0, 0.0, 1.0], None, 1.0),  # image centre
        ([1.0, 0.1, 0.0], None, 1.0),  # u = 1/4
        ([-1.0, -0.3, 0.2], None, 2.0),  # u = 3/4
        ([0.3, 0.6, -1.0], None, 1.0),  # near the left/right seam
        ([0.5, -0.2, 1.0], ([0.0, 1.0, 0.0], 90.0), 1.0),
        ([0.2, 0.4, -0.7], ([1.0, 1.0, 0.0], 35.0), 0.5),
    ],
)
def test_environment_seen_by_camera_rays(look, rotate, scale, tmp_path):
    """Escaping camera rays show texel (floor(v H), floor(u W)) of the map, x scale."""
    rng = np.random.default_rng(11)
    img = rng.random((8, 16, 3)).astype(np.float32) * 4.0
    write_image(tmp_path / "env.exr", img)
    env = {"type": "envmap", "file": str(tmp_path / "env.exr"), "scale": scale}
    to_world = np.eye(3)
    if rotate is not None:
        env["transform"] = {"rotate": rotate[0], "angle": rotate[1]}
        to_world = rotation(*rotate)
    camera = {"eye": [0, 0, 0], "look_at": look, "fov": 40}
    res = (12, 10)
    scene = luxel.scene_from_dict(
        {
            "camera": camera,
            "film": {"resolution": list(res), "filter": POINT_FILTER},
            "materials": {"unused": {"type": "diffuse"}},
            "lights": [env],
        }
    )
    image = luxel.render(scene, spp=1, integrator="path", seed=0)
    # World direction -> map frame is the inverse (transpose) of the rotation.
    d_map = pixel_rays(camera, *res) @ to_world
    u, v = envmap_uv(d_map)
    rows = np.minimum((v * img.shape[0]).astype(int), img.shape[0] - 1)
    cols = np.minimum((u * img.shape[1]).astype(int), img.shape[1] - 1)
    expected = img[rows, cols] * scale
    # A 40 degree view spans several 22.5-degree texels; a pixel centre within 1e-6 of a
    # texel edge would be ambiguous, so check there is none.
    fu, fv = u * img.shape[1] % 1.0, v * img.shape[0] % 1.0
    assert np.min(np.minimum(fu, 1 - fu)) > 1e-4 and np.min(np.minimum(fv, 1 - fv)) > 1e-4
    assert len(np.unique(expected.reshape(-1, 3), axis=0)) >= 3
    np.testing.assert_allclose(image.pixels, expected, rtol=1e-6)


WALL_CAMERA = {"eye": [28.0, 3.5, 0.0], "look_at": [-5.0, 12.0, 3.0], "fov": 10}


@pytest.mark.parametrize(
    ("center", "radius", "radiance"),
    [((0.0, 6.5, -2.8), 1.0, 7.6), ((0.0, 6.5, 2.7), 0.05, 3000.0)],
)
@pytest.mark.parametrize("integrator", ["direct", "path"])
def test_sphere_light_on_a_wall_far_from_the_origin(center, radius, radiance, integrator):
    """veach-mis's backdrop: a wall at x = -5 lit obliquely by one sphere light.

    The closed form of a sphere fully above the horizon, E = pi L (r / d)^2 cos theta,
    per pixel. Shadow rays that run from the offset origin along the sampled direction
    (instead of to the offset point on the light) were blocked by the sphere itself
    near its silhouette: 0.5 % too dark here, which this test resolves (error bar
    below 0.1 %).
    """
    res = (12, 8)
    scene = luxel.scene_from_dict(
        {
            "camera": WALL_CAMERA,
            "film": {"resolution": list(res), "filter": POINT_FILTER},
            "materials": {
                "grey": {"type": "diffuse", "reflectance": 0.5},
                "black": {"type": "diffuse", "reflectance": 0.0},
            },
            "shapes": [
                {
                    "type": "rectangle",
                    "material": "grey",
                    "transform": [
                        {"scale": 30.0},
                        {"rotate": [0, 1, 0], "angle": 90},
                        {"translate": [-5.0, 0.0, 0.0]},
                    ],
                },
                {
                    "type": "sphere",
                    "center": list(center),
                    "radius": radius,
                    "material": "black",
                    "emission": [radiance] * 3,
                },
            ],
        }
    )
    kw = {"max_depth": 2} if integrator == "path" else {}
    image = luxel.render(scene, spp=256, integrator=integrator, seed=3, **kw)
    d = pixel_rays(WALL_CAMERA, *res)
    eye = np.asarray(WALL_CAMERA["eye"], float)
    p = eye + ((-5.0 - eye[0]) / d[..., 0])[..., None] * d
    to_c = np.asarray(center) - p
    dist = np.linalg.norm(to_c, axis=-1)
    cos = to_c[..., 0] / dist
    assert np.all(np.arccos(cos) + np.arcsin(radius / dist) < math.pi / 2)
    expected = 0.5 / math.pi * math.pi * radiance * (radius / dist) ** 2 * cos
    rel = image.pixels[..., 0].astype(np.float64) / expected - 1.0
    se = rel.std(ddof=1) / math.sqrt(rel.size)
    assert se < 1e-3, se
    assert abs(rel.mean()) < 4.0 * se + 2e-4, (rel.mean(), se)
