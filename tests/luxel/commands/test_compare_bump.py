"""``luxel compare-bump``: its options and its one-line usage errors (the measurement
itself is tested in tests/luxel/tools/test_compare_bump.py)."""

from __future__ import annotations

import pytest

from luxel.cli import main


def test_help_explains_every_option(capsys):
    with pytest.raises(SystemExit) as done:
        main(["compare-bump", "--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    options = ["--output", "--heights", "--surfaces", "--methods", "--distances",
               "--resolution", "--frames", "--spp", "--assets", "--quiet"]  # fmt: skip
    for option in options:
        assert option in text
    # The choices come from the tables of luxel.tools.compare_bump.
    assert "plain, tiles" in text and "close, medium, far" in text


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["--methods", "bilinear"], "unknown name 'bilinear' (use height_bilinear"),
        (["--heights", "plain,rock"], "unknown name 'rock'"),
        ([], "required: -o/--output"),
    ],
)
def test_bad_names_are_one_line_naming_the_subcommand(tmp_path, capsys, args, fragment):
    output = [] if not args else ["-o", str(tmp_path / "out")]
    with pytest.raises(SystemExit) as done:
        main(["compare-bump", *output, *args])
    assert done.value.code == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and err.endswith("(see 'luxel compare-bump --help')")
    assert len(err.splitlines()) == 1
    assert not (tmp_path / "out").exists()
