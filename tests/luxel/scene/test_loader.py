"""``luxel.load`` on hostile files: one LuxelError naming the file, never a traceback."""

from __future__ import annotations

import os

import pytest

import luxel
from luxel.errors import LuxelError


@pytest.mark.parametrize("suffix", [".toml", ".pbrt", ".xml"])
def test_random_bytes_are_one_line(tmp_path, suffix):
    path = tmp_path / f"noise{suffix}"
    path.write_bytes(b"\xff\xfe" + os.urandom(1 << 16))
    with pytest.raises(LuxelError) as e:
        luxel.load(path)
    assert e.value.file is not None and "\n" not in str(e.value)


def test_a_toml_array_nested_100000_deep(tmp_path):
    path = tmp_path / "deep.toml"
    path.write_text("a = " + "[" * 100_000 + "]" * 100_000 + "\n")
    with pytest.raises(LuxelError, match="nested more deeply than luxel reads"):
        luxel.load(path)


def test_mitsuba_elements_nested_2000_deep(tmp_path):
    path = tmp_path / "deep.xml"
    path.write_text(
        '<scene version="3.0.0"><shape type="sphere">'
        + '<bsdf type="twosided">' * 2000
        + '<bsdf type="diffuse"/>'
        + "</bsdf>" * 2000
        + "</shape></scene>"
    )
    with pytest.raises(LuxelError, match="nested more deeply than luxel reads"):
        luxel.load(path)


def test_a_mitsuba_reference_cycle_is_named(tmp_path):
    path = tmp_path / "cycle.xml"
    path.write_text(
        '<scene version="3.0.0">'
        '<bsdf type="twosided" id="a"><ref id="b"/></bsdf>'
        '<bsdf type="twosided" id="b"><ref id="a"/></bsdf>'
        '<shape type="sphere"><ref id="a"/></shape></scene>'
    )
    with pytest.raises(LuxelError, match=r"reference cycle: a -> b -> a"):
        luxel.load(path)
