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
    "Estimate", "FlightRecord", "Incident", "Metrics", "estimate", "ideal_time", "summarize",
    "t_quantile",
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


@dataclass(frozen=True, slots=True)
class Estimate:
    """Mean of a metric over runs with a 95 % confidence interval (Student t)."""

    mean: float | None
    low: float | None
    high: float | None
    n: int

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for JSON."""
        return asdict(self)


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


def estimate(values: Iterable[float | None]) -> Estimate:
    """Mean and 95 % interval of the non-None values (interval None with fewer than 2).

    The interval is the mean plus or minus Student's t (:func:`t_quantile`) times the
    standard error.

    >>> e = estimate([1.0, 2.0, 3.0, None])
    >>> e.mean, e.n
    (2.0, 3)
    >>> round(e.high - e.mean, 4)  # 4.303 (t, 2 degrees of freedom) x 1 / sqrt(3)
    2.4843
    >>> estimate([5.0]).low is None
    True
    """
    xs = [float(v) for v in values if v is not None and math.isfinite(v)]
    n = len(xs)
    if n == 0:
        return Estimate(None, None, None, 0)
    mean = sum(xs) / n
    if n == 1:
        return Estimate(mean, None, None, 1)
    var = sum((x - mean) ** 2 for x in xs) / (n - 1)
    half = t_quantile(n - 1) * math.sqrt(var / n)
    return Estimate(mean, mean - half, mean + half, n)
