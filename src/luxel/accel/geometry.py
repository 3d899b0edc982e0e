"""Assemble the kernel-side :class:`~luxel.kernel.scene_data.Geometry`: primitives + BVH.

:func:`build_geometry` takes triangle soups and spheres from the scene compiler, checks
them, stores triangles as ``p0`` plus edges (float32), fills in missing normals and
texture coordinates, bounds every primitive and builds the BVH over primitive ids
(triangles ``0 .. T-1``, spheres ``T .. T+S-1``), a BVH of the spheres alone, and, where
Embree is the backend (:mod:`luxel.accel.embree`), Embree's scene of the triangles.

Defaults
    - Shading normals: stored only when given (``tri_n`` has zero rows otherwise, which
      saves 36 bytes a triangle); the hit code reads them only for shapes flagged
      ``FLAG_HAS_NORMALS`` and uses the geometric normal ``normalize(e1 x e2)``
      (counter-clockwise winding ``p0, p1, p2`` faces the viewer) elsewhere, as it does
      where a given normal has zero length. Given normals are normalised.
    - Texture coordinates: stored only when given (24 bytes a triangle); without them
      ``tri_uv`` has zero rows and every triangle has ``DEFAULT_UV``: ``(0, 0), (1, 0),
      (1, 1)`` at ``p0, p1, p2`` (pbrt-v4's default for triangles without uv).
    - Sphere rotation (``sph_world_to_object``): identity.

Precision
    Edges are formed in float64 from the float32-rounded first vertex, so ``p0 + e1``
    reproduces ``p1`` to the precision of the (short) edge rather than of the (long)
    position. Boxes are rounded outward to float32, so the BVH never culls a hit.

Errors
    NaN or infinite vertices, normals or uvs, and non-finite centres or non-positive
    radii of spheres raise :class:`~luxel.errors.LuxelError` naming the shape.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from os import PathLike
from typing import TypeVar

import numpy as np

from luxel.accel import embree
from luxel.accel.bvh import build_bvh, pack_nodes
from luxel.errors import LuxelError
from luxel.kernel.scene_data import Geometry, SceneData, empty_geometry
from luxel.shapes.triangle import (
    DEFAULT_UV,
    round_down_f32,
    round_up_f32,
    triangle_bounds,
)

__all__ = [
    "build_geometry",
    "attach",
    "backend",
    "has_bvh",
    "primitive_bounds",
    "geometric_normals",
    "DEFAULT_UV",
]

G = TypeVar("G", Geometry, SceneData)


def _element(names: Sequence[str] | Mapping[int, str] | None, sid: int) -> str:
    try:
        return f"shape {names[sid]!r}" if names is not None else f"shape {sid}"
    except (IndexError, KeyError):
        return f"shape {sid}"


def _check_finite(
    values: np.ndarray,
    shape_of: np.ndarray,
    what: str,
    kind: str,
    names: Sequence[str] | Mapping[int, str] | None,
    file: str | PathLike[str] | None,
) -> None:
    """Raise for the first row of ``values`` with a NaN or an infinity."""
    if values.size == 0:
        return
    bad = ~np.isfinite(values.reshape(values.shape[0], -1)).all(axis=1)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    sid = int(shape_of[i])
    # Index within its shape: rows of one shape are contiguous.
    local = i - int(np.argmax(shape_of == sid))
    flavour = "NaN" if np.isnan(values[i]).any() else "infinite"
    article = "a" if flavour == "NaN" else "an"
    raise LuxelError(
        f"{kind} {local} has {article} {flavour} {what}",
        file=file,
        element=_element(names, sid),
    )


def geometric_normals(e1: np.ndarray, e2: np.ndarray) -> np.ndarray:
    """(T, 3) float64 unit ``e1 x e2``; ``(0, 0, 1)`` for zero-area triangles."""
    ng = np.cross(e1.astype(np.float64), e2.astype(np.float64))
    length = np.linalg.norm(ng, axis=1)
    ok = length > 0.0
    ng[ok] /= length[ok, None]
    ng[~ok] = (0.0, 0.0, 1.0)
    return ng


def primitive_bounds(geom: Geometry) -> tuple[np.ndarray, np.ndarray]:
    """Boxes of all primitives of a geometry, in primitive-id order.

    Parameters
    ----------
    geom : Geometry

    Returns
    -------
    bmin, bmax : (T + S, 3) float32
        Rounded outward, so each contains its primitive as the kernels intersect it.
    """
    tlo, thi = triangle_bounds(geom.tri_p0, geom.tri_e1, geom.tri_e2)
    c = geom.sph_center.astype(np.float64)
    r = geom.sph_radius.astype(np.float64)[:, None]
    # One more float32 step outward: the sphere test's roots carry their own rounding.
    slo = np.nextafter(round_down_f32(c - r), np.float32(-np.inf))
    shi = np.nextafter(round_up_f32(c + r), np.float32(np.inf))
    return np.concatenate([tlo, slo]), np.concatenate([thi, shi])


def build_geometry(
    tri_positions: np.ndarray,
    tri_normals: np.ndarray | None,
    tri_uvs: np.ndarray | None,
    tri_shape: np.ndarray,
    sph_center: np.ndarray,
    sph_radius: np.ndarray,
    sph_shape: np.ndarray,
    sph_world_to_object: np.ndarray | None = None,
    *,
    names: Sequence[str] | Mapping[int, str] | None = None,
    file: str | PathLike[str] | None = None,
    accel: str | None = None,
) -> Geometry:
    """Validate primitives, precompute triangle edges, and build the BVH.

    Parameters
    ----------
    tri_positions : (T, 3, 3) float
        Vertices of each triangle (rows ``p0, p1, p2``).
    tri_normals : (T, 3, 3) float or None
        Per-vertex shading normals; ``None`` stores none (the geometric normal).
    tri_uvs : (T, 3, 2) float or None
        Per-vertex texture coordinates; ``None`` stores none (``DEFAULT_UV``).
    tri_shape : (T,) int
        Shape id of each triangle.
    sph_center : (S, 3) float
    sph_radius : (S,) float
    sph_shape : (S,) int
    sph_world_to_object : (S, 3, 3) float or None
        Rotation into each sphere's object space; ``None`` is the identity.
    names : sequence or mapping of str, optional
        Shape name of each shape id, for error messages.
    file : path-like, optional
        Scene file, for error messages.
    accel : {"auto", "embree", "bvh"} or None
        Which backend traces the triangles (:func:`attach`); ``None`` reads
        ``LUXEL_ACCEL``. luxel's own BVH over every primitive is built only where it
        traces (with Embree, ``node_data`` holds the root's box alone).

    Returns
    -------
    Geometry

    Raises
    ------
    LuxelError
        A non-finite vertex, normal, uv or sphere centre, or a radius that is not a
        positive finite number.
    """
    pos = np.asarray(tri_positions, np.float64).reshape(-1, 3, 3)
    n_tri = pos.shape[0]
    tri_shape = np.asarray(tri_shape, np.int32).reshape(n_tri)
    center = np.asarray(sph_center, np.float64).reshape(-1, 3)
    n_sph = center.shape[0]
    radius = np.asarray(sph_radius, np.float64).reshape(n_sph)
    sph_shape = np.asarray(sph_shape, np.int32).reshape(n_sph)

    # ---- Validate ----
    _check_finite(pos, tri_shape, "vertex", "triangle", names, file)
    if tri_normals is not None:
        tri_normals = np.asarray(tri_normals, np.float64).reshape(n_tri, 3, 3)
        _check_finite(tri_normals, tri_shape, "normal", "triangle", names, file)
    if tri_uvs is not None:
        tri_uvs = np.asarray(tri_uvs, np.float64).reshape(n_tri, 3, 2)
        _check_finite(tri_uvs, tri_shape, "texture coordinate", "triangle", names, file)
    _check_finite(center, sph_shape, "centre", "sphere", names, file)
    bad_r = ~(np.isfinite(radius) & (radius > 0.0))
    if bad_r.any():
        i = int(np.argmax(bad_r))
        raise LuxelError(
            f"sphere radius must be positive and finite, got {radius[i]}",
            file=file,
            element=_element(names, int(sph_shape[i])),
        )

    # ---- Triangles: p0 and edges ----
    p0 = pos[:, 0].astype(np.float32)
    p0_64 = p0.astype(np.float64)
    e1 = (pos[:, 1] - p0_64).astype(np.float32)
    e2 = (pos[:, 2] - p0_64).astype(np.float32)
    if tri_normals is None:
        tri_n = np.zeros((0, 3, 3))
    else:
        ng = geometric_normals(e1, e2)
        length = np.linalg.norm(tri_normals, axis=2, keepdims=True)
        ok = length > 0.0
        tri_n = np.where(ok, tri_normals / np.where(ok, length, 1.0), ng[:, None, :])
    if tri_uvs is None:
        tri_uv = np.zeros((0, 3, 2), np.float32)
    else:
        tri_uv = tri_uvs.astype(np.float32)

    # ---- Spheres ----
    if sph_world_to_object is None:
        rot = np.broadcast_to(np.eye(3), (n_sph, 3, 3)).copy()
    else:
        rot = np.asarray(sph_world_to_object, np.float64).reshape(n_sph, 3, 3).copy()

    empty = empty_geometry()
    geom = Geometry(
        tri_p0=p0,
        tri_e1=e1,
        tri_e2=e2,
        tri_n=tri_n.astype(np.float32),
        tri_uv=tri_uv,
        tri_shape=tri_shape,
        sph_center=center.copy(),
        sph_radius=radius.copy(),
        sph_shape=sph_shape,
        sph_world_to_object=rot,
        node_data=np.zeros((0, 8), np.float32),
        node_idata=np.zeros((0, 8), np.int32),
        prims=np.zeros(0, np.int32),
        sph_node_data=empty.sph_node_data,
        sph_node_idata=empty.sph_node_idata,
        sph_prims=empty.sph_prims,
        accel=empty.accel,
    )

    # ---- The spheres' own BVH, walked beside Embree's triangles ----
    bmin, bmax = primitive_bounds(geom)
    if n_sph:
        sph = build_bvh(bmin[n_tri:], bmax[n_tri:])
        sph_data, sph_idata = pack_nodes(sph)
        geom = geom._replace(sph_node_data=sph_data, sph_node_idata=sph_idata,
                             sph_prims=(sph.prims + n_tri).astype(np.int32))  # fmt: skip
    # ---- luxel's BVH over all primitives (only its root's box where Embree traces) ----
    geom = geom._replace(**_root_only(bmin, bmax))
    return attach(geom, accel, bounds=(bmin, bmax))


def _root_only(bmin: np.ndarray, bmax: np.ndarray) -> dict[str, np.ndarray]:
    """The BVH fields of a geometry whose BVH is not built: one row with the box of
    everything (the scene's bounds, which the compiler reads) and no primitives, which
    a walk takes as a miss (:func:`luxel.accel.traverse.intersect_closest`)."""
    data = np.zeros((1, 8), np.float32)
    if bmin.shape[0]:
        data[0, 0:3] = bmin.min(axis=0)
        data[0, 3:6] = bmax.max(axis=0)
    else:
        data[0, 0:3] = np.inf
        data[0, 3:6] = -np.inf
    return {"node_data": data, "node_idata": data.view(np.int32),
            "prims": np.zeros(0, np.int32)}  # fmt: skip


def has_bvh(data: Geometry | SceneData) -> bool:
    """Whether luxel's own BVH over every primitive is built (it is not where Embree
    traces the triangles: :func:`attach` builds it when it is needed)."""
    n = data.tri_p0.shape[0] + data.sph_radius.shape[0]
    return n == 0 or data.prims.shape[0] == n


def attach(data: G, accel: str | None = None, *, bounds=None) -> G:
    """``data`` (a Geometry or SceneData) with a ray-query backend of this process.

    With Embree, its scene of the triangles (spheres are walked in their own BVH);
    otherwise luxel's BVH over every primitive, built here if ``data`` lacks it. An
    Embree handle is an address in the process that built it: a geometry that arrives
    from another process (a cluster worker's) gets its own here.

    Parameters
    ----------
    accel : {"auto", "embree", "bvh"} or None
        :func:`luxel.accel.embree.choose`; ``None`` reads ``LUXEL_ACCEL``.
    bounds : (bmin, bmax), optional
        :func:`primitive_bounds` of ``data``, where the caller has them.
    """
    if embree.choose(accel) == "embree" and data.tri_p0.shape[0] > 0:
        return data._replace(accel=embree.build(data.tri_p0, data.tri_e1, data.tri_e2))
    if not has_bvh(data):
        bmin, bmax = bounds if bounds is not None else primitive_bounds(data)
        if bmin.shape[0]:
            bvh = build_bvh(bmin, bmax)
            node_data, node_idata = pack_nodes(bvh)
            data = data._replace(node_data=node_data, node_idata=node_idata,
                                 prims=bvh.prims)  # fmt: skip
    return data._replace(accel=embree.NO_SCENE.copy())


def backend(data: Geometry | SceneData) -> str:
    """``"embree"`` when ``data``'s triangles are traced by Embree, else ``"bvh"``."""
    return "embree" if int(data.accel[0]) != 0 else "bvh"
