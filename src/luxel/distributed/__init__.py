"""Distributed rendering on Dask (``pip install 'luxel[distributed]'``).

``luxel.render(scene, workers=N)`` renders on a local cluster of N worker processes,
``luxel.render(scene, scheduler="tcp://host:8786")`` on an existing Dask cluster (the
CLI's ``--workers`` and ``--scheduler``). The image is bitwise the single-process
render's with the same seed, spp and pass size, whatever the number of workers, the
order in which passes arrive, the tiles, or the workers lost on the way.

==============================  ======================================================
module                          what
==============================  ======================================================
:mod:`~.cluster`                connecting: a scheduler's address, a client, or a
                                local cluster
:mod:`~.worker`                 on the workers: the job cache (a scene travels once
                                per worker) and the pass task
:mod:`~.merge`                  on the client: passes merged in pass order
:mod:`~.render`                 the task loop: submission, retries, progress
==============================  ======================================================

What is shared with the workers: the :class:`~luxel.rendering.job.RenderJob`, i.e. the
compiled scene's arrays (meshes, textures, lights, BVH; each large array by its SHA-256,
sent once per worker and kept there for later renders), the integrator's option row and,
for an integrator with a pre-pass (``irradiance_cache``), the arrays that ``prepare``
built once on the client (the cache's records, as Radiance shares its ambient file).
Workers never run ``prepare`` and never read ``--cache-file``.
Checkpoints, previews and progress are the client's (:func:`luxel.render`).

The ``distributed`` package is imported only when a cluster render starts.
"""

from __future__ import annotations

from luxel.distributed.render import render_on_cluster

__all__ = ["render_on_cluster"]
