"""``luxel ui-bench`` on a tiny suite: its files, its figures, its options."""

from __future__ import annotations

import json

import pytest

from luxel.cli import main


def run_bench(tmp_path, *extra):
    argv = [
        "-o",
        str(tmp_path),
        "--shapes",
        "button,abutting pair",
        "--widths",
        "1",
        "--reference-samples",
        "8",
        "--zoom",
        "2",
        "--no-cairo",
        *extra,
    ]
    assert main(["ui-bench", *argv]) == 0
    return json.loads((tmp_path / "report.json").read_text())


def test_bench_writes_its_reports_and_images(tmp_path):
    from PIL import Image

    report = run_bench(tmp_path)
    assert report["methods"] == ["none", "outward 1", "centered 1", "ssaa 4"]
    assert set(report["results"]) == {"button", "abutting pair"}
    md = (tmp_path / "report.md").read_text()
    assert "| button |" in md and "centered 1" in md and "Seam" in md
    with Image.open(tmp_path / "grid.png") as grid:
        # 2 rows of canvases at 2x zoom; 4 columns (reference + 3 methods).
        assert grid.size[1] >= 2 * (24 + 30) and grid.size[0] >= 4 * 40 * 2
    with Image.open(tmp_path / "checkbox.png") as before_after:
        assert before_after.size == (2 * 24 * 2 + 8, 24 * 2)
    # Feathering beats no AA on the button; supersampling beats no AA too.
    r = report["results"]["button"]
    assert r["centered 1"]["mean"] < 0.5 * r["none"]["mean"]
    assert r["ssaa 4"]["mean"] < r["none"]["mean"]
    # Outward feathering makes every edge fatter: positive bias.
    assert r["outward 1"]["bias"] > 0.05


def test_seam_of_centered_feathering_is_a_quarter(tmp_path):
    # Along the shared edge each triangle's centered ring gives alpha 1/2 at the edge
    # itself: 1/2 over 1/2 is 3/4, a shortfall of 1/4. Outward rings overlap solid
    # interior instead: no seam.
    seams = {
        m: v["seam"] for m, v in run_bench(tmp_path)["results"]["abutting pair"].items()
    }
    assert seams["centered 1"] == pytest.approx(0.25, abs=0.02)
    assert seams["outward 1"] == pytest.approx(0.0, abs=1e-6)
    assert seams["none"] == pytest.approx(0.0, abs=1e-6)  # the top-left rule: no gaps


def test_unknown_shapes_are_refused_and_help_explains_options(tmp_path, capsys):
    assert main(["ui-bench", "-o", str(tmp_path), "--shapes", "teapot"]) == 2
    with pytest.raises(SystemExit):
        main(["ui-bench", "--help"])
    out = capsys.readouterr().out
    for option in (
        "--output",
        "--widths",
        "--shapes",
        "--list",
        "--reference-samples",
        "--ssaa",
        "--no-cairo",
        "--zoom",
    ):
        assert option in out


def test_ui_bench_is_a_subcommand_with_its_own_help(capsys):
    assert main(["ui-bench", "--list"]) == 0
    listed = capsys.readouterr().out
    assert "button" in listed and "abutting" in listed
    with pytest.raises(SystemExit) as done:
        main(["ui-bench", "--help"])
    assert done.value.code == 0
    helptext = capsys.readouterr().out
    for option in ("--output", "--widths", "--shapes", "--ssaa", "--no-cairo", "--zoom"):
        assert option in helptext
    with pytest.raises(SystemExit) as done:
        main(["ui-bench", "--bogus"])
    assert done.value.code == 2


def test_report_names_the_command_as_typed(tmp_path):
    report = run_bench(tmp_path, "--ssaa", "0")
    assert report["command"].startswith(f"luxel ui-bench -o {tmp_path} --shapes ")
    assert report["command"].endswith(" --no-cairo --ssaa 0")
    assert report["methods"] == ["none", "outward 1", "centered 1"]
    assert f"Command: `{report['command']}`" in (tmp_path / "report.md").read_text()
