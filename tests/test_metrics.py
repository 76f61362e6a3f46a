"""Run metrics (metrics.py): incidents and flights in the window, efficiency, estimates.

Units: miles, seconds. The summaries are checked on hand-made incidents and flights, by
laws that any correct window restriction obeys, and against the engines' own runs.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import fields, replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.coverage import COUNTS, SEEDS, count_coverages, efficiency_coverages
from ripna_events.app.runner import SUMMARY_FIELDS, run_one
from ripna_events.engines import simulate
from ripna_events.model.metrics import (
    METHODS,
    MIN_RUNS,
    FlightRecord,
    Incident,
    Metrics,
    estimate,
    ideal_time,
    method_of,
    summarize,
    t_quantile,
)
from ripna_events.model.params import Params
from ripna_events.model.scenario import toward

from .common import V

SMALL = Params(outer_radius=30.0, inner_radius=25.0, window=300.0, density=10)


def _inc(start: float, end: float, a: int = 0, b: int = 1, spawn_born: bool = False,
         censored: bool = False) -> Incident:
    return Incident(a, b, start, end, 1.0, start, spawn_born, censored)


def _rec(ident: int, spawn: float, arrival: float | None, t_ideal: float = 10.0
         ) -> FlightRecord:
    return FlightRecord(ident, spawn, 0.0, 0.0, 1.0, 1.0, V, t_ideal, arrival)


# ---------------------------------------------------------------------------------------
# hand-made incidents and flights
# ---------------------------------------------------------------------------------------

def test_summarize_counts_incidents_that_overlap_the_window():
    """An incident counts iff it overlaps (start, end) of the window; seconds are clipped."""
    incidents = [
        _inc(0.0, 10.0),  # ends exactly at the window start: out
        _inc(5.0, 15.0, spawn_born=True),  # straddles the start: 5 s inside
        _inc(20.0, 30.0, 0, 2),  # inside: 10 s
        _inc(95.0, 120.0, 1, 2, censored=True),  # straddles the end: 5 s
        _inc(100.0, 110.0, 3, 4),  # starts exactly at the window end: out
        _inc(40.0, 41.0, 0, 1),  # the pair (0, 1) again
    ]
    m = summarize(incidents, [], 10.0, 100.0, 0.5)
    assert m.near_misses == 4
    assert m.near_misses_spawn_born == 1
    assert m.distinct_pairs == 3
    assert m.pair_seconds == pytest.approx(5.0 + 10.0 + 5.0 + 1.0)
    assert m.min_separation == 0.5
    assert m.efficiency is None
    assert m.flights_counted == 0


def test_summarize_counts_flights_that_arrive_inside_the_window():
    """Efficiency averages the flights arriving in [start, end], both ends included."""
    flights = [
        _rec(0, 0.0, 9.0),  # arrives before the window: out
        _rec(1, 0.0, 10.0),  # at the window start: in, 10/10
        _rec(2, 50.0, 70.0),  # in, 10/20
        _rec(3, 80.0, 100.0, t_ideal=5.0),  # at the window end: in, 5/20
        _rec(4, 90.0, 101.0),  # after: out
        _rec(5, 95.0, None),  # still airborne, for 5 s of its ideal 10 s
        _rec(6, 70.0, None),  # airborne for 30 s > 2 t_ideal: overdue
    ]
    m = summarize([], flights, 10.0, 100.0, None)
    assert m.flights_counted == 3
    assert m.efficiency == pytest.approx((1.0 + 0.5 + 0.25) / 3)
    assert m.efficiency_median == pytest.approx(0.5)
    assert m.airborne_at_end == 2
    assert m.overdue_at_end == 1
    assert m.spawned == 7
    assert m.near_misses == 0
    assert m.min_separation is None


def test_flight_efficiency_is_ideal_over_actual_time():
    """A flight's efficiency is t_ideal / (arrival - spawn); None until it arrives."""
    assert _rec(0, 20.0, 60.0, t_ideal=30.0).efficiency == pytest.approx(0.75, rel=1e-15)
    assert _rec(0, 20.0, None).efficiency is None


def test_ideal_time_reaches_the_capture_circle_or_the_centre():
    """t_ideal is (distance - capture) / V by default and distance / V for "centre"."""
    assert ideal_time(50.0, V, 1.0, "capture") == pytest.approx(49.0 / V, rel=1e-15)
    assert ideal_time(50.0, V, 1.0, "centre") == pytest.approx(50.0 / V, rel=1e-15)


def test_metrics_to_dict_holds_every_field():
    """Metrics.to_dict has one entry per field, with the field's value."""
    m = summarize([_inc(0.0, 1.0)], [_rec(0, 0.0, 10.0)], 0.0, 100.0, 2.0)
    d = m.to_dict()
    assert list(d) == [f.name for f in fields(Metrics)]
    assert all(d[f.name] == getattr(m, f.name) for f in fields(Metrics))


# ---------------------------------------------------------------------------------------
# laws of the window restriction
# ---------------------------------------------------------------------------------------

@st.composite
def runs(draw: st.DrawFn) -> tuple[list[Incident], list[FlightRecord]]:
    """Draw incidents and flights in [0, 200] s.

    The incidents are disjoint within each pair, as the engines make them.
    """
    incidents = []
    for a, b in draw(st.lists(st.sampled_from([(0, 1), (0, 2), (1, 2), (3, 4)]),
                              min_size=1, max_size=4, unique=True)):
        cuts = sorted(draw(st.lists(st.floats(0.0, 200.0), min_size=2, max_size=8,
                                    unique=True)))
        for s, e in zip(cuts[::2], cuts[1::2], strict=False):
            incidents.append(Incident(a, b, s, e, draw(st.floats(0.0, 5.0)), s,
                                      draw(st.booleans()), False))
    flights = []
    for k in range(draw(st.integers(0, 8))):
        spawn = draw(st.floats(0.0, 150.0))
        arrival = draw(st.one_of(st.none(), st.floats(spawn + 1.0, spawn + 100.0)))
        flights.append(_rec(k, spawn, arrival, t_ideal=draw(st.floats(0.5, 1.0))))
    return incidents, flights


windows = st.tuples(st.floats(0.0, 200.0), st.floats(0.0, 200.0)).map(sorted)


@settings(max_examples=200)
@given(runs(), windows, st.floats(0.0, 200.0))
def test_pair_seconds_add_up_over_adjacent_windows(run, window, cut):
    """Pair-seconds over [lo, hi] are those over [lo, cut] plus those over [cut, hi]."""
    incidents, flights = run
    lo, hi = window
    cut = min(max(cut, lo), hi)
    whole = summarize(incidents, flights, lo, hi, None)
    left = summarize(incidents, flights, lo, cut, None)
    right = summarize(incidents, flights, cut, hi, None)
    assert whole.pair_seconds == pytest.approx(left.pair_seconds + right.pair_seconds,
                                               abs=1e-9)
    assert whole.near_misses <= left.near_misses + right.near_misses


@settings(max_examples=200)
@given(runs(), windows, st.floats(0.0, 50.0), st.floats(0.0, 50.0))
def test_a_wider_window_never_counts_less(run, window, before, after):
    """Widening the window never lowers the near misses, pairs or pair-seconds."""
    incidents, flights = run
    lo, hi = window
    narrow = summarize(incidents, flights, lo, hi, None)
    wide = summarize(incidents, flights, lo - before, hi + after, None)
    assert wide.near_misses >= narrow.near_misses
    assert wide.near_misses_spawn_born >= narrow.near_misses_spawn_born
    assert wide.distinct_pairs >= narrow.distinct_pairs
    assert wide.pair_seconds >= narrow.pair_seconds - 1e-9
    assert wide.flights_counted >= narrow.flights_counted


@settings(max_examples=200)
@given(runs(), windows, st.randoms(use_true_random=False))
def test_the_summary_does_not_depend_on_the_order_of_its_inputs(run, window, rnd):
    """Shuffling incidents and flights changes no metric (the mean to rounding)."""
    incidents, flights = run
    lo, hi = window
    a = summarize(incidents, flights, lo, hi, None)
    inc2, fl2 = list(incidents), list(flights)
    rnd.shuffle(inc2)
    rnd.shuffle(fl2)
    b = summarize(inc2, fl2, lo, hi, None)
    assert replace(a, efficiency=None, pair_seconds=0.0) == replace(
        b, efficiency=None, pair_seconds=0.0)
    assert b.pair_seconds == pytest.approx(a.pair_seconds, abs=1e-9)
    if a.efficiency is not None:
        assert b.efficiency == pytest.approx(a.efficiency, rel=1e-12)
        counted = [f.efficiency for f in flights
                   if f.arrival is not None and lo <= f.arrival <= hi]
        assert min(counted) <= a.efficiency <= max(counted)


# ---------------------------------------------------------------------------------------
# the engines' metrics
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("engine", ["event", "stepped"])
@pytest.mark.parametrize("seed", [0, 1])
def test_a_runs_metrics_summarize_its_incidents_and_flights(engine, seed):
    """Both engines report exactly summarize() of the incidents and flights they return."""
    r = run_one(replace(SMALL, dt=0.5), seed, "ripna", engine)
    again = summarize(r.incidents, r.flights, r.window_start, r.window_end,
                      r.metrics.min_separation)
    assert r.metrics == again
    assert r.metrics.spawned == len(r.flights)


def test_an_incident_begun_at_a_spawn_and_open_at_the_end_is_spawn_born_and_censored():
    """Two aircraft spawned 3 mi apart on parallel tracks are in near miss all the window.

    That is one spawn-born, censored incident of window seconds.
    """
    flights = [toward(0.0, 0.0, 100.0, 0.0), toward(0.0, 3.0, 100.0, 3.0)]
    r = simulate(Params(window=100.0), 0, flights, "none")
    (inc,) = r.incidents
    assert (inc.start, inc.end, inc.spawn_born, inc.censored) == (0.0, 100.0, True, True)
    assert inc.min_separation == pytest.approx(3.0, abs=1e-12)
    m = r.metrics
    assert (m.near_misses, m.near_misses_spawn_born, m.distinct_pairs) == (1, 1, 1)
    assert m.pair_seconds == pytest.approx(100.0, abs=1e-9)
    assert m.airborne_at_end == 2
    assert m.efficiency is None


def test_ideal_time_to_the_centre_scores_a_straight_flight_above_one():
    """With ideal_time = "centre" a straight 50 mi flight scores 50 / (50 - capture)."""
    flights = [toward(0.0, 0.0, 50.0, 0.0)]
    p = Params()
    to_capture = simulate(p, 0, flights, "none").metrics.efficiency
    to_centre = simulate(replace(p, ideal_time="centre"), 0, flights, "none").metrics.efficiency
    assert to_capture == pytest.approx(1.0, abs=1e-12)
    assert to_centre == pytest.approx(50.0 / (50.0 - p.capture), abs=1e-12)


# ---------------------------------------------------------------------------------------
# estimates over runs
# ---------------------------------------------------------------------------------------

def test_log_t_interval_by_hand():
    """log-t: [m / f, m f] with f = exp(t(4) s / (m sqrt(5))), t(4) = 2.776, for 1..5."""
    est = estimate([1.0, 2.0, 3.0, 4.0, 5.0], "log-t")
    f = math.exp(2.776 * math.sqrt(2.5) / math.sqrt(5.0) / 3.0)
    assert (est.n, est.mean, est.method, est.note) == (5, 3.0, "log-t", None)
    assert est.low == pytest.approx(3.0 / f, rel=1e-12)
    assert est.high == pytest.approx(3.0 * f, rel=1e-12)


def test_logit_t_interval_by_hand():
    """logit-t: logit(m) -+ t(19) s / (m (1 - m) sqrt(20)), mapped back, for 20 values."""
    xs = [0.9 + 0.01 * (k % 7) for k in range(20)]
    est = estimate(xs, "logit-t")
    m, sd = float(np.mean(xs)), float(np.std(xs, ddof=1))
    h = 2.093 * sd / math.sqrt(20) / (m * (1 - m))
    z = math.log(m / (1 - m))
    assert est.low == pytest.approx(1 / (1 + math.exp(h - z)), rel=1e-12)
    assert est.high == pytest.approx(1 / (1 + math.exp(-h - z)), rel=1e-12)


def test_t_and_atanh_t_intervals_by_hand():
    """t: m -+ t s / sqrt(n); atanh-t: tanh(atanh(m) -+ t s / ((1 - m^2) sqrt(n)))."""
    xs = [-2.0, 1.0, 3.0, 0.0]
    half = 3.182 * float(np.std(xs, ddof=1)) / 2.0
    t = estimate(xs, "t")
    assert (t.low, t.high) == pytest.approx((0.5 - half, 0.5 + half), rel=1e-12)
    fs = [x / 10 for x in xs]
    a = estimate(fs, "atanh-t")
    h = half / 10 / (1 - 0.05**2)
    assert (a.low, a.high) == pytest.approx((math.tanh(math.atanh(0.05) - h),
                                             math.tanh(math.atanh(0.05) + h)), rel=1e-12)


def test_estimate_says_why_it_gives_no_interval():
    """No interval (the note says why) below MIN_RUNS, without spread, at a range end.

    None, inf and nan are left out.
    """
    assert estimate([None, math.inf, 2.0, math.nan], "log-t") == estimate([2.0], "log-t")
    empty = estimate([None], "log-t")
    assert (empty.mean, empty.low, empty.high, empty.n) == (None, None, None, 0)
    assert empty.note == "no run has a value"
    for xs in ([2.0], [2.0, 9.0]):
        few = estimate(xs, "log-t")
        assert few.low is None
        assert few.high is None
        assert few.note == f"n < {MIN_RUNS}: too few runs for an interval"
    flat = estimate([4.0] * 5, "log-t")
    assert (flat.mean, flat.low, flat.high) == (4.0, None, None)
    assert flat.note == "no spread: every run gave this value"
    assert estimate([0.0] * 5, "log-t").low is None
    assert estimate([1.0] * 5, "logit-t").low is None


def test_an_efficiency_above_one_falls_back_to_log_t():
    """Under ideal_time = centre an efficiency may pass 1: log-t, named so, and never < 0."""
    est = estimate([1.004, 0.99, 1.002, 0.97], "logit-t")
    assert est.method == "log-t"
    assert est.low is not None
    assert est.low > 0.0
    assert estimate([1.0 + 2e-16, 0.99, 0.98], "logit-t").method == "logit-t"


def test_estimate_refuses_values_outside_the_range_and_unknown_methods():
    """A negative count, a fraction below 0 or an unknown method is a ValueError."""
    with pytest.raises(ValueError, match="log-t"):
        estimate([1.0, -1.0, 2.0], "log-t")
    with pytest.raises(ValueError, match="atanh-t"):
        estimate([0.5, -1.5, 0.2], "atanh-t")
    with pytest.raises(ValueError, match="unknown interval method"):
        estimate([1.0, 2.0, 3.0], "bootstrap")


def test_every_summary_field_has_a_method():
    """Each metric summarised over runs names its method; a difference has its own."""
    for name in SUMMARY_FIELDS:
        assert method_of(name) in METHODS
        assert method_of(name, paired=True) in METHODS
    assert method_of("efficiency") == "logit-t"
    assert method_of("near_misses", paired=True) == "t"
    with pytest.raises(KeyError, match="no interval method"):
        method_of("colour")


RANGES = {"log-t": st.floats(0.0, 1e4), "logit-t": st.floats(0.0, 1.0),
          "t": st.floats(-1e4, 1e4), "atanh-t": st.floats(-1.0, 1.0)}
ENDS = {"log-t": (0.0, math.inf), "logit-t": (0.0, 1.0), "t": (-math.inf, math.inf),
        "atanh-t": (-1.0, 1.0)}


@settings(max_examples=300)
@given(st.sampled_from(METHODS).flatmap(
    lambda m: st.tuples(st.just(m), st.lists(RANGES[m], min_size=0, max_size=30))))
def test_an_interval_never_leaves_its_range(case):
    """At any n, every interval holds its mean and stays inside its method's range."""
    method, xs = case
    est = estimate(xs, method)
    lo_end, hi_end = ENDS[method]
    assert est.n == len(xs)
    if est.mean is not None:
        assert lo_end <= est.mean <= hi_end
    if est.low is not None:
        assert est.high is not None
        assert lo_end <= est.low <= est.mean <= est.high <= hi_end
        assert len(xs) >= MIN_RUNS
    else:
        assert est.note


@settings(max_examples=100)
@given(st.lists(st.floats(0.0, 1e3), min_size=3, max_size=30), st.floats(0.01, 100.0))
def test_a_log_t_interval_scales_with_its_data(xs, scale):
    """A log-t interval in other units is the same interval, scaled (equivariance)."""
    base = estimate(xs, "log-t")
    moved = estimate([x * scale for x in xs], "log-t")
    if base.low is None or moved.low is None or base.high is None or moved.high is None:
        return
    assert moved.low == pytest.approx(base.low * scale, rel=1e-6)
    assert moved.high == pytest.approx(base.high * scale, rel=1e-6)


def test_the_same_values_give_the_same_interval_bit_for_bit():
    """Closed form, no resampling: repeated calls give identical floats."""
    xs = [0.98, 0.995, 0.93, 0.999, 0.97]
    assert repr(estimate(xs, "logit-t")) == repr(estimate(list(xs), "logit-t"))


# coverage of the nominal 95 % intervals on samples shaped like ours (analysis/coverage.py)


def test_counts_are_covered_93_to_97_percent_at_twenty_runs():
    """Nominal 95 %: log-t covers 93-97 % of over-dispersed counts (means 1-25), n = 20."""
    cov = count_coverages(20, SEEDS["counts"][20])
    assert 0.93 <= min(cov)
    assert max(cov) <= 0.97


def test_efficiencies_are_covered_93_to_97_percent_at_twenty_runs():
    """Nominal 95 %: logit-t covers 93-97 % of efficiencies with a long left tail, n = 20."""
    cov = efficiency_coverages(20, SEEDS["efficiencies"][20])
    assert 0.93 <= min(cov)
    assert max(cov) <= 0.97


def test_coverage_at_five_runs_is_92_to_97_percent():
    """At n = 5 the same intervals cover 92-97 % of counts and of efficiencies."""
    for cov in (count_coverages(5, SEEDS["counts"][5]),
                efficiency_coverages(5, SEEDS["efficiencies"][5])):
        assert 0.92 <= min(cov)
        assert max(cov) <= 0.97


def test_coverage_at_three_runs_is_85_to_97_percent():
    """At n = 3 (MIN_RUNS) counts are covered 85-97 % (a mean of 1 least), efficiencies 93-97 %."""
    counts = count_coverages(3, SEEDS["counts"][3])
    assert 0.85 <= min(counts)
    assert max(counts) <= 0.97
    assert min(counts) == counts[COUNTS.index((1.0, 1.0))]
    effs = efficiency_coverages(3, SEEDS["efficiencies"][3])
    assert 0.93 <= min(effs)
    assert max(effs) <= 0.97


def test_a_heavier_efficiency_tail_is_covered_about_92_percent():
    """A tail heavier than ours (gamma shape 1/2): 91.5-94 % at n = 20, 90-93 % at n = 5."""
    cov = efficiency_coverages(20, SEEDS["heavy"][20], shapes=[0.5])
    assert 0.915 <= min(cov)
    assert max(cov) <= 0.94
    cov5 = efficiency_coverages(5, SEEDS["heavy"][5], shapes=[0.5])
    assert 0.90 <= min(cov5)
    assert max(cov5) <= 0.93


@pytest.mark.parametrize(("dof", "value"), [(1, 12.706), (4, 2.776), (19, 2.093), (30, 2.042),
                                          (40, 2.021), (60, 2.000), (120, 1.980)])
def test_t_quantile_matches_the_table(dof, value):
    """t_{0.975} matches printed t-tables to 1e-3, inside and beyond the stored 30 dof."""
    assert t_quantile(dof) == pytest.approx(value, abs=1e-3)


def test_t_quantile_falls_toward_the_normal_quantile():
    """Beyond the table the quantile keeps falling with the dof, toward 1.96."""
    qs = [t_quantile(d) for d in range(1, 400)]
    assert all(b < a for a, b in itertools.pairwise(qs))
    assert t_quantile(10**6) == pytest.approx(1.959964, abs=1e-5)
