"""The event queue (engines/queue.py) and the event engine's events as its results show them.

The queue is checked against Python's own ordering of the keys ``(t, kind, a, b, seq)``;
the engine through what a run reports: ``event_counts`` per kind, stale events, and how
the counted events account for the incidents and arrivals it returns. The engine's
physics is in test_engine.py, the kinds' priorities in test_layout.py.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import replace
from typing import Any

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ripna_events.app.runner import result_digest
from ripna_events.engines import EventEngine, RunResult, SimulationError, simulate
from ripna_events.engines.event import Census
from ripna_events.engines.queue import KIND_NAMES, Event, EventQueue, Kind
from ripna_events.model.params import Params
from ripna_events.model.scenario import toward

from .common import head_on, plain_module

SMALL = Params(outer_radius=30.0, inner_radius=25.0, window=300.0, density=10)

pushes = st.lists(
    st.tuples(st.sampled_from([0.0, 1.0, 1.5, 2.0]) | st.floats(0.0, 100.0),
              st.sampled_from(list(Kind)), st.integers(-1, 3), st.integers(-1, 3),
              st.integers(0, 5)),
    max_size=200)


PLAIN = plain_module("ripna_events.engines.queue")  # the plain-Python heap


def _drain(q: Any) -> list[Any]:
    out = []
    while len(q):
        out.append(q.pop())
    return out


# ---------------------------------------------------------------------------------------
# the queue
# ---------------------------------------------------------------------------------------

@settings(max_examples=300)
@given(pushes)
@example([(1.0, Kind.DECISION, 0, -1, 0)] * 70)  # equal keys, past the first allocation
def test_queue_pops_in_the_total_order_of_its_keys(events):
    """Pops come in sorted (t, kind, a, b, seq) order whatever the order of the pushes.

    This holds for the queue the engine uses and for the plain-Python one alike.
    """
    want = sorted((t, kind, a, b, seq, version)
                  for seq, (t, kind, a, b, version) in enumerate(events, start=1))
    for q in (EventQueue(), PLAIN.EventQueue()):
        for t, kind, a, b, version in events:
            q.push(t, kind, a, b, version)
        assert len(q) == len(events)
        assert [tuple(e) for e in _drain(q)] == want


def test_equal_keys_pop_in_the_order_they_were_pushed():
    """Events equal in time, kind and ids come out first in, first out."""
    q = EventQueue()
    for version in range(5):
        q.push(3.0, Kind.CONFLICT, 2, 7, version)
    assert [e.version for e in _drain(q)] == [0, 1, 2, 3, 4]


@settings(max_examples=100)
@given(pushes, pushes)
def test_pops_interleaved_with_pushes_keep_the_order(first, second):
    """Pushing while popping (as the engine does) still pops each time the least key."""
    q = EventQueue()
    for t, kind, a, b, version in first:
        q.push(t, kind, a, b, version)
    live: list[tuple[Any, ...]] = [(t, k, a, b, s, v)
                                   for s, (t, k, a, b, v) in enumerate(first, start=1)]
    seq = len(first)
    for t, kind, a, b, version in second:
        seq += 1
        q.push(t, kind, a, b, version)
        live.append((t, kind, a, b, seq, version))
        least = min(live)
        assert q.peek() == least
        assert tuple(q.pop()) == least
        live.remove(least)
    assert [tuple(e) for e in _drain(q)] == sorted(live)


def test_an_event_carries_what_was_pushed():
    """A popped event has the pushed time (as a float), kind, ids, version and number."""
    q = EventQueue()
    q.push(4, Kind.SENSOR_IN, 3, 8, 12)
    q.push(2.5, Kind.ARRIVAL, 5)
    first = q.pop()
    assert (first.t, first.kind, first.a, first.b, first.version) == (2.5, Kind.ARRIVAL, 5,
                                                                      -1, 0)
    second = q.pop()
    assert type(second.t) is float
    assert second.t == 4.0
    assert second.kind is Kind.SENSOR_IN
    assert (second.a, second.b, second.version) == (3, 8, 12)
    assert (second.seq, first.seq) == (1, 2)  # numbered in the order of the pushes


def test_an_empty_queue_peeks_none_and_refuses_to_pop():
    """peek() of an empty queue is None; pop() raises IndexError."""
    q = EventQueue()
    assert q.peek() is None
    assert len(q) == 0
    with pytest.raises(IndexError):
        q.pop()
    q.push(1.0, Kind.SPAWN, 0)
    q.pop()
    assert q.peek() is None
    with pytest.raises(IndexError):
        q.pop()


# ---------------------------------------------------------------------------------------
# the engine's events, through its results
# ---------------------------------------------------------------------------------------

def test_event_counts_name_every_kind_then_stale_and_repairs():
    """event_counts has one entry per kind, in priority order, then stale and repairs."""
    r = simulate(SMALL, 0)
    assert list(r.event_counts) == [*KIND_NAMES, "stale", "repairs"]
    assert all(isinstance(n, int) and n >= 0 for n in r.event_counts.values())


@pytest.mark.parametrize("law", ["ripna", "none"])
@pytest.mark.parametrize("seed", [0, 1])
def test_every_popped_event_is_counted_once_or_stale(seed, law):
    """Each event popped before the window's end is counted under its kind or as stale.

    The window-end event, popped last, is counted under neither.
    """
    eng = EventEngine(SMALL, seed, None, law)
    seen: list[tuple[Event, bool]] = []
    eng.observe(lambda e, live: seen.append((e, live)))
    r = eng.run()
    c = r.event_counts
    handled = sum(c[k] for k in KIND_NAMES)
    assert len(seen) == handled + c["stale"] + 1
    assert sum(1 for _, live in seen if not live) == c["stale"]
    last, _ = seen[-1]
    assert last.kind is Kind.WINDOW_END
    assert last.t == r.window_end
    assert c["window_end"] == 0


@pytest.mark.parametrize("law", ["ripna", "none"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_incidents_open_and_close_at_their_events(seed, law):
    """Every incident opens at a near_in or a spawn and closes at a near_out, arrival or end.

    The arrival is one of the pair's; an incident that closes at the end is censored.
    """
    r = simulate(SMALL, seed, None, law)
    c = r.event_counts
    arrival = {f.ident: f.arrival for f in r.flights}
    spawn_born = sum(1 for i in r.incidents if i.spawn_born)
    censored = sum(1 for i in r.incidents if i.censored)
    by_arrival = sum(1 for i in r.incidents if not i.censored
                     and i.end in (arrival[i.a], arrival[i.b]))
    assert c["near_in"] + spawn_born == len(r.incidents)
    assert c["near_out"] + by_arrival + censored == len(r.incidents)
    assert c["arrival"] == sum(1 for f in r.flights if f.arrival is not None)


def test_aircraft_spawning_at_one_instant_share_one_spawn_event():
    """Flights with one spawn time enter in one spawn event; later ones in their own."""
    flights = [toward(0.0, 0.0, 30.0, 0.0), toward(0.0, 20.0, 30.0, 20.0),
               toward(0.0, 40.0, 30.0, 40.0, spawn_time=10.0)]
    r = simulate(Params(), 0, flights, "none")
    assert r.event_counts["spawn"] == 2
    assert r.event_counts["arrival"] == 3
    assert [f.spawn_time for f in r.flights] == [0.0, 0.0, 10.0]


def test_a_lone_straight_flight_needs_no_decision_and_no_pair_event():
    """A lone flight heading at its destination: one spawn, one arrival, nothing stale."""
    r = simulate(Params(), 0, [toward(0.0, 0.0, 50.0, 0.0)], "ripna")
    c = r.event_counts
    assert (c["spawn"], c["arrival"], c["decision"], c["stale"]) == (1, 1, 0, 0)
    assert all(c[k] == 0 for k in ("near_in", "near_out", "sensor_in", "sensor_out",
                                   "conflict"))


def test_a_turn_makes_the_predicted_near_miss_stale():
    """Head-on, RIPNA's turns make the predicted near miss events stale.

    Without avoidance the predicted near_in and near_out happen, nothing is stale. With
    RIPNA the pair's turns invalidate them: stale events, no near_in.
    """
    flights = list(head_on().flights)
    straight = simulate(Params(), 0, flights, "none")
    c = straight.event_counts
    assert (c["sensor_in"], c["near_in"], c["near_out"], c["sensor_out"]) == (1, 1, 1, 1)
    assert c["stale"] == 0
    assert c["decision"] == 0
    assert len(straight.incidents) == 1
    avoided = simulate(Params(), 0, flights, "ripna")
    c = avoided.event_counts
    assert c["conflict"] >= 1
    assert c["decision"] >= 1
    assert c["stale"] > 0
    assert c["near_in"] == 0
    assert avoided.incidents == ()


def test_event_counts_repeat_exactly_for_a_seed():
    """The same seed gives the same counts, stale events included; another seed does not."""
    a = simulate(replace(SMALL, density=8), 4)
    b = simulate(replace(SMALL, density=8), 4)
    c = simulate(replace(SMALL, density=8), 5)
    assert a.event_counts == b.event_counts
    assert a.event_counts != c.event_counts


# ---------------------------------------------------------------------------------------
# the kernel: now, peek, step, run(until), observe
# ---------------------------------------------------------------------------------------

KERNEL = replace(SMALL, window=120.0)  # short runs: the kernel, not the physics


def _stepped_to_the_end(eng: EventEngine) -> RunResult:
    while eng.peek() < math.inf:
        eng.step()
    return eng.run()


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000), st.integers(1, 8), st.sampled_from(["ripna", "none", "sgta"]),
       st.sampled_from(["grid", "onset"]))
@example(0, 8, "ripna", "grid")
def test_stepping_to_the_end_is_the_run_bit_for_bit(seed, density, law, reaction):
    """step() until peek() is infinite, then run(), gives run()'s result bit for bit."""
    params = replace(KERNEL, density=density, reaction=reaction)
    ran = EventEngine(params, seed, None, law, record=True).run()
    stepped = _stepped_to_the_end(EventEngine(params, seed, None, law, record=True))
    assert result_digest(stepped) == result_digest(ran)


def test_peek_is_the_time_of_the_event_that_step_processes():
    """peek() gives the next event's time, now follows it, and it is inf once ended."""
    eng = EventEngine(KERNEL, 1)
    seen: list[Event] = []
    eng.observe(lambda e, live: seen.append(e))
    assert eng.now == 0.0
    while (t := eng.peek()) < math.inf:
        eng.step()
        assert seen[-1].t == t == eng.now
    assert seen[-1].kind is Kind.WINDOW_END
    with pytest.raises(SimulationError, match="ended"):
        eng.step()


def test_run_until_ends_the_run_there():
    """run(until) processes the events up to until and measures the window up to it."""
    full = EventEngine(KERNEL, 2)
    times: list[float] = []
    full.observe(lambda e, live: times.append(e.t) if live else None)
    whole = full.run()
    until = 0.5 * (whole.window_start + whole.window_end)
    part = EventEngine(KERNEL, 2)
    counted: list[float] = []
    part.observe(lambda e, live: counted.append(e.t) if live else None)
    res = part.run(until=until)
    assert counted == [t for t in times if t <= until]
    assert (res.window_start, res.window_end, part.now) == (whole.window_start, until, until)
    assert part.peek() == math.inf
    assert part.run() is res  # the result is kept
    assert result_digest(EventEngine(KERNEL, 2).run(until=math.inf)) == result_digest(whole)


def test_an_observer_sees_the_counted_events_and_changes_no_result():
    """The live events an observer sees are event_counts, and watching changes nothing."""
    watched = EventEngine(KERNEL, 3)
    live_kinds: Counter[str] = Counter()
    watched.observe(lambda e, live: live_kinds.update([KIND_NAMES[e.kind]] if live else []))
    res = watched.run()
    assert result_digest(res) == result_digest(EventEngine(KERNEL, 3).run())
    assert live_kinds.pop("window_end") == 1
    assert live_kinds == Counter({k: n for k, n in res.event_counts.items()
                                  if k in KIND_NAMES and n})


def test_census_counts_the_airborne_and_their_pairs():
    """census() after a broad phase: density aircraft airborne, sensed pairs among tracked."""
    eng = EventEngine(KERNEL, 4)
    samples: list[Census] = []
    eng.observe(lambda e, live: samples.append(eng.census())
                if e.kind is Kind.BROADPHASE and eng.window_start is not None else None)
    eng.run()
    assert samples
    assert all(c.airborne == KERNEL.density for c in samples)
    assert all(0 <= c.sensed <= c.tracked <= c.airborne * (c.airborne - 1) // 2
               for c in samples)
