"""Baked checkerboard: the kernel lookup at every cell centre against the parity rule."""

from __future__ import annotations

import numpy as np
import pytest

from luxel.textures import ImageTexture, build_texture_table, texture_lookup
from luxel.textures.procedural import MAX_CELLS, checkerboard_texture

C0 = (0.9, 0.5, 0.1)
C1 = (0.05, 0.2, 0.7)


def _expected(i, j):
    return np.float32(C0 if (i + j) % 2 == 0 else C1).astype(np.float64)


@pytest.mark.parametrize(("nu", "nv"), [(1, 1), (2, 2), (3, 5), (8, 1), (7, 4)])
def test_cell_centres_follow_parity_from_the_bottom_left(nu, nv):
    tex = checkerboard_texture(C0, C1, nu, nv)
    assert isinstance(tex, ImageTexture) and tex.filter == "nearest"
    assert tex.texels.shape == (nv, nu, 3) and tex.texels.dtype == np.float32
    tables = build_texture_table([tex])
    for i in range(nu):
        for j in range(nv):
            u, v = (i + 0.5) / nu, (j + 0.5) / nv
            got = texture_lookup(*tables, 0, u, v)
            np.testing.assert_array_equal(got, _expected(i, j))
            # Repeats with period 1 (and negative coordinates wrap the same way).
            np.testing.assert_array_equal(
                texture_lookup(*tables, 0, u - 2.0, v + 3.0), _expected(i, j)
            )


def test_origin_cell_is_color0_and_top_left_row_order():
    tex = checkerboard_texture(C0, C1, 2, 3)
    tables = build_texture_table([tex])
    np.testing.assert_array_equal(texture_lookup(*tables, 0, 1e-6, 1e-6), _expected(0, 0))
    np.testing.assert_array_equal(texture_lookup(*tables, 0, 0.75, 0.1), _expected(1, 0))
    np.testing.assert_array_equal(texture_lookup(*tables, 0, 0.25, 0.5), _expected(0, 1))
    # Bottom image row (row H - 1) holds j = 0: color0 in column 0; top row j = 2 too.
    np.testing.assert_array_equal(tex.texels[2, 0], np.float32(C0))
    np.testing.assert_array_equal(tex.texels[0, 0], np.float32(C0))
    np.testing.assert_array_equal(tex.texels[1, 0], np.float32(C1))


def test_edges_are_sharp_under_random_lookups():
    rng = np.random.default_rng(11)
    nu, nv = 6, 9
    tables = build_texture_table([checkerboard_texture(C0, C1, nu, nv)])
    for u, v in rng.uniform(-3.0, 3.0, (500, 2)):
        i, j = int(np.floor(u * nu)) % nu, int(np.floor(v * nv)) % nv
        np.testing.assert_array_equal(texture_lookup(*tables, 0, u, v), _expected(i, j))


def test_integral_floats_and_numpy_ints_accepted():
    a = checkerboard_texture(np.array(C0), list(C1), 4.0, np.int64(3))
    b = checkerboard_texture(C0, C1, 4, 3)
    np.testing.assert_array_equal(a.texels, b.texels)
    assert checkerboard_texture(C0, C1, MAX_CELLS, 1).texels.shape == (1, MAX_CELLS, 3)


@pytest.mark.parametrize(
    "cells",
    [(0, 2), (2, -1), (2.5, 2), (2, MAX_CELLS + 1), (True, 2), ("4", 2), (np.nan, 2),
     (np.inf, 2), (None, 2)],
)  # fmt: skip
def test_bad_cell_counts_are_value_errors(cells):
    with pytest.raises(ValueError, match="cells_"):
        checkerboard_texture(C0, C1, *cells)


@pytest.mark.parametrize("color", [(1.0, 0.0), (0.0, np.nan, 1.0), "red"])
def test_bad_colours_are_value_errors(color):
    with pytest.raises(ValueError, match="color0"):
        checkerboard_texture(color, C1, 2, 2)
