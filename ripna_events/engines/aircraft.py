# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""What the event engine does to an aircraft: decisions, entries, arrivals, the broad phase.

:class:`AircraftWork` extends :class:`~ripna_events.engines.pairs.PairWork` with the
law's decisions and the handlers of the aircraft's events (a decision's hold running
out, an arrival, a spawn) and of the broad phase; the kernel
(:class:`~ripna_events.engines.event.EventEngine`) builds on it. See docs/design.md,
"The compiled core" and "The broad phase".
"""

from __future__ import annotations

import math

import cython
import numpy as np

from ..geometry.segments import Segment
from .broadphase import DENSE_MAX, close_pairs, near_point
from .common import record_arrival, record_spawn
from .queue import Kind

if cython.compiled:
    from cython.cimports.ripna_events.engines.common import decide
    from cython.cimports.ripna_events.engines.pairs import Aircraft, Pair, PairWork
    from cython.cimports.ripna_events.geometry.relative import motion_of
    from cython.cimports.ripna_events.geometry.segments import segment_from_state, track_of
    from cython.cimports.ripna_events.laws.base import Command
else:
    from ..geometry.relative import motion_of
    from ..geometry.segments import segment_from_state, track_of
    from ..laws.base import Command
    from .common import decide
    from .pairs import Aircraft, Pair, PairWork

__all__ = ["BROADPHASE", "DECISION", "NEVER", "SPAWN", "WINDOW_END", "AircraftWork"]

NEVER = math.inf
SPAWN, DECISION, BROADPHASE = Kind.SPAWN, Kind.DECISION, Kind.BROADPHASE
WINDOW_END = Kind.WINDOW_END
_NEVER = cython.declare(cython.double, NEVER)  # as a C number


class AircraftWork(PairWork):
    """Decisions and the aircraft's and broad phase's handlers (C methods in ``aircraft.pxd``)."""

    def _decide(self, ac: Aircraft, t: float) -> None:
        x, y, psi = ac.track.pose(t)
        truth = self._truth(ac, t) if self.cfg.uses_neighbours else None
        cmd: Command
        cmd, obs = decide(self.cfg.law, ac, t, x, y, psi, truth, self.cfg.p)
        # decide checked that it is a Command: compiled, its fields are read at C level
        hold, commit = cmd.hold, cmd.commit
        if obs and self.cfg.noisy and not commit:
            hold = min(hold, self.cfg.tau)
        end = t + hold
        if self.cfg.grid and hold == self.cfg.tau and not commit:
            end = self._tick_after(t)  # periodic re-evaluation on the common grid
        elif self.cfg.synchronous and end < _NEVER and not commit:
            end = self._tick_at_or_after(end)  # a Dubins switch or handover, on the grid
        ac.last_decision = t
        self._set_segment(ac, t, segment_from_state(t, x, y, psi, ac.v, cmd.u), end, cmd.mode,
                          cmd.avoiding, cmd.threat)


    def _set_segment(self, ac: Aircraft, t: float, seg: Segment, end: float, mode: str,
                     avoiding: cython.bint, threat: cython.long) -> None:
        """Fly ``seg`` from t to ``end`` under the command's mode, avoiding and threat."""
        pair: Pair
        for pair in ac.pairs.values():
            self._account(pair, t)
        if self.watchers:
            self._report(ac, t, seg, mode, threat)
        ac.seg, ac.seg_t0, ac.end, ac.mode = seg, t, end, mode
        ac.avoiding, ac.threat = avoiding, threat
        ac.track = track_of(seg)
        ac.motion = motion_of(ac.track)
        ac.version += 1
        if end < _NEVER:
            self.q.push(end, DECISION, ac.ident, -1, ac.version)
        self._predict_arrival(ac, t)
        for pair in ac.pairs.values():
            self._predict_pair(pair, t)


    def _report(self, ac: Aircraft, t: float, seg: Segment, mode: str,
                threat: cython.long) -> None:
        """Tell the flight observers that ``ac`` flies ``seg`` from t, under (mode, threat).

        Its own method, so that the loop's temporaries cost :meth:`_set_segment` nothing.
        """
        for watcher in self.watchers:
            watcher.flies(ac.ident, t, seg)
            watcher.commands(ac.ident, t, mode, threat)

    def _may_decide(self, ac: Aircraft, t: float) -> bool:
        """At most one decision per aircraft and instant, and none inside a committed hold.

        A law's output at t depends only on positions and headings at t, which a
        neighbour's segment change at t leaves unchanged, so a second decision at the
        same instant would repeat the first: skipping it is exact and rules out loops.
        """
        return ac.last_decision < t and ac.committed_until <= t

    def _ask_both(self, pair: Pair, t: float) -> None:
        """Re-decide both aircraft of a pair, each at most once per instant."""
        if self._may_decide(pair.a, t):
            self._decide(pair.a, t)
        if self._may_decide(pair.b, t):
            self._decide(pair.b, t)

    def _answer_onset(self, ac: Aircraft, other: Aircraft, t: float) -> None:
        """Re-decide ``ac`` at a conflict onset with ``other``, if that can change its command."""
        if self._may_decide(ac, t) and self._reacts(ac, other, t):
            self._decide(ac, t)

    def _lost_threat(self, ac: Aircraft, gone: cython.long, t: float) -> None:
        """``gone`` left the neighbours of ``ac``: re-decide if it was the threat avoided."""
        if (self.cfg.conflict_trigger and ac.avoiding and ac.threat == gone
                and self._may_decide(ac, t)):
            self._decide(ac, t)


    # ------------------------------------------------------------------ aircraft handlers
    def _decision(self, t: float, a_id: cython.long, version: cython.long) -> bool:
        """Let aircraft ``a_id`` decide again at t, its hold run out (if still at ``version``)."""
        ac: Aircraft | None = self.space.air.get(a_id)
        if ac is None or ac.version != version:
            return False
        self._decide(ac, t)
        return True

    def _arrival(self, t: float, a_id: cython.long, version: cython.long) -> bool:
        """Take aircraft ``a_id`` out at t, at its destination (if still at ``version``)."""
        ac: Aircraft | None = self.space.air.get(a_id)
        if ac is None or ac.version != version:
            return False
        partners = []
        other: Aircraft
        for other_id, pair in sorted(ac.pairs.items()):
            self._account(pair, t)
            if pair.incident is not None:
                self._close(pair, t, censored=False)
            other = self.space.air[other_id]
            del other.pairs[ac.ident]
            other.leave(ac.ident)
            partners.append(other)
        if self.watchers:
            for watcher in self.watchers:
                watcher.left(ac.ident, t)
        del self.space.air[ac.ident]
        for other in partners:
            self._lost_threat(other, ac.ident, t)
        record_arrival(self.rec.flights, ac.ident, t)
        if self.traffic.replacing:
            self.q.push(t, SPAWN, -1)
        return True

    def _spawn(self, t: float) -> bool:
        """Let every flight due at t enter, then each decide (in id order).

        Aircraft that spawn at one instant see one another, as in the synchronous loop.
        """
        born = []
        nxt: float | None = None
        while True:
            if self.cfg.spawn_gap > 0.0 and self._spawn_blocked(t):
                # Params.spawn_wait: the same flight tries again spawn_interval later
                self.q.push(t + self.cfg.p.spawn_interval, SPAWN, -1)
                nxt = None
                break
            born.append(self._enter(t))
            nxt, starts = self.traffic.after_spawn(t, len(self.space.air))
            if starts:
                self.window_start = t
                self.window_end = t + self.cfg.p.window
                self.q.push(self.window_end, WINDOW_END, -1)
            if nxt is None or nxt != t:
                break
        ac: Aircraft
        for ac in born:
            self._decide(ac, t)
        if self.cfg.sensor_trigger:
            for ac in born:
                for j in ac.nbrs[:]:  # a copy: a decision may repair a sensor state
                    other = self.space.air[j]
                    if self._may_decide(other, t):
                        self._decide(other, t)
        if nxt is not None:
            self.q.push(nxt, SPAWN, -1)
        return True

    def _spawn_blocked(self, t: float) -> bool:
        """Tell whether an airborne aircraft is closer than ``cfg.spawn_gap`` to the next start.

        The next flight of random traffic (:meth:`Traffic.peek`) waits then; explicit
        flights never wait.
        """
        if self.traffic.explicit is not None:
            return False
        flight = self.traffic.peek(t)
        other: Aircraft
        for other in self._spawn_candidates(flight.x, flight.y, t, self.cfg.spawn_gap):
            xo, yo, _ = other.track.pose(t)
            if math.hypot(xo - flight.x, yo - flight.y) < self.cfg.spawn_gap:
                return True
        return False

    def _enter(self, t: float) -> Aircraft:
        """Let the next flight enter at t, with its pairs; it has not decided yet."""
        flight = self.traffic.take(t)
        ac = Aircraft(self.space.next_id, flight, t, self.cfg.p, self.cfg.seed)
        self.space.next_id += 1
        record_spawn(self.rec.flights, ac, t, flight, self.cfg.p)
        if self.watchers:
            for watcher in self.watchers:
                watcher.flies(ac.ident, t, ac.seg)
        track = self.cfg.watch + 2.0 * self.cfg.vmax * max(0.0, self.space.next_refresh - t) + 1e-6
        other: Aircraft
        for other in self._spawn_candidates(flight.x, flight.y, t, track):
            xo, yo, _ = other.track.pose(t)
            d = math.hypot(xo - flight.x, yo - flight.y)
            if d < track:
                pair = Pair(ac, other, t)
                ac.pairs[other.ident] = pair
                other.pairs[ac.ident] = pair
                if d < self.cfg.r_sen:
                    self._set_sensor(pair, True)
                if d < self.cfg.near_miss:
                    self._open(pair, t, spawn_born=True)
        self.space.air[ac.ident] = ac
        self.space.recent.append(ac.ident)
        return ac

    def _spawn_candidates(self, x: float, y: float, t: float, track: float) -> list[Aircraft]:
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

    def _broadphase(self, t: float) -> bool:
        """Track the pairs that can come within range before the next broad phase."""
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
                tracked = Pair(a, b, t)
                a.pairs[j] = tracked
                b.pairs[i] = tracked
            self._predict_pair(tracked, t)
        return True
