"""Acceleration structure: the BVH over triangles and spheres, and ray queries on it.

- :mod:`luxel.accel.bvh`: binned-SAH build into flat depth-first arrays, ``sah_cost``.
- :mod:`luxel.accel.geometry`: ``build_geometry``, validated primitives + BVH, the
  :class:`~luxel.kernel.scene_data.Geometry` every kernel reads.
- :mod:`luxel.accel.traverse`: ``intersect_closest`` / ``intersect_any`` for kernels,
  batch ``trace_*`` kernels and brute-force references.

``build_geometry`` is not re-exported here: it depends on :mod:`luxel.scene`, which
imports this package, and importing it from ``luxel.accel.geometry`` avoids the cycle.
"""

from luxel.accel.bvh import BVHArrays, build_bvh, sah_cost
from luxel.accel.traverse import (
    intersect_any,
    intersect_closest,
    trace_any,
    trace_closest,
)

__all__ = [
    "BVHArrays",
    "build_bvh",
    "sah_cost",
    "intersect_any",
    "intersect_closest",
    "trace_any",
    "trace_closest",
]
