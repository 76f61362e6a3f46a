# Compiled by Cython (core.COMPILED, core.UNTYPED): annotations are type hints only here.
"""What both engines share.

Asking a law for a command, flight records, near-miss incidents, the run result.

The event-driven engine (``engines/event.py``) and the time-stepped one
(``engines/stepped.py``) differ only in their clock; everything an aircraft is, asks and
reports goes through this module, so the two cannot drift apart. Units: miles, seconds,
radians; headings CCW from +x.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import cython

from ..geometry.segments import Line, Point, Segment
from ..laws.base import LawSpec
from ..model.metrics import FlightRecord, Incident, Metrics, ideal_time, summarize
from ..model.params import Params
from ..model.scenario import Flight, validate_flights
from .sensing import noise_stream, observe

if cython.compiled:  # the records, with C fields
    from cython.cimports.ripna_events.laws.base import Command, Observation, Own
else:
    from ..laws.base import Command, Observation, Own

__all__ = [
    "NOT_PROCESSED", "PROGRESS_EVENTS", "PROGRESS_STEPS", "Chain", "Craft",
    "OpenIncident", "Progress", "RunResult", "SimulationError", "aircraft_limits", "ask_law",
    "check_inputs", "decide",
    "flight_record", "make_result", "record_arrival", "record_spawn",
]

Chain = tuple[tuple[Segment, float, float], ...]

Progress = Callable[[float, float | None, int], None]
"""``progress(t, t_end, count)``: a run has reached simulated time t (s); t_end is the
window end once the window has opened (None before, or for traffic that ends by itself);
count is the events processed (event engine) or decisions taken (stepped engine) so far."""
NOT_PROCESSED = ("stale", "repairs")  # event_counts entries that count no processed event
PROGRESS_EVENTS = 4096  # the event engine reports progress once per this many events
PROGRESS_STEPS = 200  # the stepped engine reports once per this many steps
_NEVER_COMMITTED = -math.inf  # Craft.committed_until without a committed command


class SimulationError(RuntimeError):
    """The simulation cannot go on (e.g. a Zeno loop); the message says where."""


@dataclass(frozen=True, slots=True)
class RunResult:
    """Everything one run produced. Times in s, distances in mi."""

    seed: int
    engine: str
    law: str
    params: dict[str, Any]
    metrics: Metrics
    window_start: float
    window_end: float
    incidents: tuple[Incident, ...]
    flights: tuple[FlightRecord, ...]
    event_counts: dict[str, int]
    wall_s: float
    cpu_s: float
    chains: dict[int, tuple[tuple[Segment, float, float], ...]] | None = field(default=None)
    # with record=True: per aircraft the (start time, mode, threat id or -1) of each command
    modes: dict[int, tuple[tuple[float, str, int], ...]] | None = field(default=None)

    def to_dict(self, detail: bool = False) -> dict[str, Any]:
        """Plain JSON-ready dict; ``detail`` adds incidents and flights."""
        out: dict[str, Any] = {
            "seed": self.seed, "engine": self.engine, "law": self.law,
            **self.metrics.to_dict(),
            "window_start": self.window_start, "window_end": self.window_end,
            "events": sum(n for k, n in self.event_counts.items() if k not in NOT_PROCESSED),
            "stale_events": self.event_counts.get("stale", 0),
            "event_counts": self.event_counts,
            "wall_s": self.wall_s, "cpu_s": self.cpu_s,
        }
        if detail:
            out["incidents"] = [
                {"a": i.a, "b": i.b, "start": i.start, "end": i.end,
                 "min_separation": i.min_separation, "t_min": i.t_min,
                 "spawn_born": i.spawn_born, "censored": i.censored} for i in self.incidents]
            out["flights"] = [
                {"ident": f.ident, "spawn_time": f.spawn_time, "x": f.x, "y": f.y,
                 "dest_x": f.dest_x, "dest_y": f.dest_y, "speed": f.speed,
                 "t_ideal": f.t_ideal, "arrival": f.arrival, "efficiency": f.efficiency}
                for f in self.flights]
        return out


class Craft:
    """What both engines keep of an airborne aircraft.

    Its limits, destination, the segment it flies since ``seg_t0``, its noise stream and
    until when a committed command holds.

    Compiled, a class with C fields (``common.pxd``), which the event engine's aircraft
    extends; plain, a class with these slots.
    """

    __slots__ = ("ident", "v", "r_min", "dest", "seg", "seg_t0", "rng", "committed_until")

    def __init__(self, ident: int, flight: Flight, t: float, params: Params, seed: int):
        self.ident = ident
        self.v, self.r_min = aircraft_limits(flight, params)
        self.dest = Point(flight.dest_x, flight.dest_y)
        self.seg: Segment = Line(t, flight.x, flight.y, flight.psi, self.v)
        self.seg_t0 = t
        self.rng = noise_stream(seed, ident) if params.noisy else None
        self.committed_until = _NEVER_COMMITTED  # a committed command holds to here


def check_inputs(params: Params, flights: Sequence[Flight] | None) -> None:
    """Validate a run's parameters and explicit flights, which the engines then trust.

    Raises ParameterError or ScenarioError. An engine built with ``checked=True`` skips
    this: its caller (``run_one``, ``run_many``, the command line) has validated them once.
    """
    params.validate()
    if flights is not None:
        validate_flights(flights, params)


def aircraft_limits(flight: Flight, params: Params) -> tuple[float, float]:
    """Speed (mi/s) and minimum turn radius (mi) of a flight: its own, else the defaults.

    >>> from ripna_events.model.scenario import toward
    >>> v, r = aircraft_limits(toward(0.0, 0.0, 10.0, 0.0), Params())
    >>> round(v * 3600, 6), round(r, 4)
    (500.0, 1.5915)
    """
    v = flight.speed if flight.speed is not None else params.speed
    r_min = flight.r_min if flight.r_min is not None else v / params.omega_max
    return v, r_min


def flight_record(ident: int, t: float, flight: Flight, v: float,
                  params: Params) -> FlightRecord:
    """Return the record of aircraft ``ident`` spawned at t (s), not yet arrived."""
    dist = math.hypot(flight.dest_x - flight.x, flight.dest_y - flight.y)
    return FlightRecord(ident, t, flight.x, flight.y, flight.dest_x, flight.dest_y, v,
                        ideal_time(dist, v, params.capture, params.ideal_time), None)


@cython.locals(checked=Command)
def ask_law(law: LawSpec, own: Own, dest: Point, observations: Sequence[Observation],
            params: Params) -> Command:
    """Return the law's command, checked: a Command, with hold > 0 s and |u| in limits.

    |u| must be within the aircraft's maximum turn rate. Raises SimulationError naming
    the law (and the aircraft) otherwise.
    """
    cmd = law.decide(own, dest, observations, params)
    if not isinstance(cmd, Command):
        raise SimulationError(f"law {law.name!r} returned {cmd!r}, not a Command")
    checked = cmd
    if not isinstance(checked.mode, str):
        raise SimulationError(
            f"law {law.name!r} returned mode = {checked.mode!r} (must be a str)")
    omega = own.v / own.r_min  # own.omega_max, read at C level
    if not abs(checked.u) <= omega * (1.0 + 1e-12):
        raise SimulationError(
            f"law {law.name!r} commanded u = {checked.u!r} rad/s to aircraft "
            f"{own.ident}, beyond its limit {omega!r}")
    if not checked.hold > 0.0:
        raise SimulationError(
            f"law {law.name!r} returned hold = {checked.hold!r} s (must be > 0)")
    return checked


def record_spawn(flights: dict[int, FlightRecord], ac: Craft, t: float, flight: Flight,
                 params: Params) -> None:
    """Enter the record of ``ac``, spawned at t (s) flying ``flight``, in ``flights``."""
    flights[ac.ident] = flight_record(ac.ident, t, flight, ac.v, params)


def record_arrival(flights: dict[int, FlightRecord], ident: int, t: float) -> None:
    """Note in ``flights`` that aircraft ``ident`` arrived at t (s)."""
    flights[ident] = replace(flights[ident], arrival=t)


@cython.locals(own=Own, cmd=Command)
def decide(law: LawSpec, ac: Craft, t: float, x: float, y: float, psi: float,
           truth: Sequence[Observation] | None, params: Params
           ) -> tuple[Command, tuple[Observation, ...]]:
    """Ask ``law`` for the command of ``ac`` at t (s) from its pose (x, y, psi).

    ``truth`` is the true neighbour states the aircraft observes (through
    :func:`ripna_events.engines.sensing.observe`, with its noise stream), or None for no
    observations at all (then the noise stream is not touched). A committed command
    (``Command.commit``) is noted in ``ac.committed_until``. Returns the checked command
    (:func:`ask_law`) and the observations it was decided on.
    """
    obs = observe(truth, params, ac.rng) if truth is not None else ()
    # Own(ac.ident, t, x, y, psi, ac.v, ac.r_min), its fields filled at C level
    own = Own.__new__(Own)
    own.ident, own.t, own.x, own.y, own.psi = ac.ident, t, x, y, psi
    own.v, own.r_min = ac.v, ac.r_min
    cmd = ask_law(law, own, ac.dest, obs, params)
    ac.committed_until = t + cmd.hold if cmd.commit else _NEVER_COMMITTED
    return cmd, obs


class OpenIncident:
    """A near-miss incident under way.

    Its start (s), the least separation so far (mi) and when (s), and whether it began at
    a spawn. Both engines keep one per pair inside ``near_miss`` and turn it into an
    :class:`~ripna_events.model.metrics.Incident` on closing.
    """

    __slots__ = ("start", "dmin", "tmin", "spawn_born")

    def __init__(self, t: float, d: float, spawn_born: bool):
        self.start, self.dmin, self.tmin, self.spawn_born = t, d, t, spawn_born

    def fold(self, d: float, t: float) -> None:
        """Take a separation d (mi) at time t (s) into the running minimum."""
        if d < self.dmin:
            self.dmin, self.tmin = d, t

    def close(self, a: int, b: int, t: float, censored: bool) -> Incident:
        """Return the finished incident of aircraft a < b, ending at t (s)."""
        return Incident(a, b, self.start, t, self.dmin, self.tmin, self.spawn_born, censored)


def make_result(seed: int, engine: str, law: str, params: Params,
                incidents: Sequence[Incident], flights: Mapping[int, FlightRecord],
                window_start: float | None, end: float, min_sep: float,
                counts: dict[str, int], wall: float, cpu: float,
                chains: Mapping[int, Chain] | None,
                modes: Mapping[int, Sequence[tuple[float, str, int]]] | None = None) -> RunResult:
    """Assemble a RunResult.

    Incidents in (start, a, b) order, flights by id, the metrics over [window_start, end]
    (a run that never opened its window measures [end, end]), min_sep as None when no
    pair came near (infinite).
    """
    start = window_start if window_start is not None else end
    ordered = tuple(sorted(incidents, key=lambda i: (i.start, i.a, i.b)))
    records = tuple(flights[k] for k in sorted(flights))
    sep = min_sep if math.isfinite(min_sep) else None
    metrics = summarize(ordered, records, start, end, sep)
    return RunResult(seed, engine, law, params.to_dict(), metrics, start, end, ordered,
                     records, counts, wall, cpu,
                     dict(sorted(chains.items())) if chains is not None else None,
                     {k: tuple(modes[k]) for k in sorted(modes)} if modes is not None else None)
