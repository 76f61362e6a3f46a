"""The event-driven engine: canonical encounters, run invariants, the Zeno guard.

Units: miles, seconds, radians. Random-flight runs here use a shrunk geometry (circles of
30 / 25 mi instead of 120 / 100) so that encounters are frequent and runs short.
"""

from __future__ import annotations

import json
import math
from dataclasses import replace
from itertools import pairwise
from typing import Any

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ripna_events.app.cli import main
from ripna_events.app.runner import run_many, run_one, summarize_runs
from ripna_events.engines import EventEngine, RunResult, SimulationError, simulate
from ripna_events.engines import aircraft as aircraft_module
from ripna_events.engines.broadphase import DENSE_MAX
from ripna_events.geometry import W_FLOOR, Arc, Segment, wrap_angle
from ripna_events.laws import none
from ripna_events.laws.base import Command, LawSpec
from ripna_events.model.metrics import Incident
from ripna_events.model.params import Params
from ripna_events.model.scenario import Flight, toward

from .common import (
    NEAR_MISS,
    OMEGA_MAX,
    R_DES,
    R_MIN,
    V,
    canonical,
    circle,
    crossing_90,
    head_on,
    sample_chain,
)

SMALL = Params(outer_radius=30.0, inner_radius=25.0, window=300.0)  # dense, short runs
DT = 0.05  # s, the dense replay's sampling step
TIMING = ("wall_s", "cpu_s")


def fly(flights: list[Flight], law: str | LawSpec = "ripna", record: bool = False,
        seed: int = 0, **changes: Any) -> RunResult:
    """One event-engine run of explicit flights; every run must need no state repair."""
    res = simulate(replace(Params(), **changes), seed, flights, law, record)
    assert res.event_counts["repairs"] == 0
    return res


def fly_random(density: int, seed: int, law: str = "ripna", record: bool = True,
               **changes: Any) -> RunResult:
    """One random-flights run in the shrunk geometry (a Zeno loop fails it fast)."""
    changes.setdefault("max_events_per_instant", 5000)
    res = simulate(replace(SMALL, density=density, **changes), seed, None, law, record)
    assert res.event_counts["repairs"] == 0
    return res


def without_timing(obj: Any) -> Any:
    """A JSON value with every wall/CPU timing field removed (they differ run to run)."""
    if isinstance(obj, dict):
        return {k: without_timing(v) for k, v in obj.items() if k not in TIMING}
    if isinstance(obj, list):
        return [without_timing(v) for v in obj]
    return obj


def chain_at(chain: tuple[tuple[Segment, float, float], ...], t: float) -> Segment:
    """The recorded segment flown at time t (s)."""
    return next(seg for seg, t0, t1 in chain if t0 <= t <= t1)


# ---------------------------------------------------------------------------------------
# canonical encounters
# ---------------------------------------------------------------------------------------

def test_none_law_flies_the_head_on_pair_through_each_other():
    """Without avoidance the head-on pair meets at ~0 mi and both efficiencies are 1."""
    res = fly(list(head_on().flights), "none")
    assert res.metrics.min_separation < 1e-9
    assert [(i.a, i.b, i.spawn_born) for i in res.incidents] == [(0, 1, False)]
    inc = res.incidents[0]
    assert inc.min_separation < 1e-9
    assert inc.t_min == pytest.approx(head_on().closest, abs=1e-6)
    # the pair is below 5 mi while |2 V (t - 360)| < 5, i.e. for 5 / V = 36 s
    assert inc.end - inc.start == pytest.approx(NEAR_MISS / V, abs=1e-6)
    assert [f.efficiency for f in res.flights] == pytest.approx([1.0, 1.0], abs=1e-9)


@pytest.mark.parametrize("enc", canonical(), ids=lambda e: e.name)
def test_none_law_keeps_every_efficiency_at_one(enc):
    """With the none law every flight of every canonical encounter has efficiency 1."""
    res = fly(list(enc.flights), "none")
    assert res.metrics.airborne_at_end == 0
    assert [f.efficiency for f in res.flights] == pytest.approx([1.0] * len(enc.flights),
                                                                 abs=1e-9)


# measured: 6.003661, 6.000949, 6.000226, 6.000027, 6.000001 mi (error ~ tau^2)
HEAD_ON_TAUS = (1.0, 0.5, 0.25, 0.1, 0.05)


def test_ripna_head_on_separation_converges_to_r_des_as_tau_shrinks():
    """Answered at the onset, RIPNA's head-on minimum separation lies just above R_des.

    And it tends to R_des with tau.
    """
    seps = []
    for tau in HEAD_ON_TAUS:
        res = fly(list(head_on().flights), "ripna", tau=tau, reaction="onset")
        assert res.incidents == ()
        assert res.metrics.airborne_at_end == 0
        seps.append(res.metrics.min_separation)
    errors = [s - R_DES for s in seps]
    # the sliding mode on ZEM = R_des makes the closest approach (where t_go = 0 and so
    # |r| = ZEM) land on R_des; tau only sets how far past it the chattering overshoots
    # (the engine treats a ZEM within 1e-6 of R_des as R_des, hence the small undershoot)
    assert all(-1e-5 < e < 0.01 for e in errors), seps
    assert all(later <= earlier + 1e-9 for earlier, later in pairwise(errors)), seps
    assert errors[-1] < 1e-4


def test_ripna_head_on_on_the_tau_grid_converges_to_r_des():
    """Answered on the tau grid, the head-on separation misses R_des by under 0.02 tau mi.

    And the miss shrinks with tau.
    """
    errors = []
    for tau in HEAD_ON_TAUS:
        res = fly(list(head_on().flights), "ripna", tau=tau)
        assert res.incidents == ()
        errors.append(res.metrics.min_separation - R_DES)
    assert all(abs(e) < 0.02 * tau for e, tau in zip(errors, HEAD_ON_TAUS, strict=True)), errors
    assert all(abs(later) <= abs(earlier) for earlier, later in pairwise(errors)), errors


def test_ripna_resolves_the_90_degree_crossing():
    """RIPNA takes the 90-degree crossing from a collision to about R_des, and both arrive."""
    without = fly(list(crossing_90().flights), "none")
    with_ripna = fly(list(crossing_90().flights), "ripna")
    assert without.metrics.min_separation < 1e-9
    assert with_ripna.metrics.min_separation == pytest.approx(R_DES, abs=0.01)
    assert with_ripna.incidents == ()
    assert with_ripna.metrics.airborne_at_end == 0
    assert all(0.9 < f.efficiency < 1.0 for f in with_ripna.flights)


@pytest.mark.parametrize(("reaction", "margin"), [("onset", 0.01), ("grid", 0.1)])
@pytest.mark.parametrize("enc", [e for e in canonical() if len(e.flights) == 2],
                         ids=lambda e: e.name)
def test_ripna_keeps_every_canonical_pair_apart(enc, reaction, margin):
    """RIPNA keeps every two-aircraft canonical encounter out of near miss; both arrive.

    The minimum separation stays above R_des less a margin (the grid answers up to tau
    late).
    """
    res = fly(list(enc.flights), "ripna", reaction=reaction)
    assert res.incidents == ()
    assert res.metrics.min_separation > R_DES - margin
    assert res.metrics.airborne_at_end == 0


def test_ripna_circle_of_eight_has_no_near_miss():
    """RIPNA keeps the circle of eight above 5 mi; at least six of the eight arrive."""
    res = fly(list(circle().flights), "ripna", window=1200.0)
    assert res.incidents == ()
    assert res.metrics.min_separation > NEAR_MISS
    # two of them end up flying away side by side, chattering on ZEM = R_des: the law
    # has no progress guarantee (see the report on this encounter)
    assert res.metrics.flights_counted >= 6


@pytest.mark.parametrize("law", ["none", "ripna"])
def test_single_flight_has_efficiency_one(law):
    """A lone flight heading at its destination flies straight: efficiency 1 to 1e-12."""
    res = fly([toward(-70.0, 20.0, 30.0, -40.0)], law)
    assert res.flights[0].efficiency == pytest.approx(1.0, abs=1e-12)
    assert res.metrics.efficiency == pytest.approx(1.0, abs=1e-12)


@given(x=st.floats(-100, 100), y=st.floats(-100, 100), bearing=st.floats(0, 2 * math.pi),
       dist=st.floats(1.5, 150.0))
@settings(max_examples=30)
def test_undisturbed_flight_has_efficiency_one(x, y, bearing, dist):
    """Any lone flight spawned heading at its destination scores efficiency 1 (1e-12)."""
    flight = toward(x, y, x + dist * math.cos(bearing), y + dist * math.sin(bearing))
    res = fly([flight], "none")
    assert res.flights[0].efficiency == pytest.approx(1.0, abs=1e-12)


def test_destination_inside_the_turning_circle_is_reached_by_a_cc_path():
    """D strictly inside C+ (2 mi abeam, R_min 1.59 mi): turn away, then the other way."""
    # heading east from the origin, D = (0, 2) lies left of the track inside C+ (centre
    # (0, R_min), |D - c| = 2 - R_min < R_min) and outside the 1 mi capture circle
    flight = Flight(0.0, 0.0, 0.0, 0.0, 2.0)
    res = fly([flight], "none", record=True)
    chain = res.chains[0]
    arcs = [seg for seg, t0, t1 in chain if isinstance(seg, Arc)]
    assert isinstance(chain[0][0], Arc)
    assert chain[0][0].sense == -1  # right: away from D
    assert isinstance(chain[1][0], Arc)
    assert chain[1][0].sense == 1  # then left, on C+
    assert all(seg.r == pytest.approx(R_MIN) for seg in arcs)
    assert res.flights[0].arrival is not None
    end = chain[-1][0].position(chain[-1][2])
    assert math.hypot(end.x - 0.0, end.y - 2.0) == pytest.approx(1.0, abs=1e-6)


@given(heading=st.floats(-math.pi, math.pi), bearing=st.floats(-math.pi, math.pi),
       dist=st.floats(1.01, 40.0))
@example(heading=0.0, bearing=math.pi / 2, dist=2.0)  # D inside C+: the CC path
@example(heading=0.0, bearing=math.pi, dist=1.01)  # D right behind, just outside capture
@settings(max_examples=40)
def test_free_heading_flight_arrives_on_a_continuous_path(heading, bearing, dist):
    """From any heading a lone flight reaches its capture circle on a continuous chain."""
    dx, dy = dist * math.cos(bearing), dist * math.sin(bearing)
    res = fly([Flight(0.0, 0.0, heading, dx, dy)], "none", record=True)
    rec = res.flights[0]
    assert rec.arrival is not None
    assert 0.0 < rec.efficiency <= 1.0 + 1e-12
    chain = res.chains[0]
    assert joint_problems(chain, OMEGA_MAX) == []
    end = chain[-1][0].position(chain[-1][2])
    assert math.hypot(end.x - dx, end.y - dy) == pytest.approx(1.0, abs=1e-6)


# ---------------------------------------------------------------------------------------
# invariants of whole runs
# ---------------------------------------------------------------------------------------

def test_cli_json_is_the_same_for_one_and_two_workers(capsys):
    """The same seeds give the same JSON document (timings aside) on one or two workers."""
    docs = []
    for workers in ("1", "2"):
        code = main(["--density", "8", "--window", "600", "--runs", "2", "--seed", "5",
                     "--json", "--quiet", "--workers", workers])
        out = capsys.readouterr().out
        assert code == 0
        docs.append(without_timing(json.loads(out)))
    assert docs[0] == docs[1]
    assert [r["seed"] for r in docs[0]["runs"]] == [5, 6]


def test_run_many_returns_results_in_seed_order():
    """run_many gives, in seed order, exactly the runs simulate gives one by one."""
    params = replace(SMALL, density=6)
    seeds = [11, 3, 7]
    many = run_many(params, seeds, law="ripna", workers=1)
    assert [r.seed for r in many] == seeds
    for res in many:
        alone = simulate(params, res.seed)
        assert without_timing(res.to_dict(detail=True)) == without_timing(
            alone.to_dict(detail=True))
    summary = summarize_runs(many)
    mean = sum(r.metrics.near_misses for r in many) / len(many)
    assert summary["near_misses"]["mean"] == pytest.approx(mean)
    assert summary["near_misses"]["n"] == 3


def pair_separations(res: RunResult, ts: np.ndarray) -> dict[tuple[int, int], np.ndarray]:
    """Sampled separation (mi) of every pair of a recorded run (NaN where one is absent)."""
    pos = {i: sample_chain(c, ts) for i, c in res.chains.items()}
    ids = sorted(pos)
    out = {}
    for k, a in enumerate(ids):
        ax, ay = pos[a]
        for b in ids[k + 1:]:
            bx, by = pos[b]
            out[(a, b)] = np.hypot(bx - ax, by - ay)
    return out


def missed_near_misses(res: RunResult) -> list[str]:
    """Disagreements between the reported incidents and a dense replay of the chains."""
    ts = np.arange(0.0, res.window_end + DT, DT)
    by_pair: dict[tuple[int, int], list[Incident]] = {}
    for inc in res.incidents:
        by_pair.setdefault((inc.a, inc.b), []).append(inc)
    lip = 2.0 * V * DT  # mi: how much a sample can sit above the exact minimum
    problems = []
    with np.errstate(invalid="ignore"):
        for pair, d in pair_separations(res, ts).items():
            covered = np.zeros(ts.shape, dtype=bool)
            for inc in by_pair.get(pair, []):
                covered |= (ts >= inc.start - 1e-9) & (ts <= inc.end + 1e-9)
                inside = d[(ts > inc.start) & (ts < inc.end)]
                if inc.end - inc.start > 0.2 and not np.any(inside < NEAR_MISS + 1e-9):
                    problems.append(f"incident without samples below 5 mi: {inc}")
                if inside.size and not (inc.min_separation <= np.nanmin(inside) + 1e-9
                                        <= inc.min_separation + lip + 2e-9):
                    problems.append(f"minimum {inc.min_separation} vs sampled "
                                    f"{np.nanmin(inside)}: {inc}")
            lost = np.flatnonzero((d < NEAR_MISS) & ~covered)
            if lost.size:
                problems.append(f"pair {pair} below 5 mi at t = {ts[lost[0]]} s "
                                f"({lost.size} samples) in no incident")
    return problems


@given(seed=st.integers(0, 2**31 - 1), density=st.integers(6, 10),
       law=st.sampled_from(["none", "ripna"]))
@settings(max_examples=12)
def test_no_near_miss_interval_is_missed(seed, density, law):
    """Every sampled stretch below 5 mi lies in a reported incident, and vice versa."""
    res = fly_random(density, seed, law)
    assert missed_near_misses(res) == []


@pytest.mark.slow
@given(seed=st.integers(0, 2**31 - 1), density=st.integers(6, 10),
       law=st.sampled_from(["none", "ripna"]))
@settings(max_examples=300)
def test_no_near_miss_interval_is_missed_in_many_runs(seed, density, law):
    """The dense replay agrees with the reported incidents over hundreds of runs."""
    res = fly_random(density, seed, law)
    assert missed_near_misses(res) == []


def test_window_minimum_separation_matches_the_replay():
    """The run's minimum separation is the sampled one within the sampling error."""
    for seed in range(4):
        res = fly_random(8, seed, "ripna")
        ts = np.arange(res.window_start, res.window_end, DT)
        dmin = min(np.nanmin(d) for d in pair_separations(res, ts).values()
                   if not np.all(np.isnan(d)))
        assert res.metrics.min_separation <= dmin + 1e-9
        assert dmin <= res.metrics.min_separation + 2.0 * V * DT + 1e-9


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_events_are_processed_in_time_order(seed):
    """The engine processes events in non-decreasing time, whatever their kinds."""
    eng = EventEngine(replace(SMALL, density=10), seed, None, "ripna", False)
    times: list[float] = []
    eng.observe(lambda e, live: times.append(e.t))
    res = eng.run()
    assert len(times) == sum(res.event_counts.values()) - res.event_counts["repairs"] + 1
    assert all(b >= a for a, b in pairwise(times))
    assert times[-1] == res.window_end


def joint_problems(chain: tuple[tuple[Segment, float, float], ...], omega: float,
                   pos_tol: float | None = None) -> list[str]:
    """Gaps, jumps in position or heading, and excess turn rates along one chain.

    ``pos_tol`` None allows rounding of the segments' own coordinates (an arc stores
    its centre and radius, so a point on it is known to about 1e-16 of those).
    """
    problems = []
    for (s1, _, t1), (s2, t2, _) in pairwise(chain):
        if t1 != t2:
            problems.append(f"gap [{t1}, {t2}]")
        p1, p2 = s1.position(t1), s2.position(t2)
        jump = math.hypot(p1.x - p2.x, p1.y - p2.y)
        tol = pos_tol
        if tol is None:
            scale = max(_magnitude(s1), _magnitude(s2))
            tol = 1e-9 + 4.0 * np.finfo(float).eps * scale
        if jump > tol:
            problems.append(f"position jump {jump} mi at t = {t1}")
        turn = abs(wrap_angle(s1.heading(t1) - s2.heading(t2)))
        if turn > 1e-9:
            problems.append(f"heading jump {turn} rad at t = {t1}")
    for seg, t0, _ in chain:
        if abs(seg.turn_rate) > omega * (1.0 + 1e-12):
            problems.append(f"turn rate {seg.turn_rate} rad/s at t = {t0}")
    return problems


def _magnitude(seg: Segment) -> float:
    if isinstance(seg, Arc):
        return max(abs(seg.cx), abs(seg.cy), seg.r)
    return max(abs(seg.x0), abs(seg.y0))


@pytest.mark.parametrize("seed", range(6))
def test_trajectory_is_continuous_at_every_joint(seed):
    """Recorded chains join in position and heading, turn within omega_max, start at spawn."""
    res = fly_random(8, seed, "ripna")
    for rec in res.flights:
        chain = res.chains[rec.ident]
        assert joint_problems(chain, OMEGA_MAX) == []
        seg, t0, _ = chain[0]
        start = seg.position(t0)
        assert t0 == rec.spawn_time
        assert math.hypot(start.x - rec.x, start.y - rec.y) < 1e-9
        if rec.arrival is not None:
            assert chain[-1][2] == rec.arrival


@pytest.mark.parametrize(("density", "seed"), [(8, 0), (10, 66)])
def test_trajectory_is_continuous_to_1e9_mi_at_every_joint(density, seed):
    """Every joint of every recorded chain matches in position to 1e-9 mi, flat."""
    # regression: proportional-tail arcs of radius 1e6..1e8 mi (stored as centre and
    # radius) used to jump by up to 2e-8 mi at their joints in these two runs
    res = fly_random(density, seed, "ripna")
    assert all(joint_problems(c, OMEGA_MAX, pos_tol=1e-9) == [] for c in res.chains.values())


def unanswered_conflicts(res: RunResult, p: Params) -> list[str]:
    """Sampled instants at which an aircraft not avoiding is in RIPNA conflict.

    Conflict as docs/model.md, 'Collision prediction' defines it on the true states, with
    margins that keep rounding out: ZEM below R_des (1 - 1e-5) (the engine counts a ZEM
    within 1e-6 of R_des as R_des), 1e-3 s < t_go < 1e4 s (a longer t_go is a formation flight whose
    relative velocity is all rounding), |w| above twice W_FLOOR. Modes come from the
    run's recorded (time, mode) log.
    """
    ts = np.arange(0.0, res.window_end, DT)
    state = {i: _sample_states(c, ts) for i, c in res.chains.items()}
    problems = []
    for i, log in res.modes.items():
        times = np.array([t for t, _, _ in log])
        k = np.searchsorted(times, ts, "right") - 1
        modes = np.array([m for _, m, _ in log] + ["none"])[k]  # k = -1: not spawned yet
        idle = (modes != "avoid") & (ts - times[np.maximum(k, 0)] > 1e-6) & (k >= 0)
        xi, yi, ui, vi = state[i]
        for j, (xj, yj, uj, vj) in state.items():
            if j == i:
                continue
            rx, ry, wx, wy = xj - xi, yj - yi, uj - ui, vj - vi
            with np.errstate(invalid="ignore", divide="ignore"):
                ww = wx * wx + wy * wy
                t_go = -(rx * wx + ry * wy) / ww
                zem = np.abs(rx * wy - ry * wx) / np.sqrt(ww)
                bad = (idle & (np.hypot(rx, ry) < p.r_sen * (1 - 1e-9)) & (t_go > 1e-3)
                       & (t_go < 1e4) & (zem < p.r_des * (1 - 1e-5))
                       & (ww > 4.0 * W_FLOOR * W_FLOOR))
            if bad.any():
                first = np.flatnonzero(bad)
                problems.append(f"aircraft {i} not avoiding while in conflict with {j} "
                                f"from t = {ts[first[0]]:.2f} s for {first.size * DT:.2f} s "
                                f"(ZEM {zem[first[0]]:.4f} mi)")
    return problems


def _sample_states(chain: tuple[tuple[Segment, float, float], ...], ts: np.ndarray,
                   ) -> tuple[np.ndarray, ...]:
    """Position (mi) and velocity (mi/s) of a chain at ``ts``; NaN outside it."""
    out = np.full((4, ts.size), np.nan)
    last = len(chain) - 1
    for n, (seg, t0, t1) in enumerate(chain):
        i0 = int(np.searchsorted(ts, t0, "left"))
        i1 = int(np.searchsorted(ts, t1, "right" if n == last else "left"))
        if i1 <= i0:
            continue
        tt = ts[i0:i1]
        if isinstance(seg, Arc):
            th = seg.phase0 + seg.sense * seg.v / seg.r * (tt - seg.t0)
            out[:, i0:i1] = (seg.cx + seg.r * np.cos(th), seg.cy + seg.r * np.sin(th),
                             -seg.sense * seg.v * np.sin(th), seg.sense * seg.v * np.cos(th))
        else:
            c, s = math.cos(seg.psi), math.sin(seg.psi)
            d = seg.v * (tt - seg.t0)
            out[:, i0:i1] = (seg.x0 + d * c, seg.y0 + d * s, np.full(tt.shape, seg.v * c),
                             np.full(tt.shape, seg.v * s))
    return tuple(out)


@pytest.mark.parametrize("tau", HEAD_ON_TAUS)
def test_ripna_head_on_never_leaves_a_conflict_unanswered(tau):
    """Answered at the onset, an aircraft of the head-on pair in conflict is avoiding."""
    p = replace(Params(), tau=tau, reaction="onset")
    res = fly(list(head_on().flights), "ripna", record=True, tau=tau, reaction="onset")
    assert unanswered_conflicts(res, p) == []


@pytest.mark.parametrize("seed", range(4))
def test_ripna_never_leaves_a_conflict_unanswered(seed):
    """Answered at the onset, an aircraft in RIPNA conflict is always in its avoid mode."""
    res = fly_random(8, seed, "ripna", reaction="onset")
    assert unanswered_conflicts(res, replace(SMALL, density=8, reaction="onset")) == []


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4, 64))
def test_ripna_never_leaves_a_conflict_unanswered_in_many_runs(seed):
    """The conflict invariant over sixty random runs."""
    res = fly_random(8, seed, "ripna", reaction="onset")
    assert unanswered_conflicts(res, replace(SMALL, density=8, reaction="onset")) == []


@pytest.mark.parametrize("law", ["none", "ripna"])
def test_no_state_repairs_in_random_runs(law):
    """Random runs of both laws, noiseless and noisy, never need a state repair."""
    for seed in range(3):
        fly_random(8, seed, law, record=False)
        fly_random(8, seed, law, record=False, pos_noise=0.1, heading_noise_deg=2.0)


class _SpawnScreen:
    """Screened spawns: the event engine finds entering aircraft's pairs as beyond DENSE_MAX.

    That is, from the positions of the last broad phase; the look-ups are counted.
    """

    def __enter__(self) -> _SpawnScreen:
        self.calls = 0
        self.near_point = aircraft_module.near_point

        def counted(*args: Any) -> np.ndarray:
            self.calls += 1
            return self.near_point(*args)

        aircraft_module.DENSE_MAX, aircraft_module.near_point = 0, counted
        return self

    def __exit__(self, *exc: object) -> None:
        aircraft_module.DENSE_MAX, aircraft_module.near_point = DENSE_MAX, self.near_point


@pytest.mark.parametrize(("law", "noise"), [("ripna", 0.0), ("sgta", 0.0), ("ripna", 0.1)])
def test_entering_aircraft_find_their_pairs_from_the_last_broad_phase(law, noise):
    """Pairs looked up from the last broad phase's positions: the same run, bit for bit.

    The same as with a pass over every aircraft at each entry.
    """
    every = fly_random(30, 3, law, pos_noise=noise).to_dict(detail=True)
    with _SpawnScreen() as screen:
        screened = fly_random(30, 3, law, pos_noise=noise).to_dict(detail=True)
    assert screen.calls > 20  # most of the 30 spawns, and the replacements
    assert without_timing(screened) == without_timing(every)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.floats(-30.0, 30.0), st.floats(-30.0, 30.0),
                          st.floats(0.0, 2 * math.pi), st.sampled_from([None, 0.3, 0.5])),
                min_size=1, max_size=4, unique_by=lambda s: s[:2]),
       st.lists(st.tuples(st.integers(0, 3), st.floats(1.0, 150.0), st.floats(4.0, 14.0),
                          st.floats(0.0, 2 * math.pi), st.sampled_from([None, 0.5])),
                min_size=1, max_size=8, unique_by=lambda s: s[:2]),
       st.sampled_from([20.0, 60.0]))
def test_screened_spawns_find_every_pair_of_mixed_speed_traffic(leaders, followers, period):
    """Screened spawns near where a fast aircraft has flown since the last broad phase.

    Flights of mixed speeds: the screened look-up of their pairs changes nothing in the
    run. Leaders enter at t = 0; each follower enters at its time, 4-14 mi from the point its
    leader reaches then if it flies straight.
    """
    flights = [toward(x, y, x + 80.0 * math.cos(a), y + 80.0 * math.sin(a), 0.0, speed)
               for x, y, a, speed in leaders]
    for k, t, off, bearing, speed in followers:
        x, y, a, v = leaders[k % len(leaders)]
        v = V if v is None else v
        px = x + v * t * math.cos(a) + off * math.cos(bearing)
        py = y + v * t * math.sin(a) + off * math.sin(bearing)
        flights.append(toward(px, py, px - 50.0 * math.cos(a), py - 50.0 * math.sin(a), t,
                              speed))
    every = fly(flights, broadphase_period=period, record=True).to_dict(detail=True)
    with _SpawnScreen():
        screened = fly(flights, broadphase_period=period, record=True).to_dict(detail=True)
    assert without_timing(screened) == without_timing(every)


def test_noisy_runs_are_reproducible():
    """A noisy run repeated with its seed gives the same result, timings aside."""
    kw = {"pos_noise": 0.1, "heading_noise_deg": 2.0}
    first = fly_random(8, 21, "ripna", record=False, **kw).to_dict(detail=True)
    again = fly_random(8, 21, "ripna", record=False, **kw).to_dict(detail=True)
    assert without_timing(first) == without_timing(again)


def test_noise_differs_across_seeds_and_only_noise_does():
    """With explicit flights the seed changes a noisy run but not a noiseless one."""
    flights = list(head_on().flights)
    quiet = [fly(flights, "ripna", seed=s).to_dict(detail=True) for s in (0, 1)]
    assert without_timing(quiet[0]) | {"seed": 0} == without_timing(quiet[1]) | {"seed": 0}
    noisy = [fly(flights, "ripna", seed=s, pos_noise=0.2, heading_noise_deg=2.0)
             for s in (0, 1)]
    assert noisy[0].metrics.min_separation != noisy[1].metrics.min_separation
    assert [f.arrival for f in noisy[0].flights] != [f.arrival for f in noisy[1].flights]


# ---------------------------------------------------------------------------------------
# the Zeno guard and misbehaving laws
# ---------------------------------------------------------------------------------------

class _Runaway(Exception):
    """Raised by a test law called far more often than a guarded engine would call it."""


def _constant(command: Command, calls: int = 5000, trigger: str = "none",
              uses_neighbours: bool = False) -> LawSpec:
    count = [0]

    def decide(own, dest, observations, params):
        count[0] += 1
        if count[0] > calls:
            raise _Runaway(f"{calls} decisions, last at t = {own.t!r} s")
        return command

    return LawSpec("constant", decide, trigger, uses_neighbours)  # type: ignore[arg-type]


def test_holds_that_do_not_advance_the_clock_raise():
    """A hold too short to move the clock (10 s + 1e-18 s) is a Zeno loop: SimulationError."""
    law = _constant(Command(0.0, 1e-18, "zeno"))
    with pytest.raises(SimulationError, match="Zeno"):
        fly([toward(0.0, 0.0, 50.0, 0.0, spawn_time=10.0)], law, max_events_per_instant=50)


@pytest.mark.parametrize("command", [
    Command(2.0 * OMEGA_MAX, 1.0, "too fast"),
    Command(-1.5 * OMEGA_MAX, 1.0, "too fast"),
    Command(math.nan, 1.0, "nan rate"),
    Command(0.0, 0.0, "no hold"),
    Command(0.0, -1.0, "negative hold"),
    Command(0.0, math.nan, "nan hold"),
], ids=lambda c: c.mode)
def test_commands_outside_the_limits_raise(command):
    """A law commanding |u| > omega_max or a hold that is not > 0 gives SimulationError."""
    with pytest.raises(SimulationError, match="constant"):
        fly([toward(0.0, 0.0, 50.0, 0.0)], _constant(command))


@pytest.mark.parametrize("engine", ["event", "stepped"])
@pytest.mark.parametrize(("returned", "message"), [
    ((0.0, 1.0, "a plain tuple"), "not a Command"),
    (None, "not a Command"),
    (Command(0.0, 1.0, None), "mode = None"),  # type: ignore[arg-type]
], ids=["plain tuple", "None", "mode None"])
def test_a_law_that_returns_no_command_raises(returned, message, engine):
    """A law must return a Command whose mode is a str; else SimulationError names the law.

    In both engines, which share the check.
    """
    with pytest.raises(SimulationError, match=f"constant.*{message}"):
        run_one(replace(Params(), dt=0.5), 0, law=_constant(returned), engine=engine,
                flights=[toward(0.0, 0.0, 50.0, 0.0)])


@pytest.mark.parametrize(("spawn", "hold"), [(10.0, 1e-12), (0.0, 1e-300)])
def test_sub_resolution_holds_end_the_run(spawn, hold):
    """A law that only ever holds far below root_tol ends the run, never hangs it."""
    # regression: the guard once counted only events at exactly the same time, and such
    # holds crept forward for ever (5000 decisions reached t = 10 + 5e-9 s)
    law = _constant(Command(0.0, hold, "tiny"))
    with pytest.raises(SimulationError):
        fly([toward(0.0, 0.0, 50.0, 0.0, spawn_time=spawn)], law, max_events_per_instant=50)


def _deaf(calls: int = 5000) -> LawSpec:
    """A law that asks to be told of conflicts and then ignores them."""
    count = [0]

    def decide(own, dest, observations, params):
        count[0] += 1
        if count[0] > calls:
            raise _Runaway(f"{calls} decisions, last at t = {own.t!r} s")
        return none.decide(own, dest, observations, params)

    return LawSpec("deaf", decide, "conflict", True)


def test_a_law_that_ignores_its_conflicts_ends_the_run():
    """A trigger='conflict' law that never avoids still finishes, or raises: no hang."""
    # regression: a conflict left standing was re-asked every 1e-8 s, ~1e8 decisions per
    # simulated second of the head-on pair from t = 324 s
    try:
        res = fly(list(head_on().flights), _deaf(), max_events_per_instant=50)
    except SimulationError:
        return
    assert res.metrics.airborne_at_end == 0


def test_ripna_pair_held_at_the_zem_threshold_does_not_loop():
    """A RIPNA pair flying mirror-image turns at ZEM = R_des is decided once, not per ulp."""
    # regression: from t = 15.0109 s mirror-image Dubins turns hold the pair (0, 1) at
    # ZEM = R_des (1 - 1e-6); the engine's predicate said conflict, RIPNA's none, and
    # the onset found 1-2 ulps after t was re-asked every few ulps until the Zeno guard
    res = fly_random(6, 327, "ripna")
    assert missed_near_misses(res) == []


def test_an_unreachable_density_ends_the_run():
    """Random flights whose density can never be reached end with an error, not a hang."""
    # regression: with ~14 airborne at most the window never opened and spawns went on
    # every 5 s for ever
    p = replace(Params(), density=40, outer_radius=10.0, inner_radius=5.0, window=100.0)
    law = LawSpec("counted", _deaf(1000).decide, "none", False)
    with pytest.raises((SimulationError, ValueError)):
        simulate(p, 0, None, law)
