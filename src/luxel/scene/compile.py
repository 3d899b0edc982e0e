"""Compile a Python :class:`~luxel.scene.model.Scene` into kernel arrays.

Order of work: materials and textures get rows, shapes become triangles and spheres with
shape ids, the BVH is built over them, emissive shapes become area lights, and the camera
is reduced to its parameter array. The result is a
:class:`~luxel.kernel.scene_data.SceneData`.
"""

from __future__ import annotations

import numpy as np

from luxel.accel.geometry import DEFAULT_UV, build_geometry, geometric_normals
from luxel.errors import LuxelError
from luxel.kernel.registry import current_plugins
from luxel.kernel.scene_data import SceneData, empty_scene_data
from luxel.lights import AreaLight, compile_lights
from luxel.materials import MATERIALS, feature_set_tags
from luxel.scene.model import Scene
from luxel.shapes.interaction import FLAG_FLIP_NORMALS, FLAG_HAS_NORMALS
from luxel.shapes.tangents import vertex_tangents
from luxel.textures import build_textures
from luxel.textures.bump import BUMP_NORMAL, build_bump_table

__all__ = ["compile_scene"]


def compile_scene(scene: Scene, *, accel: str | None = None) -> SceneData:
    """Flatten ``scene`` into the arrays the kernels read.

    ``accel`` chooses what traces the rays (:func:`luxel.accel.geometry.attach`):
    ``"auto"``, ``"embree"`` or ``"bvh"``; ``None`` reads ``LUXEL_ACCEL``.

    Raises
    ------
    LuxelError
        A shape names a material that does not exist, geometry holds NaN, or an emitter
        has zero area.
    """
    where = scene.source
    # ---- Materials and textures ------------------------------------------------------
    names = list(scene.materials)
    mat_index = {name: i for i, name in enumerate(names)}
    textures: list = []
    mat_tex = np.zeros(max(1, len(names)) + 1, np.int32)
    tex_bind: list[tuple[int, int, int]] = []
    mat_bump = np.full(max(1, len(names)), -1, np.int32)
    bumps = []
    rows = []
    tags = []
    for i, name in enumerate(names):
        entry = scene.materials[name]
        try:
            plugin = MATERIALS.of(entry.material)
        except LuxelError as err:
            raise LuxelError(
                err.problem, file=where, element=f"material {name!r}"
            ) from None
        material = entry.material
        bind = getattr(material, "bind", None)
        if bind is not None:  # refers to other materials by name (a mix)
            try:
                material = bind(mat_index)
            except LuxelError as err:
                raise LuxelError(
                    err.problem, file=where, element=f"material {name!r}"
                ) from None
        rows.append(material.params())
        tags.append(plugin.tag)
        for param, texture in _texture_bindings(plugin, entry, where, name):
            tex_bind.append((len(textures), param.offset, param.size))
            textures.append(texture)
        mat_tex[i + 1] = len(tex_bind)
        if entry.bump is not None:
            mat_bump[i] = len(bumps)
            bumps.append(entry.bump)
    if not rows:
        raise LuxelError("the scene defines no materials", file=where)
    _check_mix_cycles(names, scene.materials, where)
    texture_tables = build_textures(textures)
    bump_texels, bump_info = build_bump_table(bumps)

    # ---- Shapes ----------------------------------------------------------------------
    tri_pos, tri_n, tri_uv, tri_shape = [], [], [], []
    sph_c, sph_r, sph_shape, sph_rot = [], [], [], []
    shape_material = np.zeros(len(scene.shapes), np.int32)
    shape_flags = np.zeros(len(scene.shapes), np.int32)
    for sid, shape in enumerate(scene.shapes):
        if shape.material not in mat_index:
            raise LuxelError(
                f"unknown material {shape.material!r} (defined: {', '.join(names)})",
                file=where,
                element=f"shape {shape.name!r}",
            )
        shape_material[sid] = mat_index[shape.material]
        if shape.flip_normals:
            shape_flags[sid] |= FLAG_FLIP_NORMALS
        if shape.mesh is not None:
            mesh = shape.mesh
            idx = mesh.indices
            tri_pos.append(mesh.positions[idx])
            if mesh.normals is not None:
                shape_flags[sid] |= FLAG_HAS_NORMALS
                tri_n.append(mesh.normals[idx])
            else:
                tri_n.append(None)
            tri_uv.append(None if mesh.uvs is None else mesh.uvs[idx])
            tri_shape.append(np.full(len(idx), sid, np.int32))
        else:
            sph_c.append(shape.sphere_center)
            sph_r.append(shape.sphere_radius)
            sph_shape.append(sid)
            sph_rot.append(shape.sphere_world_to_object)
    positions = np.concatenate(tri_pos) if tri_pos else np.zeros((0, 3, 3))
    normals = _merge_optional(tri_n, tri_pos, _geometric_normals)
    uvs = _merge_optional(tri_uv, tri_pos, _default_uvs)
    geom = build_geometry(
        positions,
        normals,
        uvs,
        np.concatenate(tri_shape) if tri_shape else np.zeros(0, np.int32),
        np.asarray(sph_c, dtype=np.float64).reshape(-1, 3),
        np.asarray(sph_r, dtype=np.float64),
        np.asarray(sph_shape, dtype=np.int32),
        np.asarray(sph_rot, dtype=np.float64).reshape(-1, 3, 3),
        names=[s.name for s in scene.shapes],
        file=where,
        accel=accel,
    )

    # ---- Bounds ----------------------------------------------------------------------
    root = geom.node_data[0] if geom.node_data.shape[0] else np.full(8, np.inf)
    if np.all(np.isfinite(root[0:6])):
        lo = root[0:3].astype(np.float64)
        hi = root[3:6].astype(np.float64)
    else:
        lo = hi = np.zeros(3)
    center = 0.5 * (lo + hi)
    radius = max(float(np.linalg.norm(hi - lo)) * 0.5, 1e-3)

    # ---- Lights ----------------------------------------------------------------------
    lights = []
    shape_light = np.full(len(scene.shapes), -1, np.int32)
    for sid, shape in enumerate(scene.shapes):
        if shape.is_emitter:
            shape_light[sid] = len(lights)
            lights.append(
                AreaLight(
                    shape=sid,
                    radiance=tuple(float(c) for c in shape.emission),
                    scale=shape.emission_scale,
                    twosided=shape.twosided,
                )
            )
    lights.extend(scene.lights)
    try:
        light_fields = compile_lights(
            lights, geom, center, radius, shape_flags=shape_flags,
            light_sampler=scene.settings.light_sampler,
        )  # fmt: skip
    except LuxelError as err:
        if err.file is None:
            raise LuxelError(err.problem, file=where, element=err.element) from None
        raise

    # ---- Tangents, for normal maps only (16 bytes per corner) -------------------------
    tri_tangent = np.zeros((0, 3, 4), np.float32)
    if any(m.source == BUMP_NORMAL for m in bumps) and tri_pos:
        parts = []
        for shape in scene.shapes:
            mesh = shape.mesh
            if mesh is None:
                continue
            if mesh.tangents is not None:
                parts.append(np.asarray(mesh.tangents, np.float32)[mesh.indices])
            else:
                parts.append(
                    vertex_tangents(mesh.positions, mesh.indices, mesh.normals, mesh.uvs)
                )
        tri_tangent = np.concatenate(parts).astype(np.float32)

    return empty_scene_data(
        geom=geom,
        tri_tangent=tri_tangent,
        shape_material=shape_material,
        shape_light=shape_light,
        shape_flags=shape_flags,
        mat_tag=np.asarray(tags, np.int32),
        plugins=_plugins(tags),
        mat_params=np.stack(rows).astype(np.float64),
        mat_tex=mat_tex,
        tex_bind=np.asarray(tex_bind, np.int32).reshape(-1, 3),
        mat_bump=mat_bump,
        bump_texels=bump_texels,
        bump_info=bump_info,
        **texture_tables._asdict(),
        camera=scene.camera.params(),
        scene_radius=radius,
        scene_center=center,
        **light_fields,
    )


def _plugins(tags: list[int]):
    """The plugin set a scene's kernels compile with: its materials' feature set
    (``luxel.materials.FEATURE_SETS``), so that they dispatch only to those BSDFs."""
    used = feature_set_tags({MATERIALS.by_tag(t).name for t in tags})
    plugins = current_plugins()
    return plugins if used is None else plugins.only(material=used)


def _check_mix_cycles(names, materials, where) -> None:
    """Refuse a mix that contains itself, directly or through other mixes (the surface
    step would otherwise follow it until its depth limit and shade with nothing)."""
    refs = {n: tuple(getattr(materials[n].material, "materials", ())) for n in names}
    done: set[str] = set()
    for start in names:
        path: list[str] = []
        todo = [(start, 0)]
        while todo:
            name, depth = todo.pop()
            del path[depth:]
            if name in path:
                chain = " -> ".join([*path[path.index(name) :], name])
                raise LuxelError(f"mix materials form a cycle: {chain}", file=where,
                                 element=f"material {start!r}")  # fmt: skip
            if name in done:
                continue
            path.append(name)
            todo.extend((child, depth + 1) for child in refs.get(name, ()))
        done.add(start)


def _texture_bindings(plugin, entry, where, name):
    """``(Param, ImageTexture)`` for each textured parameter of a material entry: its
    base colour's texture first, then the others by name."""
    out = []
    if entry.texture is not None:
        base = plugin.traits["base"]
        if base is None:
            raise LuxelError(
                f"material type {plugin.name!r} has no base colour to texture",
                file=where,
                element=f"material {name!r}",
            )
        if base in entry.textures:
            raise LuxelError(
                f"parameter {base!r} is textured twice (as the base texture and by name)",
                file=where,
                element=f"material {name!r}",
            )
        out.append((plugin.layout[base], entry.texture))
    for key, texture in entry.textures.items():
        if key not in plugin.layout or not plugin.layout[key].texturable:
            valid = ", ".join(p.name for p in plugin.layout.texturable) or "none"
            raise LuxelError(
                f"parameter {key!r} of material type {plugin.name!r} cannot be "
                f"textured (texturable: {valid})",
                file=where,
                element=f"material {name!r}",
            )
        out.append((plugin.layout[key], texture))
    return out


def _geometric_normals(tris: np.ndarray) -> np.ndarray:
    """Per-vertex copies of each triangle's geometric normal, ``(T, 3, 3)``."""
    n = geometric_normals(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    return np.repeat(n[:, None, :], 3, axis=1)


def _default_uvs(tris: np.ndarray) -> np.ndarray:
    return np.broadcast_to(DEFAULT_UV, (tris.shape[0], 3, 2)).astype(np.float64)


def _merge_optional(parts, tris, default):
    """Concatenate per-shape arrays, filling shapes without them from their triangles."""
    if not parts or all(p is None for p in parts):
        return None
    return np.concatenate(
        [default(t) if p is None else p for p, t in zip(parts, tris, strict=True)]
    )
