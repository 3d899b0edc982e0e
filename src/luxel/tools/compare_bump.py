"""``luxel compare-bump``: every bump method against the true displaced surface.

For a height field on a surface, the ground truth is the surface displaced along its
normal, ``P(u, v) = p(u, v) + scale (h(u, v) - mean h) n(u, v)``, with ``h`` the height
texture's uniform cubic B-spline reconstruction (C2, so the displaced surface has a
continuous normal; the same reconstruction as ``bump_filter = "bicubic"``). Its normal
is known in closed form, ``normalize(dP/du x dP/dv)`` with the B-spline's exact
derivatives (:func:`reference_normals`): on a plane that is ``normalize(n - grad h)``;
on the unit sphere the curvature terms that bump mapping drops are kept. The same
surface is also built as real geometry (:func:`displaced_mesh`, a grid of up to
``REFERENCE_DENSITY`` vertices per texel with normals from its own faces) and drawn by
the raster pipeline, as a check of the closed form (it differs by tessellation and by
parallax: a bump-mapped pixel sees the base surface's point, real geometry the
displaced one).

What is compared (``report.json``, ``report.md``, one PNG grid per surface and height)
    For each height map (:data:`HEIGHTS`), surface (``plane``, ``sphere``: a uv sphere
    mesh, u around, v pole to pole) and viewing distance (:data:`DISTANCES`, set by the
    pixels per texel at the look-at point: close-up 8, medium 1, far 1/4), and for each
    method (:data:`METHODS`):

    * the shading normal from the raster pipeline (``luxel raster``'s normal output)
      and from the path tracer (``normal`` integrator, ``raw``, one sample at each
      pixel centre): its angle to the reference normal at the base surface's point of
      the same pixel, mean and 95th percentile in degrees, over pixels all see;
    * the shaded image (raster, Lambert ``kd = 0.5`` under a directional light of
      irradiance 3 at 60 degrees from the look-at direction's normal) against
      ``kd / pi E max(0, n_ref . l)``: relative MSE, ``mean((x - r)^2 / (r^2 + 0.01))``,
      and mean FLIP (HDR) when ``flip_evaluator`` imports;
    * time: raster milliseconds per frame (median of ``frames``), and path-tracer
      nanoseconds per sample of the ``direct`` integrator (one light), side by side;
    * memory: vertex bytes per vertex and in total with and without tangents, texture
      bytes per method (as uploaded, float32, and at 8 bits per channel).

Options (:func:`compare`)
    heights, surfaces, methods, distances
        Subsets of the tables below (default: all).
    resolution
        Image size (default 256 x 192).
    frames, spp
        Raster frames timed, path-tracer samples per pixel timed.
    assets
        The folder holding ``heightmap-materialx-plain/`` and
        ``bumpmaps-bitterli-bathroom/`` (default ``../shared/assets`` of the checkout,
        or of the current directory).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from luxel.errors import LuxelError
from luxel.textures.bump import HEIGHT_BICUBIC, BumpMap, bake_normal_map, height_texels_uv
from luxel.util.jit import kernel

__all__ = [
    "HEIGHTS",
    "SURFACES",
    "DISTANCES",
    "METHODS",
    "compare",
    "reference_normals",
    "displaced_mesh",
]

#: Height maps: name -> path under the assets folder.
HEIGHTS = {
    "plain": "heightmap-materialx-plain/plain_heightmap.png",
    "tiles": "bumpmaps-bitterli-bathroom/floor_tiles.png",
}
#: Surfaces and their texture repeats (uv_scale): the sphere's (4, 2) keeps texels
#: square at the equator.
SURFACES = {"plane": (4.0, 4.0), "sphere": (4.0, 2.0)}
#: Viewing distances: pixels per texel at the look-at point.
DISTANCES = {"close": 8.0, "medium": 1.0, "far": 0.25}
#: Methods: name -> (bump source, filter, screen-space method).
METHODS = {
    "height_bilinear": ("height", "bilinear", "surface"),
    "height_bicubic": ("height", "bicubic", "surface"),
    "samples": ("height", "bilinear", "samples"),
    "quad_fine": ("height", "bilinear", "quad_fine"),
    "quad_coarse": ("height", "bilinear", "quad_coarse"),
    "quad_fine_bicubic": ("height", "bicubic", "quad_fine"),
    "derivative_map": ("derivative", "bilinear", "surface"),
    "normal_map": ("normal_map", "bilinear", "surface"),
}
#: Bump scale in texel widths of the surface (world units per unit height = this
#: times one texel's world size at the look-at point).
SCALE_TEXELS = 4.0
#: Reference geometry: at most this many vertices per texel along u and v, and at
#: most ``REFERENCE_VERTICES`` in all.
REFERENCE_DENSITY = 3.0
REFERENCE_VERTICES = 1_500_000
#: Base meshes: the plane is 2 triangles; the sphere's segments (u, v).
SPHERE_SEGMENTS = (256, 128)
FOV = 45.0
#: Light: direction towards it makes this angle with the look-at point's normal.
LIGHT_ANGLE = 60.0
IRRADIANCE = 3.0
KD = 0.5
# Offset of relative MSE's denominator (the usual 1e-2 of denoising papers).
_REL_EPS = 1e-2


# ---- Reference surface -----------------------------------------------------------------


@kernel
def _bicubic_samples(texels, wid, hgt, tu, tv, out):
    """B-spline height and exact texture-space derivatives at each (tu, tv)."""
    for k in numba.prange(tu.shape[0]):
        h, hx, hy = height_texels_uv(texels, 0, wid, hgt, tu[k], tv[k], HEIGHT_BICUBIC)
        out[k, 0] = h
        out[k, 1] = hx
        out[k, 2] = hy


def bicubic(
    heights: NDArray[np.floating], tu: NDArray[np.floating], tv: NDArray[np.floating]
) -> NDArray[np.float64]:
    """``(h, dh/dtu, dh/dtv)`` of the B-spline reconstruction, (N, 3) float64.

    ``heights`` is (H, W), row 0 at the top; ``tu, tv`` (N,) texture coordinates
    (repeat wrapping, as :func:`luxel.textures.bump.height_uv`).
    """
    h = np.ascontiguousarray(heights, np.float32)
    out = np.empty((tu.size, 3))
    _bicubic_samples(
        h.ravel(),
        h.shape[1],
        h.shape[0],
        np.ravel(tu).astype(np.float64),
        np.ravel(tv).astype(np.float64),
        out,
    )
    return out


def _frame(surface: str, u: NDArray, v: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Base point, dp/du, dp/dv of a surface at mesh uvs (each (N, 3))."""
    if surface == "plane":
        p = np.stack([2.0 * u - 1.0, np.zeros_like(u), 1.0 - 2.0 * v], -1)
        du = np.broadcast_to([2.0, 0.0, 0.0], p.shape)
        dv = np.broadcast_to([0.0, 0.0, -2.0], p.shape)
        return p, du, dv
    phi = 2.0 * math.pi * u - math.pi
    lat = math.pi * (v - 0.5)
    cl, sl, cp, sp = np.cos(lat), np.sin(lat), np.cos(phi), np.sin(phi)
    p = np.stack([cl * sp, sl, cl * cp], -1)
    du = 2.0 * math.pi * np.stack([cl * cp, np.zeros_like(u), -cl * sp], -1)
    dv = math.pi * np.stack([-sl * sp, cl, -sl * cp], -1)
    return p, du, dv


def _unit(a: NDArray) -> NDArray:
    return a / np.linalg.norm(a, axis=-1, keepdims=True).clip(1e-300)


def reference_normals(
    surface: str,
    heights: NDArray[np.floating],
    scale: float,
    uv_scale: tuple[float, float],
    u: NDArray[np.floating],
    v: NDArray[np.floating],
) -> NDArray[np.float64]:
    """Exact normals of the displaced surface at mesh uvs ``(u, v)``, (N, 3).

    ``P = p + scale (h - mean) n`` with ``h`` the B-spline reconstruction at texture
    coordinates ``uv_scale * (u, v)``; the normal is ``dP/du x dP/dv`` normalised (for
    the plane ``n`` is constant; for the unit sphere ``n = p`` and
    ``dn/du = dp/du``).
    """
    u = np.ravel(u).astype(np.float64)
    v = np.ravel(v).astype(np.float64)
    s = bicubic(heights, uv_scale[0] * u, uv_scale[1] * v)
    p, du, dv = _frame(surface, u, v)
    hu = scale * uv_scale[0] * s[:, 1:2]
    hv = scale * uv_scale[1] * s[:, 2:3]
    if surface == "plane":
        n = np.array([0.0, 1.0, 0.0])
        pu = du + hu * n
        pv = dv + hv * n
    else:
        k = 1.0 + scale * (s[:, 0:1] - float(np.mean(heights)))
        pu = k * du + hu * p
        pv = k * dv + hv * p
    return _unit(np.cross(pu, pv))


def _grid(
    nu: int, nv: int, box: tuple[float, float, float, float]
) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Vertices' uvs (V, 2) and CCW triangles (F, 3) of an nu x nv cell grid."""
    u0, u1, v0, v1 = box
    uu, vv = np.meshgrid(np.linspace(u0, u1, nu + 1), np.linspace(v0, v1, nv + 1))
    uv = np.stack([uu.ravel(), vv.ravel()], -1)
    i, j = np.meshgrid(np.arange(nu), np.arange(nv))
    a = (j * (nu + 1) + i).ravel()
    b, c, d = a + 1, a + nu + 2, a + nu + 1
    tris = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)])
    return uv, tris.astype(np.int64)


def _drop_degenerate(pos: NDArray, tris: NDArray) -> tuple[NDArray, NDArray]:
    """Face normals (unnormalised) and the triangles of non-zero area (the sphere's
    poles collapse a row of cells into points)."""
    face = np.cross(pos[tris[:, 1]] - pos[tris[:, 0]], pos[tris[:, 2]] - pos[tris[:, 0]])
    keep = np.linalg.norm(face, axis=-1) > 1e-14
    return face[keep], tris[keep]


def base_mesh(surface: str) -> Any:
    """The undisplaced surface as a :class:`~luxel.shapes.mesh.TriangleMesh`."""
    from luxel.shapes.mesh import TriangleMesh

    nu, nv = (1, 1) if surface == "plane" else SPHERE_SEGMENTS
    uv, tris = _grid(nu, nv, (0.0, 1.0, 0.0, 1.0))
    p, _, _ = _frame(surface, uv[:, 0], uv[:, 1])
    _, tris = _drop_degenerate(p, tris)
    n = np.broadcast_to([0.0, 1.0, 0.0], p.shape) if surface == "plane" else p
    return TriangleMesh(p.copy(), tris, np.array(n, np.float64), uv)


def displaced_mesh(
    surface: str,
    heights: NDArray[np.floating],
    scale: float,
    uv_scale: tuple[float, float],
    box: tuple[float, float, float, float],
    density: float = REFERENCE_DENSITY,
    max_vertices: int = REFERENCE_VERTICES,
) -> tuple[Any, float]:
    """The displaced surface over the uv ``box`` as real geometry.

    Returns the mesh (vertex normals the area-weighted sums of its face normals: the
    geometry's own, not the closed form) and the vertices per texel used.
    """
    from luxel.shapes.mesh import TriangleMesh

    u0, u1, v0, v1 = box
    hgt, wid = np.shape(heights)
    tex_u = (u1 - u0) * uv_scale[0] * wid
    tex_v = (v1 - v0) * uv_scale[1] * hgt
    dens = min(density, math.sqrt(max_vertices / max(tex_u * tex_v, 1.0)))
    nu = max(2, int(math.ceil(tex_u * dens)))
    nv = max(2, int(math.ceil(tex_v * dens)))
    uv, tris = _grid(nu, nv, box)
    s = bicubic(heights, uv_scale[0] * uv[:, 0], uv_scale[1] * uv[:, 1])
    p, _, _ = _frame(surface, uv[:, 0], uv[:, 1])
    n = np.broadcast_to([0.0, 1.0, 0.0], p.shape) if surface == "plane" else p
    pos = p + scale * (s[:, 0:1] - float(np.mean(heights))) * n
    face, tris = _drop_degenerate(pos, tris)
    vn = np.zeros_like(pos)
    for k in range(3):
        np.add.at(vn, tris[:, k], face)
    return TriangleMesh(pos, tris, _unit(vn), uv), dens


# ---- Views -----------------------------------------------------------------------------


@dataclass
class View:
    """One camera on one surface: its rays' base-surface hits and the bump scale."""

    surface: str
    distance: str
    eye: NDArray[np.float64]
    look_at: NDArray[np.float64]
    up: NDArray[np.float64]
    scale: float
    hit: NDArray[np.bool_]  # (H, W)
    uv: NDArray[np.float64]  # (H, W, 2) mesh uvs at hits
    light_dir: NDArray[np.float64]  # direction the light travels


def _camera_dict(view: View, resolution: tuple[int, int]) -> dict[str, Any]:
    return {
        "eye": view.eye.tolist(),
        "look_at": view.look_at.tolist(),
        "up": view.up.tolist(),
        "fov": FOV,
    }


def _make_view(
    surface: str,
    distance: str,
    heights: NDArray,
    resolution: tuple[int, int],
) -> View:
    from luxel.cameras import PerspectiveCamera
    from luxel.cameras import perspective as camera

    rep = SURFACES[surface]
    hgt, wid = heights.shape
    if surface == "plane":
        look, normal = np.array([0.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
        texel = 2.0 / (rep[0] * wid)
        # Looking down at 50 degrees from the horizon, from +z.
        back = np.array([0.0, math.sin(math.radians(50.0)), math.cos(math.radians(50))])
        up = np.array([0.0, 1.0, 0.0])
    else:
        # The point at latitude 20 degrees facing +z; looked at along its normal,
        # tilted 25 degrees, so the view holds a range of latitudes.
        lat = math.radians(20.0)
        normal = np.array([0.0, math.sin(lat), math.cos(lat)])
        look = normal.copy()
        texel = 2.0 * math.pi * math.cos(lat) / (rep[0] * wid)
        tilt = math.radians(25.0)
        back = np.array([math.sin(tilt), 0.0, 0.0]) + math.cos(tilt) * normal
        back /= np.linalg.norm(back)
        up = np.array([0.0, 1.0, 0.0])
    ppt = DISTANCES[distance]
    tan_x = math.tan(math.radians(FOV) / 2.0)
    d = texel * resolution[0] / (2.0 * tan_x * ppt)
    eye = look + d * back
    cam = PerspectiveCamera(
        eye=tuple(eye), look_at=tuple(look), up=tuple(up), fov=FOV, resolution=resolution
    )
    prm = cam.params()
    w, h = resolution
    fx, fy = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    corner = prm[camera.CORNER : camera.CORNER + 3]
    step_x = prm[camera.STEP_X : camera.STEP_X + 3]
    step_y = prm[camera.STEP_Y : camera.STEP_Y + 3]
    dirs = corner + fx[..., None] * step_x + fy[..., None] * step_y
    dirs = _unit(dirs)
    if surface == "plane":
        t = -eye[1] / np.where(np.abs(dirs[..., 1]) > 1e-12, dirs[..., 1], -1e-12)
        p = eye + t[..., None] * dirs
        hit = (t > 0) & (np.abs(p[..., 0]) <= 1) & (np.abs(p[..., 2]) <= 1)
        uv = np.stack([(p[..., 0] + 1) / 2, (1 - p[..., 2]) / 2], -1)
    else:
        b = (dirs * eye).sum(-1)
        disc = b * b - (eye @ eye - 1.0)
        t = -b - np.sqrt(np.maximum(disc, 0.0))
        hit = (disc > 0) & (t > 0)
        p = _unit(eye + t[..., None] * dirs)
        phi = np.arctan2(p[..., 0], p[..., 2])
        uv = np.stack(
            [
                (phi + math.pi) / (2 * math.pi),
                np.arcsin(p[..., 1].clip(-1, 1)) / math.pi + 0.5,
            ],
            -1,
        )
    # Light: 60 degrees from the normal, in the plane of the normal and the camera's x.
    # The camera's x is not perpendicular to the normal on the sphere: orthogonalise,
    # or the light is not unit length (the scene normalises it; the reference did not,
    # which made every sphere shading 1.25x too dark in the reference).
    right = np.cross(-back, up)
    right = right - (right @ normal) * normal
    right /= np.linalg.norm(right)
    a = math.radians(LIGHT_ANGLE)
    to_light = math.cos(a) * normal + math.sin(a) * right
    return View(
        surface, distance, eye, look, up, texel * SCALE_TEXELS, hit, uv, -to_light
    )


# ---- Scenes ----------------------------------------------------------------------------


def _bump_for(
    method: str,
    heights: NDArray,
    scale: float,
    uv_scale: tuple[float, float],
    surface: str,
) -> BumpMap:
    from luxel.textures.bump import bake_derivative_map

    source, filt, smethod = METHODS[method]
    if source == "height":
        return BumpMap(heights, scale, filt, uv_scale=uv_scale, method=smethod)
    if source == "derivative":
        return BumpMap(bake_derivative_map(heights), scale, uv_scale=uv_scale)
    # One repeat's world size where the view looks: the plane's 2 / repeats; the
    # sphere's at the equator (a normal map cannot follow the stretch towards the
    # poles: part of what it costs).
    size = (2.0 / uv_scale[0], 2.0 / uv_scale[1])
    if surface == "sphere":
        size = (2.0 * math.pi / uv_scale[0], math.pi / uv_scale[1])
    n = bake_normal_map(heights, scale, size)
    # Stored at 8 bits per channel, as the memory accounting assumes.
    n8 = np.round((0.5 * n + 0.5) * 255.0) / 255.0
    return BumpMap(2.0 * n8 - 1.0, 1.0, uv_scale=uv_scale)


def _scene(view: View, resolution: tuple[int, int], mesh: Any, bump: BumpMap | None):
    import luxel
    from luxel.scene.model import MaterialEntry, Shape

    scene = luxel.scene_from_dict(
        {
            "camera": _camera_dict(view, resolution),
            "film": {
                "resolution": list(resolution),
                "filter": {"type": "box", "radius": 1e-4},
            },
            "materials": {"m": {"type": "diffuse", "reflectance": KD}},
            "shapes": [{"type": "rectangle", "material": "m"}],
            "lights": [
                {
                    "type": "directional",
                    "irradiance": IRRADIANCE,
                    "direction": view.light_dir.tolist(),
                }
            ],
        }
    )
    entry = scene.materials["m"]
    scene.materials["m"] = MaterialEntry(entry.material, None, bump)
    scene.shapes = [Shape(name=view.surface, material="m", mesh=mesh)]
    return scene


# ---- Metrics ---------------------------------------------------------------------------


def _angles(a: NDArray, b: NDArray) -> NDArray:
    cos = (a * b).sum(-1) / (
        np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1)
    ).clip(1e-12)
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def _stats(angle: NDArray) -> dict[str, float]:
    return {
        "mean_deg": float(angle.mean()),
        "p95_deg": float(np.percentile(angle, 95)),
    }


def _flip(ref: NDArray, test: NDArray) -> float | None:
    try:
        import flip_evaluator
    except ImportError:
        return None
    _, mean, _ = flip_evaluator.evaluate(
        np.ascontiguousarray(ref, np.float32),
        np.ascontiguousarray(test, np.float32),
        "HDR",
        applyMagma=False,
    )
    return float(mean)


def _heat(angle: NDArray, mask: NDArray, top: float = 10.0) -> NDArray[np.float32]:
    """Angle in degrees as black -> red -> yellow -> white over [0, top]."""
    t = np.clip(angle / top, 0.0, 1.0)
    rgb = np.stack(
        [np.clip(3 * t, 0, 1), np.clip(3 * t - 1, 0, 1), np.clip(3 * t - 2, 0, 1)], -1
    )
    rgb[~mask] = 0.15
    return rgb.astype(np.float32)


# ---- The comparison --------------------------------------------------------------------


def _assets_dir(assets: str | Path | None) -> Path:
    if assets is not None:
        return Path(assets)
    here = Path(__file__).resolve().parents[3] / ".." / "shared" / "assets"
    for cand in (here, Path.cwd() / ".." / "shared" / "assets"):
        if cand.is_dir():
            return cand.resolve()
    return here.resolve()


def load_height(assets: Path, name: str) -> NDArray[np.float64]:
    """The height map ``name`` of :data:`HEIGHTS` as (H, W) float64 in [0, 1]."""
    from luxel.io.images import read_image

    if name not in HEIGHTS:
        raise LuxelError(f"unknown height map {name!r} (use {', '.join(HEIGHTS)})")
    path = assets / HEIGHTS[name]
    if not path.is_file():
        raise LuxelError(
            "height map not found (compare-bump needs ../shared/assets or --assets)",
            file=path,
        )
    return read_image(path, srgb=False).astype(np.float64).mean(axis=2)


def _texture_bytes(method: str, heights: NDArray) -> dict[str, int]:
    texels = int(heights.size)
    channels = {"height": 1, "derivative": 2, "normal_map": 3}[METHODS[method][0]]
    return {"float32": 4 * channels * texels, "8bit": channels * texels}


def compare(
    out: str | Path,
    *,
    heights: list[str] | None = None,
    surfaces: list[str] | None = None,
    methods: list[str] | None = None,
    distances: list[str] | None = None,
    resolution: tuple[int, int] = (256, 192),
    frames: int = 5,
    spp: int = 4,
    assets: str | Path | None = None,
    progress: Any = None,
) -> dict[str, Any]:
    """Run the comparison and write ``out/report.json``, ``report.md`` and the grids.

    Returns the report (the JSON's contents). See the module docstring.
    """
    import luxel
    from luxel.io.images import write_image
    from luxel.raster.context import create_context
    from luxel.raster.renderer import render_raster
    from luxel.util.atomic import atomic_path

    heights = list(HEIGHTS) if heights is None else heights
    surfaces = list(SURFACES) if surfaces is None else surfaces
    methods = list(METHODS) if methods is None else methods
    distances = list(DISTANCES) if distances is None else distances
    for given, table, what in ((surfaces, SURFACES, "surface"),
                               (methods, METHODS, "method"),
                               (distances, DISTANCES, "distance")):  # fmt: skip
        for g in given:
            if g not in table:
                raise LuxelError(f"unknown {what} {g!r} (use {', '.join(table)})")
    root = _assets_dir(assets)
    maps = {name: load_height(root, name) for name in heights}
    outdir = Path(out)
    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise LuxelError(
            f"cannot create the output folder ({err.strerror})", file=out
        ) from None
    say = progress or (lambda _msg: None)
    ctx, info = create_context()
    rows: list[dict[str, Any]] = []
    views_out: list[dict[str, Any]] = []
    grids: list[str] = []
    t_start = time.perf_counter()
    try:
        for hname in heights:
            hmap = maps[hname]
            for surface in surfaces:
                rep = SURFACES[surface]
                mesh = base_mesh(surface)
                grid_rows: dict[str, list[NDArray]] = {}
                for dname in distances:
                    view = _make_view(surface, dname, hmap, resolution)
                    ref = np.zeros((*view.hit.shape, 3))
                    ref[view.hit] = reference_normals(
                        surface,
                        hmap,
                        view.scale,
                        rep,
                        view.uv[view.hit][:, 0],
                        view.uv[view.hit][:, 1],
                    )
                    to_light = -view.light_dir
                    ref_shaded = (
                        KD / math.pi * IRRADIANCE * np.clip(ref @ to_light, 0, None)
                    )
                    ref_img = np.repeat(ref_shaded[..., None], 3, -1)
                    # Real geometry over the uvs in view (with a margin for parallax).
                    uvh = view.uv[view.hit]
                    marg = 8.0 / (np.array(rep) * np.array(hmap.shape[::-1]))
                    box = (
                        max(0.0, uvh[:, 0].min() - marg[0]),
                        min(1.0, uvh[:, 0].max() + marg[0]),
                        max(0.0, uvh[:, 1].min() - marg[1]),
                        min(1.0, uvh[:, 1].max() + marg[1]),
                    )
                    dmesh, dens = displaced_mesh(surface, hmap, view.scale, rep, box)
                    dres = render_raster(
                        _scene(view, resolution, dmesh, None),
                        output="normal",
                        ctx=ctx,
                        info=info,
                    )
                    dmask = view.hit & dres.coverage
                    dang = _angles(dres.pixels, ref)
                    vinfo = {
                        "height": hname,
                        "surface": surface,
                        "distance": dname,
                        "pixels_per_texel": DISTANCES[dname],
                        "bump_scale": view.scale,
                        "eye": view.eye.tolist(),
                        "coverage": float(view.hit.mean()),
                        "displaced_mesh": {
                            "vertices": int(dmesh.positions.shape[0]),
                            "triangles": int(dmesh.indices.shape[0]),
                            "vertices_per_texel": dens,
                            **_stats(dang[dmask]),
                        },
                    }
                    views_out.append(vinfo)
                    say(
                        f"{hname}/{surface}/{dname}: displaced mesh "
                        f"{vinfo['displaced_mesh']['mean_deg']:.2f} deg mean"
                    )
                    cells = grid_rows.setdefault("reference", [])
                    cells += [ref_img, _heat(dang, dmask)]
                    for method in methods:
                        bump = _bump_for(method, hmap, view.scale, rep, surface)
                        scene = _scene(view, resolution, mesh, bump)
                        rn = render_raster(scene, output="normal", ctx=ctx, info=info)
                        rs = render_raster(
                            scene, output="shaded", frames=frames, ctx=ctx, info=info
                        )
                        pt = luxel.render(
                            scene, spp=1, integrator="normal", options={"raw": True}
                        ).pixels
                        ptimg = luxel.render(scene, spp=spp, integrator="direct")
                        mask = (
                            view.hit & rn.coverage & (np.linalg.norm(pt, axis=-1) > 0.5)
                        )
                        ra = _angles(rn.pixels, ref)
                        pa = _angles(pt, ref)
                        x = rs.pixels[mask].astype(np.float64)
                        r = ref_img[mask]
                        rel = float(np.mean((x - r) ** 2 / (r * r + _REL_EPS)))
                        shaded = np.where(mask[..., None], rs.pixels, 0.0)
                        flip = _flip(np.where(mask[..., None], ref_img, 0.0), shaded)
                        mem = rs.memory
                        row = {
                            "height": hname,
                            "surface": surface,
                            "distance": dname,
                            "method": method,
                            "pixels": int(mask.sum()),
                            "raster": _stats(ra[mask]),
                            "path_tracer": _stats(pa[mask]),
                            "raster_vs_path_tracer_mean_deg": float(
                                _angles(rn.pixels, pt)[mask].mean()
                            ),
                            "shaded_rel_mse": rel,
                            "shaded_flip": flip,
                            "raster_ms_per_frame": rs.ms_per_frame,
                            "path_tracer_ns_per_sample": 1e9
                            / ptimg.metadata["samples_per_second"],
                            "vertex_bytes_per_vertex": mem["vertex_bytes"]
                            // max(mem["vertex_count"], 1),
                            "vertex_bytes": mem["vertex_bytes"],
                            "vertex_count": mem["vertex_count"],
                            "texture_bytes": _texture_bytes(method, hmap),
                        }
                        rows.append(row)
                        say(
                            f"  {method}: raster {row['raster']['mean_deg']:.2f} / "
                            f"{row['raster']['p95_deg']:.2f} deg, path tracer "
                            f"{row['path_tracer']['mean_deg']:.2f}, "
                            f"{row['raster_ms_per_frame']:.1f} ms/frame, "
                            f"{row['path_tracer_ns_per_sample']:.0f} ns/sample"
                        )
                        cells = grid_rows.setdefault(method, [])
                        cells += [rs.pixels, _heat(ra, mask)]
                grid = _grid_image(grid_rows)
                name = f"grid-{hname}-{surface}.png"
                write_image(outdir / name, grid)
                grids.append(name)
    finally:
        ctx.release()
    report = {
        "command": "luxel compare-bump",
        "resolution": list(resolution),
        "frames": frames,
        "spp": spp,
        "gl": {"version": info.version_string, "renderer": info.renderer},
        "seconds": time.perf_counter() - t_start,
        "methods": {m: list(METHODS[m]) for m in methods},
        "views": views_out,
        "rows": rows,
        "grids": grids,
        "metrics": {
            "angles": "degrees between the shading normal and the displaced surface's "
            "closed-form normal at the same base point, over pixels both see",
            "shaded_rel_mse": "mean((x - r)^2 / (r^2 + 0.01)), r = kd/pi E max(0, n.l)",
            "shaded_flip": "mean HDR-FLIP (flip_evaluator), null when not installed",
        },
    }
    with atomic_path(outdir / "report.json", "report.json") as tmp:
        tmp.write_text(json.dumps(report, indent=1))
    with atomic_path(outdir / "report.md", "report.md") as tmp:
        tmp.write_text(markdown(report))
    return report


def _grid_image(rows: dict[str, list[NDArray]]) -> NDArray[np.float32]:
    """Rows of (image, heat map) pairs, one pair per distance, 4-pixel gutters."""
    h, w = rows["reference"][0].shape[:2]
    ncol = max(len(c) for c in rows.values())
    g = 4
    out = np.full((len(rows) * (h + g) + g, ncol * (w + g) + g, 3), 0.05, np.float32)
    for i, cells in enumerate(rows.values()):
        for j, cell in enumerate(cells):
            y, x = g + i * (h + g), g + j * (w + g)
            out[y : y + h, x : x + w] = cell
    return out


def markdown(report: dict[str, Any]) -> str:
    """The report's table as markdown."""
    lines = [
        "# luxel compare-bump",
        "",
        f"{report['resolution'][0]}x{report['resolution'][1]} pixels, GL "
        f"{report['gl']['version']} on {report['gl']['renderer']}, "
        f"{report['seconds']:.0f} s. Angles in degrees (mean / 95th percentile) against "
        "the displaced surface's closed-form normal; rel. MSE and FLIP of the raster's "
        "shaded image.",
        "",
        "| height | surface | distance | method | raster mean / p95 | path tracer mean "
        "/ p95 | rel. MSE | FLIP | raster ms/frame | path ns/sample | B/vertex | "
        "texture B (8-bit) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in report["rows"]:
        flip = "-" if r["shaded_flip"] is None else f"{r['shaded_flip']:.3f}"
        lines.append(
            f"| {r['height']} | {r['surface']} | {r['distance']} | {r['method']} | "
            f"{r['raster']['mean_deg']:.2f} / {r['raster']['p95_deg']:.2f} | "
            f"{r['path_tracer']['mean_deg']:.2f} / {r['path_tracer']['p95_deg']:.2f} | "
            f"{r['shaded_rel_mse']:.4f} | {flip} | {r['raster_ms_per_frame']:.1f} | "
            f"{r['path_tracer_ns_per_sample']:.0f} | {r['vertex_bytes_per_vertex']} | "
            f"{r['texture_bytes']['8bit']} |"
        )
    lines += ["", "Displaced-mesh check (real geometry vs the closed form; includes "
              "parallax and tessellation):", "",
              "| height | surface | distance | vertices | per texel | mean / p95 |",
              "|---|---|---|---|---|---|"]  # fmt: skip
    for v in report["views"]:
        d = v["displaced_mesh"]
        lines.append(
            f"| {v['height']} | {v['surface']} | {v['distance']} | {d['vertices']} | "
            f"{d['vertices_per_texel']:.2f} | {d['mean_deg']:.2f} / {d['p95_deg']:.2f} |"
        )
    lines += [
        "",
        "Grids (" + ", ".join(report["grids"]) + "): one row per method after the "
        "reference row (closed-form shading, and the displaced mesh's normal error); "
        "per distance ("
        + ", ".join(dict.fromkeys(v["distance"] for v in report["views"]))
        + ") the raster's shaded image and its normal-error heat "
        "map (black 0, red, yellow, white 10 degrees or more; grey: not compared).",
    ]
    return "\n".join(lines) + "\n"
