"""The fuzz suite's strategies and sandbox (importable through pytest's ``pythonpath``).

Every fuzz test draws a :class:`~luxel_fuzz.sandbox.Case` (a folder of generated,
structured hostile files) and calls :func:`check`, which runs the reader on it in a
child process capped at :data:`~luxel_fuzz.sandbox.MEMORY_LIMIT` bytes of address space
and :data:`~luxel_fuzz.sandbox.TIME_LIMIT` seconds, and fails unless the reader either
returned or raised a one-line :class:`luxel.errors.LuxelError`.

Modules: :mod:`~luxel_fuzz.sandbox` (the child process), :mod:`~luxel_fuzz.common`
(numbers, mutations, file references), :mod:`~luxel_fuzz.meshes`,
:mod:`~luxel_fuzz.images`, :mod:`~luxel_fuzz.checkpoints`, :mod:`~luxel_fuzz.scenes`.

Profiles: the default (``LUXEL_FUZZ_PROFILE`` unset or ``ci``) runs each test's own
small ``max_examples``, so the suite costs about a minute; ``LUXEL_FUZZ_PROFILE=long``
runs ``LUXEL_FUZZ_EXAMPLES`` (default 2000) examples per test. ``benchmarks/fuzz.py``
runs the same strategies for a given time and tabulates the outcomes.
"""

from __future__ import annotations

import os

from hypothesis import HealthCheck, settings

from luxel_fuzz.known import FOUND, KNOWN, known
from luxel_fuzz.sandbox import Case, Outcome, Sandbox, sandbox

__all__ = ["PROFILE", "check", "check_known", "fuzz_settings", "known_cases"]

PROFILE = os.environ.get("LUXEL_FUZZ_PROFILE", "ci")
_HEALTH = [
    HealthCheck.too_slow,
    HealthCheck.data_too_large,
    HealthCheck.large_base_example,
    HealthCheck.filter_too_much,
]
settings.register_profile(
    "luxel-fuzz-ci", deadline=None, suppress_health_check=_HEALTH, print_blob=True
)
settings.register_profile(
    "luxel-fuzz-long",
    deadline=None,
    suppress_health_check=_HEALTH,
    print_blob=True,
    max_examples=int(os.environ.get("LUXEL_FUZZ_EXAMPLES", "2000")),
)


def fuzz_settings(max_examples: int) -> settings:
    """Settings for one fuzz test: ``max_examples`` in CI, the long profile's count
    when ``LUXEL_FUZZ_PROFILE=long``."""
    if PROFILE == "long":
        return settings(settings.get_profile("luxel-fuzz-long"))
    return settings(settings.get_profile("luxel-fuzz-ci"), max_examples=max_examples)


def check(case: Case) -> Outcome:
    """Run ``case`` in the sandbox; fail unless the reader loaded it, raised a one-line
    LuxelError, or hit a fault listed in :data:`luxel_fuzz.known.KNOWN`."""
    out = sandbox().run(case)
    assert out.ok or known(case, out) is not None, (
        f"{case.reader} reader on {case.entry} ({case.label}): {out.describe()}\n"
        f"reproduce with:\n{case.snippet()}"
    )
    return out


_KNOWN_SANDBOX: Sandbox | None = None
#: Seconds a known fault's reproducer may take: each is a few kilobytes, and the ones
#: that hang fail sooner so.
KNOWN_TIME_LIMIT = 3.0


def known_cases(*labels: str) -> list:
    """The reproducers of the faults found in input classes ``labels``, as pytest
    parameters: those fixed (:data:`luxel_fuzz.known.FOUND`) plain, so that they stay
    fixed; those pending (:data:`luxel_fuzz.known.KNOWN`) marked ``xfail(strict=True)``,
    failing as XPASS once fixed."""
    import pytest

    params = []
    for entries, pending in ((FOUND, False), (KNOWN, True)):
        for entry in entries:
            if not set(entry.labels) & set(labels):
                continue
            for i, case in enumerate(entry.cases):
                name = f"{case.label}-{entry.outcome}-{entry.type or 'none'}-{i}"
                marks = (
                    [pytest.mark.xfail(strict=True, reason=entry.reason)]
                    if pending
                    else []
                )
                params.append(pytest.param(case, id=name, marks=marks))
    return params


def check_known(case: Case) -> Outcome:
    """:func:`check` for a known fault's reproducer, in a sandbox with a short time
    limit (:data:`KNOWN_TIME_LIMIT`, or the entry's own ``seconds``), which no known
    fault may pass."""
    global _KNOWN_SANDBOX
    if _KNOWN_SANDBOX is None:
        import atexit

        _KNOWN_SANDBOX = Sandbox(seconds=KNOWN_TIME_LIMIT)
        atexit.register(_KNOWN_SANDBOX.close)
    # An entry whose fixed reader takes longer by right (a large image) says so.
    own = [e.seconds for e in (*FOUND, *KNOWN) if any(c is case for c in e.cases)]
    seconds = next((s for s in own if s), None)
    out = _KNOWN_SANDBOX.run(case, seconds=seconds)
    assert out.ok, f"{case.reader} reader on {case.entry}: {out.describe()}"
    return out
