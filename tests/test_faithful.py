"""The event engine answers RIPNA's conflicts as the law sees them.

It also arrives by the shared rule, and counts what it processed. Units: miles, seconds,
radians.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ripna_events.app.runner import run_one
from ripna_events.engines import RunResult, simulate
from ripna_events.geometry import Arc, Segment
from ripna_events.laws import ripna
from ripna_events.laws.base import Command, LawSpec, Observation, Own
from ripna_events.model.params import Params
from ripna_events.model.scenario import Flight, ring_encounter, toward

SCAN = 0.002  # s: the oracle's sampling step before it refines a start by bisection


def _pose_at(chain: Sequence[tuple[Segment, float, float]], t: float
             ) -> tuple[float, float, float] | None:
    """(x, y, psi) on the piece of ``chain`` flown at t (the later piece at a joint)."""
    if not chain[0][1] <= t <= chain[-1][2]:
        return None
    k = bisect.bisect_right([piece[1] for piece in chain], t) - 1
    return chain[max(k, 0)][0].pose(t)


def _sampled_poses(chain: Sequence[tuple[Segment, float, float]], ts: np.ndarray
                   ) -> np.ndarray:
    """Return (x, y, psi) of ``chain`` at every time of ``ts`` (NaN outside it), shape (3, n).

    Numpy's rounding, for scanning only (starts are refined with the scalar poses).
    """
    out = np.full((3, ts.size), np.nan)
    for seg, t0, t1 in chain:
        i0, i1 = int(np.searchsorted(ts, t0, "left")), int(np.searchsorted(ts, t1, "right"))
        tt = ts[i0:i1]
        if isinstance(seg, Arc):
            th = seg.phase0 + seg.sense * seg.v / seg.r * (tt - seg.t0)
            out[:, i0:i1] = (seg.cx + seg.r * np.cos(th), seg.cy + seg.r * np.sin(th),
                             th + seg.sense * (math.pi / 2))
        else:
            d = seg.v * (tt - seg.t0)
            out[:, i0:i1] = (seg.x0 + d * math.cos(seg.psi), seg.y0 + d * math.sin(seg.psi),
                             np.full(tt.shape, seg.psi))
    return out


def _law_conflict(res: RunResult, p: Params, i: int, j: int, t: float) -> bool:
    """RIPNA's own conflict test of i against j at t, from the recorded trajectories."""
    assert res.chains is not None
    a, b = _pose_at(res.chains[i], t), _pose_at(res.chains[j], t)
    if a is None or b is None or math.hypot(b[0] - a[0], b[1] - a[1]) >= p.r_sen:
        return False
    own = Own(i, t, a[0], a[1], a[2], p.speed, p.r_min)
    return ripna.conflict(own, Observation(j, b[0], b[1], b[2], p.speed, 0.0), p) is not None


def _command_before(res: RunResult, i: int, t: float) -> tuple[float, str, int]:
    """The last logged command of i that started before t."""
    assert res.modes is not None
    last = res.modes[i][0]
    for entry in res.modes[i]:
        if entry[0] < t:
            last = entry
    return last


def unanswered_onsets(res: RunResult, p: Params) -> list[str]:
    """Conflict onsets (in RIPNA's own view) that no decision answered in time.

    Every pair is scanned every SCAN s; a scan step over which the law's conflict test
    turns true is narrowed by bisection to the first instant s at which it holds. If
    the aircraft was not avoiding just before s, or avoided a threat that the newcomer
    preempts (RIPNA's threat order), a decision must start within root_tol of s
    (``reaction = "onset"``), or at the first tick of the tau grid at or after s
    (``reaction = "grid"``).
    """
    assert res.chains is not None
    assert res.modes is not None
    tol = p.root_tol
    problems = []
    ids = sorted(res.chains)
    t_end = max(c[-1][2] for c in res.chains.values())
    t_first = min(c[0][1] for c in res.chains.values())  # the grid's origin
    ts = np.arange(0.0, t_end, SCAN)
    poses = {i: _sampled_poses(res.chains[i], ts) for i in ids}
    v = p.speed
    for i in ids:
        decisions = np.array([e[0] for e in res.modes[i]])
        xi, yi, pi = poses[i]
        for j in ids:
            if j == i:
                continue
            xj, yj, pj = poses[j]
            rx, ry = xj - xi, yj - yi
            wx, wy = v * np.cos(pj) - v * np.cos(pi), v * np.sin(pj) - v * np.sin(pi)
            with np.errstate(invalid="ignore"):
                rd = p.r_des * (1.0 - p.zem_margin)
                seen = ((rx * wx + ry * wy < 0.0) & (np.hypot(rx, ry) < p.r_sen)
                        & ((rx * wy - ry * wx) ** 2 < rd * rd * (wx * wx + wy * wy))
                        & (wx * wx + wy * wy >= p.w_floor ** 2))
            for k in np.flatnonzero(seen[1:] & ~seen[:-1]) + 1:
                a, b = float(ts[k - 1]), float(ts[k])
                if not _law_conflict(res, p, i, j, b) or _law_conflict(res, p, i, j, a):
                    continue  # the sampled test and the law's differ by rounding here
                while b - a > 0.05 * tol:
                    m = 0.5 * (a + b)
                    a, b = (a, m) if _law_conflict(res, p, i, j, m) else (m, b)
                start = b
                if not _law_conflict(res, p, i, j, start + tol):
                    continue  # lasts no longer than root_tol: need not be answered
                _, mode, threat = _command_before(res, i, start - tol)
                must = mode != "avoid"
                if not must and threat not in (j, -1):
                    pa = _pose_at(res.chains[i], start)
                    pn = _pose_at(res.chains[j], start)
                    pc = _pose_at(res.chains[threat], start)
                    if pa is not None and pn is not None and pc is not None:
                        own = Own(i, start, *pa, p.speed, p.r_min)
                        must = ripna.preempts(own, Observation(j, *pn, p.speed, 0.0),
                                              Observation(threat, *pc, p.speed, 0.0), p)
                if p.reaction == "grid":
                    k = math.ceil((start - t_first) / p.tau - 1e-9)
                    answer = t_first + k * p.tau
                else:
                    answer = start
                if must and not np.any(np.abs(decisions - answer) <= tol):
                    problems.append(f"{i} met {j} at t = {start!r} s unanswered")
    return problems


@pytest.mark.parametrize("reaction", ["onset", "grid"])
@settings(max_examples=4, deadline=None)
@given(n=st.integers(3, 5), seed=st.integers(0, 10_000), radius=st.floats(14.0, 22.0))
def test_every_conflict_onset_is_answered_in_time(reaction, n, seed, radius):
    """A conflict that RIPNA itself sees is answered: within root_tol, or at the next tick."""
    p = Params(capture=0.1, reaction=reaction)
    res = simulate(p, 0, ring_encounter(n, seed, radius=radius), "ripna", record=True)
    assert unanswered_onsets(res, p) == []
    assert res.event_counts["repairs"] == 0


@pytest.mark.validation
@settings(max_examples=12, deadline=None)
@given(n=st.integers(3, 6), seed=st.integers(0, 10_000), radius=st.floats(14.0, 30.0),
       rule=st.sampled_from(["paper", "gradient"]))
def test_every_conflict_onset_is_answered_in_many_encounters(n, seed, radius, rule):
    """The onset law over more encounters and both turn rules, default reaction ("grid").

    ``reaction = "onset"`` is known to miss onsets on a ZEM held flat at the threshold:
    the counterexamples hypothesis found are pinned in the next test, as expected failures.
    """
    p = Params(capture=0.1).updated({"ripna.rule": rule})
    res = simulate(p, 0, ring_encounter(n, seed, radius=radius), "ripna", record=True)
    assert unanswered_onsets(res, p) == []


ONSET_FLAT = ("reaction onset: aircraft 0 avoids 2 while 1, avoiding 0, holds ZEM of (0, 1) "
              "at the law's threshold, 5.999994 mi, to about 1e-9 mi; the onset search skips "
              "such a flat interval, so 0's onset at 105.06194 s is answered only at 105.319 s")


ONSET_MANY = ("reaction onset, 6 aircraft, seed 1, radius 14 mi, gradient rule: 28 onsets "
              "unanswered in time, the first of 0 against 3 at 71.926 s (found by the "
              "validation tier's hypothesis test; its cause not traced)")


@pytest.mark.validation
@pytest.mark.parametrize(("n", "seed", "radius", "reaction"), [
    pytest.param(3, 0, 21.0, "onset", marks=pytest.mark.xfail(strict=True, reason=ONSET_FLAT)),
    (3, 0, 21.0, "grid"),
    pytest.param(6, 1, 14.0, "onset", marks=pytest.mark.xfail(strict=True, reason=ONSET_MANY)),
    (6, 1, 14.0, "grid")])
def test_the_pinned_encounter_answers_every_onset(n, seed, radius, reaction):
    """The pinned encounters, gradient rule: every onset answered in time.

    Both fail with ``reaction = "onset"`` and pass with the default ``grid``. In the first
    (3 aircraft, seed 0, radius 21 mi), as its reason says: the law's own test of 0
    against 1 turns true and false with the last bits of that ZEM, for stretches of
    milliseconds (true from 105.06194 s and still at 105.0629 s, false at 105.0719 and
    105.1619 s, true again at 105.5619 s), and the onset search treats the flat interval
    as the boundary itself. With the default ``reaction = "grid"`` the grid's ticks in a
    flat interval are tried one by one, and the same encounter passes.
    """
    p = Params(capture=0.1, reaction=reaction).updated({"ripna.rule": "gradient"})
    res = simulate(p, 0, ring_encounter(n, seed, radius=radius), "ripna", record=True)
    assert unanswered_onsets(res, p) == []


def _fly_straight(own: Own, dest: object, observations: object, params: Params) -> Command:
    return Command(0.0, math.inf, "straight")


STRAIGHT = LawSpec("straight", _fly_straight, "none", False)


@pytest.mark.parametrize("engine", ["event", "stepped"])
@pytest.mark.parametrize(("miss", "arrives"), [(0.0, True), (1e-14, True), (1e-3, False)])
def test_a_grazing_arrival_counts_alike_in_both_engines(engine, miss, arrives):
    """A path that touches the capture circle arrives; one that misses it does not."""
    p = Params(capture=1.0, window=600.0)
    # flies along y = 1 + miss past a destination at the origin: closest approach 1 + miss
    flight = Flight(-20.0, 1.0 + miss, 0.0, 0.0, 0.0)
    res = run_one(p, 0, STRAIGHT, engine, [flight])
    arrival = res.flights[0].arrival
    assert (arrival is not None) == arrives
    if arrives:
        assert arrival == pytest.approx(20.0 / p.speed, abs=1e-6)


def test_events_processed_exclude_the_stale_ones():
    """The processed-event count leaves out stale events, which are counted apart."""
    res = simulate(Params(density=8, window=120.0), 1)
    row = res.to_dict()
    counts = res.event_counts
    assert row["stale_events"] == counts["stale"] > 0
    assert row["events"] == sum(n for k, n in counts.items() if k not in ("stale", "repairs"))


def test_a_pair_sliding_on_the_threshold_costs_a_few_events_per_tau():
    """A head-on pair sliding on ZEM = R_des costs O(1) events per tau, not more."""
    tau = 0.05
    flights = [toward(0.0, 0.0, 100.0, 0.0), toward(100.0, 0.0, 0.0, 0.0)]
    res = simulate(replace(Params(), tau=tau), 0, flights, "ripna")
    flown = res.window_end - res.window_start
    per_tau = (res.to_dict()["events"] + res.event_counts["stale"]) / (flown / tau)
    assert per_tau < 12.0
