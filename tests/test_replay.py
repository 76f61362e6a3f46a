"""Exact incidents of recorded trajectories, and how sampled ones match them (replay.py).

The oracle for straight flights is the separation's own quadratic, solved here; recorded
runs are checked against the event engine's incidents and against themselves cut
differently. Units: miles, seconds.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from ripna_events.app.replay import compare_incidents, exact_incidents
from ripna_events.app.runner import run_one
from ripna_events.engines.common import RunResult
from ripna_events.geometry import Line
from ripna_events.model.metrics import Incident
from ripna_events.model.params import Params
from ripna_events.model.scenario import toward

from .common import MPH, V, head_on

SMALL = Params(outer_radius=30.0, inner_radius=25.0, window=300.0, density=10)
NEAR = Params().near_miss  # mi


def _in_window(r: RunResult) -> list[Incident]:
    return [i for i in r.incidents if i.start < r.window_end and i.end > r.window_start]


def _same(xs: list[Incident], ys: list[Incident], tol: float) -> None:
    """Equal incident lists: the same pairs and flags, times and minima within tol."""
    assert len(xs) == len(ys)
    for x, y in zip(xs, ys, strict=True):
        assert (x.a, x.b, x.spawn_born, x.censored) == (y.a, y.b, y.spawn_born, y.censored)
        assert abs(x.start - y.start) < tol
        assert abs(x.end - y.end) < tol
        assert abs(x.min_separation - y.min_separation) < tol


# ---------------------------------------------------------------------------------------
# straight flights against the separation's quadratic
# ---------------------------------------------------------------------------------------

@settings(max_examples=300)
@given(st.floats(-20.0, 20.0), st.floats(-20.0, 20.0), st.floats(-math.pi, math.pi),
       st.floats(-math.pi, math.pi), st.floats(300.0, 700.0), st.floats(300.0, 700.0),
       st.floats(10.0, 300.0))
@example(1.5, 0.0, 0.0, 0.0, 500.0, 300.0, 27.0)  # overtaken at the chain end: d_min 0
def test_incidents_of_two_straight_flights_are_the_roots_of_their_quadratic(
        x, y, psi_a, psi_b, mph_a, mph_b, end):
    """Below near_miss exactly between the roots of |r0 + w t|^2 = near_miss^2 in [0, end].

    Spawn-born when it starts inside, censored when it lasts to the end.
    """
    va, vb = mph_a * MPH, mph_b * MPH
    a = Line(0.0, 0.0, 0.0, psi_a, va)
    b = Line(0.0, x, y, psi_b, vb)
    wx = vb * math.cos(psi_b) - va * math.cos(psi_a)
    wy = vb * math.sin(psi_b) - va * math.sin(psi_a)
    ww, rw, rr = wx * wx + wy * wy, x * wx + y * wy, x * x + y * y
    assume(ww > 1e-6)
    t_min = min(max(-rw / ww, 0.0), end)
    d_min = math.hypot(x + wx * t_min, y + wy * t_min)  # componentwise: no cancellation
    assume(abs(d_min - NEAR) > 1e-6)  # no grazing contact, whose length is rounding
    found = exact_incidents({0: ((a, 0.0, end),), 1: ((b, 0.0, end),)}, Params(), 0.0, end)
    if d_min > NEAR:
        assert found == []
        return
    half = math.sqrt(rw * rw - ww * (rr - NEAR * NEAR))
    t1, t2 = (-rw - half) / ww, (-rw + half) / ww
    assume(abs(t1) > 1e-6 and abs(t2 - end) > 1e-6)  # no root at a chain end
    (inc,) = found
    assert (inc.a, inc.b) == (0, 1)
    assert inc.start == pytest.approx(max(t1, 0.0), abs=1e-6)
    assert inc.end == pytest.approx(min(t2, end), abs=1e-6)
    assert inc.spawn_born == (t1 < 0.0)
    assert inc.censored == (t2 > end)
    assert inc.min_separation == pytest.approx(d_min, abs=1e-9)
    assert inc.t_min == pytest.approx(t_min, abs=1e-3)


def test_replay_of_a_head_on_pass_is_exact() -> None:
    """Two unavoided aircraft passing head-on are within 5 mi while 10 mi of closure last."""
    flights = list(head_on(0.0).flights)
    r = run_one(Params(), 0, "none", "stepped", flights, record=True)
    assert r.chains is not None
    (inc,) = exact_incidents(r.chains, Params(), r.window_start, r.window_end)
    assert inc.start == pytest.approx(47.5 / V, abs=1e-9)
    assert inc.end == pytest.approx(52.5 / V, abs=1e-9)
    assert inc.min_separation == pytest.approx(0.0, abs=1e-9)


# ---------------------------------------------------------------------------------------
# recorded runs
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1])
def test_replay_reproduces_the_event_engines_incidents(seed: int) -> None:
    """Exact incidents of the event engine's own chains are its incidents, to 1e-6 s."""
    p = Params(density=20, window=1500.0)
    r = run_one(p, seed, "ripna", "event", record=True)
    assert r.chains is not None
    replayed = exact_incidents(r.chains, p, r.window_start, r.window_end)
    mine = _in_window(r)
    assert len(replayed) == len(mine) > 0
    key = lambda i: (i.a, i.b, i.start)  # noqa: E731
    _same(sorted(replayed, key=key), sorted(mine, key=key), 1e-6)


def _recorded(seed: int) -> RunResult:
    r = run_one(SMALL, seed, "ripna", "event", record=True)
    assert r.chains is not None
    return r


@pytest.mark.parametrize("seed", [0, 3])
def test_cutting_the_chains_into_more_pieces_changes_no_incident(seed: int) -> None:
    """Every piece of every chain cut in two gives the same incidents.

    The same segment lies either side of the cut: junctions are not events.
    """
    r = _recorded(seed)
    assert r.chains is not None
    cut = {k: tuple(piece for seg, t0, t1 in chain
                    for piece in ((seg, t0, 0.5 * (t0 + t1)), (seg, 0.5 * (t0 + t1), t1)))
           for k, chain in r.chains.items()}
    whole = exact_incidents(r.chains, SMALL, r.window_start, r.window_end)
    assert whole
    _same(exact_incidents(cut, SMALL, r.window_start, r.window_end), whole, 1e-6)


@pytest.mark.parametrize("coarse", [1.0, 60.0])
def test_the_coarse_screen_loses_no_incident(coarse: float) -> None:
    """The far-pair screen's grid step changes nothing found (the screen is a bound)."""
    r = _recorded(1)
    assert r.chains is not None
    ref = exact_incidents(r.chains, SMALL, r.window_start, r.window_end)
    assert ref
    got = exact_incidents(r.chains, SMALL, r.window_start, r.window_end, coarse=coarse)
    _same(got, ref, 1e-9)


def test_only_incidents_overlapping_the_window_are_returned() -> None:
    """A narrower window returns exactly the incidents of the full one that overlap it."""
    r = _recorded(0)
    assert r.chains is not None
    full = exact_incidents(r.chains, SMALL, -math.inf, math.inf)
    lo, hi = r.window_start + 40.0, r.window_end - 100.0
    inside = [i for i in full if i.start < hi and i.end > lo]
    assert 0 < len(inside) < len(full)
    narrow = exact_incidents(r.chains, SMALL, lo, hi)
    assert [(i.a, i.b, i.start, i.end) for i in narrow] == [
        (i.a, i.b, i.start, i.end) for i in inside]
    assert [i.start for i in narrow] == sorted(i.start for i in narrow)


# ---------------------------------------------------------------------------------------
# matching sampled to exact incidents
# ---------------------------------------------------------------------------------------

def test_compare_incidents_counts_misses_splits_and_merges() -> None:
    """The matching counts by overlap within each pair."""
    def inc(a: int, b: int, s: float, e: float) -> Incident:
        return Incident(a, b, s, e, 4.0, s, False, False)

    exact = [inc(0, 1, 0.0, 10.0), inc(0, 1, 20.0, 21.0), inc(0, 1, 30.0, 31.0),
             inc(0, 1, 32.0, 33.0), inc(2, 3, 0.0, 5.0)]
    sampled = [inc(0, 1, 1.0, 4.0), inc(0, 1, 6.0, 9.0), inc(0, 1, 30.5, 32.5),
               inc(2, 4, 1.0, 2.0)]
    m = compare_incidents(sampled, exact)
    assert (m.exact, m.sampled) == (5, 4)
    assert (m.missed, m.split, m.merged, m.spurious) == (2, 1, 1, 1)


def test_an_incident_list_matches_itself_one_to_one() -> None:
    """Exact incidents compared with themselves: nothing missed, split, merged or spurious."""
    r = _recorded(0)
    assert r.chains is not None
    exact = exact_incidents(r.chains, SMALL, r.window_start, r.window_end)
    m = compare_incidents(exact, exact, r.window_start, r.window_end)
    assert (m.exact, m.sampled) == (len(exact), len(exact))
    assert (m.missed, m.split, m.merged, m.spurious) == (0, 0, 0, 0)


def test_a_near_miss_shorter_than_the_step_is_missed_by_sampling_and_found_by_replay():
    """A near miss between two samples is missed by the stepped engine, found by replay.

    Head-on 4.999 mi apart the pair is below 5 mi for 0.72 s, between two samples of a
    1.9 s step: the stepped engine records no incident; the replay finds it.
    """
    flights = [toward(-51.0, 0.0, 51.0, 0.0), toward(51.0, 4.999, -51.0, 4.999)]
    p = Params(dt=1.9)
    r = run_one(p, 0, "none", "stepped", flights, record=True)
    assert r.chains is not None
    assert r.incidents == ()
    (inc,) = exact_incidents(r.chains, p, r.window_start, r.window_end)
    assert inc.min_separation == pytest.approx(4.999, abs=1e-9)
    assert inc.end - inc.start == pytest.approx(2.0 * math.sqrt(NEAR**2 - 4.999**2) / (2 * V),
                                                rel=1e-6)
    m = compare_incidents(r.incidents, [inc], r.window_start, r.window_end)
    assert (m.exact, m.sampled, m.missed, m.split, m.merged) == (1, 0, 1, 0, 0)


def test_sampling_misses_and_merges_but_never_splits() -> None:
    """Sampled incidents of stepped runs miss or merge exact ones, never split them."""
    p = Params(density=20, window=900.0, dt=1.0)
    for seed in (0, 1):
        r = run_one(p, seed, "ripna", "stepped", record=True)
        assert r.chains is not None
        exact = exact_incidents(r.chains, p, r.window_start, r.window_end)
        m = compare_incidents(r.incidents, exact, r.window_start, r.window_end)
        assert m.split == 0
        assert m.spurious == 0
        assert m.sampled == r.metrics.near_misses
        assert m.exact - m.missed >= m.sampled + m.merged


# ---------------------------------------------------------------------------------------
# longer checks
# ---------------------------------------------------------------------------------------

@pytest.mark.slow
def test_replay_reproduces_event_incidents_at_density_60() -> None:
    """Replay agrees with the event engine in dense traffic too."""
    p = Params(density=60, window=1500.0)
    r = run_one(p, 0, "ripna", "event", record=True)
    assert r.chains is not None
    replayed = exact_incidents(r.chains, p, r.window_start, r.window_end)
    mine = _in_window(r)
    assert len(replayed) == len(mine)
    for x, y in zip(replayed, sorted(mine, key=lambda i: (i.start, i.a, i.b)), strict=True):
        assert abs(x.start - y.start) < 1e-6
        assert abs(x.end - y.end) < 1e-6
