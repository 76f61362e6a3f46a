"""The event engine's grid clock is the synchronous loop's.

Ticks computed one way, spawns at one instant seen by one another, a sliding pair
answered at the tick where the law's own test flips. Units: miles, seconds, radians.
"""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ripna_events.app.runner import run_one
from ripna_events.geometry.conflict import tick_index
from ripna_events.model.params import Params
from ripna_events.model.scenario import ring_encounter, toward

TAUS = st.sampled_from([0.005, 0.01, 0.02, 0.05, 0.1, 0.3, 0.5, 1.0])


@given(t0=st.floats(0.0, 1000.0), tau=TAUS, k=st.integers(0, 2_000_000))
def test_a_time_at_a_tick_is_that_tick(t0, tau, k):
    """A tick computed as t0 + k tau is recognised as tick k, whatever the rounding."""
    assert tick_index(t0, tau, t0 + k * tau) == k


@given(t0=st.floats(0.0, 1000.0), tau=TAUS, dt=st.floats(0.0, 20_000.0))
def test_the_tick_at_or_after_a_time_is_the_first_one(t0, tau, dt):
    """tick_index gives the first tick at or after t, each tick computed as t0 + k tau."""
    t = t0 + dt
    k = tick_index(t0, tau, t)
    assert t0 + k * tau >= t
    assert t0 + (k - 1) * tau < t


@pytest.mark.parametrize("engine", ["event", "stepped"])
def test_aircraft_spawning_together_see_one_another(engine):
    """Two aircraft launched head-on 9 mi apart at one instant both avoid from that instant.

    The event engine used to decide the first before the second had appeared.
    """
    p = replace(Params(tau=0.01, dt=0.01), capture=0.1)
    flights = [toward(-4.5, 0.0, 40.0, 0.0), toward(4.5, 0.0, -40.0, 0.0)]
    res = run_one(p, 0, "ripna", engine, flights, record=True)
    assert res.modes is not None
    assert res.modes[0][0] == (0.0, "avoid", 1)
    assert res.modes[1][0] == (0.0, "avoid", 0)


@pytest.mark.slow
def test_a_sliding_encounter_follows_the_stepped_engine_at_tau_equal_to_dt():
    """Three aircraft sliding along ZEM = R_des fly alike in both engines at tau = dt.

    The pairs of encounter 48 (paper rule) slide along ZEM = R_des: at tau = dt = 0.01 s
    the event engine takes the stepped engine's decisions, so the two agree to 1e-3 in
    every efficiency and in the minimum separation. Before the grid searched flat ZEM
    intervals tick by tick they parted by 0.005 in efficiency.
    """
    p = Params(capture=0.1, tau=0.01, dt=0.01).updated({"ripna.rule": "paper"})
    flights = ring_encounter(3, 48, radius=20.0)
    event = run_one(p, 0, "ripna", "event", flights)
    stepped = run_one(p, 0, "ripna", "stepped", flights)
    _assert_close(event, stepped, 1e-3)


def _assert_close(event, stepped, tol):
    """Minimum separations within tol mi and every flight's efficiency within tol."""
    assert event.metrics.min_separation == pytest.approx(stepped.metrics.min_separation,
                                                         abs=tol)
    for e, s in zip(event.flights, stepped.flights, strict=True):
        assert e.efficiency is not None
        assert s.efficiency is not None
        assert abs(e.efficiency - s.efficiency) <= tol


def _off_grid(res, tau):
    """The logged decisions of ``res`` that are neither at a spawn nor on the tau grid."""
    assert res.modes is not None
    t0 = min(log[0][0] for log in res.modes.values())
    spawns = {f.spawn_time for f in res.flights}
    return [(i, t) for i, log in res.modes.items() for t, _, _ in log
            if t not in spawns and t != t0 + tick_index(t0, tau, t) * tau]


@pytest.mark.parametrize("seed", [0, 5])
def test_a_synchronous_law_decides_only_on_the_grid(seed):
    """With reaction "synchronous" every decision but a spawn's falls on a tick t0 + k tau.

    The Dubins switches and handovers included; with "grid" those stay exact.
    """
    flights = ring_encounter(3 + seed % 4, seed, radius=20.0)
    sync = run_one(Params(capture=0.1, reaction="synchronous"), 0, "ripna", "event", flights,
                   record=True)
    grid = run_one(Params(capture=0.1, reaction="grid"), 0, "ripna", "event", flights,
                   record=True)
    assert _off_grid(sync, 0.5) == []
    assert _off_grid(grid, 0.5) != []  # the exact Dubins switches
    assert all(f.arrival is not None for f in sync.flights)


@pytest.mark.slow
def test_a_synchronous_event_engine_follows_the_stepped_engine_at_tau_equal_to_dt():
    """With every decision on the grid the event engine flies the stepped trajectories.

    Encounter 37 (4 aircraft, gradient rule) at tau = dt = 0.01 s: with every decision
    on the grid the event engine flies the stepped engine's trajectories (to 1e-3 in
    every efficiency and in the minimum separation); with exact Dubins switches
    ("grid") it passes 0.13 mi further away.
    """
    p = Params(capture=0.1, tau=0.01, dt=0.01).updated({"ripna.rule": "gradient"})
    flights = ring_encounter(4, 37, radius=20.0)
    stepped = run_one(p, 0, "ripna", "stepped", flights)
    sync = run_one(replace(p, reaction="synchronous"), 0, "ripna", "event", flights)
    grid = run_one(p, 0, "ripna", "event", flights)
    _assert_close(sync, stepped, 1e-3)
    assert abs(grid.metrics.min_separation - stepped.metrics.min_separation) > 0.1
