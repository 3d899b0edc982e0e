"""Fuzzing ``luxel.load`` on Mitsuba 3 XML scenes: it returns a scene or raises one LuxelError,
within the sandbox's memory and time limits, on hostile scene files and the files they
name (input classes: ``luxel_fuzz.scenes``)."""

from hypothesis import given

from luxel_fuzz import check, fuzz_settings
from luxel_fuzz.scenes import mitsuba_cases


@fuzz_settings(250)
@given(case=mitsuba_cases())
def test_mitsuba(case):
    check(case)
