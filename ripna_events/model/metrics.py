"""Run metrics (docs/model.md, 'Metrics'), the same code for every engine and law.

Near misses are *incidents*: maximal intervals during which a pair's separation is below
``near_miss`` miles, counted when they overlap the measurement window. Efficiency is the
mean of t_ideal / t_actual over the flights that arrive inside the window. With
``ideal_time = "capture"`` (default) t_ideal = (|D - start| - capture) / V, the time a
straight flight needs to reach the capture circle, so an undisturbed flight scores
exactly 1; ``"centre"`` uses the literal |D - start| / V (see docs/model.md).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = [
    "METHODS", "METRIC_METHODS", "MIN_RUNS", "PAIRED", "Estimate", "FlightRecord", "Incident",
    "Metrics", "estimate", "ideal_time", "method_of", "summarize", "t_quantile",
]


@dataclass(frozen=True, slots=True)
class Incident:
    """One near-miss incident of the pair (a, b): [start, end] in s, closest approach.

    ``spawn_born``: it began at the spawn of one of the two; ``censored``: still open when
    the run stopped (``end`` is then the stop time).
    """

    a: int
    b: int
    start: float
    end: float
    min_separation: float
    t_min: float
    spawn_born: bool
    censored: bool


@dataclass(frozen=True, slots=True)
class FlightRecord:
    """One flight's record.

    Its id, spawn time (s), start and destination (mi), speed (mi/s), the ideal time (s)
    and the arrival time (s, None if still airborne at the end).
    """

    ident: int
    spawn_time: float
    x: float
    y: float
    dest_x: float
    dest_y: float
    speed: float
    t_ideal: float
    arrival: float | None

    @property
    def efficiency(self) -> float | None:
        """t_ideal / t_actual, or None for a flight that did not arrive."""
        if self.arrival is None:
            return None
        return self.t_ideal / (self.arrival - self.spawn_time)


def ideal_time(distance: float, speed: float, capture: float, mode: str) -> float:
    """t_ideal in s for a flight of straight-line ``distance`` mi at ``speed`` mi/s."""
    reach = distance - capture if mode == "capture" else distance
    return reach / speed


@dataclass(frozen=True, slots=True)
class Metrics:
    """The per-run metrics of docs/model.md, 'Metrics' (window-restricted). Units: s, mi."""

    near_misses: int
    near_misses_spawn_born: int
    distinct_pairs: int
    pair_seconds: float
    min_separation: float | None  # None: no pair came within sensor range in the window
    efficiency: float | None  # None: no flight arrived inside the window
    efficiency_median: float | None
    flights_counted: int
    airborne_at_end: int
    overdue_at_end: int  # airborne at the end and flying for over twice their t_ideal
    spawned: int

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return asdict(self)


def summarize(incidents: Sequence[Incident], flights: Sequence[FlightRecord],
              window_start: float, window_end: float,
              min_separation: float | None) -> Metrics:
    """Compute :class:`Metrics` from the incidents and flights of one run."""
    counted = [i for i in incidents if i.start < window_end and i.end > window_start]
    pair_seconds = sum(min(i.end, window_end) - max(i.start, window_start) for i in counted)
    effs = [f.efficiency for f in flights
            if f.arrival is not None and window_start <= f.arrival <= window_end]
    values = [e for e in effs if e is not None]
    airborne = [f for f in flights if f.arrival is None]
    overdue = sum(1 for f in airborne if window_end - f.spawn_time > 2.0 * f.t_ideal)
    return Metrics(
        near_misses=len(counted),
        near_misses_spawn_born=sum(1 for i in counted if i.spawn_born),
        distinct_pairs=len({(i.a, i.b) for i in counted}),
        pair_seconds=pair_seconds,
        min_separation=min_separation,
        efficiency=float(np.mean(values)) if values else None,
        # statistics.median, not np.median: the same float (the middle value, or the
        # mean of the two middle ones), without loading numpy.ma (about 1.3 MB)
        efficiency_median=float(statistics.median(values)) if values else None,
        flights_counted=len(values),
        airborne_at_end=len(airborne),
        overdue_at_end=overdue,
        spawned=len(flights),
    )


MIN_RUNS = 3
"""Fewest values that get an interval: at two, t(1) = 12.7 makes any interval span orders
of magnitude (docs/model.md, 'Intervals')."""

METHODS = ("log-t", "logit-t", "t", "atanh-t")
"""The interval methods of :func:`estimate` and the range each keeps to.

``log-t``: a quantity >= 0 (a count, seconds, miles), the Student-t interval of log(mean)
(delta method: standard error s / (mean sqrt(n))), so [mean / f, mean * f] with
f = exp(t s / (mean sqrt(n))). ``logit-t``: a fraction in [0, 1] (an efficiency), the
Student-t interval of logit(mean) with standard error s / (mean (1 - mean) sqrt(n)).
``t``: a difference of two quantities >= 0 (any sign), the plain Student-t interval.
``atanh-t``: a difference of two fractions, in [-1, 1], the Student-t interval of
atanh(mean) with standard error s / ((1 - mean^2) sqrt(n)). See docs/model.md,
'Intervals'.
"""

PAIRED = {"log-t": "t", "logit-t": "atanh-t"}
"""The method of a per-seed difference, by the method of the quantity."""

METRIC_METHODS = {
    "near_misses": "log-t", "near_misses_spawn_born": "log-t", "distinct_pairs": "log-t",
    "pair_seconds": "log-t", "min_separation": "log-t", "efficiency": "logit-t",
    "efficiency_median": "logit-t", "flights_counted": "log-t", "airborne_at_end": "log-t",
    "overdue_at_end": "log-t", "spawned": "log-t", "events": "log-t",
    "stale_events": "log-t", "wall_s": "log-t", "cpu_s": "log-t",
}
"""The interval method of each per-run metric (and run field) by name."""


def method_of(metric: str, paired: bool = False) -> str:
    """Return the interval method of ``metric`` (of its per-seed difference if ``paired``).

    >>> method_of("near_misses"), method_of("efficiency", paired=True)
    ('log-t', 'atanh-t')
    """
    try:
        method = METRIC_METHODS[metric]
    except KeyError:
        raise KeyError(f"no interval method for metric {metric!r}; known: "
                       f"{', '.join(METRIC_METHODS)}") from None
    return PAIRED[method] if paired else method


@dataclass(frozen=True, slots=True)
class Estimate:
    """Mean of a metric over runs with its 95 % confidence interval (:func:`estimate`).

    ``method`` names how the interval was made (:data:`METHODS`); ``note`` says why there
    is none when ``low`` and ``high`` are None (too few runs, no spread, ...).
    """

    mean: float | None
    low: float | None
    high: float | None
    n: int
    method: str = "t"
    note: str | None = None

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return asdict(self)

    def scaled(self, k: float) -> Estimate:
        """Return the estimate of ``k`` times the quantity (k > 0), e.g. 100 for percent."""
        def times(v: float | None) -> float | None:
            return None if v is None else v * k
        return Estimate(times(self.mean), times(self.low), times(self.high), self.n,
                        self.method, self.note)


# two-sided 97.5 % quantiles of Student's t for 1..30 degrees of freedom
_T975 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201,
         2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074,
         2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042)


def t_quantile(dof: int) -> float:
    """Return the 0.975 quantile of Student's t with ``dof`` degrees of freedom."""
    if dof <= len(_T975):
        return _T975[dof - 1]
    # Cornish-Fisher expansion about the normal quantile; < 1e-3 off for dof > 30
    z = 1.959964
    return z + (z**3 + z) / (4 * dof) + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * dof**2)


_SLACK = 1e-9  # a value this far outside its range is rounding (an efficiency of 1 + 2e-16)

# each method: its range (low, high) and the transform g with its derivative and inverse
_RANGE = {"log-t": (0.0, math.inf), "logit-t": (0.0, 1.0), "t": (-math.inf, math.inf),
          "atanh-t": (-1.0, 1.0)}


def _transformed(method: str, mean: float, half: float) -> tuple[float, float]:
    """Return the interval g^-1(g(mean) -+ g'(mean) half) of ``method``."""
    if method == "t":
        return mean - half, mean + half
    if method == "log-t":
        f = math.exp(half / mean)
        return mean / f, mean * f
    if method == "logit-t":
        z = math.log(mean / (1.0 - mean))
        h = half / (mean * (1.0 - mean))
        return 1.0 / (1.0 + math.exp(-(z - h))), 1.0 / (1.0 + math.exp(-(z + h)))
    z = math.atanh(mean)
    h = half / (1.0 - mean * mean)
    return math.tanh(z - h), math.tanh(z + h)


def estimate(values: Iterable[float | None], method: str) -> Estimate:
    """Mean and 95 % interval of the finite non-None values by ``method`` (:data:`METHODS`).

    The interval is Student's t (:func:`t_quantile`, n - 1 degrees of freedom) on the
    method's transform of the mean, so that it never leaves the method's range: >= 0 for
    ``log-t``, [0, 1] for ``logit-t``, [-1, 1] for ``atanh-t``; ``t`` is unbounded. There
    is no interval (``low`` and ``high`` None, ``note`` says why) with fewer than
    :data:`MIN_RUNS` values, when every value is the same, or when the mean is at an end
    of the range. A ``logit-t`` sample with a value above 1 (efficiency under
    ``ideal_time = "centre"``) is estimated by ``log-t`` instead, and says so in
    ``method``. Closed form, no resampling: the same values give the same floats.

    >>> e = estimate([1.0, 2.0, 3.0, None], "log-t")
    >>> e.mean, e.n, round(e.low, 4), round(e.high, 4)  # 2 / f, 2 * f, f = exp(2.4843 / 2)
    (2.0, 3, 0.5775, 6.9262)
    >>> estimate([0.9, 0.95, 0.99], "logit-t").high < 1.0
    True
    >>> estimate([5.0, 6.0], "log-t").note
    'n < 3: too few runs for an interval'
    """
    if method not in _RANGE:
        raise ValueError(f"unknown interval method {method!r}; known: {', '.join(METHODS)}")
    xs = [float(v) for v in values if v is not None and math.isfinite(v)]
    n = len(xs)
    lo_end, hi_end = _RANGE[method]
    if method == "logit-t" and any(x > 1.0 + _SLACK for x in xs):
        method, (lo_end, hi_end) = "log-t", _RANGE["log-t"]
    if any(not lo_end - _SLACK <= x <= hi_end + _SLACK for x in xs):
        raise ValueError(f"{method} interval: values must lie in [{lo_end:g}, {hi_end:g}]")
    if n == 0:
        return Estimate(None, None, None, 0, method, "no run has a value")
    raw = sum(xs) / n
    mean = min(max(raw, lo_end), hi_end)  # inside the range, as the values are, but rounding
    if n < MIN_RUNS:
        return Estimate(mean, None, None, n, method,
                        f"n < {MIN_RUNS}: too few runs for an interval")
    var = sum((x - raw) ** 2 for x in xs) / (n - 1)
    if var == 0.0:
        return Estimate(mean, None, None, n, method, "no spread: every run gave this value")
    if mean in (lo_end, hi_end):
        return Estimate(mean, None, None, n, method, "the mean is at an end of the range")
    half = t_quantile(n - 1) * math.sqrt(var / n)
    low, high = _transformed(method, mean, half)
    return Estimate(mean, max(low, lo_end), min(high, hi_end), n, method)
