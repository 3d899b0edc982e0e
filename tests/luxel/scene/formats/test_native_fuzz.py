"""Fuzzing ``luxel.load`` on luxel's TOML scenes: it returns a scene or raises one
LuxelError, within the sandbox's memory and time limits, on hostile scene files and the
files they name (input classes: ``luxel_fuzz.scenes``)."""

import pytest
from hypothesis import given
from luxel_fuzz import check, check_known, fuzz_settings, known_cases
from luxel_fuzz.scenes import toml_cases


@fuzz_settings(250)
@given(case=toml_cases())
def test_toml_scene(case):
    check(case)


@pytest.mark.parametrize("case", known_cases("toml"))
def test_found_faults_stay_fixed(case):
    check_known(case)
