"""The flat arrays a kernel sees: the contract between the Python scene and the kernels.

A :class:`luxel.scene.Scene` (Python objects, validated) is *compiled* into one
:class:`SceneData`: a named tuple of numpy arrays and nothing else, so Numba caches every
kernel that takes it (no jitclass, no globals). Families of concepts dispatch on integer
tags (``MAT_*``, ``LIGHT_*``) and read their parameters from one row of a flat table.

Primitive ids
    Triangles are primitives ``0 .. T-1``; spheres are ``T .. T+S-1``. The BVH's
    ``prims`` array holds these ids in leaf order.

Conventions
    World space, right-handed, y up in the bundled scenes. Positions float32 (memory);
    everything else float64. Colours are linear RGB.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from luxel.io.images import decode_tables
from luxel.kernel.registry import current_plugins

__all__ = [
    "Geometry",
    "SceneData",
    "scene_geometry",
    "empty_geometry",
    "empty_scene_data",
    "PROCESS_LOCAL",
    "content_fields",
    "MAT_PARAMS",
    "LIGHT_PARAMS",
    "LIGHT_BVH_FLOATS",
    "CAMERA_PARAMS",
]

#: Width of one row of ``SceneData.mat_params``.
MAT_PARAMS = 16
#: Width of one row of ``SceneData.light_params``.
LIGHT_PARAMS = 16
#: Width of one row of ``SceneData.light_bvh_nodes`` (:mod:`luxel.lights.light_bvh`).
LIGHT_BVH_FLOATS = 13
#: The ``n_light`` that ``sample_li`` returns for lights without a surface (points,
#: directions, environments).
NO_NORMAL = (0.0, 0.0, 0.0)
#: Length of ``SceneData.camera``.
CAMERA_PARAMS = 32


class Geometry(NamedTuple):
    """Triangles, spheres and the BVH over both.

    Attributes
    ----------
    tri_p0, tri_e1, tri_e2 : (T, 3) float32
        First vertex and the two edges ``p1 - p0``, ``p2 - p0`` (precomputed edges are
        1.5x faster to intersect, docs/performance.md).
    tri_n : (T, 3, 3) or (0, 3, 3) float32
        Per-vertex unit shading normals, rows are vertices; read only for shapes with
        ``FLAG_HAS_NORMALS`` (equal to the geometric normal for the other shapes of a
        scene that has some). No rows when no mesh has normals.
    tri_uv : (T, 3, 2) or (0, 3, 2) float32
        Per-vertex texture coordinates, (0,0), (1,0), (1,1) for meshes without; no rows
        when no mesh has any (every triangle then has those defaults).
    tri_shape : (T,) int32
        Shape each triangle belongs to (index into the ``shape_*`` tables).
    sph_center : (S, 3) float64
    sph_radius : (S,) float64
    sph_shape : (S,) int32
    sph_world_to_object : (S, 3, 3) float64
        Rotation part of the sphere's inverse transform, for its (u, v) parameterisation.
    node_data : (N, 8) float32
        The flattened BVH, one 32-byte row per node (node 0 is the root): columns 0-2
        the box's minimum corner, 3-5 its maximum corner; columns 6 and 7 hold int32
        bits, read through ``node_idata`` (:func:`luxel.accel.bvh.pack_nodes`).
    node_idata : (N, 8) int32
        The same memory as ``node_data`` viewed as int32: column 6 is, for a leaf, the
        index of its first entry in ``prims`` and, for an interior node, the index of
        its second child (the first child is the next node, depth-first layout);
        column 7 is ``4 * count + axis``, ``count`` the leaf's number of primitives
        (0 for an interior node) and ``axis`` an interior node's split axis.
        :func:`luxel.accel.bvh.unpack_nodes` gives the separate arrays back.
    prims : (P,) int32
        Primitive ids in leaf order.
    sph_node_data, sph_node_idata, sph_prims
        A BVH of the spheres alone, in the same layout (``sph_prims`` holds sphere
        primitive ids ``T ..``; no entries without spheres): with Embree tracing the
        triangles, spheres are walked here.
    accel : (1,) uint64
        The Embree scene of the triangles (:func:`luxel.accel.embree.build`), ``0`` when
        the kernels walk luxel's own BVH. An address in this process: never hashed,
        replaced in another process (:func:`luxel.accel.geometry.attach`).
    """

    tri_p0: np.ndarray
    tri_e1: np.ndarray
    tri_e2: np.ndarray
    tri_n: np.ndarray
    tri_uv: np.ndarray
    tri_shape: np.ndarray
    sph_center: np.ndarray
    sph_radius: np.ndarray
    sph_shape: np.ndarray
    sph_world_to_object: np.ndarray
    node_data: np.ndarray
    node_idata: np.ndarray
    prims: np.ndarray
    sph_node_data: np.ndarray
    sph_node_idata: np.ndarray
    sph_prims: np.ndarray
    accel: np.ndarray


class SceneData(NamedTuple):
    """Everything a rendering kernel reads.

    The :class:`Geometry` fields come first, flattened into this tuple under the same
    names: Numba's parallel loops cannot take a named tuple nested in a named tuple, and
    because the names match, every function written for a ``Geometry`` (traversal,
    :func:`luxel.shapes.interaction.surface_interaction`) also accepts a ``SceneData``.
    Use :func:`scene_geometry` to get the ``Geometry`` back in Python.

    Attributes
    ----------
    tri_p0 ... accel
        As in :class:`Geometry`.
    shape_material : (NS,) int32
        Material row of each shape.
    shape_light : (NS,) int32
        Light index of each shape's area light, -1 where the shape does not emit.
    shape_flags : (NS,) int32
        Bit 0: flip normals (pbrt's ReverseOrientation). Bit 1: shape has shading normals.
    mat_tag : (M,) int32
        ``MAT_*`` tag of each material (see ``luxel.materials``).
    mat_params : (M, MAT_PARAMS) float64
        Parameters of each material, laid out as its module documents.
    mat_tex : (M + 1,) int32
        Material ``m``'s textured parameters are rows ``mat_tex[m] .. mat_tex[m+1]-1``
        of ``tex_bind``.
    tex_bind : (K, 3) int32
        Per textured parameter: the texture id, the parameter's first cell in the
        material's row and its cells (1: the texel's mean; 3: its RGB). The surface
        step writes the texel over the row's values (``luxel.integrators.surface``).
    tex_texels : (sum of W*H*3,) float32
        Float textures' linear RGB texels, concatenated, row 0 = top of the image
        (v = 1).
    tex_texels8 : (sum of W*H*3,) uint8
        8-bit textures' codes (as their files store them), laid out likewise.
    tex_lut : (2, 256) float32
        Linear value of each 8-bit code: row 0 sRGB-encoded, row 1 ``code / 255``
        (``luxel.io.images.decode_tables``).
    tex_kind : (X,) int32
        Texture plugin tag of each texture (``luxel.textures.texture``).
    tex_info : (X, 9) float64
        Per texture: offset (in values, into ``tex_texels`` or ``tex_texels8``), width,
        height, filter (0 nearest, 1 bilinear), the uv mapping su, sv, du, dv, and the
        encoding (0 float32 in ``tex_texels``; 1 sRGB, 2 linear codes in
        ``tex_texels8``) (see ``luxel.textures.image``).
    mat_bump : (M,) int32
        Bump map of each material (a row of ``bump_info``), or -1.
    bump_texels : (sum of W*H*C,) float32
        All bump maps' texels, concatenated, row 0 = top: one channel (heights) or two
        (texel-space derivatives) per texel (see ``luxel.textures.bump``).
    bump_info : (B, 11) float64
        Per bump map: offset into ``bump_texels`` (in floats), width, height, source
        (0 height, 1 derivative map), filter (0 bilinear, 1 bicubic), scale (world
        units per unit height), the uv mapping su, sv, du, dv, and the method at
        camera hits (``luxel.textures.bump.BUMP_METHODS``). Source 2 is a
        tangent-space normal map (three channels; scale multiplies its x and y).
    tri_tangent : (T, 3, 4) or (0, 3, 4) float32
        Per-corner MikkTSpace tangent (xyz) and bitangent sign (w) of every triangle
        (``luxel.shapes.tangents``, or the mesh file's own); no rows unless a material
        has a normal map.
    light_type : (L,) int32
        ``LIGHT_*`` tag of each light (see ``luxel.lights``).
    light_params : (L, LIGHT_PARAMS) float64
        Parameters of each light, laid out as its module documents.
    light_iparams : (L, 4) int32
        Integer parameters: for area lights (shape id, first entry in ``area_tris``,
        triangle count, sphere id or -1).
    light_cdf : (L + 1,) float64
        CDF of the light-selection distribution (proportional to power); ``light_cdf[0]``
        is 0 and ``light_cdf[L]`` is 1.
    light_sampler : int
        How lights are chosen: 0 by power (``light_cdf``), 1 by the BVH light sampler
        (the next four fields; :mod:`luxel.lights.light_bvh`). ``compile_lights`` sets
        it from the scene's ``light_sampler`` setting; a SceneData assembled by hand
        without the BVH arrays keeps 0.
    light_bvh_nodes : (N, LIGHT_BVH_FLOATS) float64
        The light BVH's nodes, depth first from the root: bounds box, cone, power.
    light_bvh_inodes : (N, 2) int32
        Per node: its second child (interior) or its light (leaf), and 1 for a leaf.
    light_bvh_bits : (L,) int64
        Per light: its trail of child choices from the root (bit ``k`` set: the second
        child at depth ``k``), -1 for a light chosen among the lights at infinity, -2
        for a light never chosen (zero power).
    light_infinite : (I,) int32
        The lights at infinity (environments, directional lights), chosen apart.
    area_tris : (K,) int32
        Triangle ids of all area lights, grouped per light.
    area_cdf : (K,) float64
        Per light, the running CDF of its triangles' areas normalised to 1 (the last
        entry of each group is 1).
    env_light : int
        Index of the environment light, -1 if there is none.
    env_image : (H, W, 3) float32
        Equirectangular environment radiance (1x1 when there is none).
    env_marginal_cdf : (H + 1,) float64
        CDF over rows of the luminance x sin(theta) distribution.
    env_conditional_cdf : (H, W + 1) float64
        Per row, CDF over columns.
    env_func_int : (H + 1,) float64
        Per row, the integral of the row's density function; entry ``H`` is the
        integral of the marginal. Used to turn CDFs into pdfs.
    camera : (CAMERA_PARAMS,) float64
        Camera parameters (see ``luxel.cameras``).
    scene_radius : float
        Radius of the bounding sphere of all geometry.
    scene_center : (3,) float64
    plugins : PluginSet
        The plugin registries the scene was compiled with; its Numba type selects the
        kernels' dispatch (:mod:`luxel.kernel.registry`).
    """

    tri_p0: np.ndarray
    tri_e1: np.ndarray
    tri_e2: np.ndarray
    tri_n: np.ndarray
    tri_uv: np.ndarray
    tri_shape: np.ndarray
    sph_center: np.ndarray
    sph_radius: np.ndarray
    sph_shape: np.ndarray
    sph_world_to_object: np.ndarray
    node_data: np.ndarray
    node_idata: np.ndarray
    prims: np.ndarray
    sph_node_data: np.ndarray
    sph_node_idata: np.ndarray
    sph_prims: np.ndarray
    accel: np.ndarray
    shape_material: np.ndarray
    shape_light: np.ndarray
    shape_flags: np.ndarray
    mat_tag: np.ndarray
    mat_params: np.ndarray
    mat_tex: np.ndarray
    tex_bind: np.ndarray
    tex_texels: np.ndarray
    tex_texels8: np.ndarray
    tex_lut: np.ndarray
    tex_kind: np.ndarray
    tex_info: np.ndarray
    mat_bump: np.ndarray
    bump_texels: np.ndarray
    bump_info: np.ndarray
    tri_tangent: np.ndarray
    light_type: np.ndarray
    light_params: np.ndarray
    light_iparams: np.ndarray
    light_cdf: np.ndarray
    light_sampler: int
    light_bvh_nodes: np.ndarray
    light_bvh_inodes: np.ndarray
    light_bvh_bits: np.ndarray
    light_infinite: np.ndarray
    area_tris: np.ndarray
    area_cdf: np.ndarray
    env_light: int
    env_image: np.ndarray
    env_marginal_cdf: np.ndarray
    env_conditional_cdf: np.ndarray
    env_func_int: np.ndarray
    camera: np.ndarray
    scene_radius: float
    scene_center: np.ndarray
    plugins: Any


#: Fields that hold values of this process (addresses), not of the scene: left out of
#: every hash of a scene and replaced where a scene moves to another process.
PROCESS_LOCAL = frozenset({"accel"})


def content_fields(data: Any):
    """``(name, value)`` of the fields of a Geometry or SceneData that describe the
    scene (all but :data:`PROCESS_LOCAL`), in order: what a hash of the scene reads."""
    for name, value in zip(data._fields, data, strict=True):
        if name not in PROCESS_LOCAL:
            yield name, value


def _empty_nodes() -> tuple[np.ndarray, np.ndarray]:
    # One node with inverted bounds (+inf / -inf), which no ray enters.
    data = np.zeros((1, 8), np.float32)
    data[0, 0:3] = np.inf
    data[0, 3:6] = -np.inf
    return data, data.view(np.int32)


def empty_geometry() -> Geometry:
    """A Geometry with no primitives and a single empty leaf (for tests and builders)."""
    f32 = np.float32
    empty = _empty_nodes()
    return Geometry(
        tri_p0=np.zeros((0, 3), f32),
        tri_e1=np.zeros((0, 3), f32),
        tri_e2=np.zeros((0, 3), f32),
        tri_n=np.zeros((0, 3, 3), f32),
        tri_uv=np.zeros((0, 3, 2), f32),
        tri_shape=np.zeros(0, np.int32),
        sph_center=np.zeros((0, 3)),
        sph_radius=np.zeros(0),
        sph_shape=np.zeros(0, np.int32),
        sph_world_to_object=np.zeros((0, 3, 3)),
        node_data=empty[0],
        node_idata=empty[1],
        prims=np.zeros(0, np.int32),
        sph_node_data=empty[0],
        sph_node_idata=empty[1],
        sph_prims=np.zeros(0, np.int32),
        accel=np.zeros(1, np.uint64),
    )


def scene_geometry(scene: SceneData) -> Geometry:
    """The :class:`Geometry` part of a :class:`SceneData`."""
    return Geometry(*(getattr(scene, name) for name in Geometry._fields))


def empty_scene_data(*, geom: Geometry | None = None, **fields) -> SceneData:
    """A valid SceneData with nothing in it; keyword arguments replace fields.

    ``geom`` sets all the geometry fields at once. Used by unit tests of one family
    (lights, materials) that need a scene around them, and by the scene compiler.
    """
    base = SceneData(
        **(geom if geom is not None else empty_geometry())._asdict(),
        shape_material=np.zeros(0, np.int32),
        shape_light=np.zeros(0, np.int32),
        shape_flags=np.zeros(0, np.int32),
        mat_tag=np.zeros(1, np.int32),
        mat_params=np.zeros((1, MAT_PARAMS)),
        mat_tex=np.zeros(2, np.int32),
        tex_bind=np.zeros((0, 3), np.int32),
        tex_texels=np.zeros(3, np.float32),
        tex_texels8=np.zeros(3, np.uint8),
        tex_lut=decode_tables(),
        tex_kind=np.zeros(1, np.int32),
        tex_info=np.array([[0, 0, 0, 1, 1, 1, 0, 0, 0]], np.float64),  # empty: black
        mat_bump=np.full(1, -1, np.int32),
        bump_texels=np.zeros(1, np.float32),
        bump_info=np.array([[0, 1, 1, 0, 0, 0, 1, 1, 0, 0, 0]], np.float64),
        tri_tangent=np.zeros((0, 3, 4), np.float32),
        light_type=np.zeros(0, np.int32),
        light_params=np.zeros((0, LIGHT_PARAMS)),
        light_iparams=np.zeros((0, 4), np.int32),
        light_cdf=np.zeros(1),
        light_sampler=0,
        light_bvh_nodes=np.zeros((0, LIGHT_BVH_FLOATS)),
        light_bvh_inodes=np.zeros((0, 2), np.int32),
        light_bvh_bits=np.zeros(0, np.int64),
        light_infinite=np.zeros(0, np.int32),
        area_tris=np.zeros(0, np.int32),
        area_cdf=np.zeros(0),
        env_light=-1,
        env_image=np.zeros((1, 1, 3), np.float32),
        env_marginal_cdf=np.array([0.0, 1.0]),
        env_conditional_cdf=np.array([[0.0, 1.0]]),
        env_func_int=np.zeros(2),
        camera=np.zeros(CAMERA_PARAMS),
        scene_radius=1.0,
        scene_center=np.zeros(3),
        plugins=current_plugins(),
    )
    return base._replace(**fields)
