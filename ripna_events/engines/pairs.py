# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""The event engine's state, and what it does to pairs: predictions and accounting.

The configuration a run reads (:class:`Config`, built once), the aircraft and pairs it
tracks (:class:`Aircraft`, :class:`Pair`), the airspace and the record that group its
state (:class:`Airspace`, :class:`Record`), and :class:`PairWork`, the part of the engine
that predicts a pair's events (crossings of the near-miss and sensor radii, conflict
onsets), an aircraft's arrival, and folds separations into the metrics. The engine's
aircraft handlers (``engines/aircraft.py``) and its kernel (``engines/event.py``) build
on it. See docs/design.md, "The compiled core".
"""

from __future__ import annotations

import math
from bisect import bisect_left
from collections.abc import Sequence
from typing import TYPE_CHECKING

import cython
import numpy as np

from ..geometry.roots import TOUCH
from ..laws.base import LawSpec, Observation, Own
from ..model.metrics import FlightRecord, Incident
from ..model.params import Params
from ..model.scenario import Flight, Traffic
from .common import OpenIncident
from .queue import KIND_NAMES, Kind

if cython.compiled:
    from cython.cimports.ripna_events.engines.common import Craft
    from cython.cimports.ripna_events.engines.queue import EventQueue
    from cython.cimports.ripna_events.geometry.approach import (
        _min_separation,
        arrival,
        crossings_of,
    )
    from cython.cimports.ripna_events.geometry.conflict import _first_conflict, tick_index
    from cython.cimports.ripna_events.geometry.relative import (
        Relative,
        far_apart,
        motion,
        relative_of,
        separation,
    )
    from cython.cimports.ripna_events.geometry.segments import track_of
    from cython.cimports.ripna_events.geometry.views import LawView, Search, law_view
    from cython.cimports.ripna_events.laws.base import Observation, Own
else:
    from ..geometry.approach import _min_separation, arrival, crossings_of
    from ..geometry.conflict import _first_conflict, tick_index
    from ..geometry.relative import Relative, far_apart, motion, relative_of, separation
    from ..geometry.segments import track_of
    from ..geometry.views import LawView, Search, law_view
    from ..laws.base import Observation, Own
    from .common import Craft
    from .queue import EventQueue

if TYPE_CHECKING:  # imported by recorded runs only (event._recorder)
    from .recorder import FlightObserver

__all__ = ["ARRIVAL", "CONFLICT", "LINE_HORIZON", "NEAR_IN", "NEAR_OUT", "NEVER", "REPAIR_TOL",
           "SENSOR_IN", "SENSOR_OUT", "Aircraft", "Airspace", "Config", "Pair", "PairWork",
           "Record"]

NEVER = math.inf
# the kinds, looked up once
NEAR_OUT, NEAR_IN, SENSOR_OUT, SENSOR_IN = (Kind.NEAR_OUT, Kind.NEAR_IN, Kind.SENSOR_OUT,
                                            Kind.SENSOR_IN)
ARRIVAL, CONFLICT = Kind.ARRIVAL, Kind.CONFLICT
LINE_HORIZON = 1.0e7  # s: how far ahead a line's arrival is searched
REPAIR_TOL = 1e-6  # mi: a pair state further off than this from the geometry is repaired
# the same as C numbers (compiled: no lookup of a module's attribute per use)
_NEVER = cython.declare(cython.double, NEVER)
_LINE_HORIZON = cython.declare(cython.double, LINE_HORIZON)
_REPAIR_TOL = cython.declare(cython.double, REPAIR_TOL)


class Aircraft(Craft):
    """An airborne aircraft as the event engine keeps it (C fields in ``pairs.pxd``)."""

    __slots__ = ("end", "version", "mode", "avoiding", "threat", "nbrs", "last_decision",
                 "pairs", "motion", "track")

    def __init__(self, ident: int, flight: Flight, t: float, params: Params, seed: int):
        super().__init__(ident, flight, t, params, seed)
        self.end = NEVER
        self.version = 0
        self.mode = "spawn"
        self.avoiding = False  # Command.avoiding of the command being flown
        self.threat = -1  # Command.threat of the command being flown
        self.nbrs: list[int] = []  # the sensed neighbours' ids, ascending
        self.last_decision = -NEVER
        self.pairs: dict[int, Pair] = {}
        self.motion = motion(self.seg)  # of self.seg, kept with it for Relative
        self.track = track_of(self.seg)  # of self.seg: its pose in C

    def join(self, j: cython.long) -> None:
        """Count aircraft j among the sensed neighbours (kept ascending), if not yet."""
        i: cython.Py_ssize_t = bisect_left(self.nbrs, j)
        if i == len(self.nbrs) or self.nbrs[i] != j:
            self.nbrs.insert(i, j)

    def leave(self, j: cython.long) -> None:
        """Take aircraft j out of the sensed neighbours, if there."""
        i: cython.Py_ssize_t = bisect_left(self.nbrs, j)
        if i < len(self.nbrs) and self.nbrs[i] == j:
            del self.nbrs[i]


class Pair:
    """A tracked pair of aircraft, a.ident < b.ident (C fields in ``pairs.pxd``)."""

    __slots__ = ("a", "b", "version", "sensor", "incident", "last", "conflict")

    def __init__(self, a: Aircraft, b: Aircraft, t: float):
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


class Config:
    """What a run reads and never changes, built once from its Params, law and flights.

    The parameters themselves (``p``, for the law), those read per event as C numbers,
    the law's trigger, and the conflict-onset search (``search``). Compiled, its fields
    are read-only (``pairs.pxd``).
    """

    __slots__ = ("broadphase_period", "capture", "conflict_trigger", "delta", "grid",
                 "hysteresis", "law", "max_per_instant", "near_miss", "near_out", "noisy", "p",
                 "preempts", "r_sen", "root_tol", "search", "seed", "sensor_trigger",
                 "spawn_gap", "synchronous", "t0", "tau", "trigger", "uses_neighbours",
                 "vmax", "watch")

    def __init__(self, params: Params, law: LawSpec, seed: int,
                 flights: Sequence[Flight] | None, t0: float):
        self.p, self.law, self.seed = params, law, seed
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
        # near-miss hysteresis: an incident opens below near_miss, closes above near_out
        self.hysteresis = params.near_miss_hysteresis
        self.near_out = params.near_miss + params.near_miss_hysteresis
        self.spawn_gap = params.spawn_wait_radius  # 0: spawns never wait
        self.watch = max(params.r_sen, self.near_out)
        self.delta = 10.0 * params.root_tol  # search predictions from a little before now
        # conflicts answered on the common tau grid; synchronous: every hold ends on it
        self.grid = params.reaction in ("grid", "synchronous")
        self.synchronous = params.reaction == "synchronous"
        self.t0 = t0  # the first spawn: origin of the grid
        self.search = Search(params.r_des, params.root_tol, params.zem_margin, params.w_floor,
                             params.flat_zem, params.flat_w, t0 if self.grid else 0.0,
                             params.tau if self.grid else 0.0)


class Airspace:
    """The aircraft airborne (by id, each with its tracked pairs) and the broad phase's view."""

    __slots__ = ("air", "next_id", "next_refresh", "recent", "snapshot")

    def __init__(self) -> None:
        self.air: dict[int, Aircraft] = {}
        self.next_id = 0
        self.next_refresh = 0.0  # the next broad phase (s)
        # the last broad phase's (ids, x, y, t) and the aircraft that entered since: where
        # an entering aircraft looks for its pairs (EventEngine._spawn_candidates)
        self.snapshot: tuple[np.ndarray, np.ndarray, np.ndarray, float] | None = None
        self.recent: list[int] = []


class Record:
    """What a run has recorded so far: incidents, flights, counts (chains: engines.recorder)."""

    __slots__ = ("counts", "flights", "incidents", "min_sep", "repairs", "stale")

    def __init__(self) -> None:
        self.incidents: list[Incident] = []
        self.flights: dict[int, FlightRecord] = {}
        self.min_sep = math.inf  # mi, over the window
        self.counts = [0] * len(KIND_NAMES)  # events processed, by kind
        self.stale = 0
        self.repairs = 0


class PairWork:
    """The engine's state and what it does to pairs (C fields in ``pairs.pxd``).

    Its configuration ``cfg``, the airspace ``space``, the record ``rec``, the queue
    ``q``, the traffic, the flight observers ``watchers`` (:meth:`observe_flights
    <ripna_events.engines.event.EventEngine.observe_flights>`) and the window's end; the
    event engine
    (:class:`~ripna_events.engines.event.EventEngine`) sets them and builds on this.
    """

    cfg: Config
    space: Airspace
    rec: Record
    q: EventQueue
    traffic: Traffic
    watchers: list[FlightObserver]
    window_start: float | None
    window_end: float

    def _observe(self, other: Aircraft, t: float) -> Observation:
        """Return the true state of ``other`` at t, as a law observes it without noise."""
        x, y, psi = other.track.pose(t)
        # Observation(other.ident, x, y, psi, other.v, u), its fields filled at C level
        obs: Observation = Observation.__new__(Observation)
        obs.ident, obs.x, obs.y, obs.psi = other.ident, x, y, psi
        obs.v, obs.u = other.v, other.track.turn_rate()
        return obs

    def _truth(self, ac: Aircraft, t: float) -> list[Observation]:
        """Return the true states at t of the neighbours of ``ac``, in id order (noise aside).

        A neighbour is read through the pair it shares with ``ac`` (every sensed
        neighbour is a tracked pair): ``ac.pairs`` is small, the airspace's table is not.
        """
        out: list[Observation] = []
        pair: Pair
        for j in ac.nbrs:  # by id
            pair = ac.pairs[j]
            out.append(self._observe(pair.b if pair.a is ac else pair.a, t))
        return out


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


    # ------------------------------------------------------------------ predictions
    def _predict_arrival(self, ac: Aircraft, t: float) -> None:
        hi = ac.end if ac.end < _NEVER else t + _LINE_HORIZON
        dest_x, dest_y = cython.cast(tuple, ac.dest)  # the Point's fields at once
        ta = arrival(ac.track, ac.seg, dest_x, dest_y, self.cfg.capture, t, hi, self.cfg.root_tol)
        if ta is not None:
            self.q.push(ta, ARRIVAL, ac.ident, -1, ac.version)

    def _predict_pair(self, pair: Pair, t: float) -> None:
        pair.version += 1
        a, b = pair.a, pair.b
        hi = min(a.end, b.end, self.space.next_refresh)
        lo = t - self.cfg.delta
        if hi <= t:
            return
        # a pair that cannot reach any watched radius within the horizon needs no solve
        reach = (a.v + b.v) * (hi - lo)
        if (pair.incident is None and not pair.sensor and far_apart(
                a.motion, b.motion, t, max(self.cfg.near_miss, self.cfg.r_sen) + reach)):
            return  # surely outside both radii, as its state says: nothing to repair either
        d = separation(a.motion, b.motion, t)
        self._repair(pair, d, t)
        rel: Relative | None = None  # built only for a pair that needs a search
        if self.cfg.hysteresis > 0.0:
            rel = self._push_hysteresis(pair, d, reach, t, lo, hi)
        elif abs(d - self.cfg.near_miss) <= reach:
            rel = relative_of(a.seg, b.seg, a.motion, b.motion)
            self._push_crossings(pair, rel, self.cfg.near_miss, NEAR_IN, NEAR_OUT, t, lo, hi)
        if abs(d - self.cfg.r_sen) <= reach:
            rel = rel or relative_of(a.seg, b.seg, a.motion, b.motion)
            self._push_crossings(pair, rel, self.cfg.r_sen, SENSOR_IN, SENSOR_OUT, t, lo, hi)
        if pair.sensor:
            self._predict_conflict(pair, t, hi, rel)

    def _push_crossings(self, pair: Pair, rel: Relative, radius: float, in_kind: Kind,
                        out_kind: Kind, t: float, lo: float, hi: float) -> None:
        """Schedule the pair's crossings of ``radius`` over [lo, hi] (none before t)."""
        for c in crossings_of(rel, radius, lo, hi, self.cfg.root_tol):
            if c.kind != TOUCH:
                kind = in_kind if c.kind < 0 else out_kind
                self.q.push(max(c.t, t), kind, pair.a.ident, pair.b.ident, pair.version)

    def _push_hysteresis(self, pair: Pair, d: float, reach: float, t: float, lo: float,
                         hi: float) -> Relative | None:
        """Schedule the near-miss crossings under a hysteresis (``near_miss_hysteresis`` > 0).

        An incident opens where the separation falls below ``near_miss`` and closes where
        it rises above ``near_miss + h``: only the inward crossings of the first radius
        and the outward ones of the second are pushed. Returns the pair's Relative if one
        was built (None otherwise).
        """
        rel: Relative | None = None
        a, b = pair.a, pair.b
        for radius, inward in ((self.cfg.near_miss, True), (self.cfg.near_out, False)):
            if abs(d - radius) > reach:
                continue
            rel = rel or relative_of(a.seg, b.seg, a.motion, b.motion)
            for c in crossings_of(rel, radius, lo, hi, self.cfg.root_tol):
                if c.kind != TOUCH and (c.kind < 0) == inward:
                    self.q.push(max(c.t, t), NEAR_IN if inward else NEAR_OUT, a.ident,
                                b.ident, pair.version)
        return rel

    def _predict_conflict(self, pair: Pair, t: float, hi: float,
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
        tc = _first_conflict(rel or relative_of(a.seg, b.seg, a.motion, b.motion), holds,
                             self.cfg.search, lo, hi)
        if tc is not None:
            if self.cfg.grid:
                tc = self._tick_at_or_after(tc)
            self.q.push(tc, CONFLICT, a.ident, b.ident, pair.version)

    def _law_sees(self, a: Aircraft, b: Aircraft) -> LawView:
        """Return the pair's conflict predicate as a law computes it from the two poses."""
        return law_view(a.track, b.track, a.v, b.v, self.cfg.search)

    def _reacts(self, ac: Aircraft, other: Aircraft, t: float) -> bool:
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

    def _repair(self, pair: Pair, d: float, t: float) -> None:
        """Make the pair's inside/outside states agree with its separation d at t.

        Crossings are found to ``root_tol``; a state that is wrong by more than
        REPAIR_TOL miles means an event was lost, which would be a bug: count it.
        """
        near = pair.incident is not None
        if self.cfg.hysteresis > 0.0:  # open: d < near_out; closed: d >= near_miss
            if ((near and d - self.cfg.near_out > _REPAIR_TOL)
                    or (not near and self.cfg.near_miss - d > _REPAIR_TOL)):
                self.rec.repairs += 1
                if near:
                    self._close(pair, t, censored=False)
                else:
                    self._open(pair, t, spawn_born=False)
        elif near != (d < self.cfg.near_miss) and abs(d - self.cfg.near_miss) > _REPAIR_TOL:
            self.rec.repairs += 1
            if near:
                self._close(pair, t, censored=False)
            else:
                self._open(pair, t, spawn_born=False)
        if pair.sensor != (d < self.cfg.r_sen) and abs(d - self.cfg.r_sen) > _REPAIR_TOL:
            self.rec.repairs += 1
            self._set_sensor(pair, not pair.sensor)

    # ------------------------------------------------------------------ near-miss events
    def _pair_of(self, a_id: cython.long, b_id: cython.long, version: cython.long) -> Pair | None:
        """Return the tracked pair (a_id, b_id) if its version is ``version``, else None."""
        a: Aircraft | None = self.space.air.get(a_id)
        if a is None:
            return None
        pair: Pair | None = a.pairs.get(b_id)
        if pair is None or pair.version != version:
            return None
        return pair

    def _near_in(self, t: float, a: cython.long, b: cython.long, version: cython.long) -> bool:
        pair = self._pair_of(a, b, version)
        if pair is None or pair.incident is not None:
            return False
        self._account(pair, t)
        self._open(pair, t, spawn_born=False)
        return True

    def _near_out(self, t: float, a: cython.long, b: cython.long, version: cython.long) -> bool:
        pair = self._pair_of(a, b, version)
        if pair is None or pair.incident is None:
            return False
        self._account(pair, t)
        self._close(pair, t, censored=False)
        return True

    # ------------------------------------------------------------------ accounting
    def _account(self, pair: Pair, t: float) -> None:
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
            rel = relative_of(a.seg, b.seg, a.motion, b.motion)
            ap = _min_separation(rel, lo, t, self.cfg.root_tol)
            inc.fold(ap.distance, ap.t)
        if self.window_start is None:
            return
        start: float = self.window_start
        wlo, whi = max(lo, start), min(t, self.window_end)
        if whi <= wlo:
            return
        # cheap lower bound first: the separation moves at most V_a + V_b
        mid = 0.5 * (wlo + whi)
        bound = separation(a.motion, b.motion, mid) - (a.v + b.v) * (whi - mid)
        if bound < self.rec.min_sep:
            rel = rel or relative_of(a.seg, b.seg, a.motion, b.motion)
            ap = _min_separation(rel, wlo, whi, self.cfg.root_tol)
            self.rec.min_sep = min(self.rec.min_sep, ap.distance)

    def _open(self, pair: Pair, t: float, spawn_born: bool) -> None:
        xa, ya, _ = pair.a.track.pose(t)
        xb, yb, _ = pair.b.track.pose(t)
        pair.incident = OpenIncident(t, math.hypot(xb - xa, yb - ya), spawn_born)

    def _close(self, pair: Pair, t: float, censored: bool) -> None:
        inc = pair.incident
        assert inc is not None
        pair.incident = None
        self.rec.incidents.append(inc.close(pair.a.ident, pair.b.ident, t, censored))

    def _set_sensor(self, pair: Pair, inside: bool) -> None:
        pair.sensor = inside
        if inside:
            pair.a.join(pair.b.ident)
            pair.b.join(pair.a.ident)
        else:
            pair.conflict = False
            pair.a.leave(pair.b.ident)
            pair.b.leave(pair.a.ident)
