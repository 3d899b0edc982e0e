"""Affine-transform helpers: splitting a similarity for analytic spheres."""

from __future__ import annotations

import numpy as np

from luxel.util import transform as tf


def test_similarity_parts_of_rotation_and_uniform_scale():
    lin = 2.5 * tf.rotate(37.0, [1.0, 2.0, -0.5])[:3, :3]
    k, rot, mirrored = tf.similarity_parts(lin)
    assert isinstance(k, float) and abs(k - 2.5) < 1e-12
    assert not mirrored
    np.testing.assert_allclose(rot * k, lin, atol=1e-12)
    np.testing.assert_allclose(rot @ rot.T, np.eye(3), atol=1e-12)


def test_similarity_parts_moves_a_mirror_into_the_local_x_axis():
    lin = 0.5 * tf.rotate(20.0, [0.0, 0.0, 1.0])[:3, :3] @ np.diag([1.0, -1.0, 1.0])
    k, rot, mirrored = tf.similarity_parts(lin)
    assert mirrored and abs(k - 0.5) < 1e-12
    assert np.linalg.det(rot) > 0.0
    np.testing.assert_allclose(k * rot @ np.diag([-1.0, 1.0, 1.0]), lin, atol=1e-12)


def test_similarity_parts_rejects_a_non_uniform_scale():
    assert tf.similarity_parts(np.diag([1.0, 1.0, 1.0 + 2e-6])) is None
    assert tf.similarity_parts(np.diag([1.0, 1.0, 1.0 + 2e-6]), rtol=1e-5) is not None
