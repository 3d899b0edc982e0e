"""The worker's side of a job: its own ray-query backend for the scene it is sent."""

from __future__ import annotations

import numpy as np
import pytest

import luxel
from luxel.accel import embree
from luxel.accel.geometry import backend, has_bvh
from luxel.accel.traverse import trace_closest
from luxel.distributed import worker
from luxel.kernel.scene_data import scene_geometry
from luxel.scene.compile import compile_scene


def test_a_worker_without_embree_builds_the_bvh_a_client_with_it_did_not_send(
    monkeypatch,
):
    if not embree.available():
        pytest.skip(f"Embree not loaded: {embree.unavailable_reason()}")
    sent = compile_scene(luxel.load(), accel="embree")._replace(accel=embree.NO_SCENE)
    assert not has_bvh(sent)  # the client traced with Embree: no BVH travels
    monkeypatch.setattr(embree, "_EMBREE", None)
    monkeypatch.setattr(worker, "_ACCEL", type(worker._ACCEL)())
    got = worker._attached(sent, ("scene",))
    assert backend(got) == "bvh" and has_bvh(got)
    assert worker._attached(sent, ("scene",)).node_data is got.node_data  # kept
    ref = compile_scene(luxel.load(), accel="bvh")
    rng = np.random.default_rng(1)
    o = np.broadcast_to(ref.scene_center, (500, 3)).copy()
    d = rng.normal(size=(500, 3))
    tmax = np.full(500, np.inf)
    t, prim = trace_closest(scene_geometry(got), o, d, tmax)
    t_ref, prim_ref = trace_closest(scene_geometry(ref), o, d, tmax)
    # (The box is open at the front: some rays leave it.)
    assert (prim >= 0).mean() > 0.5 and np.array_equal(prim, prim_ref)
    assert np.array_equal(t, t_ref)
