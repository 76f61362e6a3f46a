# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""Exact trajectory segments: straight lines and circular arcs parametrised by absolute time.

Units: miles, seconds, radians; headings counter-clockwise from +x; a positive turn rate
is a left turn. Every aircraft trajectory is a chain of these segments (docs/model.md,
'Kinematics and segments'). A
segment is valid from its start time ``t0`` onwards; where it ends is decided by whoever
holds it (the engine), so the functions here accept any time ``t >= t0`` (and extrapolate
backwards for ``t < t0``).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any, ClassVar, NamedTuple, TypeVar

import cython
from cython.cimports.libc.math import cos, fmod, sin

if cython.compiled:
    from cython.cimports.cpython.ref import Py_INCREF
    from cython.cimports.cpython.tuple import PyTuple_SET_ITEM
    from cython.cimports.ripna_events.geometry._capi import (
        is_subtype,
        is_tuple_type,
        new_instance,
        tuple_alloc,
    )

__all__ = [
    "TWO_PI", "Arc", "Kinematics", "Line", "Point", "Record", "Segment", "Track", "fields",
    "fixed_point", "record", "segment_from_state", "wrap_angle",
]

TWO_PI = 2.0 * math.pi
_PI = cython.declare(cython.double, math.pi)
_TWO_PI = cython.declare(cython.double, 2.0 * math.pi)
_HALF_PI = cython.declare(cython.double, math.pi / 2)
_NAN = cython.declare(cython.double, math.nan)
_R = TypeVar("_R")  # the record class that record() builds
_S = TypeVar("_S", bound="Record")


class Record:
    """An immutable value with C fields: the base of the records laws read and build.

    ``Own``, ``Observation``, ``Command`` (laws.base), ``Prediction`` (zem) and
    ``DubinsPlan`` (dubins) derive from it. Compiled, each is a class with read-only C
    fields (declared in the module's .pxd), which compiled code reads and fills at C
    level; plain, a class with the same attributes. Either way it behaves as the
    NamedTuple it replaced does where that is relied on: built by position or keyword,
    fields read as attributes, equal and hashed by value, its repr, ``_replace``,
    ``_asdict``, ``_fields``, unpacking (iteration) and pickling. It is not a tuple: no
    indexing, and it never equals a plain tuple.

    A subclass names its fields in order in ``_fields`` and fills them in ``__init__``,
    and, compiled, from a tuple of values in its C method ``_set`` (:func:`record`).
    """

    _fields: ClassVar[tuple[str, ...]] = ()

    def __setattr__(self, name: str, value: object) -> None:
        # compiled, the fields are set at C level and a field always has a value; plain,
        # __init__ sets each field once, through here
        if name in type(self)._fields and not hasattr(self, name):
            object.__setattr__(self, name, value)
            return
        raise AttributeError(f"{type(self).__name__}.{name} is read-only")

    def _set(self, values: tuple[Any, ...]) -> None:
        """Fill the fields from ``values``, in their order (compiled: at C level)."""
        raise NotImplementedError(type(self).__name__)

    def _values(self) -> tuple[Any, ...]:
        return tuple([getattr(self, name) for name in type(self)._fields])

    def __iter__(self) -> Iterator[Any]:
        return iter(self._values())

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._values() == cython.cast(Record, other)._values()

    def __ne__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._values() != cython.cast(Record, other)._values()

    def __hash__(self) -> int:
        return hash(self._values())

    def __repr__(self) -> str:
        inner = ", ".join([f"{name}={getattr(self, name)!r}" for name in type(self)._fields])
        return f"{type(self).__name__}({inner})"

    def __reduce__(self) -> tuple[type, tuple[Any, ...]]:
        return type(self), self._values()

    def _asdict(self) -> dict[str, Any]:
        """Return the fields as a dict, in their order."""
        return dict(zip(type(self)._fields, self._values(), strict=True))

    def _replace(self: _S, **changes: Any) -> _S:
        """Return a copy with the fields named in ``changes`` replaced."""
        return type(self)(**{**self._asdict(), **changes})


@cython.ccall
def record(cls: type[_R], values: tuple[Any, ...]) -> _R:
    """Return ``cls(*values)``; for a NamedTuple ``cls``, ``tuple.__new__(cls, values)``.

    The hot path builds its NamedTuples (segments, events) this way, without calling
    their Python-level constructors. Compiled, the instance is allocated and filled
    directly, as CPython's own ``tuple.__new__`` does for a tuple subclass without a
    ``__dict__``, skipping the lookup of ``__new__`` and the copy of ``values`` that
    calling it costs. A :class:`Record` class is, compiled, allocated by its own
    ``tp_new`` and filled by its ``_set`` at C level, without its constructor's argument
    parsing; any other class is called.

    >>> seg = record(Line, (0.0, 1.0, 2.0, 0.5, 0.1))
    >>> seg == Line(0.0, 1.0, 2.0, 0.5, 0.1), type(seg) is Line
    (True, True)
    """
    if not cython.compiled:
        return tuple.__new__(cls, values) if issubclass(cls, tuple) else cls(*values)
    if not is_tuple_type(cls):
        if not is_subtype(cls, Record):
            return cls(*values)
        filled = new_instance(cls, ())
        cython.cast(Record, filled)._set(values)
        return filled
    made = tuple_alloc(cls, len(values))
    i: cython.Py_ssize_t = 0
    for item in values:
        Py_INCREF(item)  # PyTuple_SET_ITEM takes over a reference
        PyTuple_SET_ITEM(made, i, item)
        i += 1
    return made


@cython.ccall
def fields(value: object) -> tuple[Any, ...]:
    """Return the NamedTuple ``value`` as the tuple of its fields; TypeError if it is none.

    The hot path unpacks the states a law is given (Own, Observation, Point, LawSpec)
    this way: compiled, the fields are then taken from the tuple at C level instead of
    read one by one as attributes.

    >>> x, y = fields(Point(1.0, 2.0))
    >>> x, y
    (1.0, 2.0)
    >>> fields(object())
    Traceback (most recent call last):
    TypeError: expected a NamedTuple, got object
    """
    if not isinstance(value, tuple):
        raise TypeError(f"expected a NamedTuple, got {type(value).__name__}")
    return cython.cast(tuple, value)  # the value itself, typed as a tuple


@cython.ccall
def wrap_angle(a: cython.double) -> cython.double:
    """Wrap an angle in radians to the interval (-pi, pi].

    >>> round(wrap_angle(3 * math.pi / 2), 12)
    -1.570796326795
    """
    a = fmod(a + _PI, _TWO_PI)
    if a <= 0.0:
        a += _TWO_PI
    return a - _PI


@cython.cfunc
def line_pose(t0: cython.double, x0: cython.double, y0: cython.double, psi: cython.double,
              v: cython.double, t: cython.double
              ) -> tuple[cython.double, cython.double, cython.double]:
    """(x, y, heading) at t on the :class:`Line` (t0, x0, y0, psi, v)."""
    d: cython.double = v * (t - t0)
    return x0 + d * cos(psi), y0 + d * sin(psi), psi


@cython.cfunc
def arc_pose(t0: cython.double, cx: cython.double, cy: cython.double, r: cython.double,
             sense: cython.double, phase0: cython.double, v: cython.double,
             t: cython.double) -> tuple[cython.double, cython.double, cython.double]:
    """(x, y, heading) at t on the :class:`Arc` (t0, cx, cy, r, sense, phase0, v)."""
    th: cython.double = phase0 + sense * v / r * (t - t0)
    return cx + r * cos(th), cy + r * sin(th), wrap_angle(th + sense * _HALF_PI)


class Point(NamedTuple):
    """A fixed point in miles."""

    x: float
    y: float


class Kinematics(NamedTuple):
    """Position (mi), velocity (mi/s), acceleration (mi/s^2) and jerk (mi/s^3) at a time."""

    x: float
    y: float
    vx: float
    vy: float
    ax: float
    ay: float
    jx: float
    jy: float


class Line(NamedTuple):
    """Straight flight from (x0, y0) at time t0 with heading psi (rad) and speed v (mi/s).

    A line with ``v == 0`` is a fixed point (used for a destination).

    >>> s = Line(0.0, 0.0, 0.0, 0.0, 1.0)
    >>> s.position(2.0)
    Point(x=2.0, y=0.0)
    """

    t0: float
    x0: float
    y0: float
    psi: float
    v: float

    @property
    def turn_rate(self) -> float:
        """Heading rate in rad/s (always 0 on a line)."""
        return 0.0

    @property
    def accel(self) -> float:
        """Magnitude of the acceleration in mi/s^2 (0 on a line)."""
        return 0.0

    @property
    def jerk(self) -> float:
        """Magnitude of the jerk in mi/s^3 (0 on a line)."""
        return 0.0

    @property
    def snap(self) -> float:
        """Magnitude of the fourth derivative of position in mi/s^4 (0 on a line)."""
        return 0.0

    def position(self, t: float) -> Point:
        """Position in miles at absolute time t (s)."""
        d = self.v * (t - self.t0)
        return Point(self.x0 + d * math.cos(self.psi), self.y0 + d * math.sin(self.psi))

    def heading(self, t: float) -> float:
        """Heading in radians at time t (constant)."""
        return self.psi

    def pose(self, t: float) -> tuple[float, float, float]:
        """(x, y, heading) at time t: position(t) and heading(t) in one call."""
        return line_pose(self.t0, self.x0, self.y0, self.psi, self.v, t)

    def velocity(self, t: float) -> Point:
        """Velocity vector in mi/s at time t (constant)."""
        return Point(self.v * math.cos(self.psi), self.v * math.sin(self.psi))

    def kinematics(self, t: float) -> Kinematics:
        """Position, velocity, acceleration and jerk at time t."""
        c, s = math.cos(self.psi), math.sin(self.psi)
        d = self.v * (t - self.t0)
        return Kinematics(self.x0 + d * c, self.y0 + d * s, self.v * c, self.v * s,
                          0.0, 0.0, 0.0, 0.0)


class Arc(NamedTuple):
    """Flight along a circle of centre (cx, cy) and radius r (mi) at speed v (mi/s).

    ``sense`` is +1 for a left (counter-clockwise) turn, -1 for a right turn; ``phase0`` is
    the polar angle of the aircraft about the centre at time t0. The heading is
    ``phase + sense * pi / 2``.

    >>> a = Arc(0.0, 0.0, 0.0, 1.0, 1, 0.0, 1.0)
    >>> p = a.position(math.pi / 2)
    >>> round(p.x, 12), round(p.y, 12)
    (0.0, 1.0)
    """

    t0: float
    cx: float
    cy: float
    r: float
    sense: int
    phase0: float
    v: float

    @property
    def turn_rate(self) -> float:
        """Heading rate in rad/s: sense * v / r."""
        return self.sense * self.v / self.r

    @property
    def accel(self) -> float:
        """Magnitude of the (centripetal) acceleration v^2/r in mi/s^2."""
        return self.v * self.v / self.r

    @property
    def jerk(self) -> float:
        """Magnitude of the jerk v^3/r^2 in mi/s^3."""
        return self.v * self.v * self.v / (self.r * self.r)

    @property
    def snap(self) -> float:
        """Magnitude of the fourth derivative of position, v^4/r^3, in mi/s^4."""
        return self.v ** 4 / self.r ** 3

    def phase(self, t: float) -> float:
        """Polar angle (rad, unwrapped) of the aircraft about the centre at time t."""
        return self.phase0 + self.sense * self.v / self.r * (t - self.t0)

    def position(self, t: float) -> Point:
        """Position in miles at absolute time t (s)."""
        th = self.phase(t)
        return Point(self.cx + self.r * math.cos(th), self.cy + self.r * math.sin(th))

    def heading(self, t: float) -> float:
        """Heading in radians at time t, wrapped to (-pi, pi]."""
        return wrap_angle(self.phase(t) + self.sense * (math.pi / 2))

    def pose(self, t: float) -> tuple[float, float, float]:
        """(x, y, heading) at time t: position(t) and heading(t) in one call."""
        return arc_pose(self.t0, self.cx, self.cy, self.r, self.sense, self.phase0, self.v, t)

    def velocity(self, t: float) -> Point:
        """Velocity vector in mi/s at time t."""
        th = self.phase(t)
        s = self.sense * self.v
        return Point(-s * math.sin(th), s * math.cos(th))

    def kinematics(self, t: float) -> Kinematics:
        """Position, velocity, acceleration and jerk at time t."""
        th = self.phase(t)
        c, s = math.cos(th), math.sin(th)
        w = self.sense * self.v / self.r
        r = self.r
        rw = r * w
        rw2 = rw * w
        rw3 = rw2 * w
        return Kinematics(self.cx + r * c, self.cy + r * s, -rw * s, rw * c,
                          -rw2 * c, -rw2 * s, rw3 * s, -rw3 * c)


Segment = Line | Arc


@cython.ccall
def segment_from_state(t: float, x: float, y: float, psi: float, v: float, u: float) -> Segment:
    """Return the segment flown from state (x, y, psi) at time t with speed v and turn rate u.

    ``u == 0`` gives a line; otherwise an arc of radius v/|u| turning with the sign of u.

    >>> seg = segment_from_state(0.0, 0.0, 0.0, 0.0, 1.0, 0.5)
    >>> (seg.cx, seg.cy, seg.r, seg.sense)
    (0.0, 2.0, 2.0, 1)
    """
    # record(Line, ...) is Line(...) without its Python-level __new__
    if u == 0.0 or v == 0.0:
        return record(Line, (t, x, y, psi, v))
    sense: cython.int = 1 if u > 0.0 else -1
    r = v / abs(u)
    cx = x - sense * r * sin(psi)
    cy = y + sense * r * cos(psi)
    return record(Arc, (t, cx, cy, r, sense, psi - sense * _HALF_PI, v))


def fixed_point(x: float, y: float) -> Line:
    """Return a motionless segment at (x, y), for crossing times against a destination."""
    return Line(0.0, x, y, 0.0, 0.0)


class Track:
    """One segment's pose at t, computed as :meth:`Line.pose` and :meth:`Arc.pose` do.

    From its fields held as C doubles (``segments.pxd``): x, y are x0, y0 of a line and
    cx, cy of an arc, angle its psi or phase0; r and sense are 0 on a line. It keeps the
    last pose it computed: the engine asks for one segment's pose at one instant many
    times (its observers, its pairs' views), and the same t gives the same bits.
    """

    arc: bool
    t0: float
    x: float
    y: float
    angle: float
    r: float
    sense: float
    v: float
    last_t: float  # the last pose computed: its time, x, y and heading
    last_x: float
    last_y: float
    last_psi: float

    def __init__(self, seg: Line | Arc) -> None:
        _fill(self, seg)

    def pose(self, t: cython.double) -> tuple[cython.double, cython.double, cython.double]:
        """(x, y, heading) at t, bit for bit the segment's own ``pose(t)``."""
        if t == self.last_t and t != 0.0:  # not at 0: -0.0 == 0.0 may give other zeros
            return self.last_x, self.last_y, self.last_psi
        x: cython.double
        y: cython.double
        psi: cython.double
        if self.arc:
            x, y, psi = arc_pose(self.t0, self.x, self.y, self.r, self.sense, self.angle,
                                 self.v, t)
        else:
            x, y, psi = line_pose(self.t0, self.x, self.y, self.angle, self.v, t)
        self.last_t, self.last_x, self.last_y, self.last_psi = t, x, y, psi
        return x, y, psi

    def turn_rate(self) -> cython.double:
        """Heading rate (rad/s), bit for bit the segment's own ``turn_rate``."""
        if self.arc:
            return self.sense * self.v / self.r
        return 0.0


@cython.cfunc
def _fill(track: Track, seg: Line | Arc) -> cython.void:
    # the fields unpacked in their order (compiled: read straight from the tuple)
    if isinstance(seg, Arc):
        t0, cx, cy, r, sense, phase0, v = cython.cast(tuple, seg)
        track.arc = True
        track.x, track.y, track.angle, track.r, track.sense = cx, cy, phase0, r, float(sense)
    elif isinstance(seg, Line):
        t0, x0, y0, psi, v = cython.cast(tuple, seg)
        track.arc = False
        track.x, track.y, track.angle, track.r, track.sense = x0, y0, psi, 0.0, 0.0
    else:
        raise TypeError(f"not a segment (a Line or an Arc): {seg!r}")
    track.t0, track.v = t0, v
    track.last_t = _NAN  # no pose computed yet


@cython.cfunc
def track_of(seg: Line | Arc) -> Track:
    """Track(seg), compiled without the Python-level call of the constructor."""
    track: Track = Track.__new__(Track)
    _fill(track, seg)
    return track
