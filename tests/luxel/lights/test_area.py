"""Area lights: irradiance against closed forms, pdf consistency and normalisation, Le."""

from __future__ import annotations

import numpy as np
import pytest

from luxel.errors import LuxelError
from luxel.kernel.scene_data import empty_geometry
from luxel.lights import AreaLight, compile_lights

L_RGB = np.array([1.0, 2.0, 3.0])
N = 20000


def _u(seed, n=N):
    return np.random.default_rng(seed).random((n, 2))


def _check_mc(samples, exact, rel_power=0.02):
    """Mean of ``samples`` (n, 3) within 4 standard errors of ``exact`` (3,)."""
    mean = samples.mean(axis=0)
    se = samples.std(axis=0, ddof=1) / np.sqrt(samples.shape[0])
    exact = np.asarray(exact, np.float64)
    assert np.all(np.abs(mean - exact) <= 4.0 * se + 1e-9 * np.abs(exact)), (
        mean,
        exact,
        se,
    )
    # The test must be able to fail: the error bar is small against the answer.
    assert np.all(se <= rel_power * np.abs(exact) + 1e-12)


def _irradiance_samples(lk, scene, p, n, seed):
    wi, Li, pdf, dist, delta = lk.sample_many(scene, 0, np.asarray(p, float), _u(seed))
    assert not delta.any()
    cos = np.maximum(wi @ np.asarray(n, float), 0.0)
    ok = pdf > 0.0
    f = np.zeros_like(Li)
    f[ok] = Li[ok] * (cos[ok] / pdf[ok])[:, None]
    return f, wi, Li, pdf, dist


def _lambert_polygon(p, n, corners):
    """Irradiance per unit radiance from a polygon (Lambert 1760; Arvo 1995 eq. 1)."""
    r = np.asarray(corners, float) - p
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    total = 0.0
    for i in range(len(r)):
        a, b = r[i], r[(i + 1) % len(r)]
        beta = np.arccos(np.clip(a @ b, -1.0, 1.0))
        c = np.cross(a, b)
        total += beta * (n @ c) / np.linalg.norm(c)
    return abs(total) / 2.0


def _triangle_solid_angle(p, tri):
    """Van Oosterom & Strackee 1983."""
    a, b, c = (np.asarray(v, float) - p for v in tri)
    la, lb, lc = np.linalg.norm(a), np.linalg.norm(b), np.linalg.norm(c)
    num = abs(a @ np.cross(b, c))
    den = la * lb * lc + (a @ b) * lc + (a @ c) * lb + (b @ c) * la
    return 2.0 * np.arctan2(num, den)


def _ray_triangles(p, d, tris):
    """Closest hit (n,) and geometric normal (n, 3) of rays p + t d; inf if none."""
    best = np.full(d.shape[0], np.inf)
    normal = np.zeros_like(d)
    for tri in tris:
        v0, v1, v2 = (np.asarray(v, float) for v in tri)
        e1, e2 = v1 - v0, v2 - v0
        h = np.cross(d, e2)
        a = h @ e1
        s = p - v0
        with np.errstate(divide="ignore", invalid="ignore"):
            f = 1.0 / a
            uu = f * (h @ s)
            q = np.cross(s, e1)
            vv = f * (d @ q)
            t = f * (e2 @ q)
        hit = (uu >= 0) & (vv >= 0) & (uu + vv <= 1) & (t > 0) & (t < best)
        best[hit] = t[hit]
        ng = np.cross(e1, e2)
        normal[hit] = ng / np.linalg.norm(ng)
    return best, normal


def _uniform_sphere_dirs(seed, n):
    u = np.random.default_rng(seed).random((n, 2))
    z = 1.0 - 2.0 * u[:, 0]
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = 2.0 * np.pi * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


# A convex quad at z = 2, wound clockwise seen from above so that cross(e1, e2) is -z
# (facing the origin); its fan triangles have unequal areas.
QUAD = np.array([[-1.0, -1.0, 2.0], [-0.5, 1.2, 2.0], [1.0, 1.0, 2.0], [1.5, -1.0, 2.0]])


# ---- Spheres -------------------------------------------------------------------------


@pytest.mark.parametrize("theta_deg", [0.0, 40.0])
def test_sphere_irradiance_closed_form(lk, theta_deg):
    r, d = 0.75, 3.0
    center = np.array([0.0, 0.0, d])
    scene = lk.make_scene([AreaLight(0, tuple(L_RGB))], lk.sphere_geometry(center, r))
    theta = np.radians(theta_deg)
    n = np.array([np.sin(theta), 0.0, np.cos(theta)])
    f, *_ = _irradiance_samples(lk, scene, np.zeros(3), n, seed=1)
    sin2_alpha = (r / d) ** 2
    assert theta + np.arcsin(r / d) < np.pi / 2  # fully above the horizon
    _check_mc(f, np.pi * L_RGB * sin2_alpha * np.cos(theta))


def test_sphere_inside(lk):
    """From inside a two-sided sphere E = pi L; a one-sided (outward) one is dark."""
    geom = lk.sphere_geometry((0.2, -0.1, 0.3), 2.0)
    p = np.array([0.5, 0.4, -0.6])
    n = np.array([0.0, 0.6, 0.8])
    two = lk.make_scene([AreaLight(0, tuple(L_RGB), twosided=True)], geom)
    f, *_ = _irradiance_samples(lk, two, p, n, seed=2)
    _check_mc(f, np.pi * L_RGB, rel_power=0.05)
    one = lk.make_scene([AreaLight(0, tuple(L_RGB))], geom)
    _, _, Li, pdf, _ = _irradiance_samples(lk, one, p, n, seed=3)
    assert np.all(pdf > 0.0) and np.all(Li == 0.0)
    # Reversed orientation: emits inward, dark from outside.
    flipped = lk.make_scene([AreaLight(0, tuple(L_RGB))], geom, flags=[1])
    f, *_ = _irradiance_samples(lk, flipped, p, n, seed=4)
    _check_mc(f, np.pi * L_RGB, rel_power=0.05)
    _, _, Li, _, _ = _irradiance_samples(
        lk, flipped, np.array([0.0, 0.0, 9.0]), n, seed=5
    )
    assert np.all(Li == 0.0)


def test_sphere_samples_lie_on_visible_cap(lk):
    center, r = np.array([1.0, 2.0, 3.0]), 0.5
    scene = lk.make_scene([AreaLight(0)], lk.sphere_geometry(center, r))
    p = np.array([0.0, 0.0, 0.0])
    wi, Li, pdf, dist, _ = lk.sample_many(scene, 0, p, _u(6, 2000))
    q = p + wi * dist[:, None]
    np.testing.assert_allclose(np.linalg.norm(q - center, axis=1), r, rtol=1e-9)
    normal = (q - center) / r
    assert np.all(np.einsum("ij,ij->i", normal, -wi) >= -1e-9)  # front half only
    np.testing.assert_allclose(np.linalg.norm(wi, axis=1), 1.0, rtol=1e-12)
    assert np.all(Li == 1.0)


# ---- Triangle meshes -----------------------------------------------------------------


@pytest.mark.parametrize("twosided", [False, True])
def test_quad_irradiance_lambert(lk, twosided):
    geom = lk.mesh_geometry(lk.quad_triangles(QUAD))
    scene = lk.make_scene([AreaLight(0, tuple(L_RGB), twosided=twosided)], geom)
    p = np.array([0.3, -0.2, 0.0])
    n = np.array([0.1, 0.2, 1.0]) / np.linalg.norm([0.1, 0.2, 1.0])
    f, *_ = _irradiance_samples(lk, scene, p, n, seed=7)
    _check_mc(f, L_RGB * _lambert_polygon(p, n, QUAD))


def test_quad_back_side(lk):
    """Seen from behind a one-sided quad is black; a two-sided one is not."""
    geom = lk.mesh_geometry(lk.quad_triangles(QUAD))
    p = np.array([0.2, 0.1, 4.0])
    n = np.array([0.0, 0.0, -1.0])
    one = lk.make_scene([AreaLight(0, tuple(L_RGB))], geom)
    _, _, Li, pdf, _ = _irradiance_samples(lk, one, p, n, seed=8)
    assert np.all(pdf > 0.0) and np.all(Li == 0.0)
    two = lk.make_scene([AreaLight(0, tuple(L_RGB), twosided=True)], geom)
    f, *_ = _irradiance_samples(lk, two, p, n, seed=9)
    _check_mc(f, L_RGB * _lambert_polygon(p, n, QUAD))


def test_shading_normals_set_the_emitting_side(lk):
    """With FLAG_HAS_NORMALS the front follows the vertex normals, like the hit code."""
    tris = lk.quad_triangles(QUAD)
    normals = np.zeros((2, 3, 3))
    normals[..., 2] = 1.0  # opposite to cross(e1, e2) = -z
    geom = lk.mesh_geometry(tris, normals=normals)
    scene = lk.make_scene([AreaLight(0)], geom, flags=[2])
    _, Li_below, *_ = lk.sample_many(scene, 0, np.zeros(3), _u(10, 500))
    _, Li_above, *_ = lk.sample_many(scene, 0, np.array([0, 0, 4.0]), _u(11, 500))
    assert np.all(Li_below == 0.0) and np.all(Li_above == 1.0)


def test_triangles_chosen_by_area(lk):
    tris = lk.quad_triangles(QUAD)
    areas = 0.5 * np.linalg.norm(
        np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1
    )
    fields = compile_lights([AreaLight(0)], lk.mesh_geometry(tris), np.zeros(3), 1.0)
    np.testing.assert_allclose(fields["area_cdf"], np.cumsum(areas) / areas.sum())
    np.testing.assert_array_equal(fields["area_tris"], [0, 1])
    np.testing.assert_allclose(fields["light_params"][0, 4], areas.sum(), rtol=1e-6)


# ---- pdf: consistency with sample_li and normalisation -------------------------------


def _cases(lk):
    """(scene, p, solid angle, intersect(d) -> (t, n)) for a quad and a sphere."""
    tris = lk.quad_triangles(QUAD)
    quad = lk.make_scene([AreaLight(0)], lk.mesh_geometry(tris))
    p_quad = np.array([0.3, -0.2, 0.5])
    omega_quad = sum(_triangle_solid_angle(p_quad, t) for t in tris)

    center, r = np.array([0.5, -0.5, 2.0]), 1.0
    sphere = lk.make_scene([AreaLight(0)], lk.sphere_geometry(center, r))
    p_out = np.zeros(3)
    dc = np.linalg.norm(center - p_out)
    omega_out = 2.0 * np.pi * (1.0 - np.sqrt(1.0 - (r / dc) ** 2))
    p_in = center + np.array([0.3, 0.2, -0.4])

    def hit_sphere(p, d):
        oc = p - center
        b = d @ oc
        disc = b * b - (oc @ oc - r * r)
        sq = np.sqrt(np.maximum(disc, 0.0))
        t0, t1 = -b - sq, -b + sq
        t = np.where(t0 > 0, t0, t1)
        t = np.where((disc > 0) & (t > 0), t, np.inf)
        q = p + d * np.where(np.isfinite(t), t, 0.0)[:, None]
        return t, (q - center) / r

    return [
        (quad, p_quad, omega_quad, lambda p, d: _ray_triangles(p, d, tris)),
        (sphere, p_out, omega_out, hit_sphere),
        (sphere, p_in, 4.0 * np.pi, hit_sphere),
    ]


@pytest.mark.parametrize(
    "case", [0, 1, 2], ids=["quad", "sphere-outside", "sphere-inside"]
)
def test_area_pdf_matches_sample_li(lk, case):
    scene, p, omega, intersect = _cases(lk)[case]
    wi, Li, pdf, dist, _ = lk.sample_many(scene, 0, p, _u(12 + case))
    ok = pdf > 0.0
    assert ok.mean() > 0.999
    wi, pdf, dist = wi[ok], pdf[ok], dist[ok]
    # The sampled point is where a ray along wi first meets the light.
    t, n = intersect(p, wi)
    np.testing.assert_allclose(t, dist, rtol=1e-5, atol=1e-6)
    # area_pdf at the sampled point reproduces the density sample_li reported.
    np.testing.assert_allclose(lk.area_pdf_many(scene, 0, p, wi, t, n), pdf, rtol=1e-5)
    # E[1 / pdf] under the sampling density is the light's solid angle.
    inv = 1.0 / pdf
    se = inv.std(ddof=1) / np.sqrt(inv.size)
    assert abs(inv.mean() - omega) <= 4.0 * se + 1e-9 * omega


@pytest.mark.parametrize(
    "case", [0, 1, 2], ids=["quad", "sphere-outside", "sphere-inside"]
)
def test_area_pdf_integrates_to_one(lk, case):
    """Uniform directions, brute-force intersection: the integral of area_pdf is 1."""
    scene, p, _, intersect = _cases(lk)[case]
    d = _uniform_sphere_dirs(20 + case, 40000)
    t, n = intersect(p, d)
    hit = np.isfinite(t)
    values = np.zeros(d.shape[0])
    values[hit] = lk.area_pdf_many(scene, 0, p, d[hit], t[hit], n[hit]) * 4.0 * np.pi
    se = values.std(ddof=1) / np.sqrt(values.size)
    assert se < 0.05
    assert abs(values.mean() - 1.0) <= 4.0 * se


# ---- Le and validation ---------------------------------------------------------------


def test_one_and_two_sided_Le(lk):
    geom = lk.mesh_geometry(lk.quad_triangles(QUAD))
    one = lk.make_scene([AreaLight(0, (1.0, 2.0, 3.0), scale=2.0)], geom)
    two = lk.make_scene([AreaLight(0, (1.0, 2.0, 3.0), scale=2.0, twosided=True)], geom)
    n = np.array([0.0, 0.0, -1.0])
    front = np.array([0.6, 0.0, -0.8])
    assert lk.area_Le(one, 0, n, front) == (2.0, 4.0, 6.0)
    assert lk.area_Le(one, 0, n, -front) == (0.0, 0.0, 0.0)
    assert lk.area_Le(two, 0, n, -front) == (2.0, 4.0, 6.0)


def test_zero_area_emitter():
    degenerate = np.array([[[0, 0, 0], [1, 1, 1], [2, 2, 2]]], np.float32)
    geom = empty_geometry()._replace(
        tri_p0=degenerate[:, 0].copy(),
        tri_e1=(degenerate[:, 1] - degenerate[:, 0]).copy(),
        tri_e2=(degenerate[:, 2] - degenerate[:, 0]).copy(),
        tri_n=np.zeros((1, 3, 3), np.float32),
        tri_uv=np.zeros((1, 3, 2), np.float32),
        tri_shape=np.zeros(1, np.int32),
    )
    with pytest.raises(LuxelError, match="zero-area emitter"):
        compile_lights([AreaLight(0)], geom, np.zeros(3), 1.0)
    geom = empty_geometry()._replace(
        sph_center=np.zeros((1, 3)),
        sph_radius=np.zeros(1),
        sph_shape=np.zeros(1, np.int32),
        sph_world_to_object=np.eye(3)[None].copy(),
    )
    with pytest.raises(LuxelError, match="zero-area emitter"):
        compile_lights([AreaLight(0)], geom, np.zeros(3), 1.0)


def test_shape_without_primitives():
    with pytest.raises(LuxelError, match="no triangles or sphere"):
        compile_lights([AreaLight(5)], empty_geometry(), np.zeros(3), 1.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"shape": -1},
        {"shape": 1.5},
        {"shape": True},
        {"shape": 0, "radiance": (1.0, -1.0, 0.0)},
        {"shape": 0, "radiance": (1.0, 2.0)},
        {"shape": 0, "radiance": (1.0, np.nan, 0.0)},
        {"shape": 0, "scale": -2.0},
        {"shape": 0, "scale": "x"},
        {"shape": 0, "twosided": 1},
    ],
)
def test_area_light_validation(kwargs):
    with pytest.raises(LuxelError):
        AreaLight(**kwargs)


def test_area_light_normalises_fields():
    light = AreaLight(np.int64(2), radiance=[1, 2, 3], scale=np.float32(2.0))
    assert light.shape == 2 and type(light.shape) is int
    assert light.radiance == (1.0, 2.0, 3.0) and light.scale == 2.0
