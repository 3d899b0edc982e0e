"""Passes rendered apart and merged in any arrival order are bitwise luxel.render."""

from __future__ import annotations

import numpy as np
import pytest

import luxel
from luxel.distributed.merge import PassMerger, PassResult, tile_rows
from luxel.rendering.job import RenderJob
from luxel.samplers import SAMPLERS
from luxel.scene.compile import compile_scene

RES = (12, 10)


def _job(spp: int, pass_spp: int) -> tuple[luxel.Scene, RenderJob]:
    scene = luxel.load()
    scene = luxel.Scene(**{**scene.__dict__,
                           "camera": scene.camera.with_resolution(RES)})  # fmt: skip
    opts = luxel.integrators.INTEGRATORS["path"].OPTIONS.row()
    job = RenderJob(
        integrator="path", data=compile_scene(scene), opts=opts, aux=(),
        sampler=SAMPLERS[scene.settings.sampler], seed=7, spp=spp,
        window=(0, 0, *RES), width=RES[0], filter_tag=int(scene.filter.tag),
        filter_params=scene.filter.params(), pass_spp=pass_spp,
    )  # fmt: skip
    return scene, job


def _pass(job: RenderJob, k: int, rows: tuple[int, int]) -> PassResult:
    h, w = job.film_shape(rows)
    sums, weights, bad = np.zeros((h, w, 3)), np.zeros((h, w)), np.zeros((h, w), np.int64)
    job.launch(*job.pass_range(k), sums, weights, bad, rows)
    return PassResult(sums, weights, bad if bad.any() else None, "here", 0.0)


@pytest.mark.parametrize("tiles", [1, 3])
def test_any_arrival_order_gives_the_single_process_bits(tiles):
    # 21 spp in passes of 4: five whole passes and a last one of 1 sample.
    scene, job = _job(spp=21, pass_spp=4)
    expect = luxel.render(scene, spp=21, pass_spp=4, seed=7, integrator="path",
                          options={}).pixels  # fmt: skip
    rows = tile_rows(RES[1], tiles)
    parts = [(k, t) for k in range(job.passes) for t in range(len(rows))]
    order = np.random.default_rng(3).permutation(len(parts))
    merger = PassMerger(job, rows, 0)
    film = (np.zeros((RES[1], RES[0], 3)), np.zeros(RES[::-1]),
            np.zeros(RES[::-1], np.int64), 0)  # fmt: skip
    seen = []
    for i in order:
        k, t = parts[i]
        merger.add(k, t, _pass(job, k, rows[t]))
        film = merger.merge(film)
        seen.append(film[3])
        # Never a pass out of order: the film holds exactly the first passes.
        assert film[3] == min(21, 4 * merger.next)
    assert film[3] == 21 and seen == sorted(seen)
    pixels = (film[0] / film[1][..., None]).astype(np.float32)
    assert pixels.tobytes() == expect.tobytes()


def test_the_pass_size_is_part_of_the_image():
    sums = {}
    for pass_spp in (4, 16):
        _, job = _job(spp=16, pass_spp=pass_spp)
        film = (np.zeros((RES[1], RES[0], 3)), np.zeros(RES[::-1]),
                np.zeros(RES[::-1], np.int64))  # fmt: skip
        job.launch(0, 16, *film)
        sums[pass_spp] = film[0]
    # The same estimate, summed in another order: other float64 roundings.
    np.testing.assert_allclose(sums[4], sums[16], rtol=1e-12)
    assert not np.array_equal(sums[4], sums[16])


def test_a_time_limit_stops_at_a_pass_boundary():
    scene = luxel.load()
    kwargs = dict(spp=16, resolution=(32, 32), seed=2, pass_spp=4)
    part = luxel.render(scene, time_limit=1e-3, **kwargs)
    assert part.metadata["spp"] == 4


def test_held_samples_count_passes_waiting_for_an_earlier_one():
    _, job = _job(spp=12, pass_spp=4)
    rows = tile_rows(RES[1], 2)  # rows 0-4 and 5-9
    merger = PassMerger(job, rows, 0)
    film = (np.zeros((RES[1], RES[0], 3)), np.zeros(RES[::-1]),
            np.zeros(RES[::-1], np.int64), 0)  # fmt: skip
    merger.add(2, 0, _pass(job, 2, rows[0]))
    merger.add(1, 0, _pass(job, 1, rows[0]))
    merger.add(1, 1, _pass(job, 1, rows[1]))
    assert merger.merge(film) is film  # pass 0 is missing: nothing merged
    assert merger.held_samples == 4 + 4 // 2  # pass 1 whole, half of pass 2


def test_tile_rows_cover_the_window_once():
    for height in (1, 7, 64):
        for tiles in (1, 3, 100):
            rows = tile_rows(height, tiles)
            assert rows[0][0] == 0 and rows[-1][1] == height
            assert all(r0 < r1 for r0, r1 in rows)
            assert all(rows[i][1] == rows[i + 1][0] for i in range(len(rows) - 1))
            assert len(rows) == min(tiles, height)
