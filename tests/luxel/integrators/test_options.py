"""Integrator options: every integrator declares them once, and the rows do not change.

No kernel is compiled here: only the declarations, the validation and the option rows.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import luxel
from luxel.errors import LuxelError
from luxel.integrators import (
    INTEGRATORS,
    options_help,
    requested_options,
    resolve_options,
)
from luxel.integrators.options import (
    NO_LIMIT,
    Choice,
    Option,
    Options,
    at_least,
    ordered,
)

inf = math.inf

#: (integrator, options, expected row). The rows were printed by the hand-written
#: ``options_array`` functions these declarations replaced (commit d5167fe), before
#: the change: the kernels, checkpoints and irradiance-cache files read these exact
#: values, so golden images depend on them bit for bit.
ROWS_BEFORE_THE_DECLARATIONS = [
    ("albedo", {}, [0.0] * 8),
    ("normal", {}, [0.0] * 8),
    ("normal", {"raw": True}, [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ("depth", {}, [0.0] * 8),
    ("ao", {}, [16.0, 1.0, inf, 0.0, 0.0, 0.0, 0.0, 0.0]),
    (
        "ao",
        {"samples": 4, "sampling": "uniform", "max_distance": 0.3},
        [4.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0],
    ),
    (
        "ao",
        {"samples": 9, "sampling": "stratified", "max_distance": 2},
        [9.0, 2.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ),
    ("direct", {}, [0.0] * 8),
    ("path", {}, [2147483647.0, 5.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    (
        "path",
        {"max_depth": 5, "rr_depth": 3, "min_depth": 3},
        [5.0, 3.0, 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    ),
    ("path", {"max_depth": 1}, [1.0, 5.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ("randomwalk", {}, [2147483647.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ("randomwalk", {"max_depth": 7}, [7.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
    (
        "irradiance_cache",
        {},
        [0.15, 16.0, 32.0, 3.0, 20.0, 0.0, 0.25, 1.0, 1.0, 1.0,
         16.0, 0.0, 0.0, 2147483647.0, 5.0, 1.0, 0.05, 8.0, 0.0],
    ),
    (
        "irradiance_cache",
        {"m": 8, "n": 16, "prepass": 8},
        [0.15, 8.0, 16.0, 3.0, 20.0, 0.0, 0.25, 1.0, 1.0, 1.0,
         8.0, 0.0, 0.0, 2147483647.0, 5.0, 1.0, 0.05, 8.0, 0.0],
    ),
    (
        "irradiance_cache",
        {"a": 0.3, "weight": "tabellion", "gradients": False, "gradient_limit": False,
         "neighbour_clamp": False, "max_bounces": 2, "min_px": 0.0, "max_px": inf,
         "min_radius": 0.01, "max_radius": 0.5, "max_depth": 4, "rr_depth": 2,
         "min_depth": 3, "gather_error": 0.0, "gather_rounds": 2, "regathers": 1},
        [0.3, 16.0, 32.0, 0.0, inf, 0.01, 0.5, 0.0, 0.0, 0.0,
         16.0, 2.0, 1.0, 4.0, 2.0, 3.0, 0.0, 2.0, 1.0],
    ),
]  # fmt: skip


@pytest.mark.parametrize(("name", "options", "expected"), ROWS_BEFORE_THE_DECLARATIONS)
def test_rows_are_bitwise_the_hand_written_ones(name, options, expected):
    """The row from the declaration equals, byte for byte, the row the hand-written
    ``options_array`` built for the same options (hard-coded above, recorded from the
    old code before it was replaced)."""
    row = resolve_options(name, options)
    assert row.dtype == np.float64 and row.shape == (len(expected),)
    assert row.tobytes() == np.asarray(expected, np.float64).tobytes()


def test_every_integrator_has_rows_recorded():
    assert {name for name, _, _ in ROWS_BEFORE_THE_DECLARATIONS} == set(INTEGRATORS)


@pytest.mark.parametrize("name", list(INTEGRATORS))
def test_every_integrator_declares_its_options(name):
    module = INTEGRATORS[name]
    declared = module.OPTIONS
    assert isinstance(declared, Options)
    assert declared.integrator == name
    assert not hasattr(module, "options_array")
    # Offsets follow the declaration and fit in the row.
    assert [declared.offset(o.name) for o in declared] == list(range(len(declared)))
    assert len(declared.row()) >= len(declared)
    for option in declared:
        assert option.type in (int, float, bool) or isinstance(option.type, Choice)
        assert option.help and "\n" not in option.help
        # The default passes the option's own type and rule, unchanged.
        assert option.validate(option.default) == option.default
        # The module docstring (the user documentation) mentions every option.
        assert re.search(rf"\b{re.escape(option.name)}\b", module.__doc__)
    assert declared.resolve() == declared.defaults()


@pytest.mark.parametrize(
    ("module", "constant", "option"),
    [
        ("normal", "RAW", "raw"),
        ("ao", "SAMPLES", "samples"),
        ("ao", "SAMPLING", "sampling"),
        ("ao", "MAX_DISTANCE", "max_distance"),
        ("path", "MAX_DEPTH", "max_depth"),
        ("path", "RR_DEPTH", "rr_depth"),
        ("path", "MIN_DEPTH", "min_depth"),
        ("randomwalk", "MAX_DEPTH", "max_depth"),
        ("irradiance_cache", "_A", "a"),
        ("irradiance_cache", "_WEIGHT", "weight"),
        ("irradiance_cache", "_REGATHERS", "regathers"),
    ],
)
def test_kernel_offsets_are_plain_ints_from_the_declaration(module, constant, option):
    # A plain int is what Numba freezes into the kernel as a constant.
    value = getattr(INTEGRATORS[module], constant)
    assert type(value) is int
    assert value == INTEGRATORS[module].OPTIONS.offset(option)


@pytest.mark.parametrize(
    ("name", "options", "fragment"),
    [
        ("ao", {"bogus": 1}, "unknown option 'bogus' for integrator 'ao' (valid: sam"),
        ("albedo", {"raw": True}, "unknown option 'raw' for integrator 'albedo'"),
        ("ao", {"samples": 0}, "integrator 'ao': samples must be >= 1, got 0"),
        ("ao", {"samples": 2.5}, "integrator 'ao': samples must be an int, got 2.5"),
        ("ao", {"sampling": "x"}, "unknown sampling 'x' (use uniform, cosine, strat"),
        ("ao", {"sampling": 1}, "sampling must be one of uniform, cosine, stratified"),
        ("ao", {"max_distance": 0}, "max_distance must be > 0"),
        ("ao", {"max_distance": math.nan}, "max_distance must be > 0"),
        ("normal", {"raw": "yes"}, "raw must be a bool, got 'yes'"),
        ("path", {"max_depth": 0}, "max_depth must be -1 (no limit) or >= 1, got 0"),
        ("path", {"max_depth": True}, "max_depth must be an int"),
        ("path", {"rr_depth": 0}, "integrator 'path': rr_depth must be >= 1"),
        ("randomwalk", {"max_depth": -2}, "integrator 'randomwalk': max_depth must be"),
        ("irradiance_cache", {"a": 3.0}, "a must be in (0, 2], got 3.0"),
        ("irradiance_cache", {"prepass": 3}, "prepass must be a power of two"),
        ("irradiance_cache", {"weight": "nearest"}, "unknown weight 'nearest'"),
        ("irradiance_cache", {"min_px": 30}, "need min_px <= max_px, got min_px=30.0"),
        ("irradiance_cache", {"max_bounces": -1}, "max_bounces must be >= 0 (0 = all"),
    ],
)
def test_bad_options_are_one_line_errors(name, options, fragment):
    with pytest.raises(LuxelError) as info:
        resolve_options(name, options)
    message = str(info.value)
    assert fragment in message
    assert "\n" not in message


def test_values_are_converted_as_before():
    # An int for a float option, 0 / 1 for a bool (``--option raw=1``), numpy scalars.
    assert resolve_options("ao", {"max_distance": 2})[2] == 2.0
    assert resolve_options("normal", {"raw": 1})[0] == 1.0
    assert resolve_options("ao", {"samples": np.int64(4)})[0] == 4.0
    assert resolve_options("normal", {"raw": np.bool_(True)})[0] == 1.0
    assert resolve_options("path", {"max_depth": -1})[0] == NO_LIMIT


def test_requested_options_layers_scene_options_and_max_depth():
    settings = luxel.load().settings
    base = dict(settings.integrator_options) if settings.integrator == "path" else {}
    assert requested_options("path", settings) == base
    merged = requested_options("path", settings, {"rr_depth": 2}, max_depth=3)
    assert merged == {**base, "rr_depth": 2, "max_depth": 3}
    # Another integrator does not inherit the scene's options.
    assert requested_options("ao", settings, {"samples": 4}) == {"samples": 4}
    with pytest.raises(LuxelError, match="integrator 'ao' has no max_depth option"):
        requested_options("ao", settings, max_depth=3)


def test_render_reports_bad_options_before_rendering():
    scene = luxel.load()
    with pytest.raises(LuxelError, match="has no max_depth option"):
        luxel.render(scene, integrator="direct", max_depth=2, spp=1)
    with pytest.raises(LuxelError, match="integrator 'path': rr_depth must be >= 1"):
        luxel.render(scene, integrator="path", options={"rr_depth": 0}, spp=1)


def test_options_help_lists_every_option():
    text = options_help()
    for name, module in INTEGRATORS.items():
        assert f"  {name}:" in text
        for option in module.OPTIONS:
            assert f"{option.name}={option.describe_default()}" in text
            assert option.help in text
    assert "sampling=cosine" in text and "uniform | cosine | stratified" in text
    assert "max_distance=inf" in text and "gradients=true" in text
    assert options_help("albedo").endswith("(no options)")


def test_declaration_mistakes_are_caught():
    with pytest.raises(TypeError, match="twice"):
        Options(Option("a", int, 1, "x"), Option("a", int, 2, "y"), integrator="t")
    with pytest.raises(TypeError, match="unknown options"):
        Options(Option("a", int, 1, "x"), integrator="t", constraints=[ordered("a", "b")])
    with pytest.raises(TypeError):
        Choice("x", y=1)
    declared = Options(
        Option("k", int, 1, "x", check=at_least(1)),
        Option("w", Choice(lo=3, hi=7), "hi", "y"),
        integrator="t",
        length=2,
    )
    assert declared.row().tolist() == [1.0, 7.0]
    assert declared.row(w="lo", k=2).tolist() == [2.0, 3.0]
