"""The ``luxel`` command's routing and error handling: every subcommand from one table,
one-line errors that touch nothing and name the subcommand they came from, and a
subcommand that imports only its own module.

The subcommands' own tests are in tests/luxel/commands/test_<name>.py."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import luxel
from luxel.cli import COMMANDS, command_module, main


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["render", "missing.toml"], "file not found"),
        (["render", "--spp", "0"], "must be positive"),
        (["render", "--resolution", "0x10"], "resolution must be positive"),
        (["render", "--resolution", "big"], "WIDTHxHEIGHT"),
        (["render", "--integrator", "photon"], "invalid choice"),
        (["render", "--crop", "0,0,500,500", "--resolution", "8x8"], "crop window"),
        (["render", "--option", "samples=4"], "unknown option 'samples'"),
        (["render", "-o", "x.jpg"], "unsupported output format"),
        (["render", "--bogus"], "unrecognized arguments"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_touches_nothing(
    tmp_path, capsys, args, fragment, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    keep = tmp_path / "cornell-box.png"
    keep.write_bytes(b"precious")
    with pytest.raises(SystemExit) as info:
        raise SystemExit(main(args))
    assert info.value.code == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert keep.read_bytes() == b"precious"


def test_malformed_scene_from_a_subprocess_has_no_traceback(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[camera\n")
    run = subprocess.run(
        [sys.executable, "-m", "luxel", "render", str(bad)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    assert str(bad) in run.stderr and "malformed TOML" in run.stderr
    assert not any(tmp_path.glob("*.png"))


def test_every_subcommand_is_a_module_with_add_parser_and_run(capsys):
    for name in COMMANDS:
        module = command_module(name)
        assert callable(module.add_parser) and callable(module.run), name
    with pytest.raises(SystemExit) as done:
        main(["--help"])
    assert done.value.code == 0
    text = capsys.readouterr().out
    for name in COMMANDS:
        assert f"    {name} " in text  # listed with its one-line help


@pytest.mark.parametrize(
    "args, fragment",
    [
        ([], "required: command"),
        (["rendr"], "invalid choice: 'rendr' (choose from 'render', 'info', 'bake', "),
        (["--bogus"], "required: command"),
    ],
)
def test_no_or_unknown_subcommand_is_one_line(capsys, args, fragment):
    with pytest.raises(SystemExit) as done:
        main(args)
    assert done.value.code == 2
    err = capsys.readouterr().err.strip()
    assert fragment in err and len(err.splitlines()) == 1
    assert "--help" not in err  # there is no subcommand to point at


@pytest.mark.parametrize(
    "args, command",
    [
        # Found after parsing, by the subcommand.
        (["render", "--resolution", "8x8", "--diagnostics", "d.png"], "render"),
        (
            [
                "render",
                "--integrator",
                "irradiance_cache",
                "--resolution",
                "8x8",
                "--diagnostics",
                "d.exr",
            ],
            "render",
        ),  # fmt: skip
        (["view", "--sync"], "view"),
        # Found by argparse.
        (["render", "--spp", "0"], "render"),
        (["info", "a.toml", "b.toml"], "info"),
        (["render", "--bogus"], "render"),
        (["ui-bench", "--zoom", "big"], "ui-bench"),
        (["bake"], "bake"),
        (["validate", "--width", "0"], "validate"),
    ],
)
def test_usage_errors_name_the_subcommand_they_came_from(
    tmp_path, monkeypatch, capsys, args, command
):
    # 'render --diagnostics' used to point at 'luxel view --help'.
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as done:
        raise SystemExit(main(args))
    assert done.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("luxel: error: ")
    assert err.endswith(f"(see 'luxel {command} --help')")
    assert not list(tmp_path.iterdir())


def test_a_subcommand_imports_only_its_own_module():
    # What 'luxel render' parses with: no other subcommand's module, nor what they
    # import (the raster pipeline, the research harnesses), is loaded for it.
    src = str(Path(luxel.__file__).resolve().parents[1])  # this luxel, not an install
    code = (
        "import sys; from luxel.cli import _build_parser; "
        "_build_parser(['render']).parse_args(['render', '--spp', '2']); "
        "print(' '.join(sorted(m for m in sys.modules if m.startswith('luxel.'))))"
    )
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]),
    }
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True)  # fmt: skip
    loaded = set(run.stdout.split())
    commands = {m for m in loaded if m.startswith("luxel.commands.")}
    assert commands == {"luxel.commands.argtypes", "luxel.commands.common",
                        "luxel.commands.render"}  # fmt: skip
    assert not {m for m in loaded if m.startswith(("luxel.tools", "luxel.raster"))}


@pytest.mark.skipif(os.name != "posix", reason="needs SIGINT")
@pytest.mark.parametrize("delay", [0.2, 0.6, 1.5])
def test_ctrl_c_while_starting_is_one_line_and_exit_130(tmp_path, delay):
    import signal
    import time

    # luxel.cli imports in milliseconds (the package's names load lazily), so Ctrl-C
    # while numpy and Numba load, the scene loads or kernels compile finds the CLI's
    # handler in place. (The render is far too long to end before the signal.)
    proc = subprocess.Popen(
        [sys.executable, "-m", "luxel", "render", "-q", "-o", "o.png", "--spp", "99999"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )  # fmt: skip
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    text = err.decode()
    assert proc.returncode == 130, text
    # Before the first pass: "interrupted"; after it, the partial image is named.
    assert text.count("\n") == 1 and text.startswith("luxel: interrupted"), text


def test_importing_the_cli_does_not_load_the_renderer():
    code = (
        "import sys, luxel.cli; print('numba' in sys.modules, 'luxel.api' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)  # fmt: skip
    assert out.stdout.split() == ["False", "False"]
