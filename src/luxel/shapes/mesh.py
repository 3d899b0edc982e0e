"""Triangle meshes in Python, and the convenience shapes built from them.

The canonical shapes follow Mitsuba 3 so that its scenes convert exactly:
``rectangle()`` is the square [-1, 1]^2 in the z = 0 plane facing +z, ``cube()`` the cube
[-1, 1]^3 with outward faces, ``disk()`` the unit disk at z = 0 facing +z. All carry
per-vertex uvs; a transform places them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from luxel.util.transform import transform_normals, transform_points, transform_vectors

__all__ = ["TriangleMesh", "rectangle", "cube", "disk"]


@dataclass(frozen=True)
class TriangleMesh:
    """An indexed triangle mesh.

    Attributes
    ----------
    positions : (V, 3) float64
    indices : (F, 3) int64
        Counter-clockwise seen from the front (the side the geometric normal points to).
    normals : (V, 3) float64 or None
        Per-vertex shading normals.
    uvs : (V, 2) float64 or None
        Texture coordinates, v = 0 at the bottom of the image.
    tangents : (V, 4) float64 or None
        Tangents (xyz) and bitangent signs (w), where the mesh file supplies them;
        otherwise normal maps use MikkTSpace's (``luxel.shapes.tangents``).
    """

    positions: np.ndarray
    indices: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    tangents: np.ndarray | None = None

    @property
    def triangle_count(self) -> int:
        return int(self.indices.shape[0])

    def transformed(self, matrix: np.ndarray) -> TriangleMesh:
        """This mesh in the frame of the 4x4 object-to-world ``matrix``.

        A transform with negative determinant mirrors the mesh; the winding is reversed so
        the geometric normal still points where the transformed shading normals point.
        """
        positions = transform_points(matrix, self.positions)
        normals = (
            None if self.normals is None else transform_normals(matrix, self.normals)
        )
        indices = self.indices
        mirrored = np.linalg.det(matrix[:3, :3]) < 0.0
        if mirrored:
            indices = indices[:, ::-1].copy()
        tangents = None
        if self.tangents is not None:
            # Directions along the surface move by the matrix; a mirror reverses
            # cross(n, t) against the bitangent, so the sign flips with it.
            t = transform_vectors(matrix, self.tangents[:, :3])
            length = np.linalg.norm(t, axis=1, keepdims=True)
            t = t / np.where(length > 0.0, length, 1.0)
            w = self.tangents[:, 3:4] * (-1.0 if mirrored else 1.0)
            tangents = np.concatenate([t, w], axis=1)
        return TriangleMesh(positions, indices, normals, self.uvs, tangents)

    def triangles(self) -> np.ndarray:
        """Per-triangle vertex positions, ``(F, 3, 3)`` float64."""
        return self.positions[self.indices]

    def surface_area(self) -> float:
        t = self.triangles()
        return float(
            0.5
            * np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum()
        )


def rectangle() -> TriangleMesh:
    """The square [-1, 1]^2 at z = 0, normal +z, uv (0,0) at (-1,-1)."""
    p = np.array([[-1.0, -1.0, 0.0], [1.0, -1.0, 0.0], [1.0, 1.0, 0.0], [-1.0, 1.0, 0.0]])
    n = np.tile([0.0, 0.0, 1.0], (4, 1))
    uv = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    idx = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int64)
    return TriangleMesh(p, idx, n, uv)


def cube() -> TriangleMesh:
    """The cube [-1, 1]^3 as six outward-facing rectangles (24 vertices, flat normals)."""
    faces = []
    # (normal axis, sign): a rectangle rotated so its +z normal becomes the face normal.
    base = rectangle()
    for axis in range(3):
        for sign in (1.0, -1.0):
            m = np.eye(4)
            # Columns: images of the rectangle's local x, y, z axes.
            z = np.zeros(3)
            z[axis] = sign
            x = np.zeros(3)
            x[(axis + 1) % 3] = 1.0
            y = np.cross(z, x)
            m[:3, 0], m[:3, 1], m[:3, 2] = x, y, z
            m[:3, 3] = z
            faces.append(base.transformed(m))
    positions = np.concatenate([f.positions for f in faces])
    normals = np.concatenate([f.normals for f in faces])
    uvs = np.concatenate([f.uvs for f in faces])
    indices = np.concatenate([f.indices + 4 * i for i, f in enumerate(faces)])
    return TriangleMesh(positions, indices, normals, uvs)


def disk(segments: int = 128) -> TriangleMesh:
    """The unit disk at z = 0 facing +z, as a fan of ``segments`` triangles.

    The polygon's vertices lie on the circle, so its area is
    ``segments / 2 * sin(2 pi / segments)`` (0.04 % below pi for 128 segments). uv is
    polar like Mitsuba's disk: u = r, v = phi / (2 pi).
    """
    if segments < 3:
        raise ValueError("a disk needs at least 3 segments")
    phi = np.linspace(0.0, 2.0 * np.pi, segments + 1)
    ring = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], axis=1)
    positions = np.concatenate([np.zeros((1, 3)), ring])
    normals = np.tile([0.0, 0.0, 1.0], (segments + 2, 1))
    uvs = np.concatenate(
        [[[0.0, 0.0]], np.stack([np.ones_like(phi), phi / (2 * np.pi)], 1)]
    )
    k = np.arange(segments)
    indices = np.stack([np.zeros_like(k), k + 1, k + 2], axis=1).astype(np.int64)
    return TriangleMesh(positions, indices, normals, uvs)
