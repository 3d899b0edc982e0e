"""``luxel info``: the summary of a scene."""

from __future__ import annotations

from luxel.cli import main


def test_info_prints_the_scene(capsys):
    assert main(["info"]) == 0
    text = capsys.readouterr().out
    assert "triangles" in text and "36" in text and "light" in text


def test_info_confine_refuses_a_scene_outside(tmp_path, capsys):
    (tmp_path / "jail").mkdir()
    scene = tmp_path / "s.toml"
    scene.write_text(
        "[camera]\neye = [0, 0, 5]\nlook_at = [0, 0, 0]\n"
        '[materials.m]\ntype = "diffuse"\n[[shapes]]\ntype = "sphere"\nmaterial = "m"\n'
    )
    assert main(["info", str(scene)]) == 0
    capsys.readouterr()
    assert main(["info", str(scene), "--confine", str(tmp_path / "jail")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("luxel: error: ") and "outside the folder" in err, err
