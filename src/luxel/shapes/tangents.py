"""MikkTSpace tangents: per-corner tangent frames that normal-map bakers agree on.

A tangent-space normal map is only correct when the renderer rebuilds the tangent frame
the baker used. MikkTSpace (Morten Mikkelsen, 2011; the reference ``mikktspace.c``,
which Blender, xNormal, Substance and the glTF 2.0 specification use) defines that frame
from positions, normals and texture coordinates alone, independent of vertex order and
of how a mesh is indexed. :func:`mikktspace` implements its algorithm (not its code):

1. *Weld*: corners with identical position, normal and uv are one vertex.
2. *Degenerate triangles* (two corners at the same position) take no part; their
   corners copy the frame of any good corner of the same welded vertex at the end.
3. *Per triangle*: the first-order derivatives ``vOs ~ dp/du``, ``vOt ~ dp/dv``
   (Mikkelsen's thesis, eq. 18-19, normalised, flipped with the sign of the uv area so
   they point along +u and +v) and the *orientation* (uv area > 0: orientation
   preserving). A triangle with zero uv area or a zero derivative "groups with any".
4. *Groups*: at each vertex, the fan of triangles reached across shared edges (welded
   indices, opposite directions) with the same orientation. A mirrored seam therefore
   splits a vertex into one frame per side; a "group with any" triangle adopts the
   orientation of the first group that reaches it.
5. *Tangent space of a group* (``EvalTspace``): the sum of its triangles' ``vOs``,
   each projected onto the vertex normal's tangent plane and normalised, weighted by
   the triangle's angle at the vertex (measured in that plane), normalised. With the
   reference's default angular threshold (180 degrees) a group is one sub-group except
   for exactly opposite derivatives, which are split off as the reference does.

The result is ``(tangent xyz, sign)`` per corner: the bitangent is ``sign * cross(n,
t)``, where ``sign = +1`` on orientation-preserving triangles and ``-1`` on mirrored
ones (the glTF ``TANGENT`` attribute's ``w``). Shaders use the interpolated ``n`` and
``t`` unnormalised and ``b = sign * cross(n, t)`` per pixel, as MikkTSpace's notes ask.

Differences from the reference
    Quads are not split along the shorter diagonal: luxel's loaders triangulate first,
    so a quad arrives as the two triangles of its fan. Arithmetic is float64 (the
    reference is float32), so near-ties in welding or in the sub-group threshold can
    differ in the last bits; the test compares with the tangents an exporter wrote.

Conventions
    Texture coordinates as everywhere in luxel: ``v = 0`` at the bottom of the image
    (OpenGL). glTF's ``TANGENT`` data, read with its ``v`` flipped to this convention,
    is in the same frame (``luxel.io.meshes``).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

# Imported for its side effect: Numba's cache directory (keyed by luxel's sources).
from luxel.util import jit as _jit  # noqa: F401

__all__ = ["mikktspace", "vertex_tangents", "split_vertices"]

_TINY = float(np.finfo(np.float32).tiny)  # the reference's NotZero: |x| > FLT_MIN
# cos(180 degrees): the reference's default angular threshold (genTangSpaceDefault).
_THRESHOLD_COS = -1.0


def mikktspace(
    corner_positions: NDArray[np.floating],
    corner_normals: NDArray[np.floating],
    corner_uvs: NDArray[np.floating],
) -> NDArray[np.float32]:
    """MikkTSpace tangents of a triangle soup given corner by corner.

    Parameters
    ----------
    corner_positions : (F, 3, 3) float
        Triangle corners' positions, counter-clockwise seen from the front.
    corner_normals : (F, 3, 3) float
        Unit shading normals at the corners (per-vertex normals gathered, or the face
        normal repeated for meshes without).
    corner_uvs : (F, 3, 2) float
        Texture coordinates at the corners.

    Returns
    -------
    (F, 3, 4) float32
        Unit tangent ``xyz`` and the bitangent sign ``w`` (+1 or -1) of every corner.
    """
    p = np.ascontiguousarray(corner_positions, np.float64).reshape(-1, 3, 3)
    n = np.ascontiguousarray(corner_normals, np.float64).reshape(-1, 3, 3)
    t = np.ascontiguousarray(corner_uvs, np.float64).reshape(-1, 3, 2)
    nf = p.shape[0]
    if n.shape[0] != nf or t.shape[0] != nf:
        raise ValueError("positions, normals and uvs must have one row per triangle")
    if nf == 0:
        return np.zeros((0, 3, 4), np.float32)
    # ---- 1. Weld identical corners ---------------------------------------------------
    keys = np.concatenate([p, n, t], axis=2).reshape(nf * 3, 8)
    _, welded = np.unique(keys, axis=0, return_inverse=True)
    welded = welded.reshape(nf, 3).astype(np.int64)
    # ---- 2. Degenerate triangles -----------------------------------------------------
    same = lambda a, b: (p[:, a] == p[:, b]).all(axis=1)  # noqa: E731
    degenerate = same(0, 1) | same(0, 2) | same(1, 2)
    # ---- 3. Per-triangle derivatives (thesis eq. 18-19) ------------------------------
    d1 = p[:, 1] - p[:, 0]
    d2 = p[:, 2] - p[:, 0]
    t21 = t[:, 1] - t[:, 0]
    t31 = t[:, 2] - t[:, 0]
    area = t21[:, 0] * t31[:, 1] - t21[:, 1] * t31[:, 0]
    os_ = t31[:, 1:2] * d1 - t21[:, 1:2] * d2
    ot_ = -t31[:, 0:1] * d1 + t21[:, 0:1] * d2
    orient = area > 0.0
    sign = np.where(orient, 1.0, -1.0)[:, None]
    len_os = np.linalg.norm(os_, axis=1)
    len_ot = np.linalg.norm(ot_, axis=1)
    ok_area = np.abs(area) > _TINY
    vos = np.where(
        (ok_area & (len_os > _TINY))[:, None],
        sign * os_ / np.where(len_os > 0, len_os, 1)[:, None],
        0.0,
    )
    vot = np.where(
        (ok_area & (len_ot > _TINY))[:, None],
        sign * ot_ / np.where(len_ot > 0, len_ot, 1)[:, None],
        0.0,
    )
    abs_area = np.where(ok_area, np.abs(area), 1.0)
    mag_s = np.where(ok_area, len_os / abs_area, 0.0)
    mag_t = np.where(ok_area, len_ot / abs_area, 0.0)
    with_any = ~(ok_area & (mag_s > _TINY) & (mag_t > _TINY))
    # ---- 4-5. Neighbours, groups and their tangent spaces (compiled) -----------------
    good = np.flatnonzero(~degenerate).astype(np.int64)
    out = np.zeros((nf, 3, 4))
    out[..., 0] = 1.0  # the reference's default space: (1, 0, 0), not orientation
    out[..., 3] = -1.0  # preserving, for corners that no group reaches
    if good.size:
        edges = _edge_table(welded[good])
        _groups_and_spaces(
            welded,
            good,
            edges,
            orient.copy(),
            with_any,
            vos,
            vot,
            p,
            n,
            _THRESHOLD_COS,
            out,
        )
    # ---- 2 (end). Degenerate corners copy a good corner's space ----------------------
    if degenerate.any() and good.size:
        good_w = welded[good].ravel()
        first = {}
        for k in range(good_w.size - 1, -1, -1):
            first[int(good_w[k])] = k
        for f in np.flatnonzero(degenerate):
            for i in range(3):
                k = first.get(int(welded[f, i]))
                if k is not None:
                    out[f, i] = out[good[k // 3], k % 3]
    return out.astype(np.float32)


def _edge_table(tris: NDArray[np.int64]) -> NDArray[np.int64]:
    """Edges ``(min, max, local face, edge number)`` sorted as the reference sorts them
    (by minimum index, maximum index, then face)."""
    a = tris
    b = np.roll(tris, -1, axis=1)  # edge i runs from corner i to corner i + 1
    lo = np.minimum(a, b).ravel()
    hi = np.maximum(a, b).ravel()
    face = np.repeat(np.arange(tris.shape[0]), 3)
    num = np.tile(np.arange(3), tris.shape[0])
    order = np.lexsort((face, hi, lo))
    return np.stack([lo[order], hi[order], face[order], num[order]], axis=1)


@numba.njit(cache=True)
def _groups_and_spaces(welded, good, edges, orient, with_any, vos, vot, p, n, thres, out):
    ng = good.shape[0]
    # ---- Neighbours: pair each edge with the first free edge running the other way ----
    nbr = np.full((ng, 3), -1, np.int64)
    m = edges.shape[0]
    for e in range(m):
        lo, hi, f, i = edges[e, 0], edges[e, 1], edges[e, 2], edges[e, 3]
        if nbr[f, i] != -1:
            continue
        a = welded[good[f], i]
        j = e + 1
        while j < m and edges[j, 0] == lo and edges[j, 1] == hi:
            g, k = edges[j, 2], edges[j, 3]
            # Edge k of g runs from its corner k to k + 1: the opposite of a -> b?
            if welded[good[g], k] != a and nbr[g, k] == -1:
                nbr[f, i] = g
                nbr[g, k] = f
                break
            j += 1
    # ---- Groups: flood fill over the fan at each vertex, same orientation ------------
    assigned = np.full((ng, 3), -1, np.int64)
    members = np.empty(ng * 3, np.int64)
    stack = np.empty(ng * 3 + 2, np.int64)
    n_groups = 0
    for f in range(ng):
        gf = good[f]
        for i in range(3):
            if with_any[gf] or assigned[f, i] != -1:
                continue
            group = n_groups
            n_groups += 1
            rep = welded[gf, i]
            g_orient = orient[gf]
            count = 0
            assigned[f, i] = group
            members[count] = f
            count += 1
            # Preorder depth-first, left neighbour before right, as the recursion.
            top = 0
            r = nbr[f, (i + 2) % 3]
            if r >= 0:
                stack[top] = r
                top += 1
            lft = nbr[f, i]
            if lft >= 0:
                stack[top] = lft
                top += 1
            while top > 0:
                top -= 1
                t = stack[top]
                gt = good[t]
                c = 0 if welded[gt, 0] == rep else (1 if welded[gt, 1] == rep else 2)
                if assigned[t, c] != -1:
                    continue
                if (
                    with_any[gt]
                    and assigned[t, 0] == -1
                    and assigned[t, 1] == -1
                    and (assigned[t, 2] == -1)
                ):
                    orient[gt] = g_orient  # the one order dependency of the reference
                if orient[gt] != g_orient:
                    continue
                assigned[t, c] = group
                members[count] = t
                count += 1
                r = nbr[t, (c + 2) % 3]
                if r >= 0:
                    stack[top] = r
                    top += 1
                lft = nbr[t, c]
                if lft >= 0:
                    stack[top] = lft
                    top += 1
            _group_spaces(
                welded,
                good,
                members[:count],
                rep,
                g_orient,
                with_any,
                vos,
                vot,
                p,
                n,
                thres,
                out,
            )


@numba.njit(cache=True)
def _project(v, nrm):
    d = v[0] * nrm[0] + v[1] * nrm[1] + v[2] * nrm[2]
    x = v[0] - d * nrm[0]
    y = v[1] - d * nrm[1]
    z = v[2] - d * nrm[2]
    length = math.sqrt(x * x + y * y + z * z)
    if abs(x) > _TINY or abs(y) > _TINY or abs(z) > _TINY:
        return x / length, y / length, z / length
    return x, y, z


@numba.njit(cache=True)
def _corner_of(welded, gt, rep):
    return 0 if welded[gt, 0] == rep else (1 if welded[gt, 1] == rep else 2)


@numba.njit(cache=True)
def _group_spaces(welded, good, mem, rep, g_orient, with_any, vos, vot, p, n, thres, out):
    """Each member's sub-group space at vertex ``rep`` (GenerateTSpaces, EvalTspace)."""
    k = mem.shape[0]
    for a in range(k):
        fa = good[mem[a]]
        ca = _corner_of(welded, fa, rep)
        nrm = n[fa, ca]
        sa = _project(vos[fa], nrm)
        ta = _project(vot[fa], nrm)
        sx = sy = sz = 0.0
        for b in range(k):
            fb = good[mem[b]]
            if not (with_any[fa] or with_any[fb] or fa == fb):
                sb = _project(vos[fb], nrm)
                tb = _project(vot[fb], nrm)
                cos_s = sa[0] * sb[0] + sa[1] * sb[1] + sa[2] * sb[2]
                cos_t = ta[0] * tb[0] + ta[1] * tb[1] + ta[2] * tb[2]
                if not (cos_s > thres and cos_t > thres):
                    continue
            if with_any[fb]:
                continue  # only healthy triangles contribute (EvalTspace)
            cb = _corner_of(welded, fb, rep)
            nb = n[fb, cb]
            s = _project(vos[fb], nb)
            # The triangle's angle at the vertex, measured in the tangent plane.
            p1 = p[fb, cb]
            p0 = p[fb, (cb + 2) % 3]
            p2 = p[fb, (cb + 1) % 3]
            v1 = _project((p0[0] - p1[0], p0[1] - p1[1], p0[2] - p1[2]), nb)
            v2 = _project((p2[0] - p1[0], p2[1] - p1[1], p2[2] - p1[2]), nb)
            c = min(1.0, max(-1.0, v1[0] * v2[0] + v1[1] * v2[1] + v1[2] * v2[2]))
            angle = math.acos(c)
            sx += angle * s[0]
            sy += angle * s[1]
            sz += angle * s[2]
        length = math.sqrt(sx * sx + sy * sy + sz * sz)
        if abs(sx) > _TINY or abs(sy) > _TINY or abs(sz) > _TINY:
            sx, sy, sz = sx / length, sy / length, sz / length
        out[fa, ca, 0] = sx
        out[fa, ca, 1] = sy
        out[fa, ca, 2] = sz
        out[fa, ca, 3] = 1.0 if g_orient else -1.0


def vertex_tangents(
    positions: NDArray[np.floating],
    indices: NDArray[np.integer],
    normals: NDArray[np.floating] | None,
    uvs: NDArray[np.floating] | None,
) -> NDArray[np.float32]:
    """MikkTSpace tangents of an indexed mesh, per corner: ``(F, 3, 4)`` float32.

    Meshes without normals use each face's geometric normal at its corners (what
    luxel shades with); meshes without uvs get the default (0,0), (1,0), (1,1) per
    triangle (``luxel.shapes.triangle.DEFAULT_UV``).
    """
    idx = np.asarray(indices, np.int64)
    tris = np.asarray(positions, np.float64)[idx]
    if normals is None:
        ng = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
        length = np.linalg.norm(ng, axis=1, keepdims=True)
        ng = np.divide(ng, length, out=np.zeros_like(ng), where=length > 0)
        corner_n = np.repeat(ng[:, None, :], 3, axis=1)
    else:
        corner_n = np.asarray(normals, np.float64)[idx]
    if uvs is None:
        from luxel.shapes.triangle import DEFAULT_UV

        corner_uv = np.broadcast_to(np.asarray(DEFAULT_UV, np.float64), (len(idx), 3, 2))
    else:
        corner_uv = np.asarray(uvs, np.float64)[idx]
    return mikktspace(tris, corner_n, corner_uv)


def split_vertices(
    indices: NDArray[np.integer], corner_tangents: NDArray[np.floating]
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.float32]]:
    """Split the vertices whose corners got different tangents (mirror seams).

    Parameters
    ----------
    indices : (F, 3) int
    corner_tangents : (F, 3, 4) float, from :func:`mikktspace`

    Returns
    -------
    source : (V',) int64
        The original vertex of each output vertex (gather attributes with it).
    new_indices : (F, 3) int64
    tangents : (V', 4) float32
    """
    idx = np.asarray(indices, np.int64).reshape(-1)
    tan = np.asarray(corner_tangents, np.float32).reshape(-1, 4)
    key = np.concatenate([idx[:, None].astype(np.float64), tan.astype(np.float64)], 1)
    unique, inverse = np.unique(key, axis=0, return_inverse=True)
    return (
        unique[:, 0].astype(np.int64),
        inverse.reshape(-1, 3).astype(np.int64),
        unique[:, 1:].astype(np.float32),
    )
