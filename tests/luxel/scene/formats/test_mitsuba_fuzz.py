"""Fuzzing ``luxel.load`` on Mitsuba 3 XML scenes: it returns a scene or raises one
LuxelError, within the sandbox's memory and time limits, on hostile scene files and the
files they name (input classes: ``luxel_fuzz.scenes``)."""

import pytest
from hypothesis import given
from luxel_fuzz import check, check_known, fuzz_settings, known_cases
from luxel_fuzz.scenes import mitsuba_cases


@fuzz_settings(250)
@given(case=mitsuba_cases())
def test_mitsuba(case):
    check(case)


@pytest.mark.parametrize("case", known_cases("mitsuba"))
def test_found_faults_stay_fixed(case):
    check_known(case)
