"""The documented limits: integers are integers, within range, in one line."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from luxel.errors import LuxelError
from luxel.util.limits import MAX_SPP, integer


@given(st.integers(min_value=1, max_value=MAX_SPP))
def test_integers_in_range_pass_unchanged(n):
    assert integer(n, "spp", 1, MAX_SPP) == n
    assert integer(np.int64(n), "spp", 1, MAX_SPP) == n


@given(st.one_of(st.integers(max_value=0), st.integers(min_value=MAX_SPP + 1)))
def test_integers_out_of_range_name_the_value_and_the_limit(n):
    with pytest.raises(LuxelError, match=rf"spp must be in \[1, {MAX_SPP}\], got ") as e:
        integer(n, "spp", 1, MAX_SPP)
    # A 400-digit number is shortened: the message stays one short line.
    assert "\n" not in str(e.value) and len(str(e.value)) < 120


@pytest.mark.parametrize("value", [2.5, 2.0, True, "4", None, float("nan")])
def test_non_integers_are_refused(value):
    with pytest.raises(LuxelError, match="spp must be an integer"):
        integer(value, "spp", 1, MAX_SPP)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"spp": 2.5}, "spp must be an integer"),
        ({"spp": 10**20}, "spp must be in"),
        ({"seed": 2**64}, "seed must be in"),
        ({"resolution": (10**9, 10**9)}, "resolution width must be in"),
        ({"resolution": (16, 8.5)}, "resolution height must be an integer"),
        ({"pass_spp": 0}, "pass size (spp) must be in"),
        ({"threads": 1.5}, "threads must be an integer"),
    ],
)
def test_render_checks_its_integers_before_compiling(kwargs, message):
    import luxel

    with pytest.raises(LuxelError) as e:
        luxel.render(luxel.load(), **kwargs)
    assert message in str(e.value)


def test_a_scene_film_beyond_the_limits_is_refused():
    import luxel

    with pytest.raises(LuxelError, match="beyond the limits"):
        luxel.scene_from_dict({"film": {"resolution": [100000, 100000]}})
