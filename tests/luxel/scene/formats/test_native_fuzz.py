"""Fuzzing ``luxel.load`` on luxel's TOML scenes: it returns a scene or raises one LuxelError,
within the sandbox's memory and time limits, on hostile scene files and the files they
name (input classes: ``luxel_fuzz.scenes``)."""

from hypothesis import given

from luxel_fuzz import check, fuzz_settings
from luxel_fuzz.scenes import toml_cases


@fuzz_settings(250)
@given(case=toml_cases())
def test_toml_scene(case):
    check(case)
