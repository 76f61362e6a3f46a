"""The time-stepped reference engine (engines/stepped.py)."""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from collections.abc import Sequence
from itertools import pairwise
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ripna_events.app.cli import main
from ripna_events.app.runner import run_one
from ripna_events.engines.broadphase import close_pairs
from ripna_events.engines.common import RunResult
from ripna_events.engines.stepped import SteppedEngine
from ripna_events.geometry import Line, Point
from ripna_events.laws import get_law
from ripna_events.laws.base import Command, LawSpec, Observation, Own
from ripna_events.model.params import ParameterError, Params
from ripna_events.model.scenario import Flight, toward

from .common import V, head_on, sample_positions

PACKAGE = Path(__file__).resolve().parent.parent / "ripna_events"
STEPS = (0.5, 0.1, 0.02)  # dt of the stepped engine = tau of the event engine, s


def _flights(enc_flights: Sequence[Any]) -> list[Flight]:
    return [toward(f.x, f.y, f.dest_x, f.dest_y) for f in enc_flights]


def _track(chain: Sequence[Any], ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (mi) of a recorded chain at the times ts (s) inside it."""
    xs, ys = np.full(ts.shape, np.nan), np.full(ts.shape, np.nan)
    for seg, t0, t1 in chain:
        m = (ts >= t0) & (ts <= t1)
        if m.any():
            xs[m], ys[m] = sample_positions(seg, ts[m])
    return xs, ys


def position_gap(a: RunResult, b: RunResult, step: float = 0.05) -> float:
    """Return the largest distance (mi) between the same aircraft in two recorded runs.

    Over the time both fly it, sampled every ``step`` s.
    """
    assert a.chains is not None
    assert b.chains is not None
    gap = 0.0
    for ident, ca in a.chains.items():
        cb = b.chains[ident]
        lo, hi = max(ca[0][1], cb[0][1]), min(ca[-1][2], cb[-1][2])
        ts = np.arange(lo, hi, step)
        xa, ya = _track(ca, ts)
        xb, yb = _track(cb, ts)
        gap = max(gap, float(np.nanmax(np.hypot(xa - xb, ya - yb))))
    return gap


def engine_gaps(flights: list[Flight], law: str = "ripna") -> list[tuple[float, float, float]]:
    """(step, position gap, largest arrival-time gap) of event (tau) vs stepped (dt)."""
    out = []
    # straight_tol ends the proportional tail at a fixed heading error (1e-5 rad by
    # default), which leaves an O(straight_tol * path length) floor between the engines'
    # tracks whatever the step; a tiny one isolates the convergence in dt and tau
    fine = 1e-9
    for h in STEPS:
        ev = run_one(Params(tau=h, straight_tol=fine), 0, law, "event", flights, record=True)
        st = run_one(Params(dt=h, straight_tol=fine), 0, law, "stepped", flights, record=True)
        arr = max(abs((fa.arrival or math.inf) - (fb.arrival or math.inf))
                  for fa, fb in zip(ev.flights, st.flights, strict=True))
        out.append((h, position_gap(ev, st), arr))
    return out


# ---------------------------------------------------------------------------------------
# the stepped engine flies the same trajectories as the event engine in the limit
# ---------------------------------------------------------------------------------------

def test_single_flight_trajectories_converge() -> None:
    """A flight that must turn to its destination: the engines' tracks differ by O(dt)."""
    # observed gaps: 2.0e-3, 1.5e-4, 5.7e-5 mi at 0.5, 0.1, 0.02 s
    gaps = engine_gaps([Flight(0.0, 0.0, math.pi / 2, 30.0, 0.0)])
    for h, gap, arr in gaps:
        assert gap <= 0.01 * h
        assert arr <= 0.002 * h
    assert gaps[-1][1] < gaps[0][1] / 5


@pytest.mark.parametrize("offset", [0.0, 1.0])
def test_head_on_trajectories_converge(offset: float) -> None:
    """A head-on encounter under RIPNA: the engines' tracks differ by O(dt)."""
    # observed gaps: offset 0: 5.3e-2, 1.1e-2, 2.1e-3 mi; offset 1: 3.4e-2, 4.5e-3, 1.7e-3
    gaps = engine_gaps(_flights(head_on(offset).flights))
    for h, gap, arr in gaps:
        assert gap <= 0.2 * h
        assert arr <= 0.5 * h
    assert gaps[-1][1] < gaps[0][1] / 10


def test_straight_flight_arrives_at_the_exact_capture_time() -> None:
    """With no turn the arrival time is the exact capture-circle crossing, whatever dt."""
    f = toward(0.0, 0.0, 40.0, 0.0)
    for dt in (0.7, 0.1):
        r = run_one(Params(dt=dt), 0, "none", "stepped", [f])
        assert r.flights[0].arrival == pytest.approx(39.0 / V, abs=1e-9)
        assert r.metrics.efficiency == pytest.approx(1.0, abs=1e-12)


def test_spawn_inside_a_step_holds_to_the_next_boundary() -> None:
    """A spawn between boundaries decides at its spawn time, then on the step grid."""
    asked: list[tuple[int, float]] = []
    ripna = get_law("ripna")

    def decide(own: Own, dest: Point, obs: Sequence[Observation], params: Params) -> Command:
        asked.append((own.ident, own.t))
        return ripna.decide(own, dest, obs, params)

    flights = [toward(0.0, 0.0, 40.0, 0.0), Flight(0.0, 30.0, math.pi / 2, 30.0, 30.0, 0.25)]
    r = run_one(Params(dt=0.5), 0, ripna._replace(decide=decide), "stepped", flights,
                record=True)
    assert r.chains is not None
    assert r.flights[1].spawn_time == 0.25
    assert r.chains[1][0][1] == 0.25
    times = [t for i, t in asked if i == 1]
    assert times[:3] == [0.25, 0.5, 1.0]
    assert all((t / 0.5).is_integer() for t in times[1:])


def test_stepped_rejects_an_oscillating_tail() -> None:
    """k_gain * dt >= 2 is refused with a message naming dt."""
    with pytest.raises(ParameterError, match="dt"):
        SteppedEngine(Params(dt=2.5, tau=0.5), 0)


# ---------------------------------------------------------------------------------------
# one law code for both engines
# ---------------------------------------------------------------------------------------

def _counting(spec: LawSpec, calls: Counter[str], tag: str) -> LawSpec:
    def decide(own: Own, dest: Point, obs: Sequence[Observation], params: Params) -> Command:
        calls[tag] += 1
        return spec.decide(own, dest, obs, params)

    return spec._replace(decide=decide)


def test_both_engines_call_the_law_they_are_given() -> None:
    """A counting wrapper around RIPNA's decide is called by both engines, and flies as RIPNA."""
    calls: Counter[str] = Counter()
    flights = _flights(head_on(1.0).flights)
    ripna = get_law("ripna")
    for engine in ("event", "stepped"):
        wrapped = run_one(Params(dt=0.5), 0, _counting(ripna, calls, engine), engine,
                          flights)
        plain = run_one(Params(dt=0.5), 0, "ripna", engine, flights)
        assert wrapped.flights == plain.flights
        assert wrapped.incidents == plain.incidents
    assert calls["event"] > 0
    assert calls["stepped"] > 0
    # the stepped engine asks every airborne aircraft once per step
    st = run_one(Params(dt=0.5), 0, _counting(ripna, calls, "count"), "stepped", flights)
    assert calls["count"] == st.event_counts["decisions"]


def test_stepped_engine_flies_what_the_law_commands() -> None:
    """A law that always flies straight makes the stepped engine fly straight."""
    straight = LawSpec("straight", lambda own, dest, obs, params: Command(0.0, math.inf, "s"),
                       "none", False)
    r = run_one(Params(dt=0.5), 0, straight, "stepped",
                [Flight(0.0, 0.0, 0.0, 0.0, 50.0)], record=True)
    assert r.chains is not None
    assert [type(c[0]) for c in r.chains[0]] == [Line]
    assert r.flights[0].arrival is None


def test_no_module_outside_laws_defines_the_ripna_turn() -> None:
    """RIPNA's radius law R_min exp(lambda ZEM / R_des) is written only under laws/."""
    turn = re.compile(r"exp\(.*\blam")
    found = [str(p.relative_to(PACKAGE)) for p in PACKAGE.rglob("*.py")
             if p.parent.name != "laws" and turn.search(p.read_text(encoding="utf-8"))]
    assert found == []
    assert turn.search((PACKAGE / "laws" / "ripna.py").read_text(encoding="utf-8"))


# ---------------------------------------------------------------------------------------
# reproducibility, pair search and the command line
# ---------------------------------------------------------------------------------------

def test_stepped_runs_are_deterministic() -> None:
    """The same seed gives the same stepped run, noise included."""
    p = Params(density=10, window=300.0, dt=0.5, pos_noise=0.1)

    def strip(r: RunResult) -> dict[str, Any]:
        d = r.to_dict(detail=True)
        del d["wall_s"], d["cpu_s"]
        return d

    a = run_one(p, 3, "ripna", "stepped", record=True)
    b = run_one(p, 3, "ripna", "stepped", record=True)
    assert strip(a) == strip(b)
    assert a.chains == b.chains
    assert a.engine == "stepped"


def test_close_pairs_sweep_matches_all_pairs() -> None:
    """The sweep used for many aircraft finds exactly the pairs of the all-pairs test."""
    rng = np.random.default_rng(7)
    xs, ys = rng.uniform(-120.0, 120.0, 400), rng.uniform(-120.0, 120.0, 400)
    i, j, d = close_pairs(xs, ys, 10.0)
    dx = xs[:, None] - xs[None, :]
    dy = ys[:, None] - ys[None, :]
    full = np.hypot(dx, dy)
    bi, bj = np.nonzero(np.triu(full < 10.0, 1))
    assert sorted(zip(i.tolist(), j.tolist(), strict=True)) == sorted(
        zip(bi.tolist(), bj.tolist(), strict=True))
    assert np.allclose(d, full[i, j])


def test_cli_runs_the_stepped_engine(capsys: pytest.CaptureFixture[str]) -> None:
    """``--engine stepped --dt 0.5 --density 10 --window 300`` runs and records dt."""
    assert main(["--engine", "stepped", "--dt", "0.5", "--density", "10",
                 "--window", "300", "--json", "--quiet"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["params"]["engine"] == "stepped"
    assert doc["params"]["dt"] == 0.5
    assert doc["runs"][0]["engine"] == "stepped"


# ---------------------------------------------------------------------------------------
# longer checks
# ---------------------------------------------------------------------------------------

@pytest.mark.slow
def test_stepped_metrics_approach_the_event_engine() -> None:
    """At density 20 the stepped engine's metrics are close to the event engine's.

    The near-miss count and efficiency of dt = 0.1 s are close to the event engine's at
    tau = 0.1 s (seed by seed, few runs).
    """
    for seed in range(3):
        ev = run_one(Params(tau=0.1, window=1500.0), seed, "ripna", "event")
        st = run_one(Params(dt=0.1, window=1500.0), seed, "ripna", "stepped")
        assert abs(ev.metrics.near_misses - st.metrics.near_misses) <= 2
        assert ev.metrics.efficiency is not None
        assert st.metrics.efficiency is not None
        assert abs(ev.metrics.efficiency - st.metrics.efficiency) < 0.02


def test_stepping_the_stepped_engine_to_the_end_is_its_run_bit_for_bit() -> None:
    """step() until peek() is infinite, then run(): run()'s result bit for bit."""
    from ripna_events.app.runner import result_digest

    params = Params(outer_radius=30.0, inner_radius=25.0, window=60.0, density=6, dt=0.5)
    eng = SteppedEngine(params, 1, record=True)
    boundaries: list[float] = []
    eng.observe(boundaries.append)
    while (t := eng.peek()) < math.inf:
        eng.step()
        assert eng.now == t
    stepped = eng.run()
    assert result_digest(stepped) == result_digest(SteppedEngine(params, 1, record=True).run())
    assert len(boundaries) == stepped.event_counts["steps"]
    assert all(b - a == pytest.approx(0.5) for a, b in pairwise(boundaries))
    part = SteppedEngine(params, 1)
    res = part.run(until=boundaries[-1] - 10.0)
    assert res.window_end == boundaries[-1] - 10.0
    assert part.peek() == math.inf
