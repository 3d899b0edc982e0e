"""``luxel validate``: the table it prints and its one-line errors."""

from __future__ import annotations

from luxel.cli import main


def test_cli_validate_prints_a_table(assets, capsys, monkeypatch):
    monkeypatch.setenv("COLUMNS", "200")
    args = ["--width", "16", "--spp", "2", "--scene", "cornell-box (pbrt-v4)"]
    assert main(["validate", "--assets", str(assets), *args]) == 0
    out = capsys.readouterr().out
    assert "cornell-box (pbrt-v4)" in out and "ratio" in out


def test_missing_assets_folder_is_a_clear_error(tmp_path, capsys):
    assert main(["validate", "--assets", str(tmp_path / "nowhere")]) == 2
    assert "assets folder not found" in capsys.readouterr().err
