"""``luxel info``: the summary of a scene."""

from __future__ import annotations

from luxel.cli import main


def test_info_prints_the_scene(capsys):
    assert main(["info"]) == 0
    text = capsys.readouterr().out
    assert "triangles" in text and "36" in text and "light" in text
