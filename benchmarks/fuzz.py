"""The long fuzz run: luxel's readers on structured hostile inputs, for a given time.

Runs the strategies of the fuzz suite (``tests/luxel_fuzz``) against each reader in
turn, every input in the suite's sandbox (a child process capped at 2 GiB of address
space and a time limit per input), and prints a table of what the readers did:

* ``loaded``: returned a scene, a mesh, an image or a checkpoint;
* ``LuxelError``: refused the input with one line (``wrapped``: of those, how many
  came from a catch-all that turned another exception into the LuxelError);
* ``exception``: raised anything else (a traceback for the user);
* ``warning``: emitted a warning other than a LuxelWarning (an error under
  ``filterwarnings = error``);
* ``message``: a LuxelError of several lines or over 1000 characters;
* ``memory``: asked for more than the cap; ``timeout``: ran past the limit;
  ``crashed``: killed the process.

Each new fault (reader, outcome, exception type and the line of luxel it came from) is
shrunk by Hypothesis to a minimal input, which is saved under ``--out`` as the files
themselves plus ``reproduce.py`` and ``outcome.txt``; inputs that hit an already saved
fault are counted but not shrunk again, and timeouts and crashes (each run of which
costs the whole time limit) are saved as found. Input counts include the shrinking
runs. ``LUXEL_FUZZ_PROFILE=long`` is set, so every input class is generated, including
those the CI profile leaves out (``luxel_fuzz.known.SLOW``).

Usage::

    python benchmarks/fuzz.py --minutes 15            # all readers, time split evenly
    python benchmarks/fuzz.py --readers gltf ply --examples 2000
    python benchmarks/fuzz.py --list
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from collections import Counter
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))
os.environ["LUXEL_FUZZ_PROFILE"] = "long"  # every input class (luxel_fuzz.known.enabled)

from hypothesis import HealthCheck, Phase, given, seed, settings  # noqa: E402
from luxel_fuzz.sandbox import Case, Outcome, Sandbox  # noqa: E402
from luxel_fuzz.targets import TARGETS  # noqa: E402

COLUMNS = [
    "loaded",
    "error",
    "wrapped",
    "exception",
    "warning",
    "message",
    "memory",
    "timeout",
    "crashed",
]


class Fault(Exception):
    """Raised inside a Hypothesis run to make it shrink a new fault."""


def fuzz_reader(
    name: str,
    box: Sandbox,
    *,
    seconds: float,
    examples: int | None,
    chunk: int,
    first_seed: int,
    out: Path,
    known: dict,
    tally: Counter,
) -> None:
    """Run one reader's strategy in chunks of ``chunk`` examples until the time or the
    example budget is spent, tallying every outcome into ``tally``."""
    strategy = TARGETS[name][1]
    end = time.monotonic() + seconds
    latest: dict[tuple, tuple[Case, Outcome]] = {}
    run = 0
    while time.monotonic() < end and (examples is None or tally["inputs"] < examples):
        left = chunk if examples is None else min(chunk, examples - tally["inputs"])

        @seed(first_seed + run)
        @settings(
            max_examples=left,
            deadline=None,
            database=None,
            derandomize=False,
            suppress_health_check=list(HealthCheck),
            report_multiple_bugs=True,
            phases=[Phase.generate, Phase.target, Phase.shrink],
        )
        @given(case=strategy)
        def one(case: Case) -> None:
            result = box.run(case)
            tally["inputs"] += 1
            tally[result.outcome] += 1
            if result.outcome == "error" and result.wrapped:
                tally["wrapped"] += 1
            if result.ok:
                return
            sig = result.signature(case.reader)
            if sig in known:
                known[sig]["count"] += 1
                return
            if result.outcome in ("timeout", "crashed"):
                # Each run costs the whole time limit: saved as found, not shrunk.
                known[sig] = {
                    "count": 1,
                    "dir": str(save(out, name, len(known), case, result)),
                }
                print(
                    f"  new fault (not shrunk): {name}: {result.describe()[:160]}",
                    flush=True,
                )
                return
            latest[sig] = (case, result)  # the last failing run of a fault is its minimum
            if time.monotonic() < end + 120:  # shrink, but not forever past the budget
                raise Fault(str(sig))

        try:
            one()
        except Exception:  # Hypothesis re-raises the fault(s) it shrank
            pass
        for sig, (case, result) in latest.items():
            if sig not in known:
                known[sig] = {
                    "count": 1,
                    "dir": str(save(out, name, len(known), case, result)),
                }
                print(
                    f"  new fault: {name}: {result.describe().splitlines()[0][:160]}",
                    flush=True,
                )
        latest.clear()
        run += 1


def save(out: Path, name: str, index: int, case: Case, result: Outcome) -> Path:
    folder = out / f"{index:03d}-{name}-{result.outcome}"
    folder.mkdir(parents=True, exist_ok=True)
    case.write(folder)
    (folder / "reproduce.py").write_text(case.snippet())
    (folder / "outcome.txt").write_text(result.describe() + "\n")
    return folder


def table(tallies: dict[str, Counter], seconds: dict[str, float]) -> str:
    head = f"{'reader':<12}{'inputs':>8}{'s':>7}" + "".join(f"{c:>10}" for c in COLUMNS)
    lines = [head, "-" * len(head)]
    total: Counter = Counter()
    for name, t in tallies.items():
        total.update(t)
        lines.append(
            f"{name:<12}{t['inputs']:>8}{seconds[name]:>7.0f}"
            + "".join(f"{t[c]:>10}" for c in COLUMNS)
        )
    lines.append("-" * len(head))
    lines.append(
        f"{'total':<12}{total['inputs']:>8}{sum(seconds.values()):>7.0f}"
        + "".join(f"{total[c]:>10}" for c in COLUMNS)
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description="Fuzz luxel's scene, mesh, image and checkpoint readers with "
        "structured hostile inputs in a memory- and time-capped child process, and "
        "tabulate the outcomes (see the module docstring for the columns)."
    )
    parser.add_argument(
        "--minutes",
        type=float,
        default=10.0,
        help="total time, split evenly between the readers (default 10)",
    )
    parser.add_argument(
        "--examples",
        type=int,
        default=None,
        help="stop each reader after this many inputs instead of by time",
    )
    parser.add_argument(
        "--readers",
        nargs="+",
        choices=sorted(TARGETS),
        default=None,
        metavar="NAME",
        help="readers to fuzz (default: all; --list)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("out/fuzz"),
        help="folder for the minimal reproducers (default out/fuzz)",
    )
    parser.add_argument("--seed", type=int, default=0, help="first Hypothesis seed")
    parser.add_argument(
        "--chunk", type=int, default=500, help="examples per Hypothesis run (default 500)"
    )
    parser.add_argument(
        "--time-limit",
        type=float,
        default=10.0,
        help="seconds one input may take (default 10)",
    )
    parser.add_argument(
        "--memory",
        type=float,
        default=2.0,
        help="the child's address-space cap in GiB (default 2)",
    )
    parser.add_argument(
        "--json",
        type=Path,
        default=None,
        help="also write the tallies and faults as JSON here",
    )
    parser.add_argument("--list", action="store_true", help="list the readers and exit")
    args = parser.parse_args(argv)
    if args.list:
        for name, (what, _) in TARGETS.items():
            print(f"{name:<12}{what}")
        return 0
    names = args.readers or list(TARGETS)
    per_reader = args.minutes * 60.0 / len(names)
    box = Sandbox(memory=int(args.memory * (1 << 30)), seconds=args.time_limit)
    tallies: dict[str, Counter] = {}
    seconds: dict[str, float] = {}
    known: dict = {}
    try:
        for i, name in enumerate(names):
            print(f"{name}: {TARGETS[name][0]}", flush=True)
            tallies[name] = Counter()
            start = time.monotonic()
            fuzz_reader(
                name,
                box,
                seconds=per_reader if args.examples is None else 1e9,
                examples=args.examples,
                chunk=args.chunk,
                first_seed=args.seed * 1000 + 100 * i,
                out=args.out,
                known=known,
                tally=tallies[name],
            )
            seconds[name] = time.monotonic() - start
    finally:
        box.close()
    print()
    print(table(tallies, seconds))
    print()
    print(f"{len(known)} distinct faults (reader, outcome, exception, line):")
    for sig, info in known.items():
        print(f"  {info['count']:>6}  {' | '.join(sig)}  -> {info['dir']}")
    if args.json:
        args.json.write_text(
            json.dumps(
                {
                    "tallies": {n: dict(t) for n, t in tallies.items()},
                    "seconds": seconds,
                    "faults": [{"signature": list(s), **i} for s, i in known.items()],
                },
                indent=2,
            )
        )
    return 1 if known else 0


if __name__ == "__main__":
    raise SystemExit(main())
