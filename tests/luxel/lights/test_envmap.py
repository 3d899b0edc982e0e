"""Image environment: mapping, orientation, chi-square vs env_pdf, MC integral."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from luxel.errors import LuxelError
from luxel.kernel.scene_data import empty_geometry
from luxel.lights import ImageEnvironment, compile_lights
from luxel.lights.envmap import direction_to_uv, uv_to_direction

H, W = 8, 16
N = 40000


def _rot(axis, angle):
    """Rodrigues rotation matrix."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


R = _rot((0.3, 1.0, -0.4), 0.9)


def _image(seed):
    rng = np.random.default_rng(seed)
    img = rng.random((H, W, 3)).astype(np.float32) * np.array([1.0, 2.0, 0.5], np.float32)
    img[rng.random((H, W)) < 0.25] = 0.0  # black texels must never be sampled
    img[0, 3] = 40.0  # a bright texel near the pole
    return img


def _scene(lk, img, to_world=R, scale=1.0):
    env = ImageEnvironment(img, scale=scale, to_world=to_world)
    return lk.make_scene([env], empty_geometry(), n_shapes=0)


def _uniform_sphere_dirs(seed, n):
    u = np.random.default_rng(seed).random((n, 2))
    z = 1.0 - 2.0 * u[:, 0]
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = 2.0 * np.pi * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def test_mapping_convention():
    """Mitsuba's convention: +y up, image centre toward +z, u = 1/4 toward +x."""
    cases = {
        (0.0, 0.0, 1.0): (0.5, 0.5),
        (1.0, 0.0, 0.0): (0.25, 0.5),
        (-1.0, 0.0, 0.0): (0.75, 0.5),
        (0.0, 0.0, -1.0): (0.0, 0.5),
    }
    for d, uv in cases.items():
        assert direction_to_uv(d) == pytest.approx(uv, abs=1e-12)
        np.testing.assert_allclose(uv_to_direction(*uv), d, atol=1e-12)
    assert direction_to_uv((0.0, 1.0, 0.0))[1] == 0.0
    assert direction_to_uv((0.0, -1.0, 0.0))[1] == 1.0
    for u, v in np.random.default_rng(0).random((100, 2)):
        d = uv_to_direction(u, v)
        assert np.linalg.norm(d) == pytest.approx(1.0)
        assert direction_to_uv(d) == pytest.approx((u, v), abs=1e-9)


def test_orientation_in_world(lk):
    """The image centre texel lights world direction to_world @ +z, row 0 the top."""
    img = np.zeros((H, W, 3), np.float32)
    img[H // 2, W // 2] = (1.0, 2.0, 3.0)
    img[0, :] = 0.5  # top row
    rot = _rot((0.0, 1.0, 0.0), np.pi / 2)  # map +z -> world +x
    scene = _scene(lk, img, to_world=rot, scale=2.0)
    centre = uv_to_direction((W // 2 + 0.5) / W, (H // 2 + 0.5) / H)
    d = np.array([rot @ centre, rot @ np.array([0.0, 0.99, 0.14])])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    Le, _ = lk.env_many(scene, d)
    np.testing.assert_allclose(Le, [[2.0, 4.0, 6.0], [1.0, 1.0, 1.0]])
    assert np.allclose(rot @ np.array([0.0, 0.0, 1.0]), [1.0, 0.0, 0.0])


def test_sampling_chi_square_against_env_pdf(lk):
    img = _image(1)
    scene = _scene(lk, img)
    wi, Li, pdf, dist, delta = lk.sample_many(
        scene, 0, np.zeros(3), np.random.default_rng(2).random((N, 2))
    )
    assert np.all(np.isinf(dist)) and not delta.any() and np.all(pdf > 0.0)
    Le, env_pdf = lk.env_many(scene, wi)
    np.testing.assert_allclose(env_pdf, pdf, rtol=1e-6)
    np.testing.assert_allclose(Le, Li, rtol=1e-6)
    # Texel of each sample, found through the documented mapping in the map's frame.
    local = wi @ R  # R^T wi, row-wise
    uv = np.array([direction_to_uv(d) for d in local])
    cell = np.minimum((uv[:, 1] * H).astype(int), H - 1) * W + np.minimum(
        (uv[:, 0] * W).astype(int), W - 1
    )
    counts = np.bincount(cell, minlength=H * W)
    # Expected: env_pdf integrated over each texel's solid angle (4x4 sub-cells).
    s = 4
    uu = (np.arange(W * s) + 0.5) / (W * s)
    edges = np.arange(H * s + 1) / (H * s) * np.pi
    vv = (np.arange(H * s) + 0.5) / (H * s)
    d_omega = 2.0 * np.pi / (W * s) * (np.cos(edges[:-1]) - np.cos(edges[1:]))
    grid = np.array([uv_to_direction(u, v) for v in vv for u in uu])
    _, p_grid = lk.env_many(scene, np.ascontiguousarray(grid @ R.T))
    mass = (
        (p_grid.reshape(H * s, W * s) * d_omega[:, None]).reshape(H, s, W, s).sum((1, 3))
    )
    assert mass.sum() == pytest.approx(1.0, rel=1e-3)  # env_pdf is normalised
    expected = mass.ravel() * N
    lum = (img.astype(float) @ [0.2126, 0.7152, 0.0722]).ravel()
    assert np.all(counts[lum == 0.0] == 0) and np.all(expected[lum == 0.0] == 0.0)
    keep = expected > 5.0
    obs = counts[keep]
    exp = expected[keep] * obs.sum() / expected[keep].sum()
    assert stats.chisquare(obs, exp).pvalue > 1e-3


def test_importance_sampled_integral(lk):
    """E[Le / pdf] over importance samples = sum of texel radiance x solid angle."""
    img = _image(3)
    scene = _scene(lk, img, scale=0.5)
    wi, Li, pdf, _, _ = lk.sample_many(
        scene, 0, np.zeros(3), np.random.default_rng(4).random((N, 2))
    )
    f = Li / pdf[:, None]
    edges = np.arange(H + 1) / H * np.pi
    row_omega = 2.0 * np.pi / W * (np.cos(edges[:-1]) - np.cos(edges[1:]))
    exact = 0.5 * (img.astype(float) * row_omega[:, None, None]).sum((0, 1))
    mean = f.mean(0)
    se = f.std(0, ddof=1) / np.sqrt(N)
    assert np.all(np.abs(mean - exact) <= 4.0 * se) and np.all(se < 0.02 * exact)
    # The same integral by uniform sampling of env_Le, an independent estimator.
    d = _uniform_sphere_dirs(5, 200000)
    Le, _ = lk.env_many(scene, d)
    g = Le * 4.0 * np.pi
    se_u = g.std(0, ddof=1) / np.sqrt(g.shape[0])
    assert np.all(np.abs(g.mean(0) - exact) <= 4.0 * se_u)


def test_compiled_fields_and_power():
    img = _image(6)
    fields = compile_lights(
        [ImageEnvironment(img, scale=2.0)], empty_geometry(), np.zeros(3), 3.0
    )
    assert fields["env_light"] == 0
    assert fields["env_image"].dtype == np.float32 and fields["env_image"].shape == (
        H,
        W,
        3,
    )
    assert fields["env_marginal_cdf"].shape == (H + 1,)
    assert fields["env_conditional_cdf"].shape == (H, W + 1)
    assert fields["env_func_int"].shape == (H + 1,)
    edges = np.arange(H + 1) / H * np.pi
    row_omega = 2.0 * np.pi / W * (np.cos(edges[:-1]) - np.cos(edges[1:]))
    lum = img.astype(float) @ [0.2126, 0.7152, 0.0722]
    mean_lum = 2.0 * (lum * row_omega[:, None]).sum() / (4 * np.pi)
    assert fields["light_params"][0, 11] == pytest.approx(mean_lum)
    assert fields["light_params"][0, 10] == pytest.approx(
        np.pi * 4 * np.pi * 9.0 * mean_lum
    )


def test_poles_and_black_image(lk):
    scene = _scene(lk, np.zeros((4, 4, 3), np.float32), to_world=np.eye(3))
    _, Li, pdf, _, _ = lk.sample_many(
        scene, 0, np.zeros(3), np.random.default_rng(7).random((100, 2))
    )
    assert np.all(Li == 0.0)
    _, p = lk.env_many(scene, np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]]))
    assert np.all(p == 0.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"image": np.zeros((4, 4))},
        {"image": np.zeros((4, 4, 4))},
        {"image": -np.ones((2, 2, 3))},
        {"image": np.full((2, 2, 3), np.inf)},
        {"image": np.ones((2, 2, 3)), "scale": -1.0},
        {"image": np.ones((2, 2, 3)), "to_world": 2.0 * np.eye(3)},
        {"image": np.ones((2, 2, 3)), "to_world": np.diag([1.0, 1.0, -1.0])},
        {"image": np.ones((2, 2, 3)), "to_world": np.eye(2)},
    ],
)
def test_validation(kwargs):
    with pytest.raises(LuxelError):
        ImageEnvironment(**kwargs)


def test_image_is_copied_read_only():
    img = np.ones((2, 2, 3), np.float64)
    env = ImageEnvironment(img)
    img[:] = 5.0
    assert env.image.dtype == np.float32 and np.all(env.image == 1.0)
    assert not env.image.flags.writeable
