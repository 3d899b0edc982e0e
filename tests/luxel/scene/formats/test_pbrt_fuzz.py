"""Fuzzing ``luxel.load`` on pbrt-v4 scenes: it returns a scene or raises one LuxelError,
within the sandbox's memory and time limits, on hostile scene files and the files they
name (input classes: ``luxel_fuzz.scenes``)."""

from hypothesis import given

from luxel_fuzz import check, fuzz_settings
from luxel_fuzz.scenes import pbrt_cases


@fuzz_settings(250)
@given(case=pbrt_cases())
def test_pbrt(case):
    check(case)
