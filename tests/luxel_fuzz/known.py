"""Faults the fuzz suite has found in readers whose fixes are pending, and how the suite
runs meanwhile.

Each :class:`Known` entry names a fault by the reader, the outcome, the exception (or
warning) type and the luxel module it comes from, with its reproducer in
``tests/luxel/test_fuzz_known.py`` (an ``xfail(strict=True)`` test per entry, which
starts failing, as XPASS, the day the fault is fixed: then delete the entry and the
test). While an entry is here, :func:`luxel_fuzz.check` counts an input that hits it
as known instead of failing, so the fuzz tests keep running every other input class;
``benchmarks/fuzz.py`` reports them all.

:data:`SLOW` lists input classes whose known fault costs the whole time limit per
input (a hang): the CI profile does not generate them, the long run does.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from luxel_fuzz.sandbox import Case, Outcome

__all__ = ["KNOWN", "SLOW", "Known", "enabled", "known"]


@dataclass(frozen=True)
class Known:
    reader: str
    outcome: str
    #: Exception or warning type ("" for timeouts and crashes).
    type: str
    #: The module of luxel it comes from, as the worker reports it (``where``).
    module: str
    #: What is wrong, for the test's report.
    reason: str

    def matches(self, case: Case, out: Outcome) -> bool:
        return (
            case.reader == self.reader
            and out.outcome == self.outcome
            and (out.type or out.wrapped or "") == self.type
            and out.where.startswith(self.module)
        )


#: Faults found in readers owned elsewhere, reported, not yet fixed.
KNOWN: list[Known] = []

#: Input classes that hang a reader for the whole time limit (see the module docstring).
SLOW: set[str] = set()


def enabled(input_class: str) -> bool:
    """Whether strategies generate ``input_class``: always in the long profile."""
    if os.environ.get("LUXEL_FUZZ_PROFILE") == "long" or os.environ.get("LUXEL_FUZZ_ALL"):
        return True
    return input_class not in SLOW


def known(case: Case, out: Outcome) -> Known | None:
    return next((k for k in KNOWN if k.matches(case, out)), None)
