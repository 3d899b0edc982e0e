"""The child process of the fuzz tests: runs luxel's readers on files under a memory cap.

Started by :mod:`luxel_fuzz.sandbox` as ``python worker.py LIMIT_BYTES``. It caps its
own address space with ``resource.setrlimit(RLIMIT_AS)`` before importing luxel, warms
the readers up (lazy imports, the Radiance decoder's Numba compile) and prints
``ready``; then it reads one JSON request a line from stdin::

    {"reader": "mesh", "path": "/tmp/.../m.ply", "options": {}}

and answers one JSON line on stdout::

    {"outcome": "loaded" | "error" | "exception" | "memory" | "warning",
     "type": ..., "message": ..., "where": ..., "wrapped": ..., "seconds": ...}

``error`` is a :class:`luxel.errors.LuxelError`; ``wrapped`` names the exception a
reader turned into one (``raise LuxelError(...) from err``), if any. A ``MemoryError``
anywhere in the chain of causes is ``memory``: the input asked for more than the cap,
even where a reader's catch-all turned it into a LuxelError. A warning other than
:class:`luxel.errors.LuxelWarning` is ``warning`` (the test suite runs with
``filterwarnings = error``, where it would be an exception). Time limits and crashes
are the parent's to see.

Readers: ``scene`` (:func:`luxel.load`), ``mesh`` (:func:`luxel.io.meshes.load_mesh`),
``image`` (:func:`luxel.io.images.read_image`, option ``srgb``), ``decode``
(:func:`luxel.io.images.decode_image` of the file's bytes) and ``checkpoint``
(:func:`luxel.rendering.checkpoint.load_checkpoint`).
"""

from __future__ import annotations

import json
import os
import resource
import sys
import tempfile
import time
import traceback
import warnings
from pathlib import Path


def _cap_memory(limit: int) -> None:
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))  # a crash leaves no core file


def _readers():
    import luxel
    from luxel.io.images import decode_image, read_image
    from luxel.io.meshes import load_mesh
    from luxel.rendering.checkpoint import load_checkpoint

    return {
        "scene": lambda path, **kw: luxel.load(path, **kw),
        "mesh": lambda path: load_mesh(path),
        "image": lambda path, srgb=True: read_image(path, srgb=srgb),
        "decode": lambda path, srgb=True: decode_image(
            Path(path).read_bytes(), srgb=srgb
        ),
        "checkpoint": lambda path: load_checkpoint(path),
    }


def _warm_up(readers) -> None:
    """Run each reader once on a valid file, so that imports and JIT compiles are not
    charged to the first input's time limit."""
    import numpy as np

    from luxel.io.images import write_image
    from luxel.rendering.checkpoint import save_checkpoint

    with tempfile.TemporaryDirectory() as d:
        folder = Path(d)
        hdr = folder / "w.hdr"
        hdr.write_bytes(
            b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 1 +X 1\n\x80\x80\x80\x81"
        )
        readers["image"](hdr)
        write_image(folder / "w.png", np.full((2, 2, 3), 0.5, np.float32))
        readers["image"](folder / "w.png")
        readers["decode"](folder / "w.png")
        write_image(folder / "w.exr", np.full((2, 2, 3), 0.5, np.float32))
        readers["image"](folder / "w.exr")
        (folder / "w.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
        readers["mesh"](folder / "w.obj")
        z = np.zeros((1, 1, 3))
        save_checkpoint(folder / "w.npz", {}, z, z[..., 0], z[..., 0].astype(int), 1)
        readers["checkpoint"](folder / "w.npz")
        readers["scene"](None)
        (folder / "w.pbrt").write_text('WorldBegin\nShape "sphere"\n')
        readers["scene"](folder / "w.pbrt")
        (folder / "w.xml").write_text(
            '<scene version="3.0.0"><shape type="sphere"/></scene>'
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            readers["scene"](folder / "w.xml")


def _chain(err: BaseException | None, *, all_contexts: bool = False) -> list:
    """``err`` and the exceptions it was raised from (``raise ... from e``) or while
    handling, innermost last; ``raise ... from None`` ends the chain unless
    ``all_contexts``."""
    seen: list[BaseException] = []
    while err is not None and err not in seen:
        seen.append(err)
        if err.__cause__ is not None:
            err = err.__cause__
        elif all_contexts or not err.__suppress_context__:
            err = err.__context__
        else:
            err = None
    return seen


def _where(err: BaseException) -> str:
    """``file:line in function`` of the innermost frame inside luxel (or the last)."""
    frames = traceback.extract_tb(err.__traceback__)
    inside = [f for f in frames if "/luxel/" in f.filename] or frames
    if not inside:
        return ""
    f = inside[-1]
    path = f.filename.split("/luxel/", 1)[-1] if "/luxel/" in f.filename else f.filename
    return f"{path}:{f.lineno} in {f.name}"


def _short(text: str, n: int = 400) -> str:
    return text if len(text) <= n else text[: n - 3] + "..."


def run(readers, request: dict) -> dict:
    from luxel.errors import LuxelError, LuxelWarning

    reader = readers[request["reader"]]
    path = request["path"]
    start = time.perf_counter()
    reply: dict = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            reader(path, **request.get("options", {}))
            reply = {"outcome": "loaded"}
        except LuxelError as err:
            chain = _chain(err)
            inner = [e for e in chain[1:] if not isinstance(e, LuxelError)]
            reply = {
                "outcome": "error",
                "message": str(err),
                "wrapped": type(inner[0]).__name__ if inner else None,
                "where": _where(inner[0]) if inner else _where(err),
            }
            if any(isinstance(e, MemoryError) for e in _chain(err, all_contexts=True)):
                reply["outcome"] = "memory"
        except MemoryError as err:
            reply = {"outcome": "memory", "type": "MemoryError", "where": _where(err)}
        except Exception as err:
            reply = {
                "outcome": "exception",
                "type": type(err).__name__,
                "message": _short(str(err)),
                "where": _where(err),
                "traceback": _short("".join(traceback.format_exception(err)), 4000),
            }
    stray = [w for w in caught if not issubclass(w.category, LuxelWarning)]
    if stray and reply["outcome"] in ("loaded", "error"):
        w = stray[0]
        reply = {
            "outcome": "warning",
            "type": w.category.__name__,
            "message": _short(str(w.message)),
            "where": f"{w.filename.split('/luxel/', 1)[-1]}:{w.lineno}",
        }
    reply["seconds"] = time.perf_counter() - start
    return reply


def main() -> None:
    _cap_memory(int(sys.argv[1]))
    # Replies go to the original stdout; anything a library prints goes to stderr.
    out = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    readers = _readers()
    _warm_up(readers)
    out.write("ready\n")
    out.flush()
    for line in sys.stdin:
        reply = run(readers, json.loads(line))
        out.write(json.dumps(reply) + "\n")
        out.flush()


if __name__ == "__main__":
    main()
