"""UI frame rate of the viewer, with and without a render running behind it.

A measurement for docs/ui.md ("The viewer"), not production code. A headless
:class:`luxel.viewer.Viewer` (GL through EGL, or the software compositor) draws
``--seconds`` of frames as fast as it can in three situations:

* ``idle``: the view has reached its spp cap, nothing renders;
* ``rendering``: the background thread path-traces passes at full resolution;
* ``dragging``: every frame moves the camera (an orbit), so every frame draws the
  raster preview (``--preview raster``, the default where GL works: on the UI thread,
  the worker idle) or restarts the CPU preview (``--preview cpu``: albedo, 1 spp,
  quarter resolution, on the worker).

Each frame is finished on the GPU side (``ctx.finish()``; llvmpipe draws on the CPU)
but not read back, as in the window. It prints frames/s, the median and slowest
frame, and the worker's samples/s over the same time. ``--cap 60`` sleeps out each
frame to 1/60 s as the window does (vsync, or its 60 Hz event timeout).

Usage::

    python benchmarks/bench_viewer.py [--resolution 640x480] [--backend gl]
        [--seconds 5] [--threads N] [--preview auto|raster|cpu] [--cap 60]

``--threads`` defaults to the viewer's own default (all cores but one).
"""

from __future__ import annotations

import argparse
import os
import time

import luxel
from luxel.viewer import Event, Viewer, progressive


def measure(
    viewer: Viewer, seconds: float, drag: bool, cap: float | None
) -> dict[str, float]:
    ctx = getattr(viewer.compositor, "ctx", None)
    times = []
    spp0 = viewer.progressive.snapshot().spp
    x = 500.0
    events = [Event("move", x=x, y=200.0), Event("press")] if drag else []
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        t0 = time.perf_counter()
        viewer.draw(events)
        if ctx is not None:
            ctx.finish()
        times.append(time.perf_counter() - t0)
        if cap:
            # As the window does: wait for the next 1/cap s tick (vsync or its timeout).
            time.sleep(max(0.0, 1.0 / cap - (time.perf_counter() - t0)))
        if drag:
            x = 500.0 + (40.0 if len(times) % 2 else 0.0)
            events = [Event("move", x=x, y=200.0)]
        else:
            events = []
    wall = time.perf_counter() - start
    if drag:
        viewer.draw([Event("release")])
    snap = viewer.progressive.snapshot()
    w, h = viewer.width, viewer.height
    return {
        "fps": len(times) / wall,
        "worst_ms": 1e3 * max(times),
        "median_ms": 1e3 * sorted(times)[len(times) // 2],
        "spp": snap.spp - spp0 if not drag else float("nan"),
        "msamples_per_s": (snap.spp - spp0) * w * h / wall / 1e6 if not drag else 0.0,
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--resolution", default="640x480")
    p.add_argument("--backend", default="gl", choices=["gl", "software"])
    p.add_argument("--integrator", default="path")
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--threads", type=int, default=None, help="render threads")
    p.add_argument("--preview", default="auto", choices=["auto", "raster", "cpu"])
    p.add_argument(
        "--nice",
        type=int,
        default=None,
        help="render thread's added nice value (default: the viewer's, RENDER_NICE)",
    )
    p.add_argument(
        "--cap",
        type=float,
        default=None,
        help="frames/s limit, as the window's 60 Hz (default: none)",
    )
    args = p.parse_args()
    w, h = (int(v) for v in args.resolution.split("x"))
    scene = luxel.load()
    if args.nice is not None:
        progressive.RENDER_NICE = args.nice
    kw = dict(resolution=(w, h), integrator=args.integrator, backend=args.backend,
              threads=args.threads, preview=args.preview)  # fmt: skip

    # Idle: a cap of 1 spp, reached before timing.
    viewer = Viewer(scene, spp=1, **kw)
    print(f"{os.cpu_count()} cores, {w}x{h}, {args.backend} compositor, "
          f"{args.integrator}, render threads {viewer.progressive.threads or 'all'}, "
          f"preview {'raster' if viewer.preview else 'cpu'}, "
          f"render nice +{viewer.progressive.nice}, "
          f"frame cap {args.cap or 'none'}")  # fmt: skip
    viewer.draw([], wait_spp=1)
    idle = measure(viewer, args.seconds, drag=False, cap=args.cap)
    viewer.close()

    viewer = Viewer(scene, spp=1 << 16, **kw)
    viewer.draw([], wait_spp=1)  # kernels compiled / loaded before timing
    rendering = measure(viewer, args.seconds, drag=False, cap=args.cap)
    dragging = measure(viewer, args.seconds, drag=True, cap=args.cap)
    if viewer.preview is not None:
        print(f"raster preview at 1/{viewer.preview.scale} resolution, "
              f"last frame {viewer.preview.last_ms:.1f} ms")  # fmt: skip
    viewer.close()
    for name, r in (("idle", idle), ("rendering", rendering), ("dragging", dragging)):
        print(f"{name:10s} {r['fps']:6.1f} frames/s  median {r['median_ms']:5.1f} ms  "
              f"worst {r['worst_ms']:6.1f} ms  render {r['msamples_per_s']:.2f} "
              "M samples/s")  # fmt: skip


if __name__ == "__main__":
    main()
