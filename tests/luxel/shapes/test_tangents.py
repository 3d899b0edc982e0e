"""MikkTSpace tangents: closed forms, invariances, and the glTF tangent test assets.

* A planar patch with an affine uv map has dp/du as its tangent direction everywhere
  and sign +1; mirroring u gives sign -1 and the tangent along the new +u.
* The result depends on the mesh, not on its indexing or triangle order.
* NormalTangentMirrorTest supplies tangents (w = +1 and -1) exported by a MikkTSpace
  implementation: the generated ones must agree with them.
* NormalTangentTest supplies none: rendered face-on with its normal map, each test
  cell's normal-mapped quad (right) must show the normals of its real geometry (left),
  as the asset's README asks; with the map's green channel flipped (the failure its
  README shows) they must not.
"""

from __future__ import annotations

import numpy as np
import pytest

import luxel
from luxel.io.meshes import load_mesh
from luxel.shapes.mesh import TriangleMesh
from luxel.shapes.tangents import mikktspace, split_vertices, vertex_tangents
from luxel.util import transform as tf


def _grid(n: int = 4, seed: int = 0):
    """A bumpy-free planar grid in a random plane, uvs an affine map of the grid."""
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0))
    flat = np.stack([x.ravel(), y.ravel()], axis=1)
    a = rng.normal(size=(2, 2)) + 2 * np.eye(2)
    uv = flat @ a.T + rng.normal(size=2)
    frame, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    p = np.concatenate([flat, np.zeros((len(flat), 1))], 1) @ frame.T
    q = (np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]).ravel()
    idx = np.concatenate(
        [np.stack([q, q + 1, q + n + 2], 1), np.stack([q, q + n + 2, q + n + 1], 1)]
    )
    normal = frame[:, 2]
    if np.linalg.det(a) < 0:
        idx = idx[:, ::-1]  # keep the winding facing +normal is not required; harmless
    return p, idx, np.tile(normal, (len(p), 1)), uv, frame, a


def test_planar_patch_tangent_is_dp_du():
    p, idx, n, uv, frame, a = _grid()
    t = vertex_tangents(p, idx, n, uv)
    # p = frame @ (x, y, 0), uv = A (x, y) + c  ->  dp/du = frame[:, :2] @ inv(A)[:, 0].
    dpdu = frame[:, :2] @ np.linalg.inv(a)[:, 0]
    dpdu /= np.linalg.norm(dpdu)
    np.testing.assert_allclose(
        t[..., :3].reshape(-1, 3), np.tile(dpdu, (idx.size, 1)), atol=1e-6
    )
    sign = np.sign(np.linalg.det(a)) * np.sign(
        np.dot(np.cross(frame[:, 0], frame[:, 1]), n[0])
    )
    assert np.all(t[..., 3] == sign)


def test_mirrored_uvs_flip_the_sign():
    p, idx, n, uv, _, _ = _grid()
    plain = vertex_tangents(p, idx, n, uv)
    mirrored = vertex_tangents(p, idx, n, uv * [-1.0, 1.0])
    np.testing.assert_allclose(mirrored[..., :3], -plain[..., :3], atol=1e-6)
    np.testing.assert_array_equal(mirrored[..., 3], -plain[..., 3])


def test_independent_of_indexing_and_order():
    mesh = load_mesh_sphere()
    p, idx, n, uv = mesh
    indexed = vertex_tangents(p, idx, n, uv)
    # The same triangles as a soup, in reverse order, each rotated by one corner.
    order = np.arange(len(idx))[::-1]
    rot = idx[order][:, [1, 2, 0]]
    soup = mikktspace(p[rot], n[rot], uv[rot])
    np.testing.assert_allclose(soup, indexed[order][:, [1, 2, 0]], atol=1e-5)


def load_mesh_sphere():
    """A uv sphere with a seam (duplicated vertices at u = 0 / 1), smooth normals."""
    nu, nv = 24, 12
    th, ph = np.meshgrid(
        np.linspace(0.05, np.pi - 0.05, nv + 1),
        np.linspace(0, 2 * np.pi, nu + 1),
        indexing="ij",
    )
    n = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1)
    uv = np.stack([ph / (2 * np.pi), 1 - th / np.pi], -1).reshape(-1, 2)
    n = n.reshape(-1, 3)
    row = nu + 1
    a = (np.arange(nv)[:, None] * row + np.arange(nu)[None, :]).ravel()
    idx = np.concatenate(
        [np.stack([a, a + row, a + 1], 1), np.stack([a + 1, a + row, a + row + 1], 1)]
    )
    return n.copy(), idx, n, uv


def test_sphere_tangents_follow_the_parallels():
    p, idx, n, uv = load_mesh_sphere()
    t = vertex_tangents(p, idx, n, uv)
    # dp/du of a uv sphere is along the parallel: (-sin phi, cos phi, 0).
    corner_p = p[idx]
    phi_dir = np.stack([-corner_p[..., 1], corner_p[..., 0], np.zeros(idx.shape)], -1)
    phi_dir /= np.linalg.norm(phi_dir, axis=-1, keepdims=True)
    cos = (t[..., :3] * phi_dir).sum(-1)
    # Inside the grid a vertex's fan is symmetric about its parallel, so the chords'
    # tilt cancels; on the two boundary rings and at the uv seam (split vertices) the
    # fan is one-sided and the tangent leans by up to half a segment (7.5 degrees).
    u = uv[idx][..., 0]
    inner = (np.abs(corner_p[..., 2]) < np.cos(0.05) - 1e-9) & (u > 0) & (u < 1)
    assert cos[inner].min() > 0.9999
    assert cos.min() > 0.99
    assert np.all(t[..., 3] == 1.0)


def test_split_vertices_keeps_one_frame_per_vertex():
    p, idx, n, uv, _, _ = _grid()
    t = vertex_tangents(p, idx, n, uv)
    source, new_idx, tan = split_vertices(idx, t)
    np.testing.assert_array_equal(source[new_idx], idx)
    np.testing.assert_allclose(tan[new_idx], t, atol=0)
    assert len(source) == len(p)  # a plane needs no split


def test_mirror_transform_flips_the_supplied_sign():
    mesh = TriangleMesh(
        positions=np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]),
        indices=np.array([[0, 1, 2]]),
        normals=np.tile([0.0, 0, 1], (3, 1)),
        uvs=np.array([[0.0, 0], [1, 0], [0, 1]]),
        tangents=np.tile([1.0, 0, 0, 1], (3, 1)),
    )
    m = tf.scale([-1.0, 1.0, 1.0])
    out = mesh.transformed(m)
    # The mirrored mesh's own MikkTSpace frame is what the transformed tangents say.
    gen = vertex_tangents(out.positions, out.indices, out.normals, out.uvs)
    np.testing.assert_allclose(out.tangents[out.indices], gen, atol=1e-6)


# ---- The glTF sample assets -----------------------------------------------------------


def test_generated_tangents_match_the_supplied(assets):
    (m,) = load_mesh(
        assets / "gltf-NormalTangentMirrorTest/glTF-Binary/NormalTangentMirrorTest.glb"
    )
    assert m.tangents is not None
    supplied = m.tangents[m.indices]
    assert (supplied[..., 3] < 0).any() and (supplied[..., 3] > 0).any()
    ours = vertex_tangents(m.positions, m.indices, m.normals, m.uvs)
    np.testing.assert_array_equal(np.sign(ours[..., 3]), np.sign(supplied[..., 3]))
    cos = (ours[..., :3] * supplied[..., :3]).sum(-1)
    assert np.degrees(np.arccos(np.clip(cos.min(), -1, 1))) < 0.1


def _cells(normals: np.ndarray, covered: np.ndarray):
    """The test cells of the asset seen face-on, as (left, right) pairs of crops."""
    from scipy import ndimage

    labels, count = ndimage.label(covered)
    boxes = ndimage.find_objects(labels)
    squares = []
    for k, box in enumerate(boxes):
        h = box[0].stop - box[0].start
        w = box[1].stop - box[1].start
        if 0.8 < h / w < 1.25 and h > 10:
            squares.append((box[0].start, box[1].start, h, w, k + 1))
    # Rows of squares, left to right; cells are (geometry, normal map) pairs in order.
    squares.sort(key=lambda s: (s[0], s[1]))
    rows: list[list] = []
    for sq in squares:
        if rows and abs(rows[-1][0][0] - sq[0]) <= 2:
            rows[-1].append(sq)
        else:
            rows.append([sq])
    pairs = []
    for row in rows:
        row.sort(key=lambda sq: sq[1])
        for s, t in zip(row[0::2], row[1::2], strict=False):
            size = min(s[2], s[3], t[2], t[3]) - 4
            a = normals[s[0] + 2 : s[0] + 2 + size, s[1] + 2 : s[1] + 2 + size]
            b = normals[t[0] + 2 : t[0] + 2 + size, t[1] + 2 : t[1] + 2 + size]
            pairs.append((a, b))
    return pairs


def _patch_error(pairs) -> float:
    """Mean angle (degrees) between corresponding pixels of each pair, worst pair."""
    worst = 0.0
    for a, b in pairs:
        cos = (a * b).sum(-1) / np.maximum(
            np.linalg.norm(a, axis=-1) * np.linalg.norm(b, axis=-1), 1e-12
        )
        worst = max(worst, float(np.mean(np.degrees(np.arccos(np.clip(cos, -1, 1))))))
    return worst


@pytest.mark.parametrize("flip_green", [False, True])
def test_normal_mapped_cells_match_their_geometry(assets, tmp_path, flip_green):
    glb = assets / "gltf-NormalTangentTest/glTF-Binary/NormalTangentTest.glb"
    scene = luxel.scene_from_dict(
        {
            "camera": {"eye": [0, -0.1, 4.2], "look_at": [0, -0.1, 0], "fov": 40},
            "film": {"resolution": [384, 360], "filter": {"type": "box", "radius": 1e-3}},
            "shapes": [{"type": "mesh", "file": str(glb)}],
        }
    )
    if flip_green:
        for entry in scene.materials.values():
            t = entry.bump.texels.copy()
            t[..., 1] *= -1.0
            entry.bump = type(entry.bump)(t, scale=entry.bump.scale)
    image = luxel.render(scene, spp=1, integrator="normal", options={"raw": True})
    n = image.pixels.astype(np.float64)
    pairs = _cells(n, np.linalg.norm(n, axis=-1) > 0.5)
    assert len(pairs) == 15  # 3 columns x 5 rows of (geometry, normal map) cells
    error = _patch_error(pairs)
    if flip_green:
        assert error > 15.0, error  # the README's failure is visible to the test
    else:
        assert error < 8.0, error  # measured 5.3: a tessellated bowl vs its map
