"""Shared helpers for the light tests: hand-built geometry and jitted sample loops.

The loops run the kernel-side light functions many times in one compiled call (one
Python call per sample would spend its time unboxing SceneData).
"""

from __future__ import annotations

from types import SimpleNamespace

import numba
import numpy as np
import pytest

from luxel.kernel.scene_data import empty_geometry, empty_scene_data
from luxel.lights import (
    area_Le,
    area_pdf,
    compile_lights,
    env_Le,
    env_pdf,
    light_pmf,
    sample_li,
    select_light,
)


@numba.njit
def _sample_many(scene, light, p, u):
    n = u.shape[0]
    wi = np.empty((n, 3))
    Li = np.empty((n, 3))
    pdf = np.empty(n)
    dist = np.empty(n)
    delta = np.empty(n, np.bool_)
    pt = (p[0], p[1], p[2])
    for i in range(n):
        w, L, pd, d, de, _ = sample_li(scene, light, pt, u[i, 0], u[i, 1])
        for k in range(3):
            wi[i, k] = w[k]
            Li[i, k] = L[k]
        pdf[i] = pd
        dist[i] = d
        delta[i] = de
    return wi, Li, pdf, dist, delta


@numba.njit
def _area_pdf_many(scene, light, p, wi, t, n_light):
    out = np.empty(t.shape[0])
    pt = (p[0], p[1], p[2])
    for i in range(t.shape[0]):
        w = (wi[i, 0], wi[i, 1], wi[i, 2])
        n = (n_light[i, 0], n_light[i, 1], n_light[i, 2])
        out[i] = area_pdf(scene, light, pt, w, t[i], n)
    return out


@numba.njit
def _area_Le(scene, light, n_light, w):
    return area_Le(scene, light, (n_light[0], n_light[1], n_light[2]), (w[0], w[1], w[2]))


@numba.njit
def _env_many(scene, d):
    n = d.shape[0]
    Le = np.empty((n, 3))
    pdf = np.empty(n)
    for i in range(n):
        w = (d[i, 0], d[i, 1], d[i, 2])
        L = env_Le(scene, w)
        for k in range(3):
            Le[i, k] = L[k]
        pdf[i] = env_pdf(scene, w)
    return Le, pdf


@numba.njit
def _select_at(scene, p, n, u):
    m = u.shape[0]
    light = np.empty(m, np.int64)
    pmf = np.empty(m)
    pt = (p[0], p[1], p[2])
    nt = (n[0], n[1], n[2])
    for i in range(m):
        light[i], pmf[i] = select_light(scene, pt, nt, u[i])
    return light, pmf


@numba.njit
def _pmf_at(scene, p, n, light):
    return light_pmf(scene, (p[0], p[1], p[2]), (n[0], n[1], n[2]), light)


_ORIGIN = np.zeros(3)


def _select_many(scene, u, p=_ORIGIN, n=_ORIGIN):
    """``select_light`` at point ``p`` with normal ``n`` for each of ``u``."""
    return _select_at(scene, np.asarray(p, np.float64), np.asarray(n, np.float64), u)


def _pmf(scene, light, p=_ORIGIN, n=_ORIGIN):
    """``light_pmf`` at point ``p`` with normal ``n``."""
    return _pmf_at(scene, np.asarray(p, np.float64), np.asarray(n, np.float64), light)


def sphere_geometry(center, radius):
    """One sphere, shape 0."""
    return empty_geometry()._replace(
        sph_center=np.array([center], np.float64),
        sph_radius=np.array([radius], np.float64),
        sph_shape=np.zeros(1, np.int32),
        sph_world_to_object=np.ascontiguousarray(np.eye(3)[None]),
    )


def mesh_geometry(triangles, shapes=None, normals=None):
    """Triangles ``(T, 3, 3)`` (vertex rows), all shape 0 unless ``shapes`` is given."""
    tris = np.asarray(triangles, np.float64)
    p0 = tris[:, 0]
    e1 = tris[:, 1] - p0
    e2 = tris[:, 2] - p0
    ng = np.cross(e1, e2)
    ng /= np.maximum(np.linalg.norm(ng, axis=1, keepdims=True), 1e-300)
    if normals is None:
        normals = np.repeat(ng[:, None, :], 3, axis=1)
    t = tris.shape[0]
    f32 = np.float32
    return empty_geometry()._replace(
        tri_p0=np.ascontiguousarray(p0, f32),
        tri_e1=np.ascontiguousarray(e1, f32),
        tri_e2=np.ascontiguousarray(e2, f32),
        tri_n=np.ascontiguousarray(normals, f32),
        tri_uv=np.zeros((t, 3, 2), f32),
        tri_shape=np.zeros(t, np.int32)
        if shapes is None
        else np.asarray(shapes, np.int32),
    )


def quad_triangles(c):
    """Fan of two triangles over a convex quad with corners ``c`` (4, 3) in order."""
    c = np.asarray(c, np.float64)
    return np.array([[c[0], c[1], c[2]], [c[0], c[2], c[3]]])


def make_scene(lights, geom, *, n_shapes=1, flags=None, radius=1.0, light_sampler="bvh"):
    """SceneData holding ``lights`` over ``geom``."""
    shape_flags = np.zeros(n_shapes, np.int32) if flags is None else np.asarray(flags)
    shape_flags = shape_flags.astype(np.int32)
    fields = compile_lights(
        lights, geom, np.zeros(3), radius, n_shapes=n_shapes, shape_flags=shape_flags,
        light_sampler=light_sampler,
    )  # fmt: skip
    return empty_scene_data(geom=geom, shape_flags=shape_flags, **fields)


@pytest.fixture(scope="session")
def lk():
    """Kernel loops and scene builders."""
    return SimpleNamespace(
        sample_many=_sample_many,
        area_pdf_many=_area_pdf_many,
        area_Le=_area_Le,
        env_many=_env_many,
        select_many=_select_many,
        pmf=_pmf,
        sphere_geometry=sphere_geometry,
        mesh_geometry=mesh_geometry,
        quad_triangles=quad_triangles,
        make_scene=make_scene,
    )
