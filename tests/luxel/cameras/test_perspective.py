"""PerspectiveCamera and generate_ray against closed-form projective geometry."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import stats

from luxel.cameras import PerspectiveCamera, generate_ray
from luxel.errors import LuxelError
from luxel.kernel.scene_data import CAMERA_PARAMS

RNG_SEED = 20261214


def _ray(params, fx, fy, u1=0.5, u2=0.5):
    """generate_ray as numpy arrays: (o, d, rx_o, rx_d, ry_o, ry_d), each (3,)."""
    return [np.array(v) for v in generate_ray(params, float(fx), float(fy), u1, u2)]


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _random_camera(rng, **kwargs) -> PerspectiveCamera:
    eye = rng.uniform(-5, 5, 3)
    look_at = eye + rng.normal(size=3) * rng.uniform(0.5, 10.0)
    up = rng.normal(size=3)
    args = dict(
        eye=tuple(eye),
        look_at=tuple(look_at),
        up=tuple(up),
        fov=rng.uniform(10, 120),
        resolution=(int(rng.integers(1, 400)), int(rng.integers(1, 400))),
    )
    args.update(kwargs)
    return PerspectiveCamera(**args)


def _independent_view(cam: PerspectiveCamera):
    """OpenGL-style look-at basis (right, up, back), built without the camera's code."""
    back = _unit(np.subtract(cam.eye, cam.look_at))
    right = _unit(np.cross(cam.up, back))
    up = np.cross(back, right)
    return right, up, back


def _tangents(fov, axis, width, height):
    """(tan_x, tan_y) for fov along the named axis; square pixels."""
    t = math.tan(math.radians(fov) / 2)
    if axis == "smaller":
        axis = "x" if width <= height else "y"
    if axis == "larger":
        axis = "x" if width >= height else "y"
    if axis == "x":
        return t, t * height / width
    if axis == "y":
        return t * width / height, t
    diag = math.sqrt(width**2 + height**2)
    return t * width / diag, t * height / diag


def _hit_plane(o, d, q, n):
    t = np.dot(q - o, n) / np.dot(d, n)
    return o + t * d


# ---- Geometry of the pinhole --------------------------------------------------------


@pytest.mark.parametrize("lens_radius", [0.0, 0.3])
def test_central_ray_points_at_look_at(lens_radius):
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20):
        cam = _random_camera(rng, lens_radius=lens_radius)
        w, h = cam.resolution
        # The lens centre is the concentric map's image of (0.5, 0.5).
        o, d, *_ = _ray(cam.params(), w / 2, h / 2, 0.5, 0.5)
        np.testing.assert_allclose(o, cam.eye, atol=1e-12)
        np.testing.assert_allclose(
            d, _unit(np.subtract(cam.look_at, cam.eye)), atol=1e-12
        )
        assert abs(np.linalg.norm(d) - 1) < 1e-12


@pytest.mark.parametrize("fov_axis", ["x", "y", "smaller", "larger", "diagonal"])
@pytest.mark.parametrize("resolution", [(320, 200), (150, 300), (64, 64)])
def test_pixel_ray_hits_pinhole_projection(fov_axis, resolution):
    """A ray through film point f hits a plane at a point that projects back onto f."""
    rng = np.random.default_rng(RNG_SEED + 1)
    width, height = resolution
    for _ in range(10):
        cam = _random_camera(rng, fov_axis=fov_axis, resolution=resolution)
        right, up, back = _independent_view(cam)
        tan_x, tan_y = _tangents(cam.fov, fov_axis, width, height)
        # A plane through look_at, tilted but facing the camera.
        n = _unit(back + 0.4 * rng.normal(size=3))
        p = cam.params()
        checked = 0
        for _ in range(10):
            fx, fy = rng.uniform(0, width), rng.uniform(0, height)
            o, d, *_ = _ray(p, fx, fy)
            assert abs(np.linalg.norm(d) - 1) < 1e-12
            if np.dot(np.asarray(cam.look_at) - o, n) / np.dot(d, n) <= 0:
                continue  # a wide fov can look past the tilted plane's horizon
            checked += 1
            x = _hit_plane(o, d, np.asarray(cam.look_at), n) - np.asarray(cam.eye)
            depth = -np.dot(x, back)
            fx_proj = width / 2 * (1 + np.dot(x, right) / depth / tan_x)
            fy_proj = height / 2 * (1 - np.dot(x, up) / depth / tan_y)
            assert fx_proj == pytest.approx(fx, abs=1e-7 * width)
            assert fy_proj == pytest.approx(fy, abs=1e-7 * height)
        assert checked >= 3


@pytest.mark.parametrize(
    ("fov_axis", "a", "b"),
    [
        ("x", (0, 0.5), (1, 0.5)),
        ("y", (0.5, 0), (0.5, 1)),
        ("smaller", (0.5, 0), (0.5, 1)),  # 300 x 200: height is the smaller side
        ("larger", (0, 0.5), (1, 0.5)),
        ("diagonal", (0, 0), (1, 1)),
    ],
)
def test_fov_spans_the_named_axis(fov_axis, a, b):
    cam = PerspectiveCamera(fov=70.0, fov_axis=fov_axis, resolution=(300, 200))
    p = cam.params()
    d_a = _ray(p, a[0] * 300, a[1] * 200)[1]
    d_b = _ray(p, b[0] * 300, b[1] * 200)[1]
    assert math.degrees(math.acos(np.dot(d_a, d_b))) == pytest.approx(70.0, abs=1e-9)


def test_image_is_not_mirrored():
    """Bitterli's Cornell box camera: world +x on the image's right, +y at its top."""
    cam = PerspectiveCamera(
        eye=(0, 1, 6.8), look_at=(0, 1, 0), up=(0, 1, 0), fov=19.5, resolution=(256, 256)
    )
    p = cam.params()
    q, n = np.zeros(3), np.array([0.0, 0.0, 1.0])
    right_hit = _hit_plane(*_ray(p, 200, 128)[:2], q, n)
    top_hit = _hit_plane(*_ray(p, 128, 30)[:2], q, n)
    assert right_hit[0] > 0.1 and abs(right_hit[1] - 1) < 1e-12
    assert top_hit[1] > 1.1 and abs(top_hit[0]) < 1e-12
    # Top-left pixel sees -x and +y.
    corner = _hit_plane(*_ray(p, 0.5, 0.5)[:2], q, n)
    assert corner[0] < 0 and corner[1] > 1


# ---- Thin lens ----------------------------------------------------------------------


def test_thin_lens_rays_converge_on_the_plane_of_focus():
    rng = np.random.default_rng(RNG_SEED + 2)
    for _ in range(10):
        cam = _random_camera(
            rng, lens_radius=rng.uniform(0.01, 1.0), focus_distance=rng.uniform(0.5, 20)
        )
        pin = dataclasses.replace(cam, lens_radius=0.0)
        forward = -_independent_view(cam)[2]
        eye = np.asarray(cam.eye)
        focus_plane = eye + cam.focus_distance * forward
        p, p_pin = cam.params(), pin.params()
        w, h = cam.resolution
        fx, fy = rng.uniform(0, w), rng.uniform(0, h)
        rays_pin = _ray(p_pin, fx, fy)
        for _ in range(20):
            rays = _ray(p, fx, fy, *rng.uniform(0, 1, 2))
            for k in (0, 2, 4):  # the ray and both offset rays
                target = _hit_plane(rays_pin[k], rays_pin[k + 1], focus_plane, forward)
                hit = _hit_plane(rays[k], rays[k + 1], focus_plane, forward)
                np.testing.assert_allclose(hit, target, atol=1e-9 * cam.focus_distance)


def test_thin_lens_origins_fill_the_aperture_uniformly():
    rng = np.random.default_rng(RNG_SEED + 3)
    cam = PerspectiveCamera(
        eye=(1, 2, 3),
        look_at=(2, 2, -4),
        up=(0, 1, 0),
        lens_radius=0.25,
        focus_distance=5,
    )
    right, up, back = _independent_view(cam)
    p = cam.params()
    n = 20000
    radii, angles = np.empty(n), np.empty(n)
    for i in range(n):
        o = _ray(p, 10.0, 20.0, *rng.uniform(0, 1, 2))[0] - np.asarray(cam.eye)
        assert abs(np.dot(o, back)) < 1e-12  # on the lens plane
        radii[i] = np.linalg.norm(o)
        angles[i] = math.atan2(np.dot(o, up), np.dot(o, right))
    assert radii.max() <= 0.25 * (1 + 1e-12)
    # Uniform on the disk: (r / R)^2 and the angle are independent and uniform.
    r_bin = np.minimum((radii / 0.25) ** 2 * 4, 3).astype(int)
    a_bin = np.minimum((angles + math.pi) / (2 * math.pi) * 8, 7).astype(int)
    counts = np.bincount(r_bin * 8 + a_bin, minlength=32)
    assert stats.chisquare(counts).pvalue > 1e-3


# ---- Ray differentials --------------------------------------------------------------


@pytest.mark.parametrize("lens_radius", [0.0, 0.2])
def test_differentials_are_the_rays_one_pixel_over(lens_radius):
    rng = np.random.default_rng(RNG_SEED + 4)
    for _ in range(20):
        cam = _random_camera(rng, lens_radius=lens_radius)
        p = cam.params()
        w, h = cam.resolution
        fx, fy = rng.uniform(0, w), rng.uniform(0, h)
        u = tuple(rng.uniform(0, 1, 2))
        o, d, rx_o, rx_d, ry_o, ry_d = _ray(p, fx, fy, *u)
        x_o, x_d = _ray(p, fx + 1, fy, *u)[:2]
        y_o, y_d = _ray(p, fx, fy + 1, *u)[:2]
        np.testing.assert_allclose(rx_o, x_o, atol=1e-12)
        np.testing.assert_allclose(rx_d, x_d, atol=1e-12)
        np.testing.assert_allclose(ry_o, y_o, atol=1e-12)
        np.testing.assert_allclose(ry_d, y_d, atol=1e-12)
        np.testing.assert_allclose(rx_o, o, atol=0)
        assert np.linalg.norm(rx_d - d) > 1e-6 and np.linalg.norm(ry_d - d) > 1e-6
        assert (
            abs(np.linalg.norm(rx_d) - 1) < 1e-12
            and abs(np.linalg.norm(ry_d) - 1) < 1e-12
        )


# ---- Matrices, parameters, validation ----------------------------------------------


def test_from_matrix_reads_mitsuba_convention():
    bitterli = [[-1, 0, 0, 0], [0, 1, 0, 1], [0, 0, -1, 6.8], [0, 0, 0, 1]]
    cam = PerspectiveCamera.from_matrix(bitterli, 19.5, resolution=(256, 256))
    ref = PerspectiveCamera(
        eye=(0, 1, 6.8), look_at=(0, 1, 0), fov=19.5, focus_distance=1
    )
    np.testing.assert_allclose(cam.params(), ref.params(), atol=1e-15)
    np.testing.assert_allclose(ref.to_world(), bitterli, atol=1e-15)


def test_to_world_round_trips():
    rng = np.random.default_rng(RNG_SEED + 5)
    for _ in range(20):
        cam = _random_camera(rng, lens_radius=0.1, focus_distance=3.0)
        m = cam.to_world()
        assert np.linalg.det(m[:3, :3]) == pytest.approx(1.0)
        m[:3, :3] *= 2.0  # a uniform scale is accepted and ignored
        back = PerspectiveCamera.from_matrix(
            m.tolist(),
            cam.fov,
            resolution=cam.resolution,
            lens_radius=0.1,
            focus_distance=3.0,
        )
        np.testing.assert_allclose(back.params(), cam.params(), atol=1e-12)


def test_params_layout():
    cam = PerspectiveCamera(resolution=(40, 30), lens_radius=0.5, focus_distance=2.5)
    p = cam.params()
    assert p.shape == (CAMERA_PARAMS,) and p.dtype == np.float64
    assert (p[27:] == 0).all()
    np.testing.assert_array_equal(p[14:18], [40, 30, 0.5, 2.5])
    assert cam.focus_distance == 2.5
    assert PerspectiveCamera(eye=(0, 0, 0), look_at=(0, 3, 4)).focus_distance == 5.0


@pytest.mark.parametrize(
    ("kwargs", "element"),
    [
        ({"fov": 0.0}, "fov"),
        ({"fov": 180.0}, "fov"),
        ({"fov": -10.0}, "fov"),
        ({"fov": float("nan")}, "fov"),
        ({"fov": "wide"}, "fov"),
        ({"lens_radius": None}, "lens_radius"),
        ({"fov_axis": "z"}, "fov_axis"),
        ({"up": (0, 0, 1)}, "up"),
        ({"up": (0, 0, 0)}, "up"),
        ({"look_at": (0, 0, 0)}, "look_at"),
        ({"eye": (0, 0, float("inf"))}, "eye"),
        ({"eye": (1, 2)}, "eye"),
        ({"eye": "abc"}, "eye"),
        ({"resolution": (0, 10)}, "resolution"),
        ({"resolution": (10, -1)}, "resolution"),
        ({"resolution": (2.5, 3)}, "resolution"),
        ({"lens_radius": -0.1}, "lens_radius"),
        ({"lens_radius": 0.1, "focus_distance": 0.0}, "focus_distance"),
    ],
)
def test_bad_fields_raise(kwargs, element):
    with pytest.raises(LuxelError) as info:
        PerspectiveCamera(**kwargs)
    assert info.value.element == element


@pytest.mark.parametrize(
    "m",
    [
        np.diag([1.0, 1.0, 1.0]),  # not 4x4
        np.diag([-1.0, 1.0, 1.0, 1.0]),  # mirrored
        [[1, 0.5, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]],  # sheared
        np.diag([1.0, 2.0, 1.0, 1.0]),  # non-uniform scale
        [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]],  # projective
        np.diag([1.0, 1.0, 0.0, 1.0]),  # singular
    ],
)
def test_bad_matrices_raise(m):
    with pytest.raises(LuxelError):
        PerspectiveCamera.from_matrix(m, 40.0)


def test_thin_lens_from_matrix_needs_focus_distance():
    with pytest.raises(LuxelError, match="focus_distance"):
        PerspectiveCamera.from_matrix(np.eye(4), 40.0, lens_radius=0.1)


@pytest.mark.parametrize("field", ["eye", "look_at", "up"])
def test_coordinates_beyond_float_range_name_the_field(field):
    # 1e200 squared overflows float64 in the camera's norms (a hypothesis find).
    values = {"eye": (0.0, 0.0, 5.0), "look_at": (0.0, 0.0, 0.0), "up": (0.0, 1.0, 0.0)}
    values[field] = (1e200, 0.0, 0.0)
    with pytest.raises(LuxelError, match=f"{field} must be within"):
        PerspectiveCamera(**values)
