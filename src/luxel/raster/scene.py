"""A luxel :class:`~luxel.scene.Scene` as the raster pipeline draws it (plain arrays).

Nothing here touches OpenGL: :func:`prepare` turns the scene into draws (interleaved
vertices, indices, a material's uniforms, its textures), lights and the camera's
matrix, and :class:`Memory` counts the bytes they take.

Vertex layouts (float32, interleaved)
    =========  =====================================================  ========
    layout     attributes                                             bytes
    =========  =====================================================  ========
    plain      position (3), normal (3), uv (2)                       32
    tangent    position (3), normal (3), uv (2), tangent + sign (4)   48
    =========  =====================================================  ========

    Only draws whose material has a normal map use the tangent layout, so a scene's
    vertex memory is what each method really needs. Meshes without normals or uvs are
    drawn unindexed (each triangle its own face normal and default uvs, as the path
    tracer shades them); the tangent layout splits vertices where MikkTSpace gives one
    vertex two frames (mirror seams), as an exporter must.

Camera
    The scene's perspective camera (pinhole; a thin lens is drawn as its pinhole):
    view space is ``x = right``, ``y = up``, ``z = -forward`` (OpenGL's), and the
    projection maps the image plane's half extents ``tan_x``, ``tan_y`` to NDC +-1, so
    pixel centres fall where the path tracer's do. It also flips y: GL's framebuffer
    row 0 is then the image's top row (read back as it is), and window y, hence
    ``dFdy`` and the 2x2 quads, run down the image as luxel's film coordinates do.

Approximations (listed in ``notes`` of :func:`prepare`)
    * Area lights become ``AREA_SAMPLES`` point samples over the emitter, each of
      intensity ``L A / K cos(theta_e)`` (one-sided unless ``twosided``); an emitting
      sphere becomes one point of intensity ``L pi r^2`` at its centre.
    * An environment becomes the ambient term (``kd L``, no occlusion): the constant
      radiance, or an image environment's mean.
    * Mirror, dielectric and conductor materials become Blinn-Phong lobes: ``ks`` the
      reflectance at normal incidence (Fresnel's F0), exponent ``2 / alpha^2 - 2``
      (4096 for smooth ones), ``kd = 0``.
    * No shadows; spheres are tessellated (``SPHERE_SEGMENTS``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from luxel.accel.geometry import DEFAULT_UV
from luxel.cameras import PerspectiveCamera
from luxel.lights import (
    LIGHTS,
    ConstantEnvironment,
    DirectionalLight,
    ImageEnvironment,
    PointLight,
    SpotLight,
)
from luxel.materials import (
    MATERIALS,
    BlinnPhong,
    Conductor,
    Dielectric,
    Diffuse,
    Mirror,
    blinn_phong,
    conductor,
    dielectric,
)
from luxel.raster.shaders import (
    LIGHT_AREA,
    LIGHT_AREA_TWOSIDED,
    LIGHT_DIRECTIONAL,
    LIGHT_POINT,
    LIGHT_SPOT,
    MAX_LIGHTS,
    METHODS,
)
from luxel.scene.model import MaterialEntry, Scene, Shape
from luxel.shapes.tangents import split_vertices, vertex_tangents
from luxel.textures.bump import BUMP_DERIVATIVE, BUMP_NORMAL, BumpMap

__all__ = [
    "Draw",
    "Lights",
    "Memory",
    "PreparedScene",
    "camera_projection",
    "clip_range",
    "prepare",
    "view_projection",
]

#: Point samples standing in for one area light.
AREA_SAMPLES = 16
#: Longitude segments of a tessellated sphere (half as many in latitude).
SPHERE_SEGMENTS = 96
#: Blinn exponent of a smooth (delta) reflector.
SMOOTH_EXPONENT = 4096.0
#: Bytes per vertex of the two layouts.
PLAIN_BYTES = 32
TANGENT_BYTES = 48


@dataclass
class Draw:
    """One shape: its vertices, indices, material uniforms and textures."""

    name: str
    vertices: NDArray[np.float32]  # (V, 8) or (V, 12) interleaved
    indices: NDArray[np.uint32]  # (F, 3)
    tangents: bool
    uniforms: dict[str, object]
    texture: NDArray[np.float32] | None = None  # (H, W, 3) linear, row 0 at the top
    bump: BumpMap | None = None

    @property
    def vertex_bytes(self) -> int:
        return int(self.vertices.nbytes)


@dataclass
class Lights:
    """The uniform arrays of the lights (``MAX_LIGHTS`` rows) and the ambient term."""

    count: int
    pos: NDArray[np.float32]
    dir: NDArray[np.float32]
    color: NDArray[np.float32]
    ambient: tuple[float, float, float]


@dataclass
class Memory:
    """Bytes the scene takes on the GPU (as uploaded: float32 vertices and texels)."""

    vertices: int = 0
    vertex_count: int = 0
    tangent_vertices: int = 0
    plain_vertices: int = 0
    indices: int = 0
    textures: dict[str, int] = field(default_factory=dict)

    def as_dict(self) -> dict[str, object]:
        return {
            "vertex_bytes": self.vertices,
            "vertex_count": self.vertex_count,
            "vertices_with_tangents": self.tangent_vertices,
            "vertices_without_tangents": self.plain_vertices,
            "bytes_per_vertex": {"plain": PLAIN_BYTES, "tangent": TANGENT_BYTES},
            "index_bytes": self.indices,
            "texture_bytes": dict(self.textures),
        }


@dataclass
class PreparedScene:
    draws: list[Draw]
    lights: Lights
    view_proj: NDArray[np.float32]
    eye: tuple[float, float, float]
    background: tuple[float, float, float]
    resolution: tuple[int, int]
    memory: Memory
    notes: list[str]
    #: Corners of the draws' bounding box (world), for the clip range of other cameras.
    lo: tuple[float, float, float] = (0.0, 0.0, 0.0)
    hi: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def with_camera(self, camera: PerspectiveCamera) -> PreparedScene:
        """The same draws and lights seen by ``camera`` (its matrix, eye, clip range
        and resolution): what the viewer's preview redraws as the camera moves,
        without preparing or uploading the scene again."""
        near, far = clip_range(np.asarray(self.lo), np.asarray(self.hi),
                               np.asarray(camera.eye), bool(self.draws))  # fmt: skip
        eye = tuple(float(c) for c in camera.eye)
        return replace(
            self,
            view_proj=camera_projection(camera, near, far),
            eye=(eye[0], eye[1], eye[2]),
            resolution=camera.resolution,
        )


def clip_range(
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
    eye: NDArray[np.float64],
    any_draw: bool,
) -> tuple[float, float]:
    """``(near, far)`` planes that hold the box ``lo``..``hi`` seen from ``eye``."""
    if not any_draw:
        return 1e-3, 1.0
    far = float(np.linalg.norm(np.maximum(np.abs(lo - eye), np.abs(hi - eye)))) * 1.01
    # The box's nearest point, with margin; a float depth buffer covers the rest.
    gap = float(np.linalg.norm(np.maximum(np.maximum(lo - eye, eye - hi), 0.0)))
    return max(0.5 * gap, far * 1e-5, 1e-6), far


def view_projection(scene: Scene, near: float, far: float) -> NDArray[np.float32]:
    """The (4, 4) world-to-clip matrix of the scene's camera (column vectors)."""
    return camera_projection(scene.camera, near, far)


def camera_projection(
    cam: PerspectiveCamera, near: float, far: float
) -> NDArray[np.float32]:
    """The (4, 4) world-to-clip matrix of ``cam`` (column vectors)."""
    right, up, forward = cam.frame()
    tan_x, tan_y = cam.tan_half_fov()
    view = np.eye(4)
    view[0, :3], view[1, :3], view[2, :3] = right, up, -forward
    view[:3, 3] = -view[:3, :3] @ np.asarray(cam.eye)
    proj = np.zeros((4, 4))
    proj[0, 0] = 1.0 / tan_x
    proj[1, 1] = -1.0 / tan_y  # upside down: GL row 0 is the image's top row
    proj[2, 2] = -(far + near) / (far - near)
    proj[2, 3] = -2.0 * far * near / (far - near)
    proj[3, 2] = -1.0
    return (proj @ view).astype(np.float32)


def _sphere_mesh(shape: Shape) -> tuple[np.ndarray, ...]:
    """Positions, normals, uvs and indices of a tessellated sphere, parameterised as
    the path tracer's (``u = phi / 2 pi``, ``v = 1 - theta / pi`` in object space)."""
    nu, nv = SPHERE_SEGMENTS, SPHERE_SEGMENTS // 2
    phi = np.linspace(0.0, 2.0 * math.pi, nu + 1)
    theta = np.linspace(0.0, math.pi, nv + 1)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    local = np.stack(
        [np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], axis=-1
    ).reshape(-1, 3)
    to_world = np.asarray(shape.sphere_world_to_object).T
    n = local @ to_world.T
    p = np.asarray(shape.sphere_center) + shape.sphere_radius * n
    uv = np.stack([ph / (2.0 * math.pi), 1.0 - th / math.pi], axis=-1).reshape(-1, 2)
    row = nu + 1
    a = (np.arange(nv)[:, None] * row + np.arange(nu)[None, :]).ravel()
    # Counter-clockwise seen from outside: theta grows downwards, phi to the right.
    tris = np.concatenate(
        [np.stack([a, a + row, a + 1], 1), np.stack([a + 1, a + row, a + row + 1], 1)]
    )
    if np.linalg.det(to_world) < 0:
        tris = tris[:, ::-1]
    return p, n, uv, tris.astype(np.int64)


def _material_uniforms(entry: MaterialEntry) -> dict[str, object]:
    """Lambert + normalised Blinn-Phong uniforms that approximate ``entry``'s material.

    Rows are read through each plugin's named offsets; a material raster does not know
    is drawn as Lambert with its base colour (its plugin's ``base`` parameter).
    """
    m = entry.material
    kd, ks, exponent, norm = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1.0, 1.0
    if isinstance(m, Diffuse):
        kd = m.reflectance
    elif isinstance(m, BlinnPhong):
        row = m.params()
        kd, ks, exponent = m.diffuse, m.specular, m.exponent
        norm = float(row[blinn_phong.NORM_FACTOR])
    elif isinstance(m, Mirror):
        ks, exponent = m.reflectance, SMOOTH_EXPONENT
    elif isinstance(m, Conductor):
        row = m.params()
        eta = row[conductor.ETA : conductor.ETA + 3]
        k = row[conductor.K : conductor.K + 3]
        tint = row[conductor.TINT : conductor.TINT + 3]
        f0 = ((eta - 1.0) ** 2 + k**2) / ((eta + 1.0) ** 2 + k**2) * tint
        alpha = math.sqrt(max(row[conductor.ALPHA_X] * row[conductor.ALPHA_Y], 0.0))
        ks = tuple(float(c) for c in f0)
        exponent = SMOOTH_EXPONENT if alpha < 1e-3 else max(2.0 / alpha**2 - 2.0, 1.0)
    elif isinstance(m, Dielectric):
        row = m.params()
        n1, n2 = row[dielectric.INT_IOR], row[dielectric.EXT_IOR]
        f0 = ((n1 - n2) / (n1 + n2)) ** 2
        refl = row[dielectric.REFLECTANCE : dielectric.REFLECTANCE + 3]
        ks = tuple(float(f0 * c) for c in refl)
        exponent = SMOOTH_EXPONENT
    else:
        plugin = MATERIALS.of(m)
        k0 = plugin.layout.offset(plugin.traits["base"])
        kd = tuple(float(c) for c in m.params()[k0 : k0 + 3])
    return {
        "kd": tuple(float(c) for c in kd),
        "ks": tuple(float(c) for c in ks),
        "exponent": float(exponent),
        "spec_norm": float(norm),
    }


def _bump_uniforms(bump: BumpMap | None, method: str | None) -> dict[str, object]:
    if bump is None:
        return {"bump_method": METHODS["none"]}
    if bump.source == BUMP_NORMAL:
        name = "normal_map"
    elif bump.source == BUMP_DERIVATIVE:
        name = "derivative"
    else:
        name = method or bump.method
    h, w = bump.texels.shape[:2]
    return {
        "bump_method": METHODS[name],
        "bump_bicubic": 1 if bump.filter == "bicubic" else 0,
        "bump_size": (int(w), int(h)),
        "bump_map": (*bump.uv_scale, *bump.uv_offset),
        "bump_scale": float(bump.scale),
    }


def _interleave(parts: list[np.ndarray]) -> NDArray[np.float32]:
    return np.ascontiguousarray(np.concatenate(parts, axis=1), np.float32)


def _shape_draw(
    shape: Shape,
    entry: MaterialEntry,
    method: str | None,
    linear: dict[int, NDArray[np.float32]],
) -> Draw:
    """The draw of one shape; ``linear`` holds each texture's float32 texels by the
    texture's id, decoded once however many shapes use it."""
    bump = entry.bump
    wants_tangents = bump is not None and bump.source == BUMP_NORMAL
    mesh_tangents = None
    if shape.mesh is not None:
        mesh = shape.mesh
        p, n, uv, idx = mesh.positions, mesh.normals, mesh.uvs, mesh.indices
        mesh_tangents = mesh.tangents
    else:
        p, n, uv, idx = _sphere_mesh(shape)
    if n is None or uv is None:
        # Unindexed: per-triangle face normals and default uvs, as the path tracer.
        tris = np.asarray(p, np.float64)[idx]
        if n is None:
            g = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
            length = np.linalg.norm(g, axis=1, keepdims=True)
            g = np.divide(g, length, out=np.zeros_like(g), where=length > 0)
            n_c = np.repeat(g[:, None], 3, axis=1)
        else:
            n_c = np.asarray(n)[idx]
        uv_c = (
            np.broadcast_to(DEFAULT_UV, (len(idx), 3, 2))
            if uv is None
            else np.asarray(uv)[idx]
        )
        t_c = None if mesh_tangents is None else np.asarray(mesh_tangents)[idx]
        p, n, uv = tris.reshape(-1, 3), n_c.reshape(-1, 3), uv_c.reshape(-1, 2)
        mesh_tangents = None if t_c is None else t_c.reshape(-1, 4)
        idx = np.arange(len(p)).reshape(-1, 3)
    n = np.asarray(n, np.float64)
    if shape.flip_normals:
        n = -n
        idx = idx[:, ::-1]
    parts = [np.asarray(p), n, np.asarray(uv)]
    if wants_tangents:
        if mesh_tangents is not None:
            tan = np.asarray(mesh_tangents, np.float64)
            if shape.flip_normals:
                tan = tan * np.array([1.0, 1.0, 1.0, -1.0])
            parts.append(tan)
        else:
            corner = vertex_tangents(p, idx, n, uv)
            source, idx, tan = split_vertices(idx, corner)
            parts = [a[source] for a in parts] + [tan]
    uniforms = _material_uniforms(entry)
    uniforms.update(_bump_uniforms(bump, method))
    emission = (0.0, 0.0, 0.0)
    if shape.is_emitter:
        emission = tuple(float(c) * shape.emission_scale for c in shape.emission)
    uniforms["emission"] = emission
    uniforms["emit_twosided"] = 1 if shape.twosided else 0
    texture = None
    tex = entry.base_texture
    if tex is not None:
        # The preview uploads float32 texels (8-bit textures keep codes for the
        # kernels; luxel.textures.image).
        if id(tex) not in linear:
            linear[id(tex)] = tex.linear()
        texture = linear[id(tex)]
        h, w = texture.shape[:2]
        uniforms.update(
            has_texture=1,
            base_size=(int(w), int(h)),
            base_map=(*tex.uv_scale, *tex.uv_offset),
            base_nearest=1 if tex.filter == "nearest" else 0,
        )
    else:
        uniforms["has_texture"] = 0
    return Draw(
        name=shape.name,
        vertices=_interleave(parts),
        indices=np.ascontiguousarray(idx, np.uint32),
        tangents=wants_tangents,
        uniforms=uniforms,
        texture=texture,
        bump=bump,
    )


def _area_samples(shape: Shape, draw: Draw) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """``AREA_SAMPLES`` (point, normal, area share) over an emitter's triangles,
    stratified by area (deterministic: a rank-1 lattice over the triangles)."""
    # The draw's winding already faces the emitting side (flip_normals reversed it).
    v = draw.vertices[:, :3].astype(np.float64)
    tris = v[draw.indices.astype(np.int64)]
    cross = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    areas = 0.5 * np.linalg.norm(cross, axis=1)
    total = float(areas.sum())
    if total <= 0.0:
        return []
    cdf = np.cumsum(areas) / total
    out = []
    for k in range(AREA_SAMPLES):
        u0 = (k + 0.5) / AREA_SAMPLES
        u1 = (k * 0.6180339887498949 + 0.5) % 1.0  # golden-ratio lattice
        u2 = (k * 0.7548776662466927 + 0.25) % 1.0
        t = min(int(np.searchsorted(cdf, u0)), len(areas) - 1)
        s = math.sqrt(u1)
        b0, b1 = (
            1.0 - s,
            u2 * s,
        )  # uniform on the triangle (pbrt-v4 SampleUniformTriangle)
        a, b, c = tris[t]
        point = b0 * a + b1 * b + (1.0 - b0 - b1) * c
        normal = cross[t] / max(np.linalg.norm(cross[t]), 1e-300)
        out.append((point, normal, total / AREA_SAMPLES))
    return out


def _lights(scene: Scene, draws: list[Draw], notes: list[str]) -> Lights:
    pos = np.zeros((MAX_LIGHTS, 4), np.float32)
    dirs = np.zeros((MAX_LIGHTS, 4), np.float32)
    color = np.zeros((MAX_LIGHTS, 4), np.float32)
    rows: list[tuple] = []
    ambient = np.zeros(3)
    for light in scene.lights:
        if isinstance(light, PointLight):
            i = np.asarray(light.intensity) * light.scale
            rows.append((light.position, LIGHT_POINT, (0, 0, 0), 0.0, i, 0.0))
        elif isinstance(light, SpotLight):
            i = np.asarray(light.intensity) * light.scale
            rows.append(
                (
                    light.position,
                    LIGHT_SPOT,
                    light.direction,
                    math.cos(math.radians(light.cone_angle)),
                    i,
                    math.cos(math.radians(light.falloff_start)),
                )
            )
        elif isinstance(light, DirectionalLight):
            e = np.asarray(light.irradiance) * light.scale
            rows.append(((0, 0, 0), LIGHT_DIRECTIONAL, light.direction, 0.0, e, 0.0))
        elif isinstance(light, ConstantEnvironment):
            ambient += np.asarray(light.radiance) * light.scale
        elif isinstance(light, ImageEnvironment):
            ambient += np.asarray(light.image, np.float64).mean(axis=(0, 1)) * light.scale
            notes.append("image environment drawn as its mean radiance (ambient)")
        else:
            # A light plugin raster has no approximation for yet: said, not guessed.
            notes.append(f"{LIGHTS.of(light).name} light not drawn by the raster preview")
    for shape, draw in zip(scene.shapes, draws, strict=True):
        if not shape.is_emitter:
            continue
        L = np.asarray(shape.emission, np.float64) * shape.emission_scale
        if shape.is_sphere:
            i = L * math.pi * shape.sphere_radius**2
            rows.append((shape.sphere_center, LIGHT_POINT, (0, 0, 0), 0.0, i, 0.0))
            continue
        kind = LIGHT_AREA_TWOSIDED if shape.twosided else LIGHT_AREA
        for point, normal, share in _area_samples(shape, draw):
            rows.append((point, kind, normal, 0.0, L * share, 0.0))
    if any(s.is_emitter for s in scene.shapes):
        notes.append(
            f"area lights drawn as {AREA_SAMPLES} point samples each, no shadows"
        )
    if len(rows) > MAX_LIGHTS:
        notes.append(f"{len(rows)} lights; only the first {MAX_LIGHTS} are drawn")
        rows = rows[:MAX_LIGHTS]
    for k, (p, kind, d, dw, c, cw) in enumerate(rows):
        pos[k] = (*p, kind)
        dirs[k] = (*d, dw)
        color[k] = (*c, cw)
    return Lights(
        len(rows),
        pos,
        dirs,
        color,
        (float(ambient[0]), float(ambient[1]), float(ambient[2])),
    )


def _texture_bytes(draws: list[Draw]) -> dict[str, int]:
    out: dict[str, int] = {}
    seen: set[int] = set()
    for d in draws:
        for label, arr in (
            ("base", d.texture),
            ("bump", None if d.bump is None else d.bump.texels),
        ):
            if arr is None or id(arr) in seen:
                continue
            seen.add(id(arr))
            if label == "bump":
                assert d.bump is not None
                label = {0: "height", 1: "derivative", 2: "normal_map"}[d.bump.source]
            channels = 1 if arr.ndim == 2 else arr.shape[2]
            out[label] = out.get(label, 0) + arr.shape[0] * arr.shape[1] * channels * 4
    return out


def prepare(
    scene: Scene, *, method: str | None = None, resolution: tuple[int, int] | None = None
) -> PreparedScene:
    """Everything the renderer uploads, from ``scene``.

    Parameters
    ----------
    scene : Scene
    method : str, optional
        A ``luxel.textures.bump.BUMP_METHODS`` key that replaces every height map's own
        method (for comparing methods on one scene).
    resolution : (width, height), optional
        Replaces the camera's (the field of view kept on its axis).
    """
    notes: list[str] = []
    if resolution is not None:
        scene = Scene(
            camera=scene.camera.with_resolution(resolution),
            shapes=scene.shapes,
            materials=scene.materials,
            lights=scene.lights,
            filter=scene.filter,
            settings=scene.settings,
            source=scene.source,
        )
    if scene.camera.lens_radius > 0.0:
        notes.append("thin-lens camera drawn as its pinhole (no depth of field)")
    linear: dict[int, NDArray[np.float32]] = {}
    draws = [
        _shape_draw(s, scene.materials[s.material], method, linear) for s in scene.shapes
    ]
    lights = _lights(scene, draws, notes)
    memory = Memory(textures=_texture_bytes(draws))
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    for d in draws:
        n = d.vertices.shape[0]
        memory.vertices += d.vertex_bytes
        memory.vertex_count += n
        if d.tangents:
            memory.tangent_vertices += n
        else:
            memory.plain_vertices += n
        memory.indices += int(d.indices.nbytes)
        lo = np.minimum(lo, d.vertices[:, :3].min(axis=0))
        hi = np.maximum(hi, d.vertices[:, :3].max(axis=0))
    eye = np.asarray(scene.camera.eye)
    near, far = clip_range(lo, hi, eye, bool(draws))
    return PreparedScene(
        draws=draws,
        lights=lights,
        view_proj=view_projection(scene, near, far),
        eye=(float(eye[0]), float(eye[1]), float(eye[2])),
        background=lights.ambient,
        resolution=scene.camera.resolution,
        memory=memory,
        notes=notes,
        lo=(float(lo[0]), float(lo[1]), float(lo[2])) if draws else (0.0, 0.0, 0.0),
        hi=(float(hi[0]), float(hi[1]), float(hi[2])) if draws else (0.0, 0.0, 0.0),
    )
