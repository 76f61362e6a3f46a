"""Cost of the geometry layer: pair crossings, closest approach and conflict onset.

For a fixed, seeded set of random encounters of each pair type (line-line, arc-line,
arc-arc) the script times ``crossings`` at the near-miss and sensor radii,
``min_separation`` and ``first_conflict`` over intervals of up to 60 s, and prints the
median over a few repeats of the mean cost per call in microseconds. Arcs turn at
0.5-5 deg/s, as the Dubins and RIPNA turns of the simulator do; start positions lie in
a 20-mile square, so that many pairs come within the radii (the share is printed).

Usage::

    python benchmarks/bench_crossings.py              # 400 encounters per type, 5 repeats
    python benchmarks/bench_crossings.py --n 2000 --repeats 7 --seed 3

This is a script, not a test: timings depend on the machine.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable, Sequence

import numpy as np

from ripna_events.geometry import (
    Segment,
    crossings,
    first_conflict,
    min_separation,
    segment_from_state,
)

MPH = 1.0 / 3600.0  # mi/s
OMEGA_MAX = math.radians(5.0)  # rad/s
NEAR_MISS, R_SEN, R_DES = 5.0, 10.0, 6.0  # mi

Encounter = tuple[Segment, Segment, float, float]  # a, b, t_lo, t_hi


def _segment(rng: np.random.Generator, arc: bool) -> Segment:
    t0 = float(rng.uniform(-30.0, 30.0))
    x, y = (float(c) for c in rng.uniform(-10.0, 10.0, 2))
    psi = float(rng.uniform(-math.pi, math.pi))
    v = float(rng.uniform(400.0, 600.0)) * MPH
    u = float(rng.uniform(0.1, 1.0) * OMEGA_MAX * rng.choice([-1.0, 1.0])) if arc else 0.0
    return segment_from_state(t0, x, y, psi, v, u)


def encounters(rng: np.random.Generator, n: int, arcs: int) -> list[Encounter]:
    """Draw ``n`` random pairs with ``arcs`` (0, 1 or 2) of the two segments turning."""
    out = []
    for _ in range(n):
        a = _segment(rng, arcs >= 1)
        b = _segment(rng, arcs >= 2)
        t_lo = float(rng.uniform(-10.0, 10.0))
        out.append((a, b, t_lo, t_lo + float(rng.uniform(1.0, 60.0))))
    return out


def per_call_us(fn: Callable[[Encounter], object], encs: Sequence[Encounter],
                repeats: int) -> float:
    """Median over ``repeats`` of the mean wall time per call, in microseconds."""
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        for e in encs:
            fn(e)
        runs.append((time.perf_counter() - start) / len(encs) * 1e6)
    return statistics.median(runs)


OPERATIONS: dict[str, Callable[[Encounter], object]] = {
    "crossings r=5": lambda e: crossings(e[0], e[1], NEAR_MISS, e[2], e[3]),
    "crossings r=10": lambda e: crossings(e[0], e[1], R_SEN, e[2], e[3]),
    "min_separation": lambda e: min_separation(e[0], e[1], e[2], e[3]),
    "first_conflict": lambda e: first_conflict(e[0], e[1], R_DES, e[2], e[3]),
}
PAIRS = {"line-line": 0, "arc-line": 1, "arc-arc": 2}


def main(argv: Sequence[str] | None = None) -> int:
    """Time the crossing searches and print one line per pair type."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=400, help="encounters per pair type")
    ap.add_argument("--repeats", type=int, default=5, help="timed repeats (median reported)")
    ap.add_argument("--seed", type=int, default=20240611, help="seed of the encounters")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    sets = {name: encounters(rng, args.n, arcs) for name, arcs in PAIRS.items()}
    for encs in sets.values():  # warm up
        for fn in OPERATIONS.values():
            for e in encs[:20]:
                fn(e)
    print(f"microseconds per call: median of {args.repeats} repeats, {args.n} encounters "
          f"per pair type, seed {args.seed}")
    width = max(len(k) for k in OPERATIONS)
    print(f"{'':<{width}}" + "".join(f"{name:>12}" for name in PAIRS))
    for op, fn in OPERATIONS.items():
        cells = [per_call_us(fn, sets[name], args.repeats) for name in PAIRS]
        print(f"{op:<{width}}" + "".join(f"{c:>12.1f}" for c in cells))
    for radius in (NEAR_MISS, R_SEN):
        hits = {name: sum(1 for e in encs if crossings(e[0], e[1], radius, e[2], e[3]))
                for name, encs in sets.items()}
        print(f"pairs with a crossing at r={radius:g}: "
              + ", ".join(f"{name} {hits[name]}/{args.n}" for name in PAIRS))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
