"""How often the 95 % intervals hold the truth, on synthetic samples shaped like ours.

    python -m analysis.docs --record coverage   # measure and store (about a minute)

Per-run counts are over-dispersed (negative binomial with mean mu and shape k); per-run
efficiencies lie just below 1 with a long left tail (1 minus a gamma deficit with mean d
and shape a; ours at density 20 has a coefficient of variation near 0.8, between shapes 1
and 2). Each case draws :data:`REPS` samples of n runs from a seeded generator and counts
the share whose interval (:func:`ripna_events.model.metrics.estimate`) holds the true
mean; a sample without an interval counts as a miss. tests/test_metrics.py asserts the
bounds the docs state on the same functions and seeds.

>>> coverage(np.array([[1.0, 2.0, 3.0], [5.0, 5.0, 5.0]]), 2.0, "log-t")
0.5
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from typing import Any

import numpy as np

from ripna_events.model.metrics import estimate

__all__ = ["COUNTS", "EFFICIENCIES", "REPS", "SEEDS", "count_coverages", "coverage",
           "efficiency_coverages", "study"]

COUNTS = [(mu, k) for mu in (1.0, 2.0, 5.0, 10.0, 25.0) for k in (1.0, 3.0, 10.0)]
"""(mean, shape) of each negative-binomial count case."""
EFFICIENCIES = [(d, a) for d in (0.005, 0.02, 0.05) for a in (1.0, 2.0)]
"""(mean deficit, gamma shape) of each efficiency case."""
REPS = 4000
SEEDS = {"counts": {20: 20, 5: 5, 3: 3}, "efficiencies": {20: 21, 5: 6, 3: 4},
         "heavy": {20: 22, 5: 23}}
"""The generator's seed of each study and run count n (the tests use the same)."""
HEAVY = (0.5,)  # gamma shape of a tail heavier than ours


def coverage(sample: np.ndarray, truth: float, method: str) -> float:
    """Return the share of rows of ``sample`` whose interval holds ``truth``.

    A row without an interval counts as a miss.
    """
    hits = 0
    for row in sample:
        est = estimate(row.tolist(), method)
        hits += est.low is not None and est.high is not None and est.low <= truth <= est.high
    return hits / len(sample)


def count_coverages(n: int, seed: int) -> list[float]:
    """Coverage of log-t on negative-binomial counts (every case of COUNTS) at n runs."""
    rng = np.random.default_rng(seed)
    return [coverage(rng.negative_binomial(k, k / (k + mu), size=(REPS, n)).astype(float),
                     mu, "log-t") for mu, k in COUNTS]


def efficiency_coverages(n: int, seed: int, shapes: Sequence[float] | None = None,
                         ) -> list[float]:
    """Coverage of logit-t on efficiencies 1 - gamma (every case of EFFICIENCIES) at n runs."""
    rng = np.random.default_rng(seed)
    cases = EFFICIENCIES if shapes is None else [(d, a) for d, _ in EFFICIENCIES[::2]
                                                 for a in shapes]
    return [coverage(np.clip(1.0 - rng.gamma(a, d / a, size=(REPS, n)), 0.0, 1.0), 1.0 - d,
                     "logit-t") for d, a in cases]


def study() -> dict[str, Any]:
    """Measure every coverage the docs quote: counts, efficiencies, a heavier tail."""
    return {
        "reps": REPS, "counts_cases": COUNTS, "efficiency_cases": EFFICIENCIES,
        "heavy_shapes": list(HEAVY), "seeds": {k: {str(n): s for n, s in v.items()}
                                               for k, v in SEEDS.items()},
        "counts": {str(n): count_coverages(n, s) for n, s in SEEDS["counts"].items()},
        "efficiencies": {str(n): efficiency_coverages(n, s)
                         for n, s in SEEDS["efficiencies"].items()},
        "heavy": {str(n): efficiency_coverages(n, s, shapes=list(HEAVY))
                  for n, s in SEEDS["heavy"].items()},
    }


def _range(values: Sequence[float]) -> str:
    return f"{100 * min(values):.1f}-{100 * max(values):.1f} %"


def table(doc: dict[str, Any]) -> str:
    """Render the coverage table and the heavier tail's sentence from a stored study."""
    rows = [f"| {n} | {_range(doc['counts'][n])} | {_range(doc['efficiencies'][n])} |"
            for n in sorted(doc["counts"], key=int, reverse=True)]
    heavy = doc["heavy"]
    least = min(doc["counts"]["3"])
    where = doc["counts_cases"][doc["counts"]["3"].index(least)]
    return "\n".join([
        "| n | counts (`log-t`) | efficiencies (`logit-t`) |", "|---|---|---|", *rows, "",
        textwrap.fill(
        f"A tail heavier than ours (gamma shape {doc['heavy_shapes'][0]:g}) is covered "
        f"{_range(heavy['20'])} at n = 20 and {_range(heavy['5'])} at n = 5. At n = 3 the "
        f"least covered count case is a mean of {where[0]:g} (shape {where[1]:g}), at "
        f"{100 * least:.1f} %: with so few runs, all of them are often 0.", 90)])
