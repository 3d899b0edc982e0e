"""Borrowed arrays: same values, no reference counting, views still counted."""

from __future__ import annotations

import gc
from typing import NamedTuple

import numba
import numpy as np
import pytest

from luxel.kernel.borrow import BorrowedArray, borrow, borrowed_type

pytestmark = pytest.mark.skipif(
    numba.config.DISABLE_JIT, reason="borrowing is a compiled-code optimisation"
)


class Pair(NamedTuple):
    a: np.ndarray
    b: np.ndarray
    scale: float


@numba.njit
def _weighted(pair, i):
    # Branches and several returns, like real device functions: Numba's reference-count
    # pruner cannot pair the argument's counts across them.
    if i < 0:
        return 0.0
    x = pair.a[i] * pair.scale
    for k in range(i):
        if x > 1e3:
            return x
        x += pair.b[k, 1]
    return x


@numba.njit
def _through_borrow(pair, i):
    return _weighted(borrow(pair), i)


@numba.njit
def _tail_view(a):
    return borrow(a)[2:]


def _pair() -> Pair:
    return Pair(np.arange(5.0), np.arange(10.0).reshape(5, 2), 0.5)


def test_borrowed_type_of_a_named_tuple():
    ty = numba.typeof(_pair())
    out = borrowed_type(ty)
    assert isinstance(out, numba.types.NamedTuple)
    assert out.instance_class is Pair
    assert isinstance(out.types[0], BorrowedArray)
    assert isinstance(out.types[1], BorrowedArray) and out.types[1].ndim == 2
    assert out.types[2] == ty.types[2]
    assert out != ty and out.types[0] != ty.types[0]


def test_same_values_through_a_borrowed_tuple():
    pair = _pair()
    for i in range(5):
        assert _through_borrow(pair, i) == _weighted(pair, i)


def test_a_function_taking_borrowed_arrays_counts_no_references():
    pair = _pair()
    _weighted(pair, 3)
    _through_borrow(pair, 3)
    sigs = {isinstance(s[0].types[0], BorrowedArray): s for s in _weighted.signatures}
    assert set(sigs) == {False, True}
    # The counted version calls NRT (at least its Python wrapper releases the arrays it
    # adapted); the borrowed one has no reference-count call anywhere.
    assert "NRT_decref" in _weighted.inspect_llvm(sigs[False])
    borrowed = _weighted.inspect_llvm(sigs[True])
    assert "NRT_incref" not in borrowed and "NRT_decref" not in borrowed


def test_a_view_of_a_borrowed_array_keeps_its_memory():
    a = np.arange(6.0) * 3.0
    view = _tail_view(a)
    del a
    gc.collect()
    np.testing.assert_array_equal(view, [6.0, 9.0, 12.0, 15.0])
