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
from typing import NamedTuple

import cython
import numpy as np

from ..geometry.roots import TOUCH
from ..geometry.segments import Segment
from ..laws import get_law
from ..laws.base import LawSpec, Observation, Own
from ..model.metrics import FlightRecord, Incident
from ..model.params import Params
from ..model.scenario import Flight, Traffic
from .broadphase import DENSE_MAX, close_pairs, near_point
from .common import (
    PROGRESS_EVENTS,
    OpenIncident,
    Progress,
    RunResult,
    SimulationError,
    check_inputs,
    make_result,
    record_arrival,
    record_spawn,
)
from .queue import KIND_NAMES, KINDS, Event, Kind

if cython.compiled:
    from cython.cimports.ripna_events.engines.common import Craft, decide
    from cython.cimports.ripna_events.engines.queue import EventQueue
    from cython.cimports.ripna_events.geometry.approach import (
        _min_separation,
        arrival,
        crossings_of,
    )
    from cython.cimports.ripna_events.geometry.conflict import (
        LawView,
        Search,
        _first_conflict,
        law_view,
        tick_index,
    )
    from cython.cimports.ripna_events.geometry.relative import (
        Relative,
        motion,
        motion_of,
        separation,
    )
    from cython.cimports.ripna_events.geometry.segments import (
        record,
        segment_from_state,
        track_of,
    )
else:
    from ..geometry.approach import _min_separation, arrival, crossings_of
    from ..geometry.conflict import LawView, Search, _first_conflict, law_view, tick_index
    from ..geometry.relative import Relative, motion, motion_of, separation
    from ..geometry.segments import record, segment_from_state, track_of
    from .common import Craft, decide
    from .queue import EventQueue

__all__ = [
    "ARRIVAL", "BROADPHASE", "CONFLICT", "DECISION", "LINE_HORIZON", "NEAR_IN", "NEAR_OUT",
    "NEVER", "REPAIR_TOL", "SENSOR_IN", "SENSOR_OUT", "SPAWN", "WINDOW_END", "ZENO_WINDOW",
    "Census", "EventEngine", "Observer", "simulate",
]

NEVER = math.inf
# the kinds, looked up once
NEAR_OUT, NEAR_IN, SENSOR_OUT, SENSOR_IN = (Kind.NEAR_OUT, Kind.NEAR_IN, Kind.SENSOR_OUT,
                                            Kind.SENSOR_IN)
ARRIVAL, SPAWN, CONFLICT, DECISION = Kind.ARRIVAL, Kind.SPAWN, Kind.CONFLICT, Kind.DECISION
BROADPHASE, WINDOW_END = Kind.BROADPHASE, Kind.WINDOW_END
_WINDOW_END = cython.declare(cython.long, Kind.WINDOW_END)  # as a C number
LINE_HORIZON = 1.0e7  # s: how far ahead a line's arrival is searched
REPAIR_TOL = 1e-6  # mi: a pair state further off than this from the geometry is repaired
ZENO_WINDOW = 1e-6  # s: events this close to the first of a run count as one instant


class _Aircraft(Craft):
    """An airborne aircraft as the event engine keeps it (C fields in ``event.pxd``)."""

    __slots__ = ("end", "version", "mode", "avoiding", "threat", "nbrs", "last_decision",
                 "pairs", "chain", "motion", "track")

    def __init__(self, ident: int, flight: Flight, t: float, params: Params, seed: int):
        super().__init__(ident, flight, t, params, seed)
        self.end = NEVER
        self.version = 0
        self.mode = "spawn"
        self.avoiding = False  # Command.avoiding of the command being flown
        self.threat = -1  # Command.threat of the command being flown
        self.nbrs: set[int] = set()
        self.last_decision = -NEVER
        self.pairs: dict[int, _Pair] = {}
        self.chain: list[tuple[Segment, float, float]] | None = None
        self.motion = motion(self.seg)  # of self.seg, kept with it for Relative
        self.track = track_of(self.seg)  # of self.seg: its pose in C


class _Pair:
    """A tracked pair of aircraft, a.ident < b.ident (C fields in ``event.pxd``)."""

    __slots__ = ("a", "b", "version", "sensor", "incident", "last", "conflict")

    def __init__(self, a: _Aircraft, b: _Aircraft, t: float):
        self.a, self.b = (a, b) if a.ident < b.ident else (b, a)
        self.version = 0
        self.sensor = False
        self.incident: OpenIncident | None = None  # the near miss under way, if any
        self.last = t  # separation accounted up to this time
        self.conflict = False  # the law's view of the pair was in conflict at its last look

    @property
    def near(self) -> bool:
        """Whether the pair is inside the near-miss radius (an incident is open)."""
        return self.incident is not None


class _Config:
    """What a run reads and never changes, built once from its Params, law and flights.

    The parameters themselves (``p``, for the law), those read per event as C numbers,
    the law's trigger, and the conflict-onset search (``search``). Compiled, its fields
    are read-only (``event.pxd``).
    """

    __slots__ = ("broadphase_period", "capture", "conflict_trigger", "delta", "grid", "keep",
                 "law", "max_per_instant", "near_miss", "noisy", "p", "preempts", "r_sen",
                 "root_tol", "search", "seed", "sensor_trigger", "synchronous", "t0", "tau",
                 "trigger", "uses_neighbours", "vmax", "watch")

    def __init__(self, params: Params, law: LawSpec, seed: int,
                 flights: Sequence[Flight] | None, keep: bool, t0: float):
        self.p, self.law, self.seed, self.keep = params, law, seed, keep
        trigger = law.trigger
        if params.noisy and law.uses_neighbours:
            trigger = "sensor"  # noisy observations are only refreshed at decisions
        self.trigger = trigger
        self.sensor_trigger = trigger == "sensor"
        self.conflict_trigger = trigger == "conflict"
        self.uses_neighbours = law.uses_neighbours
        self.preempts = law.preempts
        self.noisy = params.noisy
        self.near_miss, self.r_sen, self.capture = params.near_miss, params.r_sen, params.capture
        self.root_tol, self.tau = params.root_tol, params.tau
        self.broadphase_period = params.broadphase_period
        self.max_per_instant = params.max_events_per_instant
        self.vmax = max([params.speed] + [f.speed for f in flights or () if f.speed])
        self.watch = max(params.r_sen, params.near_miss)
        self.delta = 10.0 * params.root_tol  # search predictions from a little before now
        # conflicts answered on the common tau grid; synchronous: every hold ends on it
        self.grid = params.reaction in ("grid", "synchronous")
        self.synchronous = params.reaction == "synchronous"
        self.t0 = t0  # the first spawn: origin of the grid
        self.search = Search(params.r_des, params.root_tol, params.zem_margin, params.w_floor,
                             params.flat_zem, params.flat_w, t0 if self.grid else 0.0,
                             params.tau if self.grid else 0.0)


class _Airspace:
    """The aircraft airborne (by id, each with its tracked pairs) and the broad phase's view."""

    __slots__ = ("air", "next_id", "next_refresh", "recent", "snapshot")

    def __init__(self) -> None:
        self.air: dict[int, _Aircraft] = {}
        self.next_id = 0
        self.next_refresh = 0.0  # the next broad phase (s)
        # the last broad phase's (ids, x, y, t) and the aircraft that entered since: where
        # an entering aircraft looks for its pairs (EventEngine._spawn_candidates)
        self.snapshot: tuple[np.ndarray, np.ndarray, np.ndarray, float] | None = None
        self.recent: list[int] = []


class _Record:
    """What a run has recorded so far: incidents, flights, chains and modes, counts."""

    __slots__ = ("chains", "counts", "flights", "incidents", "min_sep", "modes", "repairs",
                 "stale")

    def __init__(self) -> None:
        self.incidents: list[Incident] = []
        self.flights: dict[int, FlightRecord] = {}
        self.chains: dict[int, tuple[tuple[Segment, float, float], ...]] = {}
        self.modes: dict[int, list[tuple[float, str, int]]] = {}
        self.min_sep = math.inf  # mi, over the window
        self.counts = [0] * len(KIND_NAMES)  # events processed, by kind
        self.stale = 0
        self.repairs = 0


Observer = Callable[[Event, bool], None]
"""``observer(event, live)``: called after each event the engine processed; ``live`` is
False for a stale one (:meth:`EventEngine.observe`)."""


class Census(NamedTuple):
    """What the airspace holds at one instant (:meth:`EventEngine.census`)."""

    airborne: int
    tracked: int  # pairs followed pair by pair (closer than the broad phase's radius)
    sensed: int  # pairs within sensor range


class EventEngine:
    """One run of the event-driven engine, a small kernel over a queue of events.

    ``now`` is the simulated time (s), :meth:`peek` the time of the next event,
    :meth:`step` processes one event and :meth:`run` runs to the end (or to a time) and
    returns the :class:`RunResult`; :meth:`observe` registers a callback that sees every
    event processed. :func:`simulate` builds one and runs it.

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
        self.cfg = _Config(params, law if isinstance(law, LawSpec) else get_law(law), seed,
                           flights, record, self.traffic.first_spawn_time())
        self.q = queue if queue is not None else EventQueue()
        self.space = _Airspace()
        self.rec = _Record()
        self.now = 0.0
        self.window_end = NEVER
        # the kernel: its observers, the clock of the Zeno guard, where the run ended
        self.observers: list[Observer] = []
        self.handlers: list[Callable[[Event], bool]] = []
        self.started = self.ended = False
        self.result: RunResult | None = None
        self.end = NEVER
        self.wall = self.cpu = 0.0  # the clocks at the start, then the run's durations
        self.same_t, self.same_n = -NEVER, 0
        self.popped = 0
        if progress is not None:
            self.observe(self._progress)

    @property
    def window_start(self) -> float | None:
        """When the measurement window opened (s), None before."""
        return self.traffic.window_start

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

    def peek(self) -> float:
        """Return the time (s) of the next event, ``math.inf`` when the run has ended."""
        if self.result is not None or self.ended:
            return NEVER
        self._start()
        e = self.q.peek()
        return NEVER if e is None else e.t

    def step(self) -> None:
        """Process the next event; raise SimulationError when the run has already ended."""
        if self.ended:
            raise SimulationError("the run has ended: no event left to step")
        self._start()
        if not self.q:
            self._end_at(self.now)
            return
        e = self.q.pop()
        # the event's time and kind at once (compiled: read straight from the tuple)
        t: float
        kind: cython.long
        t, kind, _a, _b, _seq, _version = cython.cast(tuple, e)
        if t > self.window_end:
            self._end_at(self.now)
            return
        if kind == _WINDOW_END:
            self.now = t
            self._end_at(t)
            self._notify(e, True)
            return
        if t - self.same_t <= ZENO_WINDOW:
            self.same_n += 1
            if self.same_n > self.cfg.max_per_instant:
                raise SimulationError(
                    f"more than {self.cfg.p.max_events_per_instant} events at t = {t!r} s "
                    f"(last: {KIND_NAMES[kind]} of {e.a},{e.b}): a Zeno loop")
        else:
            self.same_t, self.same_n = t, 0
        self.now = t
        live: cython.bint = self.handlers[kind](e)
        if live:
            self.rec.counts[kind] += 1
        else:
            self.rec.stale += 1
        if self.observers:
            self._notify(e, live)
        if not self.space.air and self.traffic.finished():
            self._end_at(t)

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
                    self.step()
            else:
                while not self.ended and self.peek() <= until:
                    self.step()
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
        # every kind but WINDOW_END, which ends the run, by its number
        handlers: dict[Kind, Callable[[Event], bool]] = {
            Kind.NEAR_OUT: self._near_out, Kind.NEAR_IN: self._near_in,
            Kind.SENSOR_OUT: self._sensor_out, Kind.SENSOR_IN: self._sensor_in,
            Kind.ARRIVAL: self._arrival, Kind.SPAWN: self._spawn,
            Kind.CONFLICT: self._conflict, Kind.DECISION: self._decision,
            Kind.BROADPHASE: self._broadphase,
        }
        self.handlers = [handlers[k] for k in KINDS[:_WINDOW_END]]

    def _end_at(self, end: float) -> None:
        """End the run at ``end`` (s) and stop its clocks."""
        self.ended = True
        self.end = end
        self.wall = time.perf_counter() - self.wall
        self.cpu = time.process_time() - self.cpu

    def _notify(self, e: Event, live: bool) -> None:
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
            if self.cfg.keep:
                self._chain_append(ac, end)
        counts = {name: n for name, n in zip(KIND_NAMES, self.rec.counts, strict=True)}
        counts["stale"] = self.rec.stale
        counts["repairs"] = self.rec.repairs
        cfg, rec = self.cfg, self.rec
        return make_result(cfg.seed, self.name, cfg.law.name, cfg.p, rec.incidents, rec.flights,
                           self.traffic.window_start, end, rec.min_sep, counts, wall, cpu,
                           rec.chains if cfg.keep else None, rec.modes if cfg.keep else None)

    # ------------------------------------------------------------------ decisions
    def _observe(self, other: _Aircraft, t: float) -> Observation:
        """Return the true state of ``other`` at t, as a law observes it without noise."""
        x, y, psi = other.track.pose(t)
        # Observation(...) without the Python-level __new__ of a NamedTuple
        return record(Observation, (other.ident, x, y, psi, other.v, other.track.turn_rate()))

    def _truth(self, ac: _Aircraft, t: float) -> list[Observation]:
        """Return the true states at t of the neighbours of ``ac`` (observed, noise aside)."""
        return [self._observe(self.space.air[j], t) for j in ac.nbrs]

    def _decide(self, ac: _Aircraft, t: float) -> None:
        x, y, psi = ac.track.pose(t)
        truth = self._truth(ac, t) if self.cfg.uses_neighbours else None
        cmd, obs = decide(self.cfg.law, ac, t, x, y, psi, truth, self.cfg.p)
        u: float
        hold: float
        commit: bool
        # the command's fields at once (decide checked it is a Command; compiled, they are
        # read straight from the tuple)
        u, hold, mode, commit, avoiding, threat = cython.cast(tuple, cmd)
        if obs and self.cfg.noisy and not commit:
            hold = min(hold, self.cfg.tau)
        end = t + hold
        if self.cfg.grid and hold == self.cfg.tau and not commit:
            end = self._tick_after(t)  # periodic re-evaluation on the common grid
        elif self.cfg.synchronous and end < NEVER and not commit:
            end = self._tick_at_or_after(end)  # a Dubins switch or handover, on the grid
        ac.last_decision = t
        self._set_segment(ac, t, segment_from_state(t, x, y, psi, ac.v, u), end, mode,
                          avoiding, threat)

    def _tick_after(self, t: float) -> float:
        """Return the first tick t0 + k tau of the common re-evaluation grid after t (s)."""
        k: cython.long = tick_index(self.cfg.t0, self.cfg.tau, t)
        if self.cfg.t0 + k * self.cfg.tau <= t:
            k += 1
        return self.cfg.t0 + k * self.cfg.tau

    def _tick_at_or_after(self, t: float) -> float:
        """Return the first tick of the grid at or after t (s).

        An onset found at a tick is answered at that tick
        (:func:`~ripna_events.geometry.conflict.tick_index`).
        """
        return self.cfg.t0 + tick_index(self.cfg.t0, self.cfg.tau, t) * self.cfg.tau

    def _set_segment(self, ac: _Aircraft, t: float, seg: Segment, end: float, mode: str,
                     avoiding: cython.bint, threat: cython.long) -> None:
        """Fly ``seg`` from t to ``end`` under the command's mode, avoiding and threat."""
        pair: _Pair
        for pair in ac.pairs.values():
            self._account(pair, t)
        if self.cfg.keep:
            self._chain_append(ac, t)
            self.rec.modes.setdefault(ac.ident, []).append((t, mode, threat))
        ac.seg, ac.seg_t0, ac.end, ac.mode = seg, t, end, mode
        ac.avoiding, ac.threat = avoiding, threat
        ac.track = track_of(seg)
        ac.motion = motion_of(ac.track)
        ac.version += 1
        if end < NEVER:
            self.q.push(end, DECISION, ac.ident, -1, ac.version)
        self._predict_arrival(ac, t)
        for pair in ac.pairs.values():
            self._predict_pair(pair, t)

    def _chain_append(self, ac: _Aircraft, t: float) -> None:
        if ac.chain is None:
            ac.chain = []
        if t > ac.seg_t0:
            ac.chain.append((ac.seg, ac.seg_t0, t))
        self.rec.chains[ac.ident] = tuple(ac.chain)

    # ------------------------------------------------------------------ predictions
    def _predict_arrival(self, ac: _Aircraft, t: float) -> None:
        hi = ac.end if ac.end < NEVER else t + LINE_HORIZON
        dest_x, dest_y = cython.cast(tuple, ac.dest)  # the Point's fields at once
        ta = arrival(ac.track, ac.seg, dest_x, dest_y, self.cfg.capture, t, hi, self.cfg.root_tol)
        if ta is not None:
            self.q.push(ta, ARRIVAL, ac.ident, -1, ac.version)

    def _predict_pair(self, pair: _Pair, t: float) -> None:
        pair.version += 1
        a, b = pair.a, pair.b
        hi = min(a.end, b.end, self.space.next_refresh)
        lo = t - self.cfg.delta
        if hi <= t:
            return
        d = separation(a.motion, b.motion, t)
        # a pair that cannot reach any watched radius within the horizon needs no solve
        reach = (a.v + b.v) * (hi - lo)
        self._repair(pair, d, t)
        rel: Relative | None = None  # built only for a pair that needs a search
        if abs(d - self.cfg.near_miss) <= reach:
            rel = Relative(a.seg, b.seg, a.motion, b.motion)
            self._push_crossings(pair, rel, self.cfg.near_miss, NEAR_IN, NEAR_OUT, t, lo, hi)
        if abs(d - self.cfg.r_sen) <= reach:
            rel = rel or Relative(a.seg, b.seg, a.motion, b.motion)
            self._push_crossings(pair, rel, self.cfg.r_sen, SENSOR_IN, SENSOR_OUT, t, lo, hi)
        if pair.sensor:
            self._predict_conflict(pair, t, hi, rel)

    def _push_crossings(self, pair: _Pair, rel: Relative, radius: float, in_kind: Kind,
                        out_kind: Kind, t: float, lo: float, hi: float) -> None:
        """Schedule the pair's crossings of ``radius`` over [lo, hi] (none before t)."""
        for c in crossings_of(rel, radius, lo, hi, self.cfg.root_tol):
            if c.kind != TOUCH:
                kind = in_kind if c.kind < 0 else out_kind
                self.q.push(max(c.t, t), kind, pair.a.ident, pair.b.ident, pair.version)

    def _predict_conflict(self, pair: _Pair, t: float, hi: float,
                          rel: Relative | None = None) -> None:
        """Schedule the pair's next conflict onset.

        That is the instant the law's own view of the pair (:meth:`_law_sees`) turns from
        no conflict to conflict.

        A conflict under way (``pair.conflict``) is no onset, whatever segment changed:
        re-deciding there would cut short the holds of the sliding mode. An onset at t
        that can change the command of an aircraft that already decided at t (before the
        other's segment change at t moved its pose by an ulp) is looked for again half a
        root_tol later rather than lost to the once-per-instant rule. docs/design.md says
        why this cannot loop.
        """
        if not self.cfg.conflict_trigger:
            return
        a, b = pair.a, pair.b
        holds = self._law_sees(a, b)
        lo = t
        if holds.holds(t):
            if pair.conflict:
                return
            if ((a.last_decision >= t and self._reacts(a, b, t))
                    or (b.last_decision >= t and self._reacts(b, a, t))):
                lo = t + 0.5 * self.cfg.root_tol
        else:
            pair.conflict = False
        tc = _first_conflict(rel or Relative(a.seg, b.seg, a.motion, b.motion), holds,
                             self.cfg.search, lo, hi)
        if tc is not None:
            if self.cfg.grid:
                tc = self._tick_at_or_after(tc)
            self.q.push(tc, CONFLICT, a.ident, b.ident, pair.version)

    def _law_sees(self, a: _Aircraft, b: _Aircraft) -> LawView:
        """Return the pair's conflict predicate as a law computes it from the two poses."""
        return law_view(a.track, b.track, a.v, b.v, self.cfg.search)

    def _reacts(self, ac: _Aircraft, other: _Aircraft, t: float) -> bool:
        """Tell whether a conflict with ``other`` beginning at t can change ``ac``'s command.

        It can when ``ac`` is not avoiding, or avoids a threat that ``other`` preempts
        (LawSpec.preempts; a lost threat always does).
        """
        if not ac.avoiding:
            return True
        if ac.threat == other.ident:
            return False
        preempts = self.cfg.preempts
        if preempts is None or ac.threat not in ac.nbrs:
            return True
        x, y, psi = ac.track.pose(t)
        own = Own(ac.ident, t, x, y, psi, ac.v, ac.r_min)
        return preempts(own, self._observe(other, t), self._observe(self.space.air[ac.threat], t),
                        self.cfg.p)

    def _repair(self, pair: _Pair, d: float, t: float) -> None:
        """Make the pair's inside/outside states agree with its separation d at t.

        Crossings are found to ``root_tol``; a state that is wrong by more than
        REPAIR_TOL miles means an event was lost, which would be a bug: count it.
        """
        near = pair.incident is not None
        if near != (d < self.cfg.near_miss) and abs(d - self.cfg.near_miss) > REPAIR_TOL:
            self.rec.repairs += 1
            if near:
                self._close(pair, t, censored=False)
            else:
                self._open(pair, t, spawn_born=False)
        if pair.sensor != (d < self.cfg.r_sen) and abs(d - self.cfg.r_sen) > REPAIR_TOL:
            self.rec.repairs += 1
            self._set_sensor(pair, not pair.sensor)

    # ------------------------------------------------------------------ accounting
    def _account(self, pair: _Pair, t: float) -> None:
        """Fold the separation of the pair over [pair.last, t] into the metrics."""
        lo = pair.last
        if t <= lo:
            return
        pair.last = t
        inc = pair.incident
        if not (inc is not None or pair.sensor):
            return
        a, b = pair.a, pair.b
        rel: Relative | None = None  # built only for a search
        if inc is not None:
            rel = Relative(a.seg, b.seg, a.motion, b.motion)
            ap = _min_separation(rel, lo, t, self.cfg.root_tol)
            inc.fold(ap.distance, ap.t)
        if self.traffic.window_start is None:
            return
        wlo, whi = max(lo, self.traffic.window_start), min(t, self.window_end)
        if whi <= wlo:
            return
        # cheap lower bound first: the separation moves at most V_a + V_b
        mid = 0.5 * (wlo + whi)
        bound = separation(a.motion, b.motion, mid) - (a.v + b.v) * (whi - mid)
        if bound < self.rec.min_sep:
            rel = rel or Relative(a.seg, b.seg, a.motion, b.motion)
            ap = _min_separation(rel, wlo, whi, self.cfg.root_tol)
            self.rec.min_sep = min(self.rec.min_sep, ap.distance)

    def _open(self, pair: _Pair, t: float, spawn_born: bool) -> None:
        xa, ya, _ = pair.a.track.pose(t)
        xb, yb, _ = pair.b.track.pose(t)
        pair.incident = OpenIncident(t, math.hypot(xb - xa, yb - ya), spawn_born)

    def _close(self, pair: _Pair, t: float, censored: bool) -> None:
        inc = pair.incident
        assert inc is not None
        pair.incident = None
        self.rec.incidents.append(inc.close(pair.a.ident, pair.b.ident, t, censored))

    def _set_sensor(self, pair: _Pair, inside: bool) -> None:
        pair.sensor = inside
        if inside:
            pair.a.nbrs.add(pair.b.ident)
            pair.b.nbrs.add(pair.a.ident)
        else:
            pair.conflict = False
            pair.a.nbrs.discard(pair.b.ident)
            pair.b.nbrs.discard(pair.a.ident)

    # ------------------------------------------------------------------ pair handlers
    def _pair_of(self, e: Event) -> _Pair | None:
        version: cython.long
        _t, _kind, a_id, b_id, _seq, version = cython.cast(tuple, e)
        a: _Aircraft | None = self.space.air.get(a_id)
        if a is None:
            return None
        pair: _Pair | None = a.pairs.get(b_id)
        if pair is None or pair.version != version:
            return None
        return pair

    def _near_in(self, e: Event) -> bool:
        pair = self._pair_of(e)
        if pair is None or pair.incident is not None:
            return False
        self._account(pair, e.t)
        self._open(pair, e.t, spawn_born=False)
        return True

    def _near_out(self, e: Event) -> bool:
        pair = self._pair_of(e)
        if pair is None or pair.incident is None:
            return False
        self._account(pair, e.t)
        self._close(pair, e.t, censored=False)
        return True

    def _sensor_in(self, e: Event) -> bool:
        pair = self._pair_of(e)
        if pair is None or pair.sensor:
            return False
        self._account(pair, e.t)
        self._set_sensor(pair, True)
        if self.cfg.sensor_trigger:
            self._ask_both(pair, e.t)
        else:
            self._predict_conflict(pair, e.t, min(pair.a.end, pair.b.end, self.space.next_refresh))
        return True

    def _sensor_out(self, e: Event) -> bool:
        pair = self._pair_of(e)
        if pair is None or not pair.sensor:
            return False
        self._account(pair, e.t)
        self._set_sensor(pair, False)
        if self.cfg.sensor_trigger:
            self._ask_both(pair, e.t)
        else:
            self._lost_threat(pair.a, pair.b.ident, e.t)
            self._lost_threat(pair.b, pair.a.ident, e.t)
        return True

    def _conflict(self, e: Event) -> bool:
        pair = self._pair_of(e)
        if pair is None or not pair.sensor:
            return False
        t = e.t
        pair.conflict = True
        for ac, other in ((pair.a, pair.b), (pair.b, pair.a)):
            if self._may_decide(ac, t) and self._reacts(ac, other, t):
                self._decide(ac, t)
        return True

    def _may_decide(self, ac: _Aircraft, t: float) -> bool:
        """At most one decision per aircraft and instant, and none inside a committed hold.

        A law's output at t depends only on positions and headings at t, which a
        neighbour's segment change at t leaves unchanged, so a second decision at the
        same instant would repeat the first: skipping it is exact and rules out loops.
        """
        return ac.last_decision < t and ac.committed_until <= t

    def _ask_both(self, pair: _Pair, t: float) -> None:
        """Re-decide both aircraft of a pair, each at most once per instant."""
        for ac in (pair.a, pair.b):
            if self._may_decide(ac, t):
                self._decide(ac, t)

    def _lost_threat(self, ac: _Aircraft, gone: cython.long, t: float) -> None:
        """``gone`` left the neighbours of ``ac``: re-decide if it was the threat avoided."""
        if (self.cfg.conflict_trigger and ac.avoiding and ac.threat == gone
                and self._may_decide(ac, t)):
            self._decide(ac, t)

    # ------------------------------------------------------------------ aircraft handlers
    def _decision(self, e: Event) -> bool:
        t: float
        version: cython.long
        t, _kind, a_id, _b, _seq, version = cython.cast(tuple, e)
        ac: _Aircraft | None = self.space.air.get(a_id)
        if ac is None or ac.version != version:
            return False
        self._decide(ac, t)
        return True

    def _arrival(self, e: Event) -> bool:
        ac = self.space.air.get(e.a)
        if ac is None or ac.version != e.version:
            return False
        t = e.t
        partners = []
        for other_id, pair in sorted(ac.pairs.items()):
            self._account(pair, t)
            if pair.incident is not None:
                self._close(pair, t, censored=False)
            other = self.space.air[other_id]
            del other.pairs[ac.ident]
            other.nbrs.discard(ac.ident)
            partners.append(other)
        if self.cfg.keep:
            self._chain_append(ac, t)
        del self.space.air[ac.ident]
        for other in partners:
            self._lost_threat(other, ac.ident, t)
        record_arrival(self.rec.flights, ac.ident, t)
        if self.traffic.replacing:
            self.q.push(t, SPAWN, -1)
        return True

    def _spawn(self, e: Event) -> bool:
        """Let every flight due at e.t enter, then each decide (in id order).

        Aircraft that spawn at one instant see one another, as in the synchronous loop.
        """
        t = e.t
        born = []
        while True:
            born.append(self._enter(t))
            nxt, starts = self.traffic.after_spawn(t, len(self.space.air))
            if starts:  # the traffic notes the window's start, here t
                self.window_end = t + self.cfg.p.window
                self.q.push(self.window_end, WINDOW_END, -1)
            if nxt is None or nxt != t:
                break
        ac: _Aircraft
        for ac in born:
            self._decide(ac, t)
        if self.cfg.sensor_trigger:
            for ac in born:
                for j in sorted(ac.nbrs):
                    other = self.space.air[j]
                    if self._may_decide(other, t):
                        self._decide(other, t)
        if nxt is not None:
            self.q.push(nxt, SPAWN, -1)
        return True

    def _enter(self, t: float) -> _Aircraft:
        """Let the next flight enter at t, with its pairs; it has not decided yet."""
        flight = self.traffic.take(t)
        ac = _Aircraft(self.space.next_id, flight, t, self.cfg.p, self.cfg.seed)
        self.space.next_id += 1
        record_spawn(self.rec.flights, ac, t, flight, self.cfg.p)
        track = self.cfg.watch + 2.0 * self.cfg.vmax * max(0.0, self.space.next_refresh - t) + 1e-6
        other: _Aircraft
        for other in self._spawn_candidates(flight.x, flight.y, t, track):
            xo, yo, _ = other.track.pose(t)
            d = math.hypot(xo - flight.x, yo - flight.y)
            if d < track:
                pair = _Pair(ac, other, t)
                ac.pairs[other.ident] = pair
                other.pairs[ac.ident] = pair
                if d < self.cfg.r_sen:
                    self._set_sensor(pair, True)
                if d < self.cfg.near_miss:
                    self._open(pair, t, spawn_born=True)
        self.space.air[ac.ident] = ac
        self.space.recent.append(ac.ident)
        return ac

    def _spawn_candidates(self, x: float, y: float, t: float, track: float) -> list[_Aircraft]:
        """Return, in id order, the aircraft that can be closer than ``track`` to (x, y) at t.

        Up to DENSE_MAX aircraft, or before the first broad phase: all of them. Beyond,
        those whose position at the last broad phase (t_b) was closer than ``track``
        plus the distance ``vmax (t - t_b)`` any of them can have flown since, and those
        that entered after it: a superset of the aircraft within ``track`` (the caller
        tests each exactly), found without a pass in Python over every aircraft.
        """
        if self.space.snapshot is None or len(self.space.air) <= DENSE_MAX:
            return list(self.space.air.values())  # in id order: ids are given increasing
        snap_ids, snap_x, snap_y, snap_t = self.space.snapshot
        reach = track + self.cfg.vmax * (t - snap_t)
        reach = reach * (1.0 + 1e-9) + 1e-9  # a margin for the rounding of the screen
        ids = snap_ids[near_point(snap_x, snap_y, x, y, reach)].tolist()
        ids.extend(self.space.recent)  # none of them in snap_ids
        ids.sort()
        return [self.space.air[i] for i in ids if i in self.space.air]  # those not yet arrived

    def _broadphase(self, e: Event) -> bool:
        t = e.t
        self.space.next_refresh = t + self.cfg.broadphase_period
        self.q.push(self.space.next_refresh, BROADPHASE, -1)
        track = self.cfg.watch + 2.0 * self.cfg.vmax * self.cfg.broadphase_period + 1e-6
        ids = sorted(self.space.air)
        pos = [self.space.air[i].seg.position(t) for i in ids]
        xs = np.fromiter((pt.x for pt in pos), float, len(pos))
        ys = np.fromiter((pt.y for pt in pos), float, len(pos))
        self.space.snapshot = (np.array(ids), xs, ys, t)
        self.space.recent = []
        ii, jj, _ = close_pairs(xs, ys, track)
        near = {(ids[i], ids[j]) for i, j in zip(ii.tolist(), jj.tolist(), strict=True)}
        for i in sorted(self.space.air):
            ac = self.space.air[i]
            for j in sorted(ac.pairs):
                if i < j and (i, j) not in near:
                    self._account(ac.pairs[j], t)
                    del ac.pairs[j]
                    del self.space.air[j].pairs[i]
        for i, j in sorted(near):
            a, b = self.space.air[i], self.space.air[j]
            tracked = a.pairs.get(j)
            if tracked is None:
                tracked = _Pair(a, b, t)
                a.pairs[j] = tracked
                b.pairs[i] = tracked
            self._predict_pair(tracked, t)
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
