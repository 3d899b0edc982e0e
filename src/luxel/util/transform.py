"""4x4 affine transforms as numpy arrays (column vectors: ``p' = M @ [p, 1]``).

Python-side only: shapes are transformed to world space once, when a scene is compiled.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "identity",
    "translate",
    "scale",
    "rotate",
    "transform_points",
    "transform_vectors",
    "transform_normals",
    "similarity_parts",
]


def identity() -> np.ndarray:
    return np.eye(4)


def translate(v) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = np.asarray(v, dtype=np.float64)
    return m


def scale(s) -> np.ndarray:
    s = np.broadcast_to(np.asarray(s, dtype=np.float64), (3,))
    return np.diag([s[0], s[1], s[2], 1.0])


def rotate(angle_deg: float, axis) -> np.ndarray:
    """Rotation by ``angle_deg`` degrees about ``axis`` (right-hand rule, Rodrigues)."""
    a = np.asarray(axis, dtype=np.float64)
    n = np.linalg.norm(a)
    if n == 0.0:
        raise ValueError("rotation axis has zero length")
    x, y, z = a / n
    t = math.radians(angle_deg)
    c, s = math.cos(t), math.sin(t)
    C = 1.0 - c
    m = np.eye(4)
    m[:3, :3] = [
        [c + x * x * C, x * y * C - z * s, x * z * C + y * s],
        [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
        [z * x * C - y * s, z * y * C + x * s, c + z * z * C],
    ]
    return m


def transform_points(m: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Apply an affine ``(4,4)`` matrix to ``(n,3)`` points."""
    return p @ m[:3, :3].T + m[:3, 3]


def transform_vectors(m: np.ndarray, v: np.ndarray) -> np.ndarray:
    return v @ m[:3, :3].T


def transform_normals(m: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Normals transform by the inverse transpose; the result is renormalised."""
    inv_t = np.linalg.inv(m[:3, :3]).T
    out = n @ inv_t.T
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return out / np.where(length > 0.0, length, 1.0)


def similarity_parts(
    lin: np.ndarray, rtol: float = 1e-6
) -> tuple[float, np.ndarray, bool] | None:
    """Split a 3x3 rotation times uniform scale, possibly mirrored, for analytic spheres.

    Returns ``(scale, rotation, mirrored)``: ``rotation`` is proper (det +1), with a
    mirror moved into a flip of the local x axis (``lin = scale * rotation`` when not
    mirrored). ``None`` when the singular values of ``lin`` differ by more than
    ``rtol`` of the largest: the transform would turn a sphere into an ellipsoid.
    """
    sv = np.linalg.svd(lin, compute_uv=False)
    if sv.max() - sv.min() > rtol * sv.max():
        return None
    rot = lin / sv[0]
    mirrored = bool(np.linalg.det(rot) < 0.0)
    if mirrored:
        rot = rot @ np.diag([-1.0, 1.0, 1.0])
    return float(sv[0]), rot, mirrored
