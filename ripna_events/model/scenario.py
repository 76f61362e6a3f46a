"""Who flies where and when: the random-flights test case and explicit flight lists.

Units: miles, seconds, radians. Both engines draw their traffic from a :class:`Traffic`,
so the same seed gives the same sequence of flights for every law and engine (common
random numbers; docs/model.md, 'The random-flights test case').

File format of an explicit scenario (JSON ``{"flights": [...]}`` or a CSV with a header;
a BlueSky ``.scn`` file is read by :mod:`.bluesky` into the same fields)::

    x, y            start position (mi)
    dest_x, dest_y  destination (mi)
    spawn_time      s, default 0
    heading         deg CCW from +x, default: straight at the destination
    speed           mph, default: the run's speed (500 mph)
    r_min           mi, default: speed / max turn rate
"""

from __future__ import annotations

import csv
import json
import math
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .bluesky import ScnError, read_scn
from .params import MPH, ParameterError, Params


class ScenarioError(ValueError):
    """A scenario that cannot be flown; the message says which flight and why."""


class ScenarioNotice(UserWarning):
    """Something a scenario file asked for that was ignored or adjusted (one per kind)."""


class Flight(NamedTuple):
    """One flight to fly.

    Its start (mi), initial heading (rad), destination (mi), spawn time (s), and
    optionally its own speed (mi/s) and minimum turn radius (mi).
    """

    x: float
    y: float
    psi: float
    dest_x: float
    dest_y: float
    spawn_time: float = 0.0
    speed: float | None = None
    r_min: float | None = None


def toward(x: float, y: float, dest_x: float, dest_y: float, spawn_time: float = 0.0,
           speed: float | None = None, r_min: float | None = None) -> Flight:
    """Return a flight that starts heading straight at its destination."""
    return Flight(x, y, math.atan2(dest_y - y, dest_x - x), dest_x, dest_y, spawn_time,
                  speed, r_min)


def random_flight(rng: np.random.Generator, params: Params, spawn_time: float) -> Flight:
    """Draw one flight of the random-flights case.

    Start uniform on the outer circle, destination uniform on the inner circle
    (independent angles), heading straight at it.
    """
    a_start, a_dest = rng.uniform(0.0, 2.0 * math.pi, size=2)
    sx = params.outer_radius * math.cos(a_start)
    sy = params.outer_radius * math.sin(a_start)
    dx = params.inner_radius * math.cos(a_dest)
    dy = params.inner_radius * math.sin(a_dest)
    return toward(float(sx), float(sy), float(dx), float(dy), spawn_time)


def ring_encounter(n: int, seed: int, radius: float = 40.0, jitter: float = 2.0,
                   dest_jitter: float = 0.15) -> list[Flight]:
    """Return ``n`` aircraft launched at t = 0 from a circle of ``radius`` mi, toward the far side.

    Aircraft k starts at the angle 2 pi k / n plus a uniform jitter of up to half a slot,
    at ``radius`` plus up to ``jitter`` mi; its destination lies on the same circle
    opposite its start, turned by up to ``dest_jitter`` rad. All meet near the centre at
    about the same time: the multi-aircraft encounter of docs/validation.md. Seeded by
    ``SeedSequence([seed, 2, n])``.

    >>> [round(f.x, 3) for f in ring_encounter(3, 0)][:1]
    [39.345]
    """
    if n < 1:
        raise ParameterError(f"an encounter needs at least one aircraft, got {n}")
    rng = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, 2, n])))
    slot = 2.0 * math.pi / n
    out = []
    for k in range(n):
        a = k * slot + float(rng.uniform(-0.5, 0.5)) * slot
        r = radius + float(rng.uniform(-jitter, jitter))
        b = a + math.pi + float(rng.uniform(-dest_jitter, dest_jitter))
        out.append(toward(r * math.cos(a), r * math.sin(a), radius * math.cos(b),
                          radius * math.sin(b)))
    return out


def flight_stream(seed: int) -> np.random.Generator:
    """Return the generator whose k-th pair of draws is the k-th spawned flight of ``seed``."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, 0])))


COORD_MAX = 1e5  # mi: how far from the origin a start or destination may lie
SPAWN_MAX = 1e7  # s: the latest spawn time
SPEED_MAX = 1.0  # mi/s (3600 mph), as Params.speed
TURN_RATE_MAX = math.pi / 2  # rad/s: r_min must be at least speed / this, as Params.omega_max


def validate_flights(flights: Sequence[Flight], params: Params) -> None:
    """Raise ScenarioError for a flight that cannot be flown under ``params``.

    That is a value that is not a finite number or lies outside its range (module
    constants above), a start within the capture radius of its destination, or a flight
    listed twice (every field equal).
    """
    if not flights:
        raise ScenarioError("the scenario has no flights")
    seen: dict[Flight, int] = {}
    for k, f in enumerate(flights):
        values = [f.x, f.y, f.psi, f.dest_x, f.dest_y, f.spawn_time]
        if not all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                   for v in values):
            raise ScenarioError(f"flight {k}: every coordinate must be a finite number")
        if max(abs(f.x), abs(f.y), abs(f.dest_x), abs(f.dest_y)) > COORD_MAX:
            raise ScenarioError(f"flight {k}: coordinates must lie within {COORD_MAX:g} mi "
                                "of the origin")
        if not 0.0 <= f.spawn_time <= SPAWN_MAX:
            raise ScenarioError(
                f"flight {k}: spawn_time must be in [0, {SPAWN_MAX:g}] s, got {f.spawn_time}")
        for name, unit, scale in (("speed", "mph", 1.0 / MPH), ("r_min", "mi", 1.0)):
            v = getattr(f, name)
            if v is not None and not (isinstance(v, int | float) and math.isfinite(v)
                                      and v > 0.0):
                shown = f"{v * scale:.6g}" if isinstance(v, int | float) else repr(v)
                raise ScenarioError(f"flight {k}: {name} must be positive, got {shown} {unit}")
        v, r_min = f.speed if f.speed is not None else params.speed, f.r_min
        if v > SPEED_MAX:
            raise ScenarioError(f"flight {k}: speed must be at most {SPEED_MAX * 3600:g} mph, "
                                f"got {v * 3600:g} mph")
        if r_min is not None and not v / TURN_RATE_MAX <= r_min <= COORD_MAX:
            raise ScenarioError(
                f"flight {k}: r_min must be in [{v / TURN_RATE_MAX:.4g}, {COORD_MAX:g}] mi "
                f"(a turn of at most 90 deg/s at its speed), got {r_min}")
        if math.hypot(f.dest_x - f.x, f.dest_y - f.y) <= params.capture:
            raise ScenarioError(
                f"flight {k} starts within the capture radius ({params.capture} mi) "
                "of its destination"
            )
        twin = seen.setdefault(Flight(*f), k)
        if twin != k:
            raise ScenarioError(f"flight {k} duplicates flight {twin} (every field equal)")


RAMP_LIMIT = 10.0  # the ramp may last this many times density * spawn_interval


class Traffic:
    """The spawn schedule of a run (docs/model.md, 'The random-flights test case').

    Both engines share it. Random flights (``flights is None``): one spawn at t = 0 and
    every spawn_interval after until ``density`` are airborne; the window starts then;
    afterwards every arrival is replaced at the same instant. Explicit flights: each
    spawns at its own time, none is replaced, and the window starts at the first spawn.
    The flights must have been validated (:func:`validate_flights`), as the engines do.
    """

    def __init__(self, params: Params, seed: int, flights: Sequence[Flight] | None = None):
        self.params = params
        self.explicit = None if flights is None else sorted(
            enumerate(flights), key=lambda kf: (kf[1].spawn_time, kf[0]))
        self._rng = flight_stream(seed)
        self._next = 0
        self._held: Flight | None = None  # the next random flight, drawn by peek()
        self.opened = False  # whether the window has started (the engine keeps when)
        self.replacing = False

    @property
    def target(self) -> int:
        """The airborne count the window waits for."""
        return self.params.density if self.explicit is None else len(self.explicit)

    def first_spawn_time(self) -> float:
        """Time (s) of the first spawn."""
        return 0.0 if self.explicit is None else self.explicit[0][1].spawn_time

    def take(self, t: float) -> Flight:
        """Return the next flight, spawning at time t."""
        if self.explicit is None:
            self._next += 1
            held, self._held = self._held, None
            if held is not None:
                return held._replace(spawn_time=t)
            return random_flight(self._rng, self.params, t)
        flight = self.explicit[self._next][1]
        self._next += 1
        return flight

    def peek(self, t: float) -> Flight:
        """Return the flight that :meth:`take` will return next, without taking it.

        A random flight is drawn once and held until taken, so that a spawn that waits
        (``Params.spawn_wait``) keeps its start and destination and the flights after
        it are the same as without the wait.
        """
        if self.explicit is not None:
            return self.explicit[self._next][1]
        if self._held is None:
            self._held = random_flight(self._rng, self.params, t)
        return self._held

    def after_spawn(self, t: float, airborne: int) -> tuple[float | None, bool]:
        """Return what follows a scheduled spawn at t.

        Called after that spawn: (next scheduled spawn time or None, whether the
        measurement window starts now).
        """
        starts = False
        if (self.explicit is None and not self.opened
                and t > RAMP_LIMIT * self.params.spawn_interval * self.params.density):
            raise ScenarioError(
                f"density {self.params.density} is never reached: after {t:g} s of spawns "
                f"every {self.params.spawn_interval:g} s only {airborne} are airborne "
                "(flights arrive faster than they spawn; use larger circles or a lower "
                "density)")
        if not self.opened and (
            (self.explicit is None and airborne >= self.params.density)
            or (self.explicit is not None and self._next == 1)
        ):
            self.opened = True
            self.replacing = self.explicit is None
            starts = True
        if self.explicit is None:
            return (None if self.opened
                    else t + self.params.spawn_interval), starts
        if self._next < len(self.explicit):
            return self.explicit[self._next][1].spawn_time, starts
        return None, starts

    def finished(self) -> bool:
        """Tell whether no more spawns can come (explicit flights all spawned)."""
        return self.explicit is not None and self._next >= len(self.explicit)


# ---------------------------------------------------------------------------------------
# reading scenario files
# ---------------------------------------------------------------------------------------

_FIELDS = ("x", "y", "dest_x", "dest_y", "spawn_time", "heading", "speed", "r_min")


def _number(k: int, key: str, value: Any, text: bool) -> float | None:
    """Return a field's value as a float (None when absent).

    ``text``: CSV cells, which are strings, rather than JSON values, which must be
    numbers.
    """
    if value is None or (text and isinstance(value, str) and not value.strip()):
        return None
    if isinstance(value, bool) or not isinstance(value, int | float | str) or (
            isinstance(value, str) and not text):
        raise ScenarioError(f"flight {k}: {key} must be a number, got {value!r}")
    try:
        return float(value)
    except (ValueError, OverflowError):
        raise ScenarioError(f"flight {k}: {key} must be a number, got {value!r}") from None


def _flight_from_record(k: int, rec: dict[Any, Any], text: bool = True) -> Flight:
    if None in rec:  # csv.DictReader files surplus values of a row under the key None
        raise ScenarioError(f"flight {k}: more values than the header has columns")
    unknown = sorted(str(key) for key in set(rec) - set(_FIELDS))
    if unknown:
        raise ScenarioError(f"flight {k}: unknown field(s) {', '.join(unknown)}")
    vals = {key: _number(k, key, rec.get(key), text) for key in _FIELDS}
    for key in ("x", "y", "dest_x", "dest_y"):
        if vals[key] is None:
            raise ScenarioError(f"flight {k}: missing {key}")
    x, y, dx, dy = (float(vals[key]) for key in ("x", "y", "dest_x", "dest_y"))  # type: ignore[arg-type]
    heading = vals["heading"]
    psi = math.atan2(dy - y, dx - x) if heading is None else math.radians(heading)
    speed = None if vals["speed"] is None else vals["speed"] * MPH
    return Flight(x, y, psi, dx, dy, vals["spawn_time"] or 0.0, speed, vals["r_min"])


def flights_from_records(records: Iterable[dict[str, Any]], text: bool = True) -> list[Flight]:
    """Flights from dicts with the file fields above (units as in the file format).

    With ``text`` (CSV rows) values may be numbers written as strings; without it (JSON
    objects) every value must be a JSON number or null.
    """
    out = []
    for k, rec in enumerate(records):
        if not isinstance(rec, dict):
            raise ScenarioError(f"flight {k}: expected an object with fields, got {rec!r:.60}")
        out.append(_flight_from_record(k, rec, text))
    return out


def load_flights(path: str | Path, band: tuple[float, float] | None = None) -> list[Flight]:
    """Read an explicit scenario from a .json, .csv or BlueSky .scn file.

    The fields are those of the module docstring; a ``.scn`` file is read by
    :func:`.bluesky.read_scn`, which keeps only the flights created inside the altitude
    ``band`` (ft) when one is given, and each of its notices (settings ignored, the
    altitudes' spread) is issued as a :class:`ScenarioNotice` warning.
    """
    p = Path(path)
    if p.suffix.lower() == ".scn":
        try:
            scn = read_scn(p, band)
        except ScnError as exc:
            raise ScenarioError(str(exc)) from None
        for notice in scn.notices:
            warnings.warn(notice, ScenarioNotice, stacklevel=2)
        fields = set(_FIELDS)
        return flights_from_records([{k: v for k, v in rec.items() if k in fields}
                                     for rec in scn.records], text=False)
    try:
        text = p.read_text(encoding="utf-8-sig")  # a leading byte-order mark is not data
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file {p}: {exc.strerror}") from None
    except UnicodeDecodeError:
        raise ScenarioError(f"{p}: not a text file (expected UTF-8 JSON or CSV)") from None
    if p.suffix.lower() == ".csv":
        try:
            rows = list(csv.DictReader(text.splitlines()))
        except csv.Error as exc:
            raise ScenarioError(f"{p}: not a valid CSV file ({exc})") from None
        if not rows:
            raise ScenarioError(f"{p}: no flights (a header line and one row per flight)")
        return flights_from_records(rows)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(f"{p}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise ScenarioError(f"{p}: JSON nested too deeply") from None
    records = doc.get("flights") if isinstance(doc, dict) else doc
    if not isinstance(records, list):
        raise ScenarioError(f'{p}: expected {{"flights": [...]}} or a list of flights')
    return flights_from_records(records, text=False)


__all__ = [
    "COORD_MAX", "RAMP_LIMIT", "SPAWN_MAX", "SPEED_MAX", "TURN_RATE_MAX", "Flight",
    "ScenarioError", "ScenarioNotice", "Traffic", "flight_stream", "flights_from_records",
    "load_flights", "random_flight", "ring_encounter", "toward", "validate_flights",
]
