"""The UI benchmark's measurement: its figures' closed forms and the cairo anchor
(the command and its files: tests/luxel/commands/test_ui_bench.py)."""

from __future__ import annotations

import numpy as np
import pytest

from luxel.tools import ui_bench as bench


def test_measure_of_a_perfect_answer_is_zero():
    shape = bench.SUITE[0]
    ref = np.random.default_rng(0).uniform(0, 1, shape.size[::-1])
    m = bench.measure(shape, ref, ref)
    assert m == {"mean": 0.0, "max": 0.0, "bias": 0.0}


def test_cairo_anchor_is_close_to_the_reference():
    pytest.importorskip("cairocffi", reason="cairo is a comparison peer: luxel[peers]")
    from luxel.ui.reference import coverage

    shape = next(s for s in bench.SUITE if s.name == "circle r6")
    ref = coverage(shape.reference, *shape.size)
    m = bench.measure(shape, bench.draw_alpha(shape, "cairo"), ref)
    assert m["mean"] < 0.01 and m["max"] < 0.1


def test_benchmark_writes_its_outputs_without_the_command_line(tmp_path):
    report = bench.benchmark(
        tmp_path / "out", bench.SUITE[:1], (1.0,), ssaa=0, cairo=False,
        reference_samples=4, zoom=1,
    )  # fmt: skip
    assert report["methods"] == ["none", "outward 1", "centered 1"]
    assert report["command"] == "luxel ui-bench"
    names = {"report.json", "report.md", "grid.png", "checkbox.png"}
    assert {p.name for p in (tmp_path / "out").iterdir()} == names
