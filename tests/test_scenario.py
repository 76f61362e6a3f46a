"""The random-flights test case and explicit flight lists.

The test case is that of docs/model.md, 'The random-flights test case'.

Units: miles, seconds. Schedules are checked against an independent reference built from
the same random stream, using the ``none`` law, whose flights go straight to the capture
circle so that every arrival time is known in closed form.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import replace

import numpy as np
import pytest

from ripna_events.engines import simulate
from ripna_events.model.metrics import FlightRecord
from ripna_events.model.params import Params
from ripna_events.model.scenario import Traffic, flight_stream, random_flight, toward

V = Params().speed


def drawn(rec: FlightRecord) -> tuple[float, float, float, float]:
    """The random part of a flight: start and destination (mi)."""
    return (rec.x, rec.y, rec.dest_x, rec.dest_y)


def reference_schedule(p: Params, seed: int) -> tuple[list[tuple[float, float, float, float,
                                                                 float]], float]:
    """Return the random-flights schedule for straight flights.

    That is [(spawn, x, y, dest_x, dest_y)] and the window start, built from the k-th
    draws of the run's stream.
    """
    rng = flight_stream(seed)
    spawns = []
    arrivals: list[float] = []

    def spawn(t: float) -> None:
        f = random_flight(rng, p, t)
        spawns.append((t, f.x, f.y, f.dest_x, f.dest_y))
        dist = math.hypot(f.dest_x - f.x, f.dest_y - f.y)
        heapq.heappush(arrivals, t + (dist - p.capture) / V)

    t = 0.0
    while True:
        while arrivals and arrivals[0] <= t:  # arrivals come before a spawn at equal t
            heapq.heappop(arrivals)  # during the ramp-up: not replaced
        spawn(t)
        if len(arrivals) >= p.density:
            start = t
            break
        t += p.spawn_interval
    end = start + p.window
    while arrivals and arrivals[0] <= end:
        spawn(heapq.heappop(arrivals))  # replaced at the same instant
    return spawns, start


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_flights_are_common_random_numbers_across_laws(seed):
    """The same seed gives the same sequence of starts and destinations for every law."""
    p = replace(Params(), density=12, window=600.0)
    runs = {law: simulate(p, seed, None, law) for law in ("none", "ripna")}
    seqs = {law: [drawn(f) for f in r.flights] for law, r in runs.items()}
    n = min(len(s) for s in seqs.values())
    assert n >= 12
    assert seqs["ripna"][:n] == seqs["none"][:n]
    # the ramp-up does not depend on the law either
    ramp = {law: [f.spawn_time for f in r.flights[:12]] for law, r in runs.items()}
    assert ramp["ripna"] == ramp["none"] == [5.0 * k for k in range(12)]


def test_traffic_draws_the_kth_flight_from_the_kth_pair_of_draws():
    """Traffic hands out random_flight draws of the seed's stream, in order."""
    p = Params()
    traffic = Traffic(p, 7)
    rng = flight_stream(7)
    for k in range(5):
        assert traffic.take(5.0 * k) == random_flight(rng, p, 5.0 * k)
    other = Traffic(p, 8).take(0.0)
    assert other != Traffic(p, 7).take(0.0)


def test_random_flights_start_on_the_outer_and_end_on_the_inner_circle():
    """Starts lie on the outer circle, destinations on the inner one, headed straight."""
    p = Params()
    rng = flight_stream(3)
    for k in range(200):
        f = random_flight(rng, p, float(k))
        assert math.hypot(f.x, f.y) == pytest.approx(p.outer_radius, rel=1e-12)
        assert math.hypot(f.dest_x, f.dest_y) == pytest.approx(p.inner_radius, rel=1e-12)
        assert f.psi == pytest.approx(math.atan2(f.dest_y - f.y, f.dest_x - f.x))
        assert f.spawn_time == float(k)


def test_ramp_up_spawns_every_5_s_until_density_then_the_window_starts():
    """N = 8 aircraft spawn at 0, 5, ..., 35 s; the window opens at 35 s and lasts 3000 s."""
    p = replace(Params(), density=8)
    res = simulate(p, 4, None, "none")
    assert [f.spawn_time for f in res.flights[:8]] == [5.0 * k for k in range(8)]
    assert res.window_start == 35.0
    assert res.window_end == 35.0 + 3000.0
    assert all(f.spawn_time > 35.0 for f in res.flights[8:])


TINY = replace(Params(), density=12, outer_radius=12.0, inner_radius=6.0, window=400.0)


@pytest.mark.parametrize(("seed", "stretched"), [(0, True), (1, False), (2, True), (5, True)])
def test_spawn_schedule_follows_the_spec(seed, stretched):
    """Spawns, window start and replacements match an independent reference of the schedule."""
    # circles of 12 / 6 mi: some flights arrive during the ramp-up, are not replaced, and
    # so stretch it beyond 5 (N - 1) s
    res = simulate(TINY, seed, None, "none")
    expected, start = reference_schedule(TINY, seed)
    assert res.window_start == start
    ramp_arrivals = [f for f in res.flights if f.arrival is not None and f.arrival < start]
    assert bool(ramp_arrivals) == stretched
    assert (start > 5.0 * (TINY.density - 1)) == stretched
    got = [(f.spawn_time, *drawn(f)) for f in res.flights]
    assert len(got) == len(expected)
    np.testing.assert_allclose(np.array(got), np.array(expected), rtol=0, atol=1e-6)


@pytest.mark.parametrize("seed", [0, 5])
def test_every_arrival_in_the_window_is_replaced_at_the_same_instant(seed):
    """After the window opens each arrival spawns a flight at its time: N stay airborne."""
    p = replace(TINY, window=200.0)
    for law in ("none", "ripna"):
        res = simulate(p, seed, None, law)
        arrivals = sorted(f.arrival for f in res.flights
                          if f.arrival is not None and f.arrival > res.window_start)
        later = sorted(f.spawn_time for f in res.flights if f.spawn_time > res.window_start)
        assert arrivals == later
        for t in np.linspace(res.window_start, res.window_end, 97)[1:-1]:
            aloft = sum(1 for f in res.flights
                        if f.spawn_time <= t and (f.arrival is None or f.arrival > t))
            assert aloft == p.density
        assert res.metrics.airborne_at_end == p.density


def test_explicit_flights_spawn_at_their_times_and_are_not_replaced():
    """Explicit flights spawn at their own times; the window opens at the first spawn."""
    flights = [toward(0.0, 0.0, 30.0, 0.0, spawn_time=10.0),
               toward(0.0, 50.0, 30.0, 50.0, spawn_time=25.0),
               toward(0.0, -50.0, 30.0, -50.0, spawn_time=40.0)]
    res = simulate(Params(), 0, flights, "none")
    assert [f.spawn_time for f in res.flights] == [10.0, 25.0, 40.0]
    assert res.window_start == 10.0
    assert res.metrics.spawned == 3
    assert res.metrics.airborne_at_end == 0
    assert [f.arrival for f in res.flights] == pytest.approx(
        [t + 29.0 / V for t in (10.0, 25.0, 40.0)])
    assert res.window_end == pytest.approx(40.0 + 29.0 / V)  # ends when the last arrives
