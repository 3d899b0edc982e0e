"""LuxelError and warnings print on one line, whatever a hostile file puts in them."""

from __future__ import annotations

import warnings

import pytest

from luxel.errors import LuxelError, LuxelWarning, warn


def test_control_characters_from_a_file_are_escaped():
    # A name read from a scene with a newline and a terminal escape sequence in it.
    err = LuxelError("unknown element <a\nb\x1b[2J>", file="s.xml", element="line 3")
    assert str(err) == "s.xml: line 3: unknown element <a\\nb\\x1b[2J>"
    assert err.problem == "unknown element <a\nb\x1b[2J>"  # the raw text stays


def test_long_quotes_are_cut():
    text = str(LuxelError("bad name " + "x" * 100_000, file="s.pbrt"))
    assert len(text) < 500 and text.endswith("(100009 characters)")


def test_warnings_are_cleaned_the_same_way():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        warn("ignored option \r\x07", file="s.toml")
    assert [str(w.message) for w in caught] == ["s.toml: ignored option \\r\\x07"]
    assert caught[0].category is LuxelWarning


@pytest.mark.parametrize("text", ["plain", "été ünïcode", "tab\tinside"])
def test_printable_text_is_unchanged_except_tabs(text):
    assert str(LuxelError(text)) == text.replace("\t", "\\t")
