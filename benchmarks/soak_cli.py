"""Soak test of the command line: many fuzzed calls, with I/O faults and extreme values.

Each call is drawn by ``tests/test_cli_inputs.py``'s ``fuzzed_calls`` strategy (a
generated command line or one with values at the accepted ends of the ranges, and a
fault: a full or closed stdout, ``--out`` on a full device or below a regular file,
``--replay`` below a regular file) and run in this process by ``main([...])``, as that
test does. A call fails when it prints a traceback, ends with an exit code or output
other than the allowed ones, or takes longer than 10 s.

Usage (the test extra provides hypothesis)::

    python benchmarks/soak_cli.py                          # 10,000 calls
    python benchmarks/soak_cli.py --calls 500 --out soak.json

It prints the calls, failures, calls over the bound, the exit codes, the faults and the
slowest calls, and with ``--out`` writes them as JSON. Exit code 1 when any call failed.
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import seed as seeded

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # the strategies live with the tests
    sys.path.insert(0, str(ROOT))

from ripna_events.app.faults import guarded, writing  # noqa: E402
from tests.test_cli_inputs import CALL_BOUND_S, check_call, fuzzed_calls  # noqa: E402


def soak(calls: int, seed: int) -> dict[str, Any]:
    """Run ``calls`` fuzzed calls drawn from ``seed``; return the tally."""
    codes: Counter[str] = Counter()
    faults: Counter[str] = Counter()
    failures: list[dict[str, Any]] = []
    slowest: list[tuple[float, list[str], str]] = []
    over = 0
    count = 0

    @seeded(seed)
    @settings(max_examples=calls, deadline=None, database=None,
              suppress_health_check=list(HealthCheck))
    @given(fuzzed_calls())
    def one(call: tuple[list[str], str]) -> None:
        nonlocal over, count
        argv, fault = call
        count += 1
        faults[fault] += 1
        t0 = time.perf_counter()
        try:
            code, _ = check_call(argv, fault)
        except AssertionError as exc:  # a traceback, a wrong code or a wrong output
            if len(failures) < 20:
                failures.append({"argv": argv, "fault": fault, "error": str(exc)[:500]})
            else:
                failures.append({})
            return
        seconds = time.perf_counter() - t0
        codes[str(code)] += 1
        over += seconds > CALL_BOUND_S
        slowest.append((seconds, argv, fault))
        slowest.sort(key=lambda s: -s[0])
        del slowest[5:]

    t0 = time.perf_counter()
    cpu0 = time.process_time()
    one()
    return {"calls": count, "failures": len(failures),
            "failed_examples": [f for f in failures if f], "over_bound": over,
            "bound_s": CALL_BOUND_S, "exit_codes": dict(sorted(codes.items())),
            "faults": dict(sorted(faults.items())),
            "slowest": [{"seconds": round(s, 3), "argv": a, "fault": f}
                        for s, a, f in slowest],
            "wall_s": round(time.perf_counter() - t0, 1),
            "cpu_s": round(time.process_time() - cpu0, 1), "seed": seed,
            "python": platform.python_version()}


def _main(argv: list[str] | None) -> int:
    ap = argparse.ArgumentParser(prog="python benchmarks/soak_cli.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=10_000, help="fuzzed calls (default 10000)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    ap.add_argument("--out", default=None, help="also write the tally to this JSON file")
    ns = ap.parse_args(argv)
    tally = soak(ns.calls, ns.seed)
    text = json.dumps(tally, indent=1)
    print(text)
    if ns.out:
        with writing(ns.out):
            Path(ns.out).write_text(text + "\n", encoding="utf-8")
    return 1 if tally["failures"] or tally["over_bound"] else 0


def main(argv: list[str] | None = None) -> int:
    """Run the soak; returns 1 when a call failed or took longer than the bound."""
    return guarded("soak_cli", lambda: _main(argv))


if __name__ == "__main__":
    sys.exit(main())
