"""Borrowed arrays: the scene's arrays inside a kernel without reference counting.

Why
    Numba counts references to every array a compiled function binds, and binding an
    argument counts as binding: a device function that takes the ``SceneData`` tuple
    calls ``NRT_incref`` on entry and ``NRT_decref`` on exit for each of its ~40 arrays,
    whether it reads one of them or all. These calls are not inlined (Numba keeps them
    visible to its reference-count pruner, which cannot pair them across the branches of
    a real function), so in the optimised ``path`` kernel a diffuse bounce made several
    hundred of them: ``_sample_triangles`` alone, a dozen arithmetic operations, cost
    225 ns a call, of which ~210 ns were 110 reference-count calls (measured with
    ``benchmarks/bench_borrow.py`` and the kernel's assembly).

What
    :class:`BorrowedArray` is a NumPy array type with the same memory layout as Numba's
    own, whose data model reports no reference count: Numba emits no increment or
    decrement for it at all. Every array operation accepts it (it is a ``types.Array``);
    views taken of it (``a[i]`` of a 2D array) are ordinary arrays again, which keep the
    owner's count pointer and count as usual. :func:`borrow` retypes an array, or a
    tuple or named tuple of them (``SceneData``, ``Geometry``), at no run-time cost.

Safety
    A borrowed array does not keep its memory alive. Kernels borrow their own arguments,
    which the Python caller holds for the whole call, and never return or store a
    borrowed array. Without the JIT ``borrow`` is the identity.
"""

from __future__ import annotations

import numba
from numba import types
from numba.core.datamodel import models, register_default
from numba.extending import intrinsic

__all__ = ["BorrowedArray", "borrow", "borrowed_type"]


class BorrowedArray(types.Array):
    """A ``types.Array`` whose references are not counted (module docstring)."""

    def __init__(self, dtype, ndim, layout, readonly=False, aligned=True):
        name = f"borrowed array({dtype}, {ndim}d, {layout})"
        super().__init__(dtype, ndim, layout, readonly=readonly, name=name,
                         aligned=aligned)  # fmt: skip

    @property
    def key(self):
        return ("borrowed",) + super().key


@register_default(BorrowedArray)
class _BorrowedArrayModel(models.ArrayModel):
    # Same members as an array; reference counting finds no meminfo inside.
    def has_nrt_meminfo(self):
        return False

    def traverse(self, builder):
        return []


def borrowed_type(ty):
    """The type :func:`borrow` gives a value of type ``ty``."""
    if isinstance(ty, BorrowedArray):
        return ty
    if isinstance(ty, types.Array):
        return BorrowedArray(ty.dtype, ty.ndim, ty.layout, readonly=not ty.mutable,
                             aligned=ty.aligned)  # fmt: skip
    if isinstance(ty, types.NamedTuple):
        return types.NamedTuple([borrowed_type(t) for t in ty.types], ty.instance_class)
    if isinstance(ty, types.BaseTuple):
        return types.Tuple([borrowed_type(t) for t in ty.types])
    return ty


if numba.config.DISABLE_JIT:

    def borrow(value):
        """Identity without the JIT (Python counts references itself)."""
        return value

else:

    @intrinsic
    def borrow(typingctx, value):
        """``value`` (an array or a tuple of arrays) as borrowed arrays."""
        result = borrowed_type(value)

        def codegen(context, builder, signature, args):
            # Same layout: only the type changes. The borrowed value holds no reference,
            # so none is taken; members that stay counted get one of their own.
            for ty, item in _counted_members(builder, value, args[0]):
                context.nrt.incref(builder, ty, item)
            return args[0]

        return result(value), codegen


def _counted_members(builder, ty, value):
    """Members of ``value`` that keep their reference counting under :func:`borrow`."""
    if isinstance(ty, types.Array):
        return []
    if isinstance(ty, types.BaseTuple):
        out = []
        for i, member in enumerate(ty.types):
            out += _counted_members(builder, member, builder.extract_value(value, i))
        return out
    return [(ty, value)]
