"""Passes accumulate exactly as luxel.render does; a view change restarts."""

from __future__ import annotations

import os
import sys
import threading

import numpy as np
import pytest

import luxel
from luxel.viewer.orbit import Orbit
from luxel.viewer.progressive import PREVIEW_SCALE, RENDER_NICE, Progressive, View

RES = (24, 16)


def _scene():
    scene = luxel.load()
    camera = scene.camera.with_resolution(RES)
    return luxel.Scene(**{**scene.__dict__, "camera": camera})


def test_passes_are_bitwise_luxel_render():
    scene = _scene()
    prog = Progressive(scene, spp=5, background=False)
    prog.set_view(View(scene.camera, "albedo"))
    while prog.step():
        pass
    snap = prog.snapshot()
    direct = luxel.render(scene, spp=5, integrator="albedo")
    assert snap.spp == 5
    np.testing.assert_array_equal(snap.image, direct.pixels)
    assert not prog.step()  # done at the cap


def test_background_thread_converges_and_restarts():
    scene = _scene()
    prog = Progressive(scene, spp=4, background=True)
    try:
        prog.set_view(View(scene.camera, "albedo"))
        assert prog.wait(4, timeout=60)
        first = prog.snapshot()
        np.testing.assert_array_equal(
            first.image, luxel.render(scene, spp=4, integrator="albedo").pixels
        )
        orbit = Orbit(scene.camera)
        orbit.orbit(0.5, 0.0)
        moved = View(orbit.camera(), "albedo")
        prog.set_view(moved)
        assert prog.wait(4, timeout=60)
        second = prog.snapshot()
        assert second.view == moved and second.spp == 4
        assert not np.array_equal(first.image, second.image)
    finally:
        prog.close()


def test_preview_is_a_cheap_upscaled_albedo():
    scene = _scene()
    prog = Progressive(scene, spp=8, background=False)
    prog.set_view(View(scene.camera, "albedo", preview=True))
    assert prog.step() and not prog.step()  # one pass, then done
    snap = prog.snapshot()
    assert snap.image.shape == (RES[1], RES[0], 3) and snap.spp == 1
    small = (RES[0] // PREVIEW_SCALE, RES[1] // PREVIEW_SCALE)
    direct = luxel.render(scene, spp=1, integrator="albedo", resolution=small).pixels
    up = np.repeat(np.repeat(direct, PREVIEW_SCALE, axis=0), PREVIEW_SCALE, axis=1)
    np.testing.assert_array_equal(snap.image, up)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread nice: Linux")
def test_worker_runs_at_lower_priority_than_the_ui():
    scene = _scene()
    base = os.getpriority(os.PRIO_PROCESS, 0)
    prog = Progressive(scene, spp=1, nice=RENDER_NICE)
    try:
        prog.set_view(View(scene.camera, "albedo"))
        assert prog.wait(1)
        tid = prog.worker_id
        assert tid is not None and tid != threading.get_native_id()
        assert os.getpriority(os.PRIO_PROCESS, tid) == min(19, base + RENDER_NICE)
        # The calling (UI) thread keeps its priority.
        assert os.getpriority(os.PRIO_PROCESS, threading.get_native_id()) == base
    finally:
        prog.close()
