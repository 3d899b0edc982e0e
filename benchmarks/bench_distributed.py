"""Cluster rendering on this machine, and a model of it on large clusters.

Prints:

* samples/s and CPU time per sample (the client with its scheduler, and the workers) of a
  ``path`` render of the Cornell box (default 256x256, 64 spp, passes of
  8) in one process, and on a local Dask cluster of 1 worker x 1 thread, 1 worker x 2
  threads and 2 workers x 1 thread, each render checked bitwise against the
  single-process image; the scaling efficiency of 2 workers over 1 (same threads per
  worker) and over the single process;
* the bytes sent: the scene's arrays once per worker, the template that travels with
  each task, and the result of a pass;
* a model of a 1080p frame at 4096 spp on 10, 100 and 1000 workers of this machine's
  kind (2 cores each), from the measured time per sample of one worker, the measured
  client merge time of a 1080p pass and the result bytes of a pass, for two client
  links (1 and 10 Gbit/s) and three pass/tile choices, naming the bound that holds.

The cluster renders use a client connected to a running local cluster, so the cluster's
start (worker processes importing luxel) is timed apart; each is preceded by a short
render that sends the job and loads the kernels on the workers.

Usage::

    python benchmarks/bench_distributed.py [--resolution 256] [--spp 64] [--pass-spp 8]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

import luxel

#: Dask's scheduler overhead per task (its documentation: "about 1 ms" of scheduler
#: time per task, more with many workers); the model uses it as the task-rate bound.
TASK_OVERHEAD_S = 1e-3


def cluster_rate(scene, kw: dict, workers: int, threads: int, expect: np.ndarray):
    import distributed

    t0 = time.perf_counter()
    with (
        distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            silence_logs=50,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        client.wait_for_workers(workers)
        started = time.perf_counter() - t0
        # Send the job and load the kernels on every worker.
        luxel.render(scene, scheduler=client, threads=threads,
                     **{**kw, "spp": kw["pass_spp"] * workers})  # fmt: skip
        cpu0 = time.process_time() + sum(client.run(time.process_time).values())
        image = luxel.render(scene, scheduler=client, threads=threads, **kw)
        cpu = time.process_time() + sum(client.run(time.process_time).values()) - cpu0
    same = image.pixels.tobytes() == expect.tobytes()
    return image.metadata, started, same, cpu


def merge_seconds(width: int, height: int) -> float:
    """Client time to add one pass of a width x height film (sums and weights)."""
    sums, p = np.random.rand(height, width, 3), np.random.rand(height, width, 3)
    w, pw = np.random.rand(height, width), np.random.rand(height, width)
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        _ = sums + p
        _ = w + pw
        best = min(best, time.perf_counter() - t0)
    return best


def model(
    workers: int,
    *,
    sample_s: float,
    pass_spp: int,
    tiles: int,
    spp: int,
    pixels: int,
    link: float,
    merge_s: float,
    scene_bytes: int,
) -> tuple[float, str]:
    """Seconds for the frame on ``workers`` workers, and the bound that sets it."""
    passes = math.ceil(spp / pass_spp)
    tasks = passes * tiles
    task_s = pixels * pass_spp * sample_s / tiles
    task_bytes = pixels * 32 / tiles  # sums (3 x float64) and weights (float64)
    bounds = {
        # Every worker busy, in waves of `workers` tasks (the last wave can be partly
        # empty); then the last result crosses the client's link and is merged.
        "compute": math.ceil(tasks / workers) * task_s + task_bytes / link + merge_s,
        # From the first result on, every pass's sums and weights cross the client's
        # link one after another and are added to the film there.
        "client link": task_s + tasks * task_bytes / link + passes * merge_s,
        "scheduler": tasks * TASK_OVERHEAD_S,
    }
    bound = max(bounds, key=bounds.get)
    # The job crosses the client's link once (scatter), then Dask replicates it from
    # worker to worker, doubling the holders each round.
    send = scene_bytes / link * (1 + math.ceil(math.log2(max(workers, 2))))
    return bounds[bound] + send, bound


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--resolution", type=int, default=256)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--pass-spp", type=int, default=8)
    args = parser.parse_args()
    n = args.resolution
    scene = luxel.load()
    kw = dict(spp=args.spp, resolution=(n, n), seed=1, integrator="path",
              pass_spp=args.pass_spp)  # fmt: skip
    luxel.render(scene, **{**kw, "spp": args.pass_spp})  # compile / load the kernel
    cpu0 = time.process_time()
    single = luxel.render(scene, threads=2, **kw)
    samples = n * n * args.spp
    base_cpu = (time.process_time() - cpu0) / samples
    base = single.metadata["samples_per_second"]
    print(f"{n}x{n}, {args.spp} spp, path, passes of {args.pass_spp} spp")
    print(f"single process, 2 threads: {base / 1e6:.3f} M samples/s, "
          f"{base_cpu * 1e6:.2f} CPU-us per sample")  # fmt: skip
    rates = {}
    cpus = {}
    info = {}
    for workers, threads in ((1, 1), (1, 2), (2, 1)):
        meta, started, same, cpu = cluster_rate(scene, kw, workers, threads,
                                                single.pixels)  # fmt: skip
        rate = meta["samples_per_second"]
        rates[workers, threads] = rate
        info[workers, threads] = meta["distributed"]
        d = meta["distributed"]
        print(
            f"{workers} worker(s) x {threads} thread(s): {rate / 1e6:.3f} M samples/s "
            f"(cluster start {started:.1f} s, kernel {d['task_seconds'] / d['tasks']:.3f}"
            f" s per task, {cpu / samples * 1e6:.2f} CPU-us per sample, all processes; "
            f"bitwise equal: {same})"
        )
        cpus[workers, threads] = cpu / samples
    eff = rates[2, 1] / (2 * rates[1, 1])
    print(f"efficiency, 2 workers x 1 thread over 2 x (1 worker x 1 thread): {eff:.2f}")
    print(f"2 workers x 1 thread over the single process: {rates[2, 1] / base:.2f}")
    print(f"1 worker x 2 threads over the single process: {rates[1, 2] / base:.2f}")
    # CPU per sample does not depend on what else the machine runs: the cluster's cost.
    print(f"CPU efficiency (single-process CPU per sample / the cluster's), 2 workers x "
          f"1 thread: {base_cpu / cpus[2, 1]:.2f}; 1 worker x 2 threads: "
          f"{base_cpu / cpus[1, 2]:.2f}")  # fmt: skip

    d = info[2, 1]
    arrays = d["scene_bytes"] - d["task_bytes"]
    print(f"bytes to each worker: the scene's arrays {arrays} once, the template "
          f"{d['task_bytes']} with each task")  # fmt: skip
    per_pass = d["result_bytes"] // d["tasks"]
    print(f"bytes back per pass: {per_pass} ({n}x{n}: 32 per pixel)")

    # ---- Model: 1080p, 4096 spp, workers like one 2-thread worker here -------------
    sample_s = 1.0 / rates[1, 2]
    width, height, spp = 1920, 1080, 4096
    pixels = width * height
    merge_s = merge_seconds(width, height)
    print(
        f"\nmodel: {width}x{height} at {spp} spp; a worker = this machine "
        f"({sample_s * 1e6:.2f} us per sample), client merge {merge_s * 1e3:.0f} ms "
        f"per 1080p pass, {pixels * 32 / 1e6:.0f} MB per 1080p pass"
    )
    print(f"one worker: {pixels * spp * sample_s / 3600:.1f} h")
    for link_name, link in (("1 Gbit/s", 125e6), ("10 Gbit/s", 1250e6)):
        for pass_spp, tiles in ((8, 1), (64, 1), (64, 16)):
            row = []
            for workers in (10, 100, 1000):
                t, bound = model(
                    workers, sample_s=sample_s, pass_spp=pass_spp,
                    tiles=tiles, spp=spp, pixels=pixels, link=link, merge_s=merge_s,
                    scene_bytes=d["scene_bytes"],
                )  # fmt: skip
                row.append(f"{workers}: {t:7.0f} s ({bound})")
            print(f"{link_name}, passes of {pass_spp}, {tiles} tiles: " + "; ".join(row))
        big = 100e6 / link * (1 + math.ceil(math.log2(1000)))
        print(f"{link_name}: a 100 MB scene reaches 1000 workers in {big:.0f} s")


if __name__ == "__main__":
    main()
