"""``irradiance_cache``: closed forms, gradients against finite differences of the same
estimator, agreement with ``path``, determinism, and the cache file."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile

import numba
import numpy as np
import pytest

import luxel
from luxel.errors import LuxelError
from luxel.integrators.irradiance_cache import compute_records, diagnostic_image
from luxel.integrators.irradiance_records import WEIGHT_WARD, Records, octree_arrays
from luxel.scene.compile import compile_scene

SKY = 0.8  # radiance of the uniform environment


def sky_scene(wall: bool) -> luxel.Scene:
    """A floor (y = 0, albedo 0.5) under a uniform sky; optionally a wall at x = 0
    (facing +x, 1 high, 20 wide)."""
    shapes = [
        {
            "type": "rectangle",
            "material": "m",
            "transform": [{"scale": 100.0}, {"rotate": [1, 0, 0], "angle": -90}],
        }
    ]
    if wall:
        shapes.append(
            {
                "type": "rectangle",
                "material": "m",
                "transform": [
                    {"scale": [10.0, 0.5, 1.0]},
                    {"rotate": [0, 1, 0], "angle": 90},
                    {"translate": [0.0, 0.5, 0.0]},
                ],
            }
        )
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0.0, 1.0, 0.0], "look_at": [0.0, 0.0, 0.0],
                       "up": [0, 0, -1], "fov": 30},
            "film": {"resolution": [8, 8], "filter": "box"},
            "materials": {"m": {"type": "diffuse", "reflectance": 0.5}},
            "shapes": shapes,
            "lights": [{"type": "constant", "radiance": SKY}],
        }
    )  # fmt: skip


def gather(scene, points, normals, *, M=16, N=32, streams=1, emitted=True):
    """Records at ``points`` (each with ``streams`` random streams), total irradiance."""
    data = compile_scene(scene)
    points = np.repeat(np.asarray(points, np.float64), streams, axis=0)
    normals = np.repeat(np.asarray(normals, np.float64), streams, axis=0)
    k = points.shape[0]
    ids = np.tile(np.arange(streams, dtype=np.int64), k // streams)
    empty = octree_arrays(Records.empty(), np.zeros(3), 1.0)
    E, gr, gt, rh, rm, *_ = compute_records(
        data, empty, points, np.tile([0.0, 1.0, 0.0], (k, 1)), normals, ids,
        np.zeros(k, np.int64), 7, M, N, emitted, False, 0.15, WEIGHT_WARD, True,
    )  # fmt: skip
    return E, gr, gt, rh, rm


def test_plane_under_uniform_sky_has_irradiance_pi_L():
    E, gr, gt, rh, _ = gather(
        sky_scene(False), [[0.3, 0.0, -0.2]], [[0, 1, 0]], streams=4
    )
    # Every ray escapes to L: the stratified estimate is exact, gradients vanish.
    np.testing.assert_allclose(E, math.pi * SKY, rtol=1e-9)
    assert np.all(np.abs(gt) < 1e-12)
    # grad_r of a uniform sky: the tan-weighted sum over a full azimuth cancels.
    assert np.all(np.abs(gr) < 1e-9)
    assert np.all(np.isinf(rh))


def test_corner_translational_gradient_matches_finite_differences():
    scene = sky_scene(True)
    x, h, streams = 0.6, 0.05, 16
    pts = [[x - h, 0.0, 0.0], [x, 0.0, 0.0], [x + h, 0.0, 0.0]]
    E, _, gt, _, _ = gather(scene, pts, [[0, 1, 0]] * 3, streams=streams)
    E = E.reshape(3, streams, 3).mean(axis=1)
    grad = gt.reshape(3, streams, 3, 3).mean(axis=1)[1]  # at x: (channel, xyz)
    fd = (E[2] - E[0]) / (2 * h)
    # The wall (darker than the sky) blocks less sky farther away: E grows with x.
    assert np.all(fd > 0.05 * SKY)
    np.testing.assert_allclose(grad[:, 0], fd, rtol=0.06)
    # No variation along the wall, and nothing normal to the floor by construction.
    assert np.all(np.abs(grad[:, 2]) < 0.1 * np.abs(fd))
    assert np.all(np.abs(grad[:, 1]) < 1e-9)


def test_rotational_gradient_matches_rotating_the_normal():
    scene = sky_scene(True)
    d, streams = 0.05, 16
    p = [0.4, 0.0, 0.0]
    # Rotate the floor normal +y about the z axis (parallel to the wall) by -d, 0, +d.
    normals = [[-math.sin(a), math.cos(a), 0.0] for a in (-d, 0.0, d)]
    E, gr, _, _, _ = gather(scene, [p] * 3, normals, streams=streams)
    E = E.reshape(3, streams, 3).mean(axis=1)
    grad = gr.reshape(3, streams, 3, 3).mean(axis=1)[1]
    # n(a) = n cos a + (z x n) sin a, so dE/da = z . grad_r (module docstring).
    fd = (E[2] - E[0]) / (2 * math.sin(d))
    # Tilting toward the wall (+z rotation turns +y toward -x) sees more wall: darker.
    assert np.all(fd < 0.0)
    np.testing.assert_allclose(grad[:, 2], fd, rtol=0.06)
    assert np.all(np.abs(grad[:, 0]) < 0.1 * np.abs(fd))


def furnace(albedo: float, Le: float) -> luxel.Scene:
    """The camera inside a closed Lambertian sphere (radius 2) emitting ``Le``."""
    return luxel.scene_from_dict(
        {
            "camera": {"eye": [0, 0, 0], "look_at": [0, 0, -1], "fov": 90},
            "film": {"resolution": [8, 8], "filter": "box"},
            "materials": {"wall": {"type": "diffuse", "reflectance": albedo}},
            "shapes": [{"type": "sphere", "radius": 2.0, "material": "wall",
                        "emission": Le, "flip_normals": True}],
        }
    )  # fmt: skip


@pytest.mark.parametrize("emitted", [False, True])
def test_path_traced_gather_sees_every_bounce_in_a_furnace(emitted):
    # Radiance everywhere in the furnace is Le / (1 - a); the gather rays' paths
    # (max_bounces = 0) collect all of it: E = pi Le / (1 - a) in total, and
    # pi a Le / (1 - a) without the emission of the gather hits (what is cached).
    a, Le, streams = 0.6, 1.0, 8
    data = compile_scene(furnace(a, Le))
    points = np.tile([0.0, -2.0, 0.0], (streams, 1))
    up = np.tile([0.0, 1.0, 0.0], (streams, 1))
    empty = octree_arrays(Records.empty(), np.zeros(3), 1.0)
    E, gr, gt, *_ = compute_records(
        data, empty, points, up, up, np.arange(streams, dtype=np.int64),
        np.zeros(streams, np.int64), 11, 8, 16, emitted, False, 0.15, WEIGHT_WARD, True,
        True, -1, 5,
    )  # fmt: skip
    expected = math.pi * Le * (1.0 if emitted else a) / (1.0 - a)
    mean = E.mean(axis=0)
    err = E.std(axis=0, ddof=1) / math.sqrt(streams)
    assert np.all(err < 0.05 * expected)  # 128 rays a record: a few per cent
    np.testing.assert_allclose(mean, expected, atol=4.5 * err.max() + 1e-9)


def test_gather_variance_estimate_matches_the_spread_of_records():
    # In the furnace every cell's radiance has the same distribution, so the
    # neighbouring-cell estimate of Var(E) (what the adaptive gathers act on) must
    # match the variance of E across independent streams.
    a, Le, streams = 0.6, 1.0, 64
    data = compile_scene(furnace(a, Le))
    points = np.tile([0.0, -2.0, 0.0], (streams, 1))
    up = np.tile([0.0, 1.0, 0.0], (streams, 1))
    empty = octree_arrays(Records.empty(), np.zeros(3), 1.0)
    out = compute_records(
        data, empty, points, up, up, np.arange(streams, dtype=np.int64),
        np.zeros(streams, np.int64), 5, 4, 8, False, False, 0.15, WEIGHT_WARD, True,
        True, -1, 5,
    )  # fmt: skip
    E, var = out[0], out[9]
    ratio = var.mean(axis=0) / E.var(axis=0, ddof=1)
    # The sample variance of 64 values is itself uncertain by sqrt(2/63) ~ 18 %.
    assert np.all((ratio > 0.6) & (ratio < 1.6)), ratio


def test_adaptive_gathers_add_rounds_only_where_the_error_asks():
    kw = dict(integrator="irradiance_cache", spp=1, seed=3)
    base = {"m": 4, "n": 8, "prepass": 4}
    # Under a uniform sky every ray sees the same radiance: no variance, one round.
    sky = luxel.render(sky_scene(False), options={**base, "gather_error": 0.01}, **kw)
    assert all(g["rays_per_record"] == 32
               for g in sky.metadata["prepare"]["gather_rounds"])  # fmt: skip
    # In the furnace the path-traced rays are noisy: a tight target takes every round.
    hot = luxel.render(furnace(0.6, 1.0),
                       options={**base, "gather_error": 1e-4, "gather_rounds": 3},
                       **kw)  # fmt: skip
    rounds = hot.metadata["prepare"]["gather_rounds"]
    assert rounds and all(g["max_rounds_used"] == 3 for g in rounds)
    off = luxel.render(furnace(0.6, 1.0), options={**base, "gather_error": 0.0}, **kw)
    assert off.metadata["prepare"]["gather_rounds"] == []


@pytest.mark.parametrize("options", [{"regathers": 1}, {"gather_error": 0.01}])
def test_furnace_render_with_regathers_or_more_rays_stays_unbiased(options, stats):
    a, Le = 0.5, 1.0
    image = luxel.render(furnace(a, Le), integrator="irradiance_cache", spp=16, seed=2,
                         options={"m": 8, "n": 16, "prepass": 4, **options})  # fmt: skip
    mean, err = stats(image.pixels)
    np.testing.assert_allclose(mean, Le / (1.0 - a), rtol=0.02, atol=4.5 * err.max())


@pytest.mark.parametrize("min_depth", [1, 3])
def test_furnace_render_is_le_over_one_minus_albedo(min_depth, stats):
    # L = Le / (1 - a); paths of >= 3 segments carry Le a^2 / (1 - a).
    a, Le = 0.5, 1.0
    image = luxel.render(furnace(a, Le), integrator="irradiance_cache", spp=16, seed=2,
                         options={"m": 8, "n": 16, "prepass": 4,
                                  "min_depth": min_depth})  # fmt: skip
    mean, err = stats(image.pixels)
    expected = Le * a ** (min_depth - 1) / (1.0 - a)
    # Noise of the records (the same few records behind every pixel) is not in `err`.
    np.testing.assert_allclose(mean, expected, rtol=0.02, atol=4.5 * err.max())


def test_render_of_plane_under_sky_is_albedo_times_L(stats):
    # The floor sees only sky (direct light): the cache holds zero indirect light and
    # the image is rho L from light sampling plus the MIS-weighted BSDF half.
    image = luxel.render(sky_scene(False), integrator="irradiance_cache", spp=16,
                         options={"m": 4, "n": 8})  # fmt: skip
    mean, err = stats(image.pixels)
    np.testing.assert_allclose(mean, 0.5 * SKY, atol=4.5 * err.max() + 1e-6)
    assert image.metadata["prepare"]["records"] > 0
    assert image.metadata["prepare"]["lookup_misses"] == 0


CORNELL = dict(spp=4, resolution=(24, 24), seed=3)
CORNELL_OPTIONS = {"m": 8, "n": 16, "prepass": 8}


def test_cornell_box_is_finite_and_close_to_path():
    scene = luxel.load()
    # The same camera samples in both (seed, spp): at 24 x 24 pixels which samples
    # see the light would otherwise move the means by several per cent.
    ic = luxel.render(scene, integrator="irradiance_cache", options=CORNELL_OPTIONS,
                      **{**CORNELL, "spp": 32})  # fmt: skip
    assert np.all(np.isfinite(ic.pixels)) and ic.metadata["invalid_samples"] == 0
    ref = luxel.render(scene, integrator="path", **{**CORNELL, "spp": 32})
    ratio = ic.pixels.mean(axis=(0, 1)) / ref.pixels.mean(axis=(0, 1))
    # All bounces (path-traced gathers): the same light as path, up to the
    # interpolation's bias and ~1 % noise of the path reference at this size.
    assert np.all((ratio > 0.96) & (ratio < 1.04)), ratio
    info = ic.metadata["prepare"]
    assert info["records"] > 10 and info["mean_records_per_lookup"] >= 1.0


def test_same_seed_same_bits_for_any_thread_count():
    scene = luxel.load()
    kw = dict(integrator="irradiance_cache", options=CORNELL_OPTIONS, **CORNELL)
    a = luxel.render(scene, threads=1, **kw)
    b = luxel.render(scene, threads=numba.config.NUMBA_NUM_THREADS, **kw)
    assert a.pixels.tobytes() == b.pixels.tobytes()
    assert a.metadata["prepare"]["records"] == b.metadata["prepare"]["records"]
    c = luxel.render(scene, **{**kw, "seed": 4})
    assert c.pixels.tobytes() != a.pixels.tobytes()


def test_cache_file_round_trip(tmp_path):
    scene = luxel.load()
    path = tmp_path / "cornell.irc"
    kw = dict(integrator="irradiance_cache", options=CORNELL_OPTIONS, **CORNELL)
    first = luxel.render(scene, cache_file=path, **kw)
    assert path.is_file() and not first.metadata["prepare"]["loaded"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["cornell.irc"]  # no temp left
    second = luxel.render(scene, cache_file=path, **kw)
    assert second.metadata["prepare"]["loaded"]
    assert second.metadata["prepare"]["records"] == first.metadata["prepare"]["records"]
    assert second.pixels.tobytes() == first.pixels.tobytes()


def test_mismatched_cache_file_is_refused_in_one_line(tmp_path):
    scene = luxel.load()
    path = tmp_path / "c.irc"
    kw = dict(integrator="irradiance_cache", **CORNELL)
    luxel.render(scene, cache_file=path, options=CORNELL_OPTIONS, **kw)
    with pytest.raises(LuxelError, match="other settings") as err:
        luxel.render(scene, cache_file=path, options={**CORNELL_OPTIONS, "a": 0.3}, **kw)
    assert "c.irc" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(LuxelError, match="different scene"):
        luxel.render(sky_scene(False), cache_file=path, integrator="irradiance_cache",
                     spp=1, options=CORNELL_OPTIONS)  # fmt: skip


@pytest.mark.parametrize("content", [b"", b"not a zip file at all", b"PK\x03\x04junk"])
def test_corrupt_cache_file_is_refused_in_one_line(tmp_path, content):
    path = tmp_path / "bad.irc"
    path.write_bytes(content)
    with pytest.raises(LuxelError, match="bad.irc") as err:
        luxel.render(sky_scene(False), cache_file=path, integrator="irradiance_cache",
                     spp=1, options={"m": 4, "n": 8})  # fmt: skip
    assert "\n" not in str(err.value)


def test_bad_options_are_reported():
    with pytest.raises(LuxelError, match="weight"):
        luxel.render(sky_scene(False), integrator="irradiance_cache", spp=1,
                     options={"weight": "nearest"})  # fmt: skip
    with pytest.raises(LuxelError, match="prepass"):
        luxel.render(sky_scene(False), integrator="irradiance_cache", spp=1,
                     options={"prepass": 3})  # fmt: skip


def test_diagnostic_image_marks_records_and_radii():
    base = luxel.load()
    scene = luxel.Scene(
        **{**base.__dict__, "camera": base.camera.with_resolution((24, 24))}
    )
    image = luxel.render(
        scene, integrator="irradiance_cache", spp=1, options=CORNELL_OPTIONS
    )
    out = diagnostic_image(image.pixels, compile_scene(scene), options=CORNELL_OPTIONS)
    assert out.shape == (24, 24, 3) and out.dtype == np.float32
    assert np.all((out >= 0.0) & (out <= 1.0))
    # Some pixels hold record dots (pure white), most are image + heat map.
    white = np.all(out == 1.0, axis=2)
    assert 0 < white.sum() < white.size


def test_single_bounce_cache_matches_path_of_three_segments():
    # max_bounces = 1 caches light that reached the gather hit directly: the image is
    # then the path tracer's with paths of at most camera - p - hit - light.
    scene = luxel.load()
    kw = {**CORNELL, "spp": 32}
    ic = luxel.render(scene, integrator="irradiance_cache",
                      options={**CORNELL_OPTIONS, "max_bounces": 1}, **kw)  # fmt: skip
    ref = luxel.render(scene, integrator="path", max_depth=3, **kw)
    ratio = ic.pixels.mean(axis=(0, 1)) / ref.pixels.mean(axis=(0, 1))
    np.testing.assert_allclose(ratio, 1.0, atol=0.03)


def test_kernels_stay_valid_python():
    # NUMBA_DISABLE_JIT=1 (the kernels stay valid Python) builds the same cache and image.
    code = (
        "import luxel, numpy as np, sys;"
        "img = luxel.render(luxel.load(), integrator='irradiance_cache', spp=1,"
        " resolution=(4, 4), options={'m': 2, 'n': 3, 'prepass': 2, 'max_bounces': 2});"
        "np.save(sys.argv[1], img.pixels)"
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "nojit.npy")
        env = dict(os.environ, NUMBA_DISABLE_JIT="1")
        done = subprocess.run([sys.executable, "-c", code, out], env=env,
                              capture_output=True, text=True, timeout=300)  # fmt: skip
        assert done.returncode == 0, done.stderr
        nojit = np.load(out)
    options = {"m": 2, "n": 3, "prepass": 2, "max_bounces": 2}
    # Without the JIT the rays are luxel's BVH's (Embree is called from compiled code
    # only); the cache's choices follow the hits to the last bit, so compare like with
    # like.
    jit = luxel.render(luxel.load(), integrator="irradiance_cache", spp=1,
                       resolution=(4, 4), options=options, accel="bvh")  # fmt: skip
    np.testing.assert_allclose(nojit, jit.pixels, rtol=1e-4, atol=1e-6)
