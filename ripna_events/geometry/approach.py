# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""When two exact segments come to a given separation, and how close they get.

Units: miles and seconds. The separation of two aircraft a, b is |r(t)| with
r = p_b - p_a. For two lines |r|^2 is a quadratic in t and everything is closed form.
Whenever an arc is involved the times come from guaranteed root isolation
(:func:`.roots.isolate_roots`, docs/design.md) with bounds from :class:`.Relative`.

This module is compiled (Cython in pure-Python mode) when the package is built with a C
compiler, and runs as plain Python otherwise: the ``cython`` annotations are C types for
the compiler and no-ops for the interpreter, and both give the same results bit for bit
(docs/design.md, "The compiled core").
"""

from __future__ import annotations

from typing import NamedTuple

import cython
from cython.cimports.libc.math import copysign, sqrt

from .roots import TOUCH, Crossing, _Flat
from .segments import Segment, fixed_point

if cython.compiled:
    from cython.cimports.ripna_events.geometry.relative import Relative, hypot
    from cython.cimports.ripna_events.geometry.roots import Smooth, _isolate
    from cython.cimports.ripna_events.geometry.segments import Track
else:
    from .relative import Relative, hypot
    from .roots import Smooth, _isolate
    from .segments import Track

__all__ = [
    "FLAT_TOL", "Approach", "arrival", "crossings", "crossings_of", "first_arrival",
    "min_separation",
]


class Approach(NamedTuple):
    """The closest approach over an interval: time t (s) and distance (mi)."""

    t: float
    distance: float


def _quadratic_roots(qa: float, qb: float, qc: float) -> tuple[float, float] | None:
    """Real roots (t1 <= t2) of qa t^2 + qb t + qc, numerically stable; None if complex."""
    disc: cython.double = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return None
    sq: cython.double = sqrt(disc)
    q: cython.double = -0.5 * (qb + copysign(sq, qb))
    if q == 0.0:
        return (0.0, 0.0)
    t1: cython.double = q / qa
    t2: cython.double = qc / q
    return (t1, t2) if t1 <= t2 else (t2, t1)


def _straight_crossings(rel: Relative, radius: float, a: float, b: float,
                        tol: float) -> list[Crossing]:
    # the relative position and velocity at a (compiled: read from the C tuple, unboxed)
    rx, ry, wx, wy, _ax, _ay, _jx, _jy = rel.at(a)
    qa: cython.double = wx * wx + wy * wy
    qb: cython.double = 2.0 * (rx * wx + ry * wy)
    qc: cython.double = rx * rx + ry * ry - radius * radius
    if qa == 0.0:
        return []  # constant separation: never crosses
    span: cython.double = b - a
    # a closest approach at the radius to within rounding (the isolation's flat
    # tolerance) is a grazing contact: a touch, whatever the sign of the rounding
    cross: cython.double = rx * wy - ry * wx
    tm: cython.double
    if abs(cross * cross / qa - radius * radius) <= FLAT_TOL * radius * radius:
        tm = -0.5 * qb / qa
        return [Crossing(a + tm, TOUCH)] if 0.0 <= tm <= span else []
    roots = _quadratic_roots(qa, qb, qc)
    if roots is None:
        return []
    t1: cython.double
    t2: cython.double
    t1, t2 = roots
    # a double root (or a dip shorter than tol) is a touch
    if t2 - t1 <= tol:
        tm = 0.5 * (t1 + t2)
        return [Crossing(a + tm, TOUCH)] if 0.0 <= tm <= span else []
    out = []
    if 0.0 <= t1 <= span:
        out.append(Crossing(a + t1, -1))
    if 0.0 <= t2 <= span:
        out.append(Crossing(a + t2, 1))
    return out


FLAT_TOL = 1e-13  # |d^2 - radius^2| / radius^2 below which the separation is at the radius


@cython.final
@cython.cclass
class _Separation(Smooth):
    """f = |r|^2 - radius^2, whose roots are the crossings of the radius."""

    rel = cython.declare(Relative)
    r2 = cython.declare(cython.double)
    waves2 = cython.declare(cython.double)

    def __init__(self, rel: Relative, r2: float) -> None:
        self.rel = rel
        self.r2 = r2
        self.waves2 = rel.wave_bounds(2, 2)[0]

    @cython.ccall
    def value(self, t: cython.double) -> cython.double:
        k = self.rel.at(t)
        self.slope = 2.0 * (k[0] * k[2] + k[1] * k[3])
        return k[0] * k[0] + k[1] * k[1] - self.r2

    @cython.ccall
    def bound2(self, m: cython.double, w: cython.double) -> cython.double:
        b = self.rel.local(self.rel.at(m), w)
        rmax: cython.double = b[0]
        wmax: cython.double = b[1]
        amax: cython.double = b[2]
        return min(2.0 * (wmax * wmax + rmax * amax), self.waves2)


def crossings(sa: Segment, sb: Segment, radius: float, t_lo: float, t_hi: float,
              tol: float = 1e-9, *, rel: Relative | None = None) -> list[Crossing]:
    """Return the times in [t_lo, t_hi] at which the separation of two segments is ``radius``.

    Each is classified ENTRY (separation falls below ``radius``), EXIT or TOUCH (reaches
    it without crossing, to within ``tol`` seconds). Units: miles, seconds. Straight
    pairs are solved in closed form; pairs with an arc by guaranteed isolation.

    >>> import math
    >>> from ripna_events.geometry import Line
    >>> a = Line(0.0, -10.0, 0.0, 0.0, 1.0); b = Line(0.0, 10.0, 0.0, math.pi, 1.0)
    >>> [(round(c.t, 9), c.kind) for c in crossings(a, b, 5.0, 0.0, 20.0)]
    [(7.5, -1), (12.5, 1)]
    """
    if rel is None:  # callers that query one pair several times pass it in
        rel = Relative(sa, sb)
    return crossings_of(rel, radius, t_lo, t_hi, tol)


def crossings_of(rel: Relative, radius: float, t_lo: float, t_hi: float,
                 tol: float) -> list[Crossing]:
    """:func:`crossings` of the pair whose relative motion is ``rel``."""
    if rel.straight:
        return _straight_crossings(rel, radius, t_lo, t_hi, tol)
    r2: cython.double = radius * radius
    # _isolate reports kind +1 for f rising (separation growing): an EXIT
    return _isolate(_Separation(rel, r2), t_lo, t_hi, tol, FLAT_TOL * r2, None)


def first_arrival(seg: Segment, dest_x: float, dest_y: float, capture: float, t_lo: float,
                  t_hi: float, tol: float = 1e-9) -> float | None:
    """Return the first time in [t_lo, t_hi] at which ``seg`` reaches its destination.

    That is, comes within ``capture`` mi of the destination (dest_x, dest_y); None if it
    does not. Both engines arrive by this one rule.

    Reaching the capture circle counts: a touch, or a dip into it shorter than ``tol``
    seconds, arrives at its time just as an entry does.

    >>> import math
    >>> from ripna_events.geometry import Line
    >>> first_arrival(Line(0.0, 0.0, 1.0, 0.0, 1.0), 10.0, 0.0, 1.0, 0.0, 20.0)
    10.0
    """
    return arrival(Track(seg), seg, dest_x, dest_y, capture, t_lo, t_hi, tol)


def arrival(track: Track, seg: Segment, dest_x: float, dest_y: float, capture: float,
            t_lo: float, t_hi: float, tol: float) -> float | None:
    """:func:`first_arrival` of ``seg``, whose :class:`Track` the caller keeps."""
    x: cython.double
    y: cython.double
    x, y, _ = track.pose(t_lo)
    gap: cython.double = hypot(x - dest_x, y - dest_y) - capture
    if gap <= 0.0:
        return t_lo
    if gap > track.v * (t_hi - t_lo):
        return None  # too far to arrive in time
    for c in crossings(seg, fixed_point(dest_x, dest_y), capture, t_lo, t_hi, tol):
        if c.kind <= 0:  # ENTRY or TOUCH
            return max(c.t, t_lo)
    return None


@cython.final
@cython.cclass
class _Closing(Smooth):
    """h = (|r|^2)' = 2 r.w, whose rising roots are the local minima of the separation."""

    rel = cython.declare(Relative)
    waves3 = cython.declare(cython.double)

    def __init__(self, rel: Relative) -> None:
        self.rel = rel
        self.waves3 = rel.wave_bounds(3, 3)[0]

    @cython.ccall
    def value(self, t: cython.double) -> cython.double:
        k = self.rel.at(t)
        self.slope = 2.0 * (k[2] * k[2] + k[3] * k[3] + k[0] * k[4] + k[1] * k[5])
        return 2.0 * (k[0] * k[2] + k[1] * k[3])

    @cython.ccall
    def bound2(self, m: cython.double, w: cython.double) -> cython.double:
        b = self.rel.local(self.rel.at(m), w)
        rmax: cython.double = b[0]
        wmax: cython.double = b[1]
        amax: cython.double = b[2]
        jmax: cython.double = b[3]
        return min(6.0 * wmax * amax + 2.0 * rmax * jmax, self.waves3)


def min_separation(sa: Segment, sb: Segment, t_lo: float, t_hi: float,
                   tol: float = 1e-9, *, rel: Relative | None = None) -> Approach:
    """Closest approach of two segments over [t_lo, t_hi]: the time and distance (mi).

    >>> import math
    >>> from ripna_events.geometry import Line
    >>> a = Line(0.0, 0.0, 0.0, 0.0, 1.0); b = Line(0.0, 10.0, 3.0, math.pi, 1.0)
    >>> tuple(round(v, 9) for v in min_separation(a, b, 0.0, 20.0))
    (5.0, 3.0)
    """
    if rel is None:  # callers that query one pair several times pass it in
        rel = Relative(sa, sb)
    return _min_separation(rel, t_lo, t_hi, tol)


@cython.cfunc
def _min_separation(rel: Relative, t_lo: cython.double, t_hi: cython.double,
                    tol: cython.double) -> Approach:
    best_t: cython.double = t_lo
    best_d: cython.double = rel.distance(t_lo)
    end_d: cython.double = rel.distance(t_hi)
    if end_d < best_d:
        best_t, best_d = t_hi, end_d
    rx: cython.double
    ry: cython.double
    wx: cython.double
    wy: cython.double
    s: cython.double
    d: cython.double
    if rel.straight:
        rx, ry, wx, wy = rel.at(t_lo)[:4]
        ww: cython.double = wx * wx + wy * wy
        if ww > 0.0:
            s = -(rx * wx + ry * wy) / ww
            if 0.0 < s < t_hi - t_lo:
                d = hypot(rx + wx * s, ry + wy * s)
                if d < best_d:
                    best_t, best_d = t_lo + s, d
        return Approach(best_t, best_d)
    lip: cython.double = rel.lipschitz
    scale: cython.double = lip * (best_d + lip * (t_hi - t_lo))
    flats: list[_Flat] = []
    for c in _isolate(_Closing(rel), t_lo, t_hi, tol, 1e-13 * scale, flats):
        if c.kind >= 0:  # h' rising through zero (or touching it): a local minimum
            d = rel.distance(c.t)
            if d < best_d:
                best_t, best_d = c.t, d
    # where h' is flat at zero (an osculating contact, a formation) its one report, the
    # run's middle, can miss the minimum by more than the rounding of h': search the run
    for lo, hi in flats:
        ap = _golden_min(rel, lo, hi, tol)
        if ap[1] < best_d:
            best_t, best_d = ap[0], ap[1]
    return Approach(best_t, best_d)


@cython.cfunc
def _golden_min(rel: Relative, lo: cython.double, hi: cython.double,
                tol: cython.double) -> tuple[cython.double, cython.double]:
    """Return a local minimum (t, distance) of the separation on [lo, hi].

    Found by golden-section search, to ``tol`` s.
    """
    g: cython.double = 0.5 * (sqrt(5.0) - 1.0)
    x1: cython.double = hi - g * (hi - lo)
    x2: cython.double = lo + g * (hi - lo)
    f1: cython.double = rel.distance(x1)
    f2: cython.double = rel.distance(x2)
    for _ in range(200):  # (1/g)^200 far exceeds any interval over tol
        if hi - lo <= tol:
            break
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = rel.distance(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = rel.distance(x2)
    return (x1, f1) if f1 <= f2 else (x2, f2)
