"""The time-stepped reference engine (docs/model.md, 'The two engines').

Steps of ``params.dt`` seconds on the grid t_k = t_0 + k dt (t_0 the first spawn). At
every boundary all airborne aircraft decide from one snapshot: each observes (through
:func:`ripna_events.engines.sensing.observe`, with its own noise stream) the neighbours whose true
distance is below ``r_sen`` and the turn rate they flew in the step just ended, and asks
the same law code as the event engine. Every command is then held for the whole step
and flown exactly, as a line or an arc. ``Command.hold`` matters only for a committed
command (``Command.commit``): the law is not asked again before that hold ends, and the
aircraft next decides at the first boundary at or after its end. Nothing in between is
integrated; the trajectories are chains of exact segments like the event engine's.

Separations are *sampled*: at every boundary, and for a new aircraft at its spawn. A
near-miss incident is a maximal run of samples below ``near_miss``: it starts at the first
sample below and ends at the first sample that is not (below ``near_miss`` +
``near_miss_hysteresis`` once open; or when one of the pair arrives, or at the window
end, censored); its minimum separation is the least sample. An incident
is spawn-born when the pair's first sample, taken at a spawn, is below. The window's
minimum separation is the least sample in the window (None when no sampled pair was
within ``max(r_sen, near_miss + near_miss_hysteresis)``).

Arrival: an aircraft arrives in a step when its closest approach to the destination over
the step is below ``capture``; its arrival time is the exact first time in the step at
which the segment reaches the capture radius. A spawn happens at the Traffic's exact time
(replacements at the arrival instant; docs/model.md, 'The random-flights test case'):
inside a step the new aircraft decides at its spawn time and holds that command to the
next boundary, where it joins the synchronous steps; a spawn within ``SNAP`` seconds of a
boundary joins that boundary's synchronous decision directly. Units: miles, seconds, radians.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..geometry.approach import first_arrival
from ..geometry.segments import segment_from_state
from ..laws import get_law
from ..laws.base import Command, LawSpec, Observation
from ..model.metrics import FlightRecord, Incident
from ..model.params import ParameterError, Params
from ..model.scenario import Flight, Traffic
from .broadphase import close_pairs
from .common import (
    PROGRESS_STEPS,
    Craft,
    OpenIncident,
    Progress,
    RunResult,
    SimulationError,
    check_inputs,
    decide,
    make_result,
    record_arrival,
    record_spawn,
)

if TYPE_CHECKING:  # imported by recorded runs only (_recorder)
    from .recorder import FlightObserver, Recorder

__all__ = ["NEVER", "SNAP", "StepObserver", "SteppedEngine", "check_step"]

NEVER = math.inf
SNAP = 1e-9  # s: a spawn this close to a step boundary joins that boundary's decision


class _Craft(Craft):
    __slots__ = ("u", "shown")

    def __init__(self, ident: int, flight: Flight, t: float, params: Params, seed: int):
        super().__init__(ident, flight, t, params, seed)
        self.u = 0.0  # the turn rate being flown (the command, exactly as the law gave it)
        self.shown: tuple[str, int] | None = None  # the (mode, threat) last reported


class _Snapshot(NamedTuple):
    """All airborne aircraft at a boundary, their poses and who senses whom.

    The aircraft by id, their (x, y, psi) in mi and rad, and for each (by index) the
    indices of the aircraft it senses.
    """

    crafts: list[_Craft]
    states: list[tuple[float, float, float]]
    nbrs: dict[int, list[int]]


class _Samples:
    """The stepped engine's record of sampled separations.

    The incidents under way (by pair, a < b ids) and closed, and the window's least
    sample (mi).
    """

    __slots__ = ("below", "incidents", "min_sep", "open", "stay")

    def __init__(self, below: float, hysteresis: float = 0.0) -> None:
        self.below = below  # the near-miss radius (mi)
        self.stay = below + hysteresis  # an open incident goes on while a sample is below
        self.open: dict[tuple[int, int], OpenIncident] = {}
        self.incidents: list[Incident] = []
        self.min_sep = math.inf

    def first(self, t: float, ident: int, near: list[tuple[int, float]], in_window: bool,
              ) -> None:
        """Fold the first samples of a new aircraft ``ident`` at t: spawn-born if below."""
        for j, d in near:
            if d < self.below:
                self.open[(j, ident)] = OpenIncident(t, d, True)
            if in_window and d < self.min_sep:
                self.min_sep = d

    def sample(self, t: float, near: list[tuple[int, int, float]], in_window: bool) -> None:
        """Fold one sample of every pair closer than ``watch`` (a < b ids) at t (s)."""
        seen = set()
        for a, b, d in near:
            if d < self.below or (d < self.stay and (a, b) in self.open):
                key = (a, b)
                seen.add(key)
                inc = self.open.get(key)
                if inc is None:
                    self.open[key] = OpenIncident(t, d, False)
                else:
                    inc.fold(d, t)
        for key in [k for k in self.open if k not in seen]:
            self.close(key, t, censored=False)
        if in_window:
            for _, _, d in near:
                if d < self.min_sep:
                    self.min_sep = d

    def close(self, key: tuple[int, int], t: float, censored: bool) -> None:
        """Close the incident of the pair ``key`` at t (s)."""
        self.incidents.append(self.open.pop(key).close(key[0], key[1], t, censored))


def _arrival_time(ac: _Craft, lo: float, hi: float, params: Params) -> float | None:
    """Return the first time in [lo, hi] at which ``ac`` reaches its capture radius.

    The rule of :func:`ripna_events.geometry.approach.first_arrival`, shared with the
    event engine.
    """
    return first_arrival(ac.seg, ac.dest.x, ac.dest.y, params.capture, lo, hi,
                         params.root_tol)


def check_step(params: Params) -> None:
    """Refuse a step too long for the proportional tail: k_gain * dt must stay below 2.

    Sampled every dt, the tail's heading error is multiplied by 1 - k_gain dt per step,
    which oscillates without decaying from 2 on. Raises ParameterError naming dt.
    """
    if params.k_gain * params.dt >= 2.0:
        raise ParameterError(
            f"k_gain * dt = {params.k_gain * params.dt:g} >= 2: the stepped proportional "
            "tail would oscillate; lower dt or k_gain")


StepObserver = Callable[[float], None]
"""``observer(t)``: called after each step, t (s) the boundary it began at."""


class SteppedEngine:
    """One run of the time-stepped engine; the constructor and the kernel are EventEngine's.

    ``now``, :meth:`peek`, :meth:`run` and :meth:`observe` are as the event engine's;
    :meth:`step` takes one time step of ``params.dt``.

    >>> from ripna_events.model.scenario import toward
    >>> r = SteppedEngine(Params(), 0, flights=[toward(0.0, 0.0, 50.0, 0.0)]).run()
    >>> round(r.metrics.efficiency, 12), r.event_counts["arrival"]
    (1.0, 1)
    """

    name = "stepped"

    def __init__(self, params: Params, seed: int = 0,
                 flights: Sequence[Flight] | None = None, law: str | LawSpec = "ripna",
                 record: bool = False, progress: Progress | None = None, *,
                 checked: bool = False):
        if not checked:
            check_inputs(params, flights)
            check_step(params)
        self.p = params
        self.progress = progress
        self.seed = seed
        self.law = law if isinstance(law, LawSpec) else get_law(law)
        self.traffic = Traffic(params, seed, flights)
        self.watch = max(params.r_sen, params.near_miss + params.near_miss_hysteresis)
        self.air: dict[int, _Craft] = {}
        self.next_id = 0
        self.pending: list[float] = []  # spawn times, a heap
        self.t0 = 0.0
        self.window_start: float | None = None  # when the window opened (s)
        self.window_end = NEVER
        self.samples = _Samples(params.near_miss, params.near_miss_hysteresis)
        self.flights: dict[int, FlightRecord] = {}
        self.counts = {"steps": 0, "decisions": 0, "spawn": 0, "arrival": 0}
        self.stop: float | None = None  # set when explicit traffic has all arrived
        # the kernel: the next step's index, its observers, where the run ended
        self.k = 0
        self.now = 0.0
        self.observers: list[StepObserver] = []
        self.watchers: list[FlightObserver] = []
        self.started = False
        self.end: float | None = None
        self.result: RunResult | None = None
        self.wall = self.cpu = 0.0  # the clocks at the start, then the run's durations
        if progress is not None:
            self.observe(self._progress)
        self.recorder = _recorder(self) if record else None

    # ------------------------------------------------------------------ the kernel
    def observe(self, callback: StepObserver) -> None:
        """Call ``callback(t)`` after each step, t (s) the boundary it began at."""
        self.observers.append(callback)

    def observe_flights(self, observer: FlightObserver) -> None:
        """As the event engine's; ``commands``: each new (mode, threat), ``flies``: new rates."""
        self.watchers.append(observer)

    def peek(self) -> float:
        """Return the time (s) of the next step's boundary, ``math.inf`` once ended."""
        if self.end is not None:
            return NEVER
        self._start()
        return min(self.t0 + self.k * self.p.dt, self.window_end)

    def step(self) -> None:
        """Take one time step: decide at its boundary, fly to the next one.

        The step at the window's end only samples, and ends the run. Raises
        SimulationError when the run has already ended.
        """
        if self.end is not None:
            raise SimulationError("the run has ended: no step left")
        self._start()
        p = self.p
        k = self.k
        t = min(self.t0 + k * p.dt, self.window_end)
        self.now = t
        while (self.pending and self.pending[0] <= t + SNAP
               and self.pending[0] <= self.window_end):
            self._spawn(heapq.heappop(self.pending), now=False)
        snap = self._snapshot(t)
        if t >= self.window_end:
            self._end_at(t)
            return
        t_next = min(self.t0 + (k + 1) * p.dt, self.window_end)
        self._decide_all(t, snap)
        self.counts["steps"] += 1
        self._advance(t, t_next, snap.crafts)
        for callback in self.observers:
            callback(t)
        if self.stop is not None:
            self._end_at(self.stop)
            return
        k += 1
        if not self.air and self.pending:  # nobody airborne: go to the next spawn
            k = max(k, math.floor((self.pending[0] - self.t0) / p.dt))
        self.k = k

    def run(self, until: float | None = None) -> RunResult:
        """Step until the run ends, or past ``until`` (s); return its result.

        As :meth:`EventEngine.run <ripna_events.engines.event.EventEngine.run>`: with
        ``until`` every step whose boundary is at or before it is taken, and the run
        then ends at ``until``.
        """
        if self.result is None:
            if until is None:
                while self.end is None:
                    self.step()
            else:
                while self.end is None and self.peek() <= until:
                    self.step()
                if self.end is None:
                    self.now = max(self.now, until)
                    self._end_at(self.now)
            assert self.end is not None
            self.result = self._finish(self.end, self.wall, self.cpu)
        return self.result

    def _start(self) -> None:
        """Schedule the first spawn, once, and start the clocks."""
        if self.started:
            return
        self.started = True
        self.wall, self.cpu = time.perf_counter(), time.process_time()
        self.t0 = self.traffic.first_spawn_time()
        heapq.heappush(self.pending, self.t0)

    def _end_at(self, end: float) -> None:
        self.end = end
        self.wall = time.perf_counter() - self.wall
        self.cpu = time.process_time() - self.cpu
        for watcher in self.watchers:
            watcher.ended(end)

    def _progress(self, t: float) -> None:
        """Report to ``progress`` once per PROGRESS_STEPS steps (an observer)."""
        if self.progress is not None and self.counts["steps"] % PROGRESS_STEPS == 0:
            self.progress(t, self.window_end if self.window_end < NEVER else None,
                          self.counts["decisions"])

    def _finish(self, end: float, wall: float, cpu: float) -> RunResult:
        for key in sorted(self.samples.open):
            self.samples.close(key, end, censored=True)
        chains, modes = self.recorder.recorded() if self.recorder is not None else (None, None)
        return make_result(self.seed, self.name, self.law.name, self.p, self.samples.incidents,
                           self.flights, self.window_start, end, self.samples.min_sep,
                           dict(self.counts), wall, cpu, chains, modes)

    # ------------------------------------------------------------------ a boundary
    def _snapshot(self, t: float) -> _Snapshot:
        """States at t, sampled separations, and each aircraft's sensed neighbours."""
        crafts = [self.air[i] for i in sorted(self.air)]
        states = []
        for ac in crafts:
            states.append(ac.seg.pose(t))
        nbrs: dict[int, list[int]] = {}
        if len(crafts) < 2:
            self.samples.sample(t, [], self._in_window(t))
            return _Snapshot(crafts, states, nbrs)
        xs = np.fromiter((s[0] for s in states), float, len(states))
        ys = np.fromiter((s[1] for s in states), float, len(states))
        ii, jj, dd = close_pairs(xs, ys, self.watch)
        pairs = list(zip(ii.tolist(), jj.tolist(), dd.tolist(), strict=True))
        self.samples.sample(t, [(crafts[i].ident, crafts[j].ident, d) for i, j, d in pairs],
                            self._in_window(t))
        r_sen = self.p.r_sen
        for i, j, d in pairs:
            if d < r_sen:
                nbrs.setdefault(i, []).append(j)
                nbrs.setdefault(j, []).append(i)
        return _Snapshot(crafts, states, nbrs)

    def _in_window(self, t: float) -> bool:
        ws = self.window_start
        return ws is not None and ws <= t <= self.window_end

    def _decide_all(self, t: float, snap: _Snapshot) -> None:
        """Every aircraft's command from the one snapshot, then all of them flown."""
        crafts, states, nbrs = snap
        uses = self.law.uses_neighbours
        commands: list[Command | None] = []
        for i, ac in enumerate(crafts):
            if ac.committed_until > t + SNAP:
                commands.append(None)  # the law committed to its command for its whole hold
                continue
            x, y, psi = states[i]
            truth: list[Observation] | None = None
            if uses and i in nbrs:
                truth = [Observation(crafts[j].ident, states[j][0], states[j][1], states[j][2],
                                     crafts[j].v, crafts[j].u) for j in nbrs[i]]
            cmd, _ = decide(self.law, ac, t, x, y, psi, truth, self.p)
            commands.append(cmd)
            self.counts["decisions"] += 1
        for i, ac in enumerate(crafts):
            chosen = commands[i]
            if chosen is not None:
                self._fly(ac, t, states[i], chosen)

    def _fly(self, ac: _Craft, t: float, state: tuple[float, float, float],
             cmd: Command) -> None:
        """Fly cmd.u from t on (the same rate keeps the segment), told to the flight observers."""
        if self.watchers and (cmd.mode, cmd.threat) != ac.shown:
            ac.shown = (cmd.mode, cmd.threat)
            for watcher in self.watchers:
                watcher.commands(ac.ident, t, cmd.mode, cmd.threat)
        if cmd.u == ac.u:
            return
        x, y, psi = state
        ac.seg, ac.seg_t0, ac.u = segment_from_state(t, x, y, psi, ac.v, cmd.u), t, cmd.u
        if self.watchers:
            for watcher in self.watchers:
                watcher.flies(ac.ident, t, ac.seg)

    # ------------------------------------------------------------------ inside a step
    def _advance(self, t: float, t_next: float, crafts: list[_Craft]) -> None:
        """Arrivals and spawns inside (t, t_next], in time order (arrivals first)."""
        arrivals: list[tuple[float, int]] = []
        for ac in crafts:
            ta = _arrival_time(ac, t, t_next, self.p)
            if ta is not None:
                arrivals.append((ta, ac.ident))
        heapq.heapify(arrivals)
        last = min(t_next - SNAP, self.window_end)
        while True:
            ta = arrivals[0][0] if arrivals else NEVER
            ts = self.pending[0] if self.pending and self.pending[0] < last else NEVER
            if ta == NEVER and ts == NEVER:
                return
            if ta <= ts:
                self._arrive(self.air[heapq.heappop(arrivals)[1]], ta)
                if not self.air and self.traffic.finished():
                    self.stop = ta
                    return
            else:
                heapq.heappop(self.pending)
                born = self._spawn(ts, now=True)
                if born is None:
                    continue
                tb = _arrival_time(born, ts, t_next, self.p)
                if tb is not None:
                    heapq.heappush(arrivals, (tb, born.ident))

    def _arrive(self, ac: _Craft, t: float) -> None:
        for key in sorted(k for k in self.samples.open if ac.ident in k):
            self.samples.close(key, t, censored=False)
        for watcher in self.watchers:
            watcher.left(ac.ident, t)
        del self.air[ac.ident]
        record_arrival(self.flights, ac.ident, t)
        self.counts["arrival"] += 1
        if self.traffic.replacing:
            heapq.heappush(self.pending, t)

    def _spawn(self, t: float, now: bool) -> _Craft | None:
        """Add a new aircraft at t, its separations sampled; None when the spawn waits.

        A spawn that waits (``Params.spawn_wait``) is put back spawn_interval later.

        Inside a step (``now``) it asks its law at once and holds the command to the next
        boundary; at a boundary it joins the synchronous decision instead.
        """
        if self.p.spawn_wait != "none" and _spawn_blocked(self, t):
            heapq.heappush(self.pending, t + self.p.spawn_interval)  # the same flight, later
            return None
        flight = self.traffic.take(t)
        ac = _Craft(self.next_id, flight, t, self.p, self.seed)
        self.next_id += 1
        record_spawn(self.flights, ac, t, flight, self.p)
        for watcher in self.watchers:
            watcher.flies(ac.ident, t, ac.seg)
        self.counts["spawn"] += 1
        others, states, sample = _around(self.air, t, flight.x, flight.y, self.watch)
        self.air[ac.ident] = ac
        nxt, starts = self.traffic.after_spawn(t, len(self.air))
        if nxt is not None:
            heapq.heappush(self.pending, nxt)
        if starts:
            self.window_start = t
            self.window_end = t + self.p.window
        in_window = self._in_window(t)
        self.samples.first(t, ac.ident, sample, in_window)
        if now:
            truth: list[Observation] | None = None
            if self.law.uses_neighbours:
                truth = [Observation(o.ident, s[0], s[1], s[2], o.v, o.u)
                         for o, s in zip(others, states, strict=True) if s[3] < self.p.r_sen]
            cmd, _ = decide(self.law, ac, t, flight.x, flight.y, flight.psi, truth, self.p)
            self.counts["decisions"] += 1
            self._fly(ac, t, (flight.x, flight.y, flight.psi), cmd)
        return ac


def _spawn_blocked(engine: SteppedEngine, t: float) -> bool:
    """Tell whether an airborne aircraft is closer to the next start than spawn_wait's radius.

    Explicit flights never wait (as in the event engine).
    """
    if engine.traffic.explicit is not None:
        return False
    flight = engine.traffic.peek(t)
    gap = engine.p.spawn_wait_radius
    for other in engine.air.values():
        x, y, _ = other.seg.pose(t)
        if math.hypot(x - flight.x, y - flight.y) < gap:
            return True
    return False


def _around(air: dict[int, _Craft], t: float, x: float, y: float, watch: float,
            ) -> tuple[list[_Craft], list[tuple[float, float, float, float]],
                       list[tuple[int, float]]]:
    """Airborne aircraft by id, their (x, y, psi, distance) at t, those within ``watch``."""
    others = [air[i] for i in sorted(air)]
    states = []
    sample = []
    for other in others:
        ox, oy, psi = other.seg.pose(t)
        d = math.hypot(ox - x, oy - y)
        states.append((ox, oy, psi, d))
        if d < watch:
            sample.append((other.ident, d))
    return others, states, sample


def _recorder(engine: SteppedEngine) -> Recorder:
    """Return a Recorder attached to ``engine``; only a recorded run imports its module."""
    from .recorder import attach

    return attach(engine)
