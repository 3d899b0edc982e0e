"""Diffuse area light: a shape (triangle mesh or sphere) that emits constant radiance.

Parameters
==========  ======================  ===========  ===============================
name        type                    default      meaning
==========  ======================  ===========  ===============================
shape       int                     (required)   id of the emitting shape
radiance    (float, float, float)   (1, 1, 1)    emitted radiance ``L``, linear RGB
scale       float                   1.0          multiplies ``radiance``
twosided    bool                    False        emit on both sides of the surface
==========  ======================  ===========  ===============================

A one-sided light emits on the side its *geometric* normal points to: ``cross(e1, e2)``
for triangles (counter-clockwise winding), outward for spheres, reversed where the shape
has the flip-normals flag, and, for meshes with shading normals, turned to the side of
the interpolated normal, exactly as :mod:`luxel.shapes.interaction` reports it.

Example: ``AreaLight(shape=3, radiance=(17, 12, 4))`` for the Cornell box ceiling light.

Sampling (pbrt-v4 sections 6.2.4, 6.5.4, 12.2)
    Triangle meshes: a triangle is chosen with probability proportional to its area
    (``SceneData.area_tris`` / ``area_cdf``), then a point uniformly on it
    (:func:`luxel.util.sampling.sample_uniform_triangle`), so the area density is
    ``1 / A`` over the whole mesh and the solid-angle pdf is ``1/A * t^2 / |cos|``
    (pbrt-v4 eq. 6.20): it does not depend on which triangle is hit, so
    :func:`area_light_pdf` needs no triangle id. Spheres, seen from outside: directions
    uniform in the cone of the sphere's silhouette
    (:func:`luxel.util.sampling.sample_uniform_cone`, pbrt-v4 6.2.4), pdf
    ``1 / (2 pi (1 - cos theta_max))``; from inside: points uniform on the surface.

Power (for light selection): ``pi * A * luminance(L)``, twice that when two-sided.

Bounds (BVH light sampler, :mod:`luxel.lights.light_bvh`): the shape as a whole, as
:func:`area_light_sample_li` picks its triangles by area over the whole shape and
:func:`area_light_pdf` does not depend on the triangle. A mesh's box holds its
triangles, ``phi = 4 pi A luminance(L)`` (``A L`` bounds its radiant intensity) and its
cone holds every triangle's emitting normal (both orientations of a triangle whose
vertex normals disagree about its side; every direction if the shape's flags are not
known); ``theta_e = pi / 2``. A sphere emits into every direction with intensity
``pi r^2 L``.

Row layout (``LAYOUT``)
    ``light_params``: ``RADIANCE`` radiance times scale (3), ``TWOSIDED`` 1.0 if
    two-sided else 0.0, ``AREA`` total area ``A``, ``POWER``. ``light_iparams``:
    (shape id, first entry in ``area_tris``, triangle count, sphere id or -1). A sphere
    light has no triangles (count 0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from luxel.errors import LuxelError
from luxel.kernel.registry import Layout, Param
from luxel.kernel.scene_data import LIGHT_PARAMS, Geometry
from luxel.lights.light import CompiledLight, LightContext, register_light
from luxel.lights.light_bvh import LightBounds
from luxel.lights.validation import nonnegative, vec3
from luxel.shapes.interaction import FLAG_FLIP_NORMALS, FLAG_HAS_NORMALS
from luxel.util.color import luminance
from luxel.util.distribution import sample_discrete_ends
from luxel.util.jit import device
from luxel.util.sampling import (
    sample_uniform_cone,
    sample_uniform_sphere,
    sample_uniform_triangle,
    uniform_cone_pdf,
)
from luxel.util.vecmath import (
    coordinate_system,
    cross,
    dot,
    normalize,
    scale,
    sub,
    to_world,
)

__all__ = [
    "LAYOUT",
    "LIGHT_AREA",
    "AreaLight",
    "area_bounds",
    "compile_area",
    "area_light_sample_li",
    "area_light_pdf",
    "area_light_Le",
]


RADIANCE = 0
TWOSIDED = 3
AREA = 4
POWER = 5
LAYOUT = Layout(
    LIGHT_PARAMS,
    [
        Param("radiance", RADIANCE, 3),
        Param("twosided", TWOSIDED),
        Param("area", AREA),
        Param("power", POWER),
    ],
)


@dataclass(frozen=True)
class AreaLight:
    """A shape emitting constant radiance ``radiance * scale`` (module docstring)."""

    shape: int
    radiance: tuple[float, float, float] = (1.0, 1.0, 1.0)
    scale: float = 1.0
    twosided: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.shape, bool) or not isinstance(self.shape, int | np.integer):
            raise LuxelError("shape must be an integer shape id", element="area light")
        if self.shape < 0:
            raise LuxelError("shape id must be >= 0", element="area light")
        object.__setattr__(self, "shape", int(self.shape))
        object.__setattr__(
            self, "radiance", vec3(self.radiance, "area light.radiance", nonneg=True)
        )
        object.__setattr__(self, "scale", nonnegative(self.scale, "area light.scale"))
        if not isinstance(self.twosided, bool | np.bool_):
            raise LuxelError("twosided must be true or false", element="area light")
        object.__setattr__(self, "twosided", bool(self.twosided))


def compile_area(
    light: AreaLight, geom: Geometry, first: int
) -> tuple[np.ndarray, np.ndarray, float, np.ndarray, np.ndarray]:
    """Rows and triangle table of one area light.

    Parameters
    ----------
    light : AreaLight
    geom : Geometry
        The scene's primitives; ``light.shape`` must own triangles or one sphere.
    first : int
        Where this light's triangles start in the scene's ``area_tris``.

    Returns
    -------
    params : (LIGHT_PARAMS,) float64
    iparams : (4,) int32
    power : float
    tris : (n,) int32
        Triangle ids of the shape (empty for a sphere).
    ends : (n,) float64
        Running area CDF over ``tris``, last entry 1.

    Raises
    ------
    LuxelError
        The shape has no primitives, more than one sphere, or zero area.
    """
    element = f"area light on shape {light.shape}"
    tris = np.flatnonzero(np.asarray(geom.tri_shape) == light.shape).astype(np.int32)
    spheres = np.flatnonzero(np.asarray(geom.sph_shape) == light.shape)
    if tris.size and spheres.size or spheres.size > 1:
        raise LuxelError("emitting shape must be one mesh or one sphere", element=element)
    sphere = -1
    ends = np.zeros(0)
    if spheres.size:
        sphere = int(spheres[0])
        area = 4.0 * math.pi * float(geom.sph_radius[sphere]) ** 2
    elif tris.size:
        e1 = np.asarray(geom.tri_e1, np.float64)[tris]
        e2 = np.asarray(geom.tri_e2, np.float64)[tris]
        areas = 0.5 * np.linalg.norm(np.cross(e1, e2), axis=1)
        area = float(areas.sum())
        if area > 0.0:
            ends = np.cumsum(areas) / np.cumsum(areas)[-1]
            ends[-1] = 1.0
    else:
        raise LuxelError("emitting shape has no triangles or sphere", element=element)
    if not (area > 0.0) or not math.isfinite(area):
        raise LuxelError("zero-area emitter", element=element)
    L = np.array(light.radiance) * light.scale
    sides = 2.0 if light.twosided else 1.0
    lum = float(luminance(L))
    power = float(math.pi * area * lum * sides)
    params = np.zeros(LIGHT_PARAMS)
    params[RADIANCE : RADIANCE + 3] = L
    params[TWOSIDED] = 1.0 if light.twosided else 0.0
    params[AREA] = area
    params[POWER] = power
    iparams = np.array([light.shape, first, tris.size, sphere], np.int32)
    return params, iparams, power, tris, ends


def area_bounds(
    light: AreaLight, geom: Geometry, shape_flags: np.ndarray | None
) -> LightBounds:
    """Bounds of area light ``light`` for the BVH light sampler (module docstring).

    ``shape_flags`` orients one-sided meshes (``None``: every direction is allowed).
    """
    L = np.array(light.radiance) * light.scale
    lum = float(luminance(L))
    spheres = np.flatnonzero(np.asarray(geom.sph_shape) == light.shape)
    if spheres.size:
        c = np.asarray(geom.sph_center[spheres[0]], np.float64)
        r = float(geom.sph_radius[spheres[0]])
        return LightBounds(
            lo=tuple(c - r), hi=tuple(c + r), phi=4.0 * math.pi * math.pi * r * r * lum
        )
    tris = np.flatnonzero(np.asarray(geom.tri_shape) == light.shape)
    p0 = np.asarray(geom.tri_p0, np.float64)[tris]
    e1 = np.asarray(geom.tri_e1, np.float64)[tris]
    e2 = np.asarray(geom.tri_e2, np.float64)[tris]
    corners = np.concatenate([p0, p0 + e1, p0 + e2])
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    cross_n = np.cross(e1, e2)
    area = float(0.5 * np.linalg.norm(cross_n, axis=1).sum())
    phi = 4.0 * math.pi * area * lum
    if shape_flags is None or light.shape >= len(shape_flags):
        return LightBounds(lo=tuple(lo), hi=tuple(hi), phi=phi, twosided=light.twosided)
    flags = int(shape_flags[light.shape])
    lengths = np.linalg.norm(cross_n, axis=1, keepdims=True)
    ng = cross_n / np.where(lengths > 0.0, lengths, 1.0)
    # The emitting side, as _sample_triangles orients it: ng follows the interpolated
    # normal, which keeps one side over the triangle when all three vertices agree.
    normals = [ng]
    if flags & FLAG_HAS_NORMALS and geom.tri_n.shape[0]:
        sides = np.einsum("tvk,tk->tv", np.asarray(geom.tri_n, np.float64)[tris], ng)
        normals = [ng[np.all(sides >= 0.0, axis=1)], -ng[np.all(sides <= 0.0, axis=1)]]
        mixed = ~(np.all(sides >= 0.0, axis=1) | np.all(sides <= 0.0, axis=1))
        normals += [ng[mixed], -ng[mixed]]
    n = np.concatenate(normals)
    if flags & FLAG_FLIP_NORMALS:
        n = -n
    mean = n.sum(axis=0)
    norm = float(np.linalg.norm(mean))
    if norm < 1e-9 * len(n):
        return LightBounds(lo=tuple(lo), hi=tuple(hi), phi=phi, twosided=light.twosided)
    w = mean / norm
    cos_o = float(np.clip((n @ w).min(), -1.0, 1.0))
    # A hair wider than the normals' spread, for rounding in the kernel's angles.
    theta_o = min(math.acos(cos_o) + 1e-6, math.pi)
    return LightBounds(
        lo=tuple(lo), hi=tuple(hi), phi=phi, w=tuple(w), theta_o=theta_o,
        twosided=light.twosided,
    )  # fmt: skip


# ---- Kernel side ---------------------------------------------------------------------


@device
def _emits_toward(params, n_light, w):
    """Whether a surface with geometric normal ``n_light`` emits toward ``w``."""
    return params[TWOSIDED] != 0.0 or dot(n_light, w) > 0.0


@device
def _flags(scene, shape):
    if shape < scene.shape_flags.shape[0]:
        return scene.shape_flags[shape]
    return 0


@device
def _sample_triangles(scene, light, p, u1, u2):
    params = scene.light_params[light]
    first = scene.light_iparams[light, 1]
    count = scene.light_iparams[light, 2]
    k, _, u1r = sample_discrete_ends(scene.area_cdf, first, count, u1)
    tri = scene.area_tris[first + k]
    b0, b1, b2 = sample_uniform_triangle(u1r, u2)
    e1 = (
        np.float64(scene.tri_e1[tri, 0]),
        np.float64(scene.tri_e1[tri, 1]),
        np.float64(scene.tri_e1[tri, 2]),
    )
    e2 = (
        np.float64(scene.tri_e2[tri, 0]),
        np.float64(scene.tri_e2[tri, 1]),
        np.float64(scene.tri_e2[tri, 2]),
    )
    q = (
        scene.tri_p0[tri, 0] + b1 * e1[0] + b2 * e2[0],
        scene.tri_p0[tri, 1] + b1 * e1[1] + b2 * e2[1],
        scene.tri_p0[tri, 2] + b1 * e1[2] + b2 * e2[2],
    )
    ng = normalize(cross(e1, e2))
    flags = _flags(scene, scene.light_iparams[light, 0])
    if flags & FLAG_HAS_NORMALS:
        # Same orientation rule as the hit code: ng follows the interpolated normal.
        n = scene.tri_n[tri]
        ns = (
            b0 * n[0, 0] + b1 * n[1, 0] + b2 * n[2, 0],
            b0 * n[0, 1] + b1 * n[1, 1] + b2 * n[2, 1],
            b0 * n[0, 2] + b1 * n[1, 2] + b2 * n[2, 2],
        )
        if dot(ns, ng) < 0.0:
            ng = (-ng[0], -ng[1], -ng[2])
    if flags & FLAG_FLIP_NORMALS:
        ng = (-ng[0], -ng[1], -ng[2])
    return _to_solid_angle(params, p, q, ng, 1.0 / params[AREA])


@device
def _to_solid_angle(params, p, q, ng, pdf_area):
    """Direction, radiance, solid-angle pdf and distance for point ``q`` on the light."""
    d = sub(q, p)
    dist2 = dot(d, d)
    if dist2 == 0.0:
        return (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 0.0, 0.0, False, ng
    dist = math.sqrt(dist2)
    wi = scale(d, 1.0 / dist)
    cos_l = abs(dot(ng, wi))
    if cos_l == 0.0:
        return wi, (0.0, 0.0, 0.0), 0.0, dist, False, ng
    pdf = pdf_area * dist2 / cos_l
    if _emits_toward(params, ng, (-wi[0], -wi[1], -wi[2])):
        return (wi, (params[RADIANCE], params[RADIANCE + 1], params[RADIANCE + 2]), pdf,
                dist, False, ng)  # fmt: skip
    return wi, (0.0, 0.0, 0.0), pdf, dist, False, ng


#: Points closer than this (relative) to a sphere light's surface count as on it.
_ON_SPHERE = 1e-4


@device
def _use_area_sampling(dc2, r):
    """Whether a sphere light is sampled by area (from inside or on it) or by cone.

    A point on the sphere itself (a hit on an emitting sphere seen from inside) lies
    within rounding of ``r``: deciding by ``dc2 <= r^2`` alone would pick the cone for
    about half of them, whose near intersection is the point itself. The margin keeps
    :func:`area_light_sample_li` and :func:`area_light_pdf` on the same strategy.
    """
    return dc2 <= r * r * (1.0 + _ON_SPHERE)


@device
def _sample_sphere(scene, light, p, u1, u2):
    params = scene.light_params[light]
    sphere = scene.light_iparams[light, 3]
    c = (
        scene.sph_center[sphere, 0],
        scene.sph_center[sphere, 1],
        scene.sph_center[sphere, 2],
    )
    r = scene.sph_radius[sphere]
    flip = _flags(scene, scene.light_iparams[light, 0]) & FLAG_FLIP_NORMALS
    to_c = sub(c, p)
    dc2 = dot(to_c, to_c)
    if _use_area_sampling(dc2, r):
        # Inside or on the sphere: uniform area sampling (pbrt-v4 6.2.4).
        n = sample_uniform_sphere(u1, u2)
        q = (c[0] + r * n[0], c[1] + r * n[1], c[2] + r * n[2])
        if flip:
            n = (-n[0], -n[1], -n[2])
        return _to_solid_angle(params, p, q, n, 1.0 / params[AREA])
    # Outside: uniform in the cone of directions that hit the sphere.
    dc = math.sqrt(dc2)
    sin2_max = r * r / dc2
    cos_max = math.sqrt(max(0.0, 1.0 - sin2_max))
    axis = scale(to_c, 1.0 / dc)
    s, t = coordinate_system(axis)
    wl = sample_uniform_cone(u1, u2, cos_max)
    wi = to_world(wl, s, t, axis)
    # Nearest intersection of p + x wi with the sphere; the discriminant is clamped
    # because rounding can push a sample on the silhouette just outside it.
    cos_t = wl[2]
    sin2_t = max(0.0, 1.0 - cos_t * cos_t)
    disc = max(0.0, r * r - dc2 * sin2_t)
    dist = dc * cos_t - math.sqrt(disc)
    q = (p[0] + dist * wi[0], p[1] + dist * wi[1], p[2] + dist * wi[2])
    n = normalize(sub(q, c))
    if flip:
        n = (-n[0], -n[1], -n[2])
    pdf = uniform_cone_pdf(cos_max)
    if _emits_toward(params, n, (-wi[0], -wi[1], -wi[2])):
        return (wi, (params[RADIANCE], params[RADIANCE + 1], params[RADIANCE + 2]), pdf,
                dist, False, n)  # fmt: skip
    return wi, (0.0, 0.0, 0.0), pdf, dist, False, n


@device
def area_light_sample_li(scene, light, p, u1, u2):
    """A point on area light ``light`` as seen from ``p``.

    Returns
    -------
    (wi, Li, pdf, dist, is_delta, n_light)
        Unit direction toward the point, its radiance toward ``p`` ((0, 0, 0) if a
        one-sided light faces away), the solid-angle pdf (0 marks an unusable sample:
        ``p`` on the light or a grazing point), the distance, False, and the light's
        unit geometric normal at the point (either orientation).
    """
    if scene.light_iparams[light, 3] >= 0:
        return _sample_sphere(scene, light, p, u1, u2)
    return _sample_triangles(scene, light, p, u1, u2)


@device
def area_light_pdf(scene, light, p, wi, t, n_light):
    """Solid-angle pdf of :func:`area_light_sample_li` from ``p`` for point ``p + t wi``.

    ``wi`` is unit, ``n_light`` the geometric normal at the hit. Triangles are chosen
    proportionally to area, so the pdf is the same whichever triangle was hit.
    """
    params = scene.light_params[light]
    sphere = scene.light_iparams[light, 3]
    if sphere >= 0:
        r = scene.sph_radius[sphere]
        to_c = (
            scene.sph_center[sphere, 0] - p[0],
            scene.sph_center[sphere, 1] - p[1],
            scene.sph_center[sphere, 2] - p[2],
        )
        dc2 = dot(to_c, to_c)
        if not _use_area_sampling(dc2, r):
            cos_max = math.sqrt(max(0.0, 1.0 - r * r / dc2))
            return uniform_cone_pdf(cos_max)
    cos_l = abs(dot(n_light, wi))
    if cos_l == 0.0:
        return 0.0
    return t * t / (cos_l * params[AREA])


@device
def area_light_Le(scene, light, n_light, w):
    """Radiance emitted toward ``w`` (pointing away) where the normal is ``n_light``."""
    params = scene.light_params[light]
    if _emits_toward(params, n_light, w):
        return (params[RADIANCE], params[RADIANCE + 1], params[RADIANCE + 2])
    return (0.0, 0.0, 0.0)


def _compile(light: AreaLight, ctx: LightContext) -> CompiledLight:
    params, iparams, power, tris, ends = compile_area(light, ctx.geom,
                                                      ctx.first_area_tri)  # fmt: skip
    bounds = area_bounds(light, ctx.geom, ctx.shape_flags)
    return CompiledLight(params, iparams, power, area_tris=tris, area_cdf=ends,
                         bounds=bounds)  # fmt: skip


LIGHT_AREA = register_light(
    "area", AreaLight, layout=LAYOUT, role="area", compile=_compile, tag=0,
    sample_li=area_light_sample_li, surface_Le=area_light_Le,
    surface_pdf=area_light_pdf,
)  # fmt: skip
