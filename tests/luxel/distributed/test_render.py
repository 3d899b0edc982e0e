"""Cluster renders on local Dask clusters are bitwise the single-process render.

The clusters are small (two worker processes with one thread each, tiny images, the
``path`` kernel that other tests compile) and every wait is bounded.
"""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

import luxel
from luxel.errors import LuxelError
from luxel.rendering.checkpoint import load_checkpoint

distributed = pytest.importorskip("distributed", reason="needs luxel[distributed]")

RES = (24, 24)
KW = dict(spp=24, resolution=RES, seed=11, integrator="path")


def _local_cluster(processes: bool = True):
    """Two workers on the loopback interface, one Dask thread each."""
    return distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=processes,
        host="127.0.0.1" if processes else None,
        dashboard_address="127.0.0.1:0",
        silence_logs=50,
    )


@pytest.fixture(scope="module")
def client():
    """Two worker processes, one Dask thread and one Numba thread each."""
    with _local_cluster() as cluster, distributed.Client(cluster) as c:
        c.wait_for_workers(2, timeout=60)
        yield c


@pytest.fixture(scope="module")
def expect():
    return luxel.render(luxel.load(), **KW).pixels


def test_cluster_render_is_bitwise_and_sends_the_scene_once_per_worker(client, expect):
    scene = luxel.load()
    for tiles in (1, 3):
        image = luxel.render(scene, scheduler=client, threads=1, tiles=tiles, **KW)
        assert image.pixels.tobytes() == expect.tobytes()
        info = image.metadata["distributed"]
        assert info["tasks"] == 3 * tiles  # 24 spp in passes of 8
        # The scene's arrays went to both workers for the first render, to none for
        # the second; tasks carry only the small template.
        assert info["scene_sends"] == (2 if tiles == 1 else 0)
        assert info["sent_bytes"] == (2 * info["scene_bytes"] - 2 * info["task_bytes"]
                                      if tiles == 1 else 0)  # fmt: skip
    assert image.metadata["spp"] == 24
    # Another image of the same scene (resolution, spp, seed): nothing to send.
    other = luxel.render(scene, scheduler=client, spp=8, resolution=(16, 12), seed=3)
    assert other.metadata["distributed"]["scene_sends"] == 0
    assert other.pixels.tobytes() == luxel.render(scene, spp=8, resolution=(16, 12),
                                                  seed=3).pixels.tobytes()  # fmt: skip


def test_checkpoint_and_resume_on_a_cluster(client, expect, tmp_path):
    scene = luxel.load()
    cp = tmp_path / "c.npz"
    part = luxel.render(scene, scheduler=client, threads=1, checkpoint=cp,
                        checkpoint_interval=1e-6, time_limit=1e-3, **KW)  # fmt: skip
    done = load_checkpoint(cp).done
    assert 0 < done == part.metadata["spp"] < 24 and done % 8 == 0
    # Resumed here and on the cluster alike: the uninterrupted image.
    here = luxel.render(scene, resume=cp, **KW)
    there = luxel.render(scene, scheduler=client, threads=1, resume=cp, **KW)
    assert here.pixels.tobytes() == there.pixels.tobytes() == expect.tobytes()


def test_the_irradiance_cache_is_built_once_and_shared(client):
    scene = luxel.load()
    kw = dict(spp=8, resolution=(16, 16), seed=1, integrator="irradiance_cache")
    alone = luxel.render(scene, **kw)
    shared = luxel.render(scene, scheduler=client, threads=1, **kw)
    assert shared.pixels.tobytes() == alone.pixels.tobytes()
    # The client's pre-pass made the records; the workers were sent them in the job.
    assert shared.metadata["prepare"]["records"] > 0
    plain = luxel.render(scene, scheduler=client, threads=1,
                         **{**kw, "integrator": "path"})  # fmt: skip
    assert (shared.metadata["distributed"]["scene_bytes"]
            > plain.metadata["distributed"]["scene_bytes"])  # fmt: skip


def test_a_worker_killed_mid_render_loses_no_pass(expect):
    scene = luxel.load()
    big = {**KW, "spp": 96, "resolution": (64, 64)}  # 12 passes of 8 spp
    killed: list[int] = []
    with _local_cluster() as cluster, distributed.Client(cluster) as c:
        c.wait_for_workers(2, timeout=60)
        pids = c.run(os.getpid)

        def kill_a_busy_worker(p) -> None:
            # At the first merged pass that finds a worker running a pass, kill it. A
            # pass can end before the client has merged the one before it (the client
            # may be slowed by the machine's other work), so a merge that finds no pass
            # in flight waits for the next; the passes are big enough (~0.1 s each)
            # that one is nearly always running.
            if killed or p.samples_done >= p.samples_total:
                return
            busy = [w for w, tasks in c.processing().items() if tasks]
            if busy:
                killed.append(pids[busy[0]])
                os.kill(pids[busy[0]], signal.SIGKILL)

        image = luxel.render(scene, scheduler=c, threads=1, progress=kill_a_busy_worker,
                             **big)  # fmt: skip
        assert killed, "no merge found a pass in flight to interrupt"
        assert killed[0] not in c.run(os.getpid).values()
    alone = luxel.render(scene, **big)
    assert image.metadata["spp"] == 96
    assert image.pixels.tobytes() == alone.pixels.tobytes()


def test_a_pass_failing_on_every_worker_is_reported_in_one_line(
    monkeypatch, capsys, tmp_path
):
    from luxel.cli import main
    from luxel.distributed import worker

    # In-process workers (threads of this process) that see other luxel sources.
    monkeypatch.setattr(worker, "_sources", lambda: "0123456789abcdef")
    with _local_cluster(processes=False) as cluster:
        with pytest.raises(LuxelError, match=r"pass \d+ failed on worker .* another "
                           r"version .* \(and 1 other workers\)"):  # fmt: skip
            luxel.render(luxel.load(), scheduler=cluster.scheduler_address, **KW)
        out = str(tmp_path / "no.exr")
        status = main(["render", "--scheduler", cluster.scheduler_address, "--spp", "8",
                       "--resolution", "8x8", "-q", "-o", out])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and err[0].startswith("luxel: error: pass ")
    assert not (tmp_path / "no.exr").exists()


def test_bad_cluster_arguments_are_refused(monkeypatch):
    from luxel.distributed import cluster

    scene = luxel.load()
    monkeypatch.setattr(cluster, "CONNECT_TIMEOUT", 0.5)
    with pytest.raises(LuxelError, match="cannot reach the Dask scheduler"):
        luxel.render(scene, scheduler="tcp://127.0.0.1:9", **KW)
    with pytest.raises(LuxelError, match="not both"):
        luxel.render(scene, workers=2, scheduler="tcp://127.0.0.1:1", **KW)
    with pytest.raises(LuxelError, match="tiles"):
        luxel.render(scene, tiles=2, **KW)


def test_cli_workers_with_preview_and_checkpoint(tmp_path):
    import subprocess
    import sys

    from luxel.io.images import read_image

    args = ["render", "--workers", "2", "--spp", "16", "--resolution", "16x16",
            "--seed", "4", "-q", "--preview", "p.png", "--checkpoint", "c.npz",
            "-o", "out.exr"]  # fmt: skip
    done = subprocess.run([sys.executable, "-m", "luxel", *args], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    alone = luxel.render(luxel.load(), spp=16, resolution=(16, 16), seed=4)
    assert np.array_equal(read_image(tmp_path / "out.exr"), alone.pixels)
    assert load_checkpoint(tmp_path / "c.npz").done == 16
    assert read_image(tmp_path / "p.png").shape == (16, 16, 3)
