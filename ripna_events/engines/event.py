# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""The exact event-driven engine (docs/model.md, 'The two engines').

Every aircraft flies a chain of exact segments (lines and arcs). A guidance law is asked
for a command when something it depends on changes: its own hold running out (a Dubins
switch, the epsilon handover, the periodic re-evaluation tau), a neighbour's conflict
onset or a change of its neighbour set (as its LawSpec.trigger says), its spawn. Between
decisions nothing is integrated: pair events (sensor range, near miss, conflict onset)
and arrivals are predicted in closed form or by guaranteed root isolation on the
segments, and scheduled in one deterministic queue.

Far pairs are never looked at pair by pair: a broad phase every ``broadphase_period``
seconds tracks only the pairs that could come within range before the next one, using
|d/dt separation| <= V_a + V_b. See docs/design.md for the invariants.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NamedTuple

import cython

from ..laws import get_law
from ..laws.base import LawSpec
from ..model.params import Params
from ..model.scenario import Flight, Traffic
from .common import (
    PROGRESS_EVENTS,
    Progress,
    RunResult,
    SimulationError,
    check_inputs,
    make_result,
)
from .queue import KIND_NAMES, KINDS, Event, Kind

if cython.compiled:
    from cython.cimports.ripna_events.engines.aircraft import AircraftWork
    from cython.cimports.ripna_events.engines.pairs import Airspace, Config, Record
    from cython.cimports.ripna_events.engines.queue import EventQueue
    from cython.cimports.ripna_events.geometry.segments import record
else:
    from ..geometry.segments import record
    from .aircraft import AircraftWork
    from .pairs import Airspace, Config, Record
    from .queue import EventQueue
if TYPE_CHECKING:  # imported by recorded runs only (_recorder)
    from .recorder import FlightObserver, Recorder

__all__ = [
    "ARRIVAL", "BROADPHASE", "CONFLICT", "DECISION", "NEAR_IN", "NEAR_OUT", "NEVER",
    "SENSOR_IN", "SENSOR_OUT", "SPAWN", "WINDOW_END", "ZENO_WINDOW",
    "Census", "EventEngine", "Observer", "simulate",
]

NEVER = math.inf
# the kinds, looked up once
NEAR_OUT, NEAR_IN, SENSOR_OUT, SENSOR_IN = (Kind.NEAR_OUT, Kind.NEAR_IN, Kind.SENSOR_OUT,
                                            Kind.SENSOR_IN)
ARRIVAL, SPAWN, CONFLICT, DECISION = Kind.ARRIVAL, Kind.SPAWN, Kind.CONFLICT, Kind.DECISION
BROADPHASE, WINDOW_END = Kind.BROADPHASE, Kind.WINDOW_END
# the kinds as C numbers, for the dispatch
_NEAR_OUT = cython.declare(cython.long, Kind.NEAR_OUT)
_NEAR_IN = cython.declare(cython.long, Kind.NEAR_IN)
_SENSOR_OUT = cython.declare(cython.long, Kind.SENSOR_OUT)
_SENSOR_IN = cython.declare(cython.long, Kind.SENSOR_IN)
_ARRIVAL = cython.declare(cython.long, Kind.ARRIVAL)
_SPAWN = cython.declare(cython.long, Kind.SPAWN)
_CONFLICT = cython.declare(cython.long, Kind.CONFLICT)
_DECISION = cython.declare(cython.long, Kind.DECISION)
_BROADPHASE = cython.declare(cython.long, Kind.BROADPHASE)
_WINDOW_END = cython.declare(cython.long, Kind.WINDOW_END)
ZENO_WINDOW = 1e-6  # s: events this close to the first of a run count as one instant
_ZENO_WINDOW = cython.declare(cython.double, ZENO_WINDOW)  # as a C number

Observer = Callable[[Event, bool], None]
"""``observer(event, live)``: called after each event the engine processed; ``live`` is
False for a stale one (:meth:`EventEngine.observe`)."""


class Census(NamedTuple):
    """What the airspace holds at one instant (:meth:`EventEngine.census`)."""

    airborne: int
    tracked: int  # pairs followed pair by pair (closer than the broad phase's radius)
    sensed: int  # pairs within sensor range


class EventEngine(AircraftWork):
    """One run of the event-driven engine, a small kernel over a queue of events.

    ``now`` is the simulated time (s), :meth:`peek` the time of the next event,
    :meth:`step` processes one event and :meth:`run` runs to the end (or to a time) and
    returns the :class:`RunResult`; :meth:`observe` registers a callback that sees every
    event processed, :meth:`observe_flights` an observer of what the aircraft fly (with
    ``record``, the engine registers a :class:`~ripna_events.engines.recorder.Recorder`,
    whose chains and command logs the result holds). :func:`simulate` builds one and
    runs it.

    The parameters and explicit flights are validated here, once, unless ``checked``
    says that the caller has (the runner and the command line do); the engine then
    trusts them. ``queue`` replaces the event queue (a benchmark records one).

    >>> from ripna_events.model.scenario import toward
    >>> eng = EventEngine(Params(), seed=0, flights=[toward(0.0, 0.0, 30.0, 0.0)])
    >>> seen = []
    >>> eng.observe(lambda e, live: seen.append(e.kind.name))
    >>> eng.peek(), eng.now
    (0.0, 0.0)
    >>> eng.step()
    >>> seen
    ['SPAWN']
    >>> r = eng.run()
    >>> seen[-1], eng.peek(), r.metrics.flights_counted
    ('ARRIVAL', inf, 1)
    """

    name = "event"

    def __init__(self, params: Params, seed: int = 0,
                 flights: Sequence[Flight] | None = None, law: str | LawSpec = "ripna",
                 record: bool = False, progress: Progress | None = None, *,
                 queue: EventQueue | None = None, checked: bool = False):
        if not checked:
            check_inputs(params, flights)
        self.progress = progress
        self.traffic = Traffic(params, seed, flights)
        self.cfg = Config(params, law if isinstance(law, LawSpec) else get_law(law), seed,
                           flights, self.traffic.first_spawn_time())
        self.q = queue if queue is not None else EventQueue()
        self.space = Airspace()
        self.rec = Record()
        self.now = 0.0
        self.window_start: float | None = None  # when the window opened (s)
        self.window_end = NEVER
        # the kernel: its observers, the clock of the Zeno guard, where the run ended
        self.observers: list[Observer] = []
        self.watchers: list[FlightObserver] = []
        self.started = self.ended = False
        self.result: RunResult | None = None
        self.end = NEVER
        self.wall = self.cpu = 0.0  # the clocks at the start, then the run's durations
        self.same_t, self.same_n = -NEVER, 0
        self.popped = 0
        if progress is not None:
            self.observe(self._progress)
        self.recorder = _recorder(self) if record else None

    @property
    def processed(self) -> int:
        """How many events the engine has processed so far, stale ones included."""
        return sum(self.rec.counts) + self.rec.stale

    # ------------------------------------------------------------------ the kernel
    def observe(self, callback: Observer) -> None:
        """Call ``callback(event, live)`` after each event the engine processes.

        ``live`` is False for a stale event, which changed nothing. The window's end, the
        last event of a random-flights run, is passed too (live). Observers are called
        in the order they were registered; one that raises ends the run with its error.
        With none registered the loop pays one test of an empty list per event.
        """
        self.observers.append(callback)

    def observe_flights(self, observer: FlightObserver) -> None:
        """Report what every aircraft flies to ``observer`` (a :class:`FlightObserver`).

        Its ``flies(ident, t, segment)`` is called at each aircraft's spawn and each
        change of its segment, ``commands(ident, t, mode, threat)`` with each command
        (every decision starts a segment), ``left(ident, t)`` at its arrival and
        ``ended(t)`` once, when the run ends. With none registered the engine pays one
        test of an empty list per decision, spawn and arrival.
        """
        self.watchers.append(observer)

    def peek(self) -> float:
        """Return the time (s) of the next event, ``math.inf`` when the run has ended."""
        if self.result is not None or self.ended:
            return NEVER
        self._start()
        e = self.q.peek()
        return NEVER if e is None else e.t

    def step(self) -> None:
        """Process the next event; raise SimulationError when the run has already ended."""
        self._step()

    def _step(self) -> None:
        """:meth:`step`, called at C level by :meth:`run` (no Python call per event)."""
        if self.ended:
            raise SimulationError("the run has ended: no event left to step")
        self._start()
        if not self.q:
            self._end_at(self.now)
            return
        # the event's fields, without an Event (compiled: a C tuple)
        t: float
        kind: cython.long
        a: cython.long
        b: cython.long
        seq: cython.long
        version: cython.long
        t, kind, a, b, seq, version = self.q.pop_fields()
        if t > self.window_end:
            self._end_at(self.now)
            return
        if kind == _WINDOW_END:
            self.now = t
            self._end_at(t)
            self._notify(t, kind, a, b, seq, version, True)
            return
        if t - self.same_t <= _ZENO_WINDOW:
            self.same_n += 1
            if self.same_n > self.cfg.max_per_instant:
                raise SimulationError(
                    f"more than {self.cfg.p.max_events_per_instant} events at t = {t!r} s "
                    f"(last: {KIND_NAMES[kind]} of {a},{b}): a Zeno loop")
        else:
            self.same_t, self.same_n = t, 0
        self.now = t
        live: cython.bint = self._handle(t, kind, a, b, version)
        if live:
            self.rec.counts[kind] += 1
        else:
            self.rec.stale += 1
        if self.observers:
            self._notify(t, kind, a, b, seq, version, live)
        if not self.space.air and self.traffic.finished():
            self._end_at(t)

    def _handle(self, t: float, kind: cython.long, a: cython.long, b: cython.long,
                version: cython.long) -> cython.bint:
        """Process the event (t, kind, a, b, version); tell whether it was live.

        A C call per kind, the commonest first (every kind but WINDOW_END).
        """
        if kind == _DECISION:
            return self._decision(t, a, version)
        if kind == _CONFLICT:
            return self._conflict(t, a, b, version)
        if kind == _SENSOR_IN:
            return self._sensor_in(t, a, b, version)
        if kind == _SENSOR_OUT:
            return self._sensor_out(t, a, b, version)
        if kind == _ARRIVAL:
            return self._arrival(t, a, version)
        if kind == _SPAWN:
            return self._spawn(t)
        if kind == _BROADPHASE:
            return self._broadphase(t)
        if kind == _NEAR_IN:
            return self._near_in(t, a, b, version)
        if kind == _NEAR_OUT:
            return self._near_out(t, a, b, version)
        raise SimulationError(f"an event of unknown kind {kind}")

    def run(self, until: float | None = None) -> RunResult:
        """Process events until the run ends, or past ``until`` (s); return its result.

        Without ``until`` the run goes on until the window ends (or explicit traffic has
        all arrived). With it, every event at or before ``until`` is processed and the
        run then ends at ``until``: the metrics measure the window up to there, and
        incidents still open are censored. The result is the same, bit for bit, as
        stepping (:meth:`step`) to the same point and calling ``run()``. Once ended, the
        engine keeps its result: ``run()`` returns it again.
        """
        if self.result is None:
            if until is None:
                while not self.ended:
                    self._step()
            else:
                while not self.ended and self.peek() <= until:
                    self._step()
                if not self.ended:
                    self._end_at(max(self.now, until))
            self.result = self._finish(self.end, self.wall, self.cpu)
        return self.result

    def census(self) -> Census:
        """Return how many aircraft are airborne and how many pairs are tracked and sensed."""
        tracked = sensed = 0
        for ac in self.space.air.values():
            for pair in ac.pairs.values():
                if pair.a is ac:
                    tracked += 1
                    sensed += pair.sensor
        return Census(len(self.space.air), tracked, sensed)

    def _start(self) -> None:
        """Schedule the first spawn and broad phase, once, and start the clocks."""
        if self.started:
            return
        self.started = True
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        t0 = self.cfg.t0
        self.q.push(t0, SPAWN, -1)
        self.space.next_refresh = t0 + self.cfg.broadphase_period
        self.q.push(self.space.next_refresh, BROADPHASE, -1)

    def _end_at(self, end: float) -> None:
        """End the run at ``end`` (s) and stop its clocks."""
        self.ended = True
        self.end = end
        self.wall = time.perf_counter() - self.wall
        self.cpu = time.process_time() - self.cpu
        for watcher in self.watchers:
            watcher.ended(end)

    def _notify(self, t: float, kind: cython.long, a: cython.long, b: cython.long,
                seq: cython.long, version: cython.long, live: cython.bint) -> None:
        """Call the observers with the event (t, kind, a, b, seq, version) as an Event."""
        if not self.observers:
            return
        e = record(Event, (t, KINDS[kind], a, b, seq, version))
        for callback in self.observers:
            callback(e, live)

    def _progress(self, e: Event, live: bool) -> None:
        """Report to ``progress`` once per PROGRESS_EVENTS events (an observer)."""
        self.popped += 1
        if self.popped % PROGRESS_EVENTS == 0 and self.progress is not None:
            self.progress(e.t, self.window_end if self.window_end < NEVER else None,
                          self.popped - self.rec.stale)

    def _finish(self, end: float, wall: float, cpu: float) -> RunResult:
        for ac in sorted(self.space.air.values(), key=lambda a: a.ident):
            for pair in list(ac.pairs.values()):
                if pair.a is ac:
                    self._account(pair, end)
                    if pair.near:
                        self._close(pair, end, censored=True)
        counts = {name: n for name, n in zip(KIND_NAMES, self.rec.counts, strict=True)}
        counts["stale"] = self.rec.stale
        counts["repairs"] = self.rec.repairs
        cfg, rec = self.cfg, self.rec
        chains, modes = self.recorder.recorded() if self.recorder is not None else (None, None)
        return make_result(cfg.seed, self.name, cfg.law.name, cfg.p, rec.incidents, rec.flights,
                           self.window_start, end, rec.min_sep, counts, wall, cpu,
                           chains, modes)


    # ------------------------------------------------------------------ pair handlers
    def _sensor_in(self, t: float, a: cython.long, b: cython.long,
                   version: cython.long) -> bool:
        pair = self._pair_of(a, b, version)
        if pair is None or pair.sensor:
            return False
        self._account(pair, t)
        self._set_sensor(pair, True)
        if self.cfg.sensor_trigger:
            self._ask_both(pair, t)
        else:
            self._predict_conflict(pair, t, min(pair.a.end, pair.b.end, self.space.next_refresh))
        return True

    def _sensor_out(self, t: float, a: cython.long, b: cython.long,
                    version: cython.long) -> bool:
        pair = self._pair_of(a, b, version)
        if pair is None or not pair.sensor:
            return False
        self._account(pair, t)
        self._set_sensor(pair, False)
        if self.cfg.sensor_trigger:
            self._ask_both(pair, t)
        else:
            self._lost_threat(pair.a, pair.b.ident, t)
            self._lost_threat(pair.b, pair.a.ident, t)
        return True

    def _conflict(self, t: float, a: cython.long, b: cython.long, version: cython.long) -> bool:
        pair = self._pair_of(a, b, version)
        if pair is None or not pair.sensor:
            return False
        pair.conflict = True
        self._answer_onset(pair.a, pair.b, t)
        self._answer_onset(pair.b, pair.a, t)
        return True


def simulate(params: Params | None = None, seed: int = 0,
             flights: Sequence[Flight] | None = None, law: str | LawSpec | None = None,
             record: bool = False, progress: Progress | None = None) -> RunResult:
    """Run one simulation with the event-driven engine.

    ``flights=None`` flies the random-flights case at ``params.density``; otherwise the
    given flights. ``law`` defaults to RIPNA. ``record`` keeps every aircraft's segment
    chain (segment, t_start, t_end) and its command log (t, mode, threat) in the result.
    ``progress(t, t_end, events)`` is called now and then (engines.common.Progress).

    >>> from ripna_events.model.scenario import toward
    >>> r = simulate(Params(), flights=[toward(0.0, 0.0, 50.0, 0.0)])
    >>> round(r.metrics.efficiency, 12)
    1.0
    """
    p = params or Params()
    return EventEngine(p, seed, flights, law or "ripna", record, progress).run()


def _recorder(engine: EventEngine) -> Recorder:
    """Return a Recorder attached to ``engine``; only a recorded run imports its module."""
    from .recorder import attach

    return attach(engine)
