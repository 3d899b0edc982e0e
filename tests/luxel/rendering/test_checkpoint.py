"""Checkpoints: resumed renders are bitwise the uninterrupted ones; bad files refused."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import luxel
from luxel.errors import LuxelError
from luxel.io.images import read_image
from luxel.rendering.checkpoint import load_checkpoint

RES = (32, 32)


def test_resume_is_bitwise_the_uninterrupted_render(tmp_path):
    scene = luxel.load()
    full = luxel.render(scene, spp=16, resolution=RES)
    cp = tmp_path / "c.npz"
    # A time limit stops after the first pass: a checkpoint part way.
    part = luxel.render(scene, spp=16, resolution=RES, checkpoint=cp,
                        checkpoint_interval=1e-6, time_limit=1e-3)  # fmt: skip
    stored = load_checkpoint(cp)
    assert 0 < stored.done == part.metadata["spp"] < 16
    resumed = luxel.render(scene, spp=16, resolution=RES, resume=cp)
    assert resumed.metadata["spp"] == 16
    assert np.array_equal(resumed.pixels, full.pixels)


def test_a_checkpoint_of_another_render_is_refused(tmp_path):
    scene = luxel.load()
    cp = tmp_path / "c.npz"
    luxel.render(scene, spp=4, resolution=RES, checkpoint=cp)
    with pytest.raises(LuxelError, match="spp differs"):
        luxel.render(scene, spp=8, resolution=RES, resume=cp)
    with pytest.raises(LuxelError, match="seed differs"):
        luxel.render(scene, spp=4, resolution=RES, seed=99, resume=cp)
    other = luxel.scene_from_dict({
        "camera": {"eye": [0, 0, 3], "look_at": [0, 0, 0], "fov": 40},
        "film": {"resolution": list(RES)},
        "materials": {"m": {"type": "diffuse"}},
        "shapes": [{"type": "sphere", "material": "m"}],
        "lights": [{"type": "constant", "radiance": 1.0}],
    })  # fmt: skip
    with pytest.raises(LuxelError, match="the scene differs"):
        luxel.render(other, spp=4, resolution=RES, resume=cp)


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty"])
def test_corrupt_checkpoints_are_refused(tmp_path, damage):
    scene = luxel.load()
    cp = tmp_path / "c.npz"
    luxel.render(scene, spp=2, resolution=RES, checkpoint=cp)
    data = cp.read_bytes()
    cp.write_bytes({"truncated": data[: len(data) // 2], "garbage": b"x" * 999,
                    "empty": b""}[damage])  # fmt: skip
    with pytest.raises(LuxelError, match="c.npz"):
        luxel.render(scene, spp=2, resolution=RES, resume=cp)


def _default_sigint() -> None:
    # A shell without job control starts background jobs with SIGINT ignored, and
    # Python keeps an ignored SIGINT ignored (no KeyboardInterrupt): a test suite run
    # that way would see the child ignore Ctrl-C. The child gets the default back.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _luxel(*args: str, cwd: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "luxel", *args], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=_default_sigint if os.name == "posix" else None,
                            )  # fmt: skip


def _wait_for_progress(cp: Path, spp: int, timeout: float = 120.0) -> None:
    t0 = time.time()
    while time.time() - t0 < timeout:
        if cp.exists():
            try:
                if 0 < load_checkpoint(cp).done < spp:
                    return
            except LuxelError:
                pass  # being replaced right now: the next look sees a whole file
        time.sleep(0.02)
    raise AssertionError("the render made no checkpoint in time")


RENDER = ["render", "--resolution", "48x48", "--spp", "384", "--seed", "5", "-q",
          "--checkpoint", "c.npz", "--checkpoint-interval", "0.02",
          "-o", "out.exr"]  # fmt: skip


@pytest.mark.skipif(os.name != "posix", reason="needs SIGKILL / SIGINT")
def test_sigkill_then_resume_is_bitwise_the_uninterrupted_render(tmp_path):
    expect = luxel.render(luxel.load(), spp=384, resolution=(48, 48), seed=5).pixels
    rng = np.random.default_rng()
    for _ in range(2):  # two kills at random moments, possibly during a write
        proc = (
            _luxel(*RENDER, cwd=tmp_path)
            if not (tmp_path / "c.npz").exists()
            else (
                _luxel("render", "--resume", "c.npz", "-q", "-o", "out.exr", cwd=tmp_path)
            )  # fmt: skip
        )
        _wait_for_progress(tmp_path / "c.npz", 384)
        time.sleep(rng.uniform(0.0, 0.3))
        proc.send_signal(signal.SIGKILL)
        proc.communicate(timeout=60)  # reaps it and closes its pipes
    done = subprocess.run([sys.executable, "-m", "luxel", "render", "--resume", "c.npz",
                           "-q", "-o", "out.exr"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert np.array_equal(read_image(tmp_path / "out.exr"), expect)


@pytest.mark.skipif(os.name != "posix", reason="needs SIGINT")
def test_ctrl_c_writes_the_checkpoint_and_the_partial_image(tmp_path):
    # Far more samples than the render could finish before the signal is handled.
    spp = 100_000
    argv = [str(spp) if a == "384" else a for a in RENDER]
    proc = _luxel(*argv, cwd=tmp_path)
    _wait_for_progress(tmp_path / "c.npz", spp)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    line = err.decode().strip().splitlines()[-1]
    assert line.startswith("luxel: interrupted after") and "c.npz" in line
    partial = read_image(tmp_path / "out.exr")
    done = load_checkpoint(tmp_path / "c.npz").done
    assert 0 < done < spp and partial.shape == (48, 48, 3) and partial.mean() > 0
    # The partial image is the checkpoint's film.
    cp = load_checkpoint(tmp_path / "c.npz")
    film = (cp.sums / cp.weights[..., None]).astype(np.float32)
    assert np.array_equal(partial, film)


def _interrupt_before_any_pass(job, current, commit, *, time_limit, copies):
    raise KeyboardInterrupt  # as Ctrl-C during the first kernel compile


def test_ctrl_c_before_the_first_sample_keeps_the_checkpoint(tmp_path, monkeypatch):
    import luxel.api
    from luxel.rendering.session import RenderInterrupted

    scene = luxel.load()
    c = tmp_path / "c.npz"
    luxel.render(scene, spp=4, resolution=(8, 8), checkpoint=c)
    before = c.read_bytes()
    monkeypatch.setattr(luxel.api, "render_locally", _interrupt_before_any_pass)
    with pytest.raises(RenderInterrupted) as stop:
        luxel.render(scene, spp=4, resolution=(8, 8), seed=1, checkpoint=c,
                     overwrite=True)  # fmt: skip
    assert stop.value.image.metadata["spp"] == 0
    assert c.read_bytes() == before  # not replaced by an empty film


def test_ctrl_c_before_the_first_sample_writes_no_output(tmp_path, monkeypatch, capsys):
    import luxel.api
    from luxel.cli import main

    out = tmp_path / "out.png"
    out.write_bytes(b"the user's earlier image")
    monkeypatch.setattr(luxel.api, "render_locally", _interrupt_before_any_pass)
    code = main(["render", "--resolution", "8x8", "--spp", "4", "-q", "-o", str(out)])
    assert code == 130
    assert out.read_bytes() == b"the user's earlier image"
    assert not (tmp_path / "out.exr").exists()
    err = capsys.readouterr().err.strip()
    assert err == "luxel: interrupted before the first sample: nothing written"


# ---- Hostile checkpoint files: refused from their headers, before allocating ---------


def _npz(path: Path, arrays: dict[str, tuple[tuple[int, ...], str] | np.ndarray]) -> Path:
    """An .npz whose arrays are real, or only an .npy header declaring a shape."""
    import io
    import zipfile

    with zipfile.ZipFile(path, "w") as z:
        for name, a in arrays.items():
            buf = io.BytesIO()
            if isinstance(a, tuple):
                np.lib.format.write_array_header_1_0(
                    buf, {"descr": a[1], "fortran_order": False, "shape": a[0]}
                )
            else:
                np.save(buf, np.asarray(a))
            z.writestr(f"{name}.npy", buf.getvalue())
    return path


def _meta(**fields) -> np.ndarray:
    import json

    return np.array(json.dumps({"version": 2, "fingerprint": {}, "argv": None,
                                **fields}))  # fmt: skip


GOOD = {"sums": np.zeros((2, 2, 3)), "weights": np.ones((2, 2)),
        "bad": np.zeros((2, 2), np.int64), "done": np.int64(8)}  # fmt: skip


@pytest.mark.parametrize(
    ("arrays", "message"),
    [
        # A few hundred bytes declaring a 3.4 GB (here 36 GB) film.
        ({"sums": ((30000, 30000, 3), "<f8"), "weights": ((30000, 30000), "<f8"),
          "bad": ((30000, 30000), "<i8"), "done": np.int64(3), "meta": _meta()},
         "declares a 30000x30000 film, more than 268435456 pixels"),
        ({**GOOD, "meta": _meta()} | {"bad": np.zeros((2, 3), np.int64)},
         "inconsistent arrays"),
        ({**GOOD, "meta": _meta()} | {"sums": np.zeros((2, 2, 3), np.float32)},
         "'sums' is float32"),
        ({k: v for k, v in GOOD.items() if k != "done"} | {"meta": _meta()},
         "no 'done' array"),
        ({**GOOD, "meta": _meta(fingerprint=[1, 2])}, "no fingerprint"),
        ({**GOOD, "meta": _meta(argv=["render", 7])}, "the stored command line"),
        ({**GOOD, "meta": _meta(version="2")}, "not a luxel checkpoint of this version"),
        ({**GOOD, "meta": np.array("[1, 2")}, "corrupt or truncated checkpoint"),
        ({**GOOD, "meta": _meta()} | {"sums": np.full((2, 2, 3), np.inf)},
         "sums that are not finite"),
        ({**GOOD, "meta": _meta()} | {"done": np.int64(-5)}, "sample count -5"),
    ],
)  # fmt: skip
def test_hostile_checkpoints_are_one_line(tmp_path, arrays, message):
    path = _npz(tmp_path / "c.npz", arrays)
    with pytest.raises(LuxelError) as e:
        load_checkpoint(path)
    assert message in str(e.value) and str(e.value).startswith(str(path)), e.value


def test_a_checkpoint_film_over_the_memory_budget_is_refused(tmp_path):
    from luxel.util.memory import limited

    path = _npz(tmp_path / "c.npz", {**GOOD, "meta": _meta()})
    assert load_checkpoint(path).done == 8
    with limited(100), pytest.raises(LuxelError, match="the checkpoint's 2x2 film needs"):
        load_checkpoint(path)


def test_damaged_archives_are_one_line(tmp_path):
    import zipfile

    # A bare .npy (np.load returns an array, not an archive).
    path = tmp_path / "c.npz"
    with open(path, "wb") as f:
        np.save(f, np.zeros(3))
    with pytest.raises(LuxelError, match="not an .npz archive"):
        load_checkpoint(path)
    # A deflated member whose bytes were damaged after the CRC was computed: zlib's
    # own error, not a traceback.
    good = _npz(tmp_path / "g.npz", {**GOOD, "meta": _meta()})
    with zipfile.ZipFile(good) as z, zipfile.ZipFile(path, "w") as out:
        for info in z.infolist():
            out.writestr(info.filename, z.read(info), zipfile.ZIP_DEFLATED)
    data = bytearray(path.read_bytes())
    start = data.index(b"sums.npy") + 8 + 10
    data[start : start + 20] = b"\xff" * 20
    path.write_bytes(bytes(data))
    with pytest.raises(LuxelError, match="c.npz: corrupt or truncated checkpoint"):
        load_checkpoint(path)
