"""Fuzzing ``luxel.load`` on pbrt-v4 scenes: it returns a scene or raises one LuxelError,
within the sandbox's memory and time limits, on hostile scene files and the files they
name (input classes: ``luxel_fuzz.scenes``)."""

import pytest
from hypothesis import given
from luxel_fuzz import check, check_known, fuzz_settings, known_cases
from luxel_fuzz.scenes import pbrt_cases


@fuzz_settings(250)
@given(case=pbrt_cases())
def test_pbrt(case):
    check(case)


@pytest.mark.parametrize("case", known_cases("pbrt"))
def test_found_faults_stay_fixed(case):
    check_known(case)
