"""The replay recorder (engines/recorder.py), an observer of the engines' flights.

The recorder sees the engines only through ``observe_flights``; these tests check that
what it keeps is what the engines kept when they recorded inside themselves (pinned
digests of replay data made by that code), that any outside observer sees the same, and
that the chains it builds are contiguous from spawn to arrival. Units: miles, seconds.
"""

from __future__ import annotations

import hashlib
import itertools
import json

import pytest

from ripna_events.app.runner import run_one
from ripna_events.app.viewer import replay_data
from ripna_events.engines.event import EventEngine
from ripna_events.engines.recorder import Recorder
from ripna_events.engines.stepped import SteppedEngine
from ripna_events.geometry import Segment
from ripna_events.model.params import Params, legacy_values

# at the values of the parameters added since the pins (legacy_values), as they were made
SMALL = Params(outer_radius=30.0, inner_radius=25.0, window=300.0,
               density=10).updated(legacy_values())
ENGINES = {"event": EventEngine, "stepped": SteppedEngine}

# sha256 of the replay page's data (viewer.replay_data, as sorted compact JSON) of seed 2
# of SMALL, made by the engines when they still recorded chains and modes themselves
PINNED = {
    ("event", "ripna"): "73cb96163ee1665f1f4fbcc9a66c194f54aa12cdcd2e9a10ef89bca7c895e351",
    ("stepped", "ripna"): "e740ccc23f13ddf5b2bd87803168f3253d4a97ec30a6048260f0ff51719ee752",
    ("event", "sgta"): "6ac185690c12ac1c403aa537ef5aeb6f11fec6849032a47b46e2ebdf3549ce59",
}


@pytest.mark.parametrize(("engine", "law"), sorted(PINNED))
def test_a_replay_is_the_one_the_engines_recorded_themselves(engine: str, law: str) -> None:
    """A recorded run's replay data is byte for byte the one the engine-internal recording made."""
    r = run_one(SMALL, 2, law=law, engine=engine, record=True)
    replay = replay_data(r)
    # the pins predate the parameters added since (legacy_values, here at those values)
    for name, value in legacy_values().items():
        block, _, option = name.rpartition(".")
        assert (replay["params"][block] if block else replay["params"]).pop(option) == value
    data = json.dumps(replay, sort_keys=True, separators=(",", ":"))
    assert hashlib.sha256(data.encode()).hexdigest() == PINNED[(engine, law)]


class _Log:
    """A flight observer that writes down every call."""

    def __init__(self) -> None:
        self.calls: list[tuple[str, tuple[object, ...]]] = []

    def flies(self, ident: int, t: float, segment: Segment) -> None:
        self.calls.append(("flies", (ident, t, segment)))

    def commands(self, ident: int, t: float, mode: str, threat: int) -> None:
        self.calls.append(("commands", (ident, t, mode, threat)))

    def left(self, ident: int, t: float) -> None:
        self.calls.append(("left", (ident, t)))

    def ended(self, t: float) -> None:
        self.calls.append(("ended", (t,)))


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_an_outside_observer_sees_what_record_keeps(engine: str) -> None:
    """A Recorder registered from outside keeps the chains and modes of ``record=True``.

    The unrecorded run's result holds none, and its other results are the recorded run's.
    """
    kind = ENGINES[engine]
    recorded = kind(SMALL, 4, record=True).run()
    eng = kind(SMALL, 4)
    outside, log = Recorder(), _Log()
    eng.observe_flights(outside)
    eng.observe_flights(log)
    plain = eng.run()
    assert plain.chains is None
    assert plain.modes is None
    assert outside.chains() == recorded.chains
    assert outside.modes() == recorded.modes
    assert plain.metrics == recorded.metrics
    assert plain.incidents == recorded.incidents
    kinds = [name for name, _ in log.calls]
    assert kinds.count("ended") == 1
    assert kinds[-1] == "ended"
    assert log.calls[-1][1] == (plain.window_end,)
    arrived = sorted(f.ident for f in plain.flights if f.arrival is not None)
    assert sorted(args[0] for name, args in log.calls if name == "left") == arrived


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_recorded_chains_run_unbroken_from_spawn_to_arrival(engine: str) -> None:
    """Each chain starts at its spawn, its pieces meet end to start, and it ends at arrival.

    An aircraft still airborne at the run's end flies to there; no piece lasts no time.
    """
    r = ENGINES[engine](SMALL, 1, record=True).run()
    assert r.chains is not None
    assert r.modes is not None
    assert sorted(r.chains) == sorted(f.ident for f in r.flights)
    for f in r.flights:
        chain = r.chains[f.ident]
        assert chain[0][1] == f.spawn_time
        assert all(a < b for _, a, b in chain)
        assert all(p[2] == q[1] for p, q in itertools.pairwise(chain))
        assert chain[-1][2] == (f.arrival if f.arrival is not None else r.window_end)
        assert r.modes[f.ident][0][0] == f.spawn_time  # the spawn's decision, logged


def test_stepping_records_what_run_records() -> None:
    """Stepping a recorded event engine to its end records what ``run()`` records."""
    eng = EventEngine(SMALL, 3, record=True)
    while eng.peek() < float("inf"):
        eng.step()
    stepped = eng.run()
    whole = EventEngine(SMALL, 3, record=True).run()
    assert stepped.chains == whole.chains
    assert stepped.modes == whole.modes
