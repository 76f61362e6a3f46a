"""The readings of the test case that the paper leaves open: near-miss hysteresis, spawns that wait.

The event engine's incidents under a hysteresis are checked against dense sampling of
the recorded chains (an independent oracle); spawns that wait against the positions of
the aircraft airborne at each spawn.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ripna_events.app.runner import run_one
from ripna_events.model.params import ParameterError, Params
from ripna_events.model.scenario import flight_stream, random_flight, ring_encounter
from tests.common import chain_poses, sample_chain

STEP = 0.02  # s, the oracle's sampling step
TOL = 1e-6  # mi


def _separations(result, a: int, b: int, ts: np.ndarray) -> np.ndarray:
    ax, ay = sample_chain(result.chains[a], ts)
    bx, by = sample_chain(result.chains[b], ts)
    return np.hypot(bx - ax, by - ay)


@settings(max_examples=12, deadline=None)
@given(n=st.integers(3, 5), seed=st.integers(0, 10_000), h=st.floats(0.005, 1.0),
       r_des=st.sampled_from([5.0, 5.5, 6.0]))
def test_hysteresis_incidents_match_dense_sampling(n: int, seed: int, h: float,
                                                   r_des: float) -> None:
    """Under a hysteresis h, incidents open below 5 mi, close above 5 + h, and cover every dip."""
    flights = ring_encounter(n, seed, radius=25.0)
    params = Params(r_des=r_des, near_miss_hysteresis=h)
    res = run_one(params, 0, flights=flights, law="ripna", record=True)
    plain = run_one(Params(r_des=r_des), 0, flights=flights, law="ripna", record=True)
    assert res.chains is not None
    assert plain.chains is not None
    # the metric does not steer: the same trajectories, and no more incidents than at h = 0
    assert repr(res.chains) == repr(plain.chains)
    assert len(res.incidents) <= len(plain.incidents)
    assert res.event_counts["repairs"] == 0
    arrivals = {f.ident: f.arrival for f in res.flights}
    for a in range(n):
        for b in range(a + 1, n):
            mine = [i for i in res.incidents if (i.a, i.b) == (a, b)]
            t_end = min(res.chains[a][-1][2], res.chains[b][-1][2])
            ts = np.arange(0.0, t_end, STEP)
            d = _separations(res, a, b, ts)
            inside = np.zeros(ts.shape, bool)
            for inc in mine:
                span = (ts > inc.start) & (ts < inc.end)
                inside |= (ts >= inc.start) & (ts <= inc.end)
                assert np.all(d[span] < 5.0 + h + TOL)
                poses = chain_poses(res.chains, inc.end)
                if not inc.censored and inc.end not in (arrivals[a], arrivals[b]):
                    (xa, ya, _), (xb, yb, _) = poses[a], poses[b]
                    assert math.hypot(xb - xa, yb - ya) == pytest.approx(5.0 + h, abs=TOL)
            assert np.all(inside[d < 5.0 - TOL]), "a dip below 5 mi outside every incident"


def test_hysteresis_merges_the_dips_of_a_sliding_pair() -> None:
    """At R_des = 5 mi a small hysteresis turns many dips below 5 mi into far fewer incidents."""
    base = Params(density=20, r_des=5.0, window=600.0)
    dips = run_one(base, 0).metrics
    merged = run_one(base.updated({"near_miss_hysteresis": 0.05}), 0).metrics
    assert merged.near_misses < dips.near_misses
    assert merged.distinct_pairs == dips.distinct_pairs
    assert merged.efficiency == dips.efficiency


def test_stepped_hysteresis_keeps_an_incident_open_between_the_radii() -> None:
    """The stepped engine's incidents under a hysteresis are no more than at h = 0."""
    base = Params(density=10, r_des=5.0, window=300.0, dt=0.5)
    plain = run_one(base, 0, engine="stepped")
    merged = run_one(base.updated({"near_miss_hysteresis": 0.05}), 0, engine="stepped")
    assert len(merged.incidents) <= len(plain.incidents)
    assert merged.metrics.distinct_pairs == plain.metrics.distinct_pairs


@pytest.mark.parametrize("engine", ["event", "stepped"])
@pytest.mark.parametrize("wait", ["r_sen", "near_miss"])
def test_a_waiting_spawn_starts_clear_and_keeps_its_flight(engine: str, wait: str) -> None:
    """With spawn_wait no aircraft is within its radius of a start at the spawn; draws are kept."""
    params = Params(density=20, window=600.0, spawn_wait=wait, dt=0.5)
    radius = params.spawn_wait_radius
    res = run_one(params, 3, engine=engine, record=True)
    assert res.chains is not None
    rng = flight_stream(3)
    for f in res.flights:
        drawn = random_flight(rng, params, 0.0)
        assert (f.x, f.y, f.dest_x, f.dest_y) == (drawn.x, drawn.y, drawn.dest_x, drawn.dest_y)
        others = chain_poses({k: c for k, c in res.chains.items() if k != f.ident}, f.spawn_time)
        for k, (x, y, _) in others.items():
            arrived = next(g.arrival for g in res.flights if g.ident == k)
            if arrived != f.spawn_time:
                assert math.hypot(x - f.x, y - f.y) >= radius - 1e-9
    if wait == "r_sen":
        assert res.metrics.near_misses_spawn_born == 0


def test_spawn_wait_off_is_the_default_and_a_bad_name_is_refused() -> None:
    """spawn_wait defaults to none (no waits) and refuses an unknown radius name."""
    assert Params().spawn_wait == "none"
    assert Params().spawn_wait_radius == 0.0
    with pytest.raises(ParameterError, match="spawn_wait"):
        Params(spawn_wait="far").validate()
    with pytest.raises(ParameterError, match="near_miss_hysteresis"):
        Params(near_miss_hysteresis=-0.1).validate()
