"""Fuzzing ``load_checkpoint``: it returns a checkpoint or raises one LuxelError, within
the sandbox's memory and time limits, on hostile ``.npz`` files (input classes:
``luxel_fuzz.checkpoints``)."""

import pytest
from hypothesis import given
from luxel_fuzz import check, check_known, fuzz_settings, known_cases
from luxel_fuzz.checkpoints import checkpoint_cases


@fuzz_settings(300)
@given(case=checkpoint_cases())
def test_checkpoint(case):
    check(case)


@pytest.mark.parametrize("case", known_cases("checkpoint"))
def test_found_faults_stay_fixed(case):
    check_known(case)
