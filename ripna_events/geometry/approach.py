"""When two exact segments come to a given separation, and how close they get.

Units: miles and seconds. The separation of two aircraft a, b is |r(t)| with
r = p_b - p_a. For two lines |r|^2 is a quadratic in t and everything is closed form.
Whenever an arc is involved the times come from guaranteed root isolation
(:func:`.roots.isolate_roots`, docs/design.md) with bounds from :class:`.Relative`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

from .relative import Relative
from .roots import TOUCH, Crossing, isolate_roots
from .segments import Segment, fixed_point


class Approach(NamedTuple):
    """The closest approach over an interval: time t (s) and distance (mi)."""

    t: float
    distance: float


def _quadratic_roots(qa: float, qb: float, qc: float) -> tuple[float, float] | None:
    """Real roots (t1 <= t2) of qa t^2 + qb t + qc, numerically stable; None if complex."""
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        return None
    sq = math.sqrt(disc)
    q = -0.5 * (qb + math.copysign(sq, qb))
    if q == 0.0:
        return (0.0, 0.0)
    t1, t2 = q / qa, qc / q
    return (t1, t2) if t1 <= t2 else (t2, t1)


def _straight_crossings(rel: Relative, radius: float, a: float, b: float,
                        tol: float) -> list[Crossing]:
    rx, ry, wx, wy = rel.at(a)[:4]
    qa = wx * wx + wy * wy
    qb = 2.0 * (rx * wx + ry * wy)
    qc = rx * rx + ry * ry - radius * radius
    if qa == 0.0:
        return []  # constant separation: never crosses
    span = b - a
    # a closest approach at the radius to within rounding (the isolation's flat
    # tolerance) is a grazing contact: a touch, whatever the sign of the rounding
    cross = rx * wy - ry * wx
    if abs(cross * cross / qa - radius * radius) <= FLAT_TOL * radius * radius:
        tm = -0.5 * qb / qa
        return [Crossing(a + tm, TOUCH)] if 0.0 <= tm <= span else []
    roots = _quadratic_roots(qa, qb, qc)
    if roots is None:
        return []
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


def crossings(sa: Segment, sb: Segment, radius: float, t_lo: float, t_hi: float,
              tol: float = 1e-9, *, rel: Relative | None = None) -> list[Crossing]:
    """Times in [t_lo, t_hi] at which the separation of two segments equals ``radius``.

    Each is classified ENTRY (separation falls below ``radius``), EXIT or TOUCH (reaches
    it without crossing, to within ``tol`` seconds). Units: miles, seconds. Straight
    pairs are solved in closed form; pairs with an arc by guaranteed isolation.

    >>> from ripna_events.geometry import Line
    >>> a = Line(0.0, -10.0, 0.0, 0.0, 1.0); b = Line(0.0, 10.0, 0.0, math.pi, 1.0)
    >>> [(round(c.t, 9), c.kind) for c in crossings(a, b, 5.0, 0.0, 20.0)]
    [(7.5, -1), (12.5, 1)]
    """
    if rel is None:  # callers that query one pair several times pass it in
        rel = Relative(sa, sb)
    if rel.straight:
        return _straight_crossings(rel, radius, t_lo, t_hi, tol)
    r2 = radius * radius

    def fn(t: float) -> tuple[float, float]:
        rx, ry, wx, wy = rel.at(t)[:4]
        return rx * rx + ry * ry - r2, 2.0 * (rx * wx + ry * wy)

    waves2 = rel.wave_bound(2)

    def bound2(m: float, w: float) -> float:
        rmax, wmax, amax, _ = rel.local(rel.at(m), w)
        return min(2.0 * (wmax * wmax + rmax * amax), waves2)

    # isolate_roots reports kind +1 for f rising (separation growing): an EXIT
    return isolate_roots(fn, bound2, t_lo, t_hi, tol, FLAT_TOL * r2)


def first_arrival(seg: Segment, dest_x: float, dest_y: float, capture: float, t_lo: float,
                  t_hi: float, tol: float = 1e-9) -> float | None:
    """The first time in [t_lo, t_hi] at which ``seg`` comes within ``capture`` mi of the
    destination (dest_x, dest_y), or None. Both engines arrive by this one rule.

    Reaching the capture circle counts: a touch, or a dip into it shorter than ``tol``
    seconds, arrives at its time just as an entry does.

    >>> from ripna_events.geometry import Line
    >>> first_arrival(Line(0.0, 0.0, 1.0, 0.0, 1.0), 10.0, 0.0, 1.0, 0.0, 20.0)
    10.0
    """
    pos = seg.position(t_lo)
    gap = math.hypot(pos.x - dest_x, pos.y - dest_y) - capture
    if gap <= 0.0:
        return t_lo
    if gap > seg.v * (t_hi - t_lo):
        return None  # too far to arrive in time
    for c in crossings(seg, fixed_point(dest_x, dest_y), capture, t_lo, t_hi, tol):
        if c.kind <= 0:  # ENTRY or TOUCH
            return max(c.t, t_lo)
    return None


def min_separation(sa: Segment, sb: Segment, t_lo: float, t_hi: float,
                   tol: float = 1e-9, *, rel: Relative | None = None) -> Approach:
    """Closest approach of two segments over [t_lo, t_hi]: the time and distance (mi).

    >>> from ripna_events.geometry import Line
    >>> a = Line(0.0, 0.0, 0.0, 0.0, 1.0); b = Line(0.0, 10.0, 3.0, math.pi, 1.0)
    >>> tuple(round(v, 9) for v in min_separation(a, b, 0.0, 20.0))
    (5.0, 3.0)
    """
    if rel is None:  # callers that query one pair several times pass it in
        rel = Relative(sa, sb)
    best = Approach(t_lo, rel.distance(t_lo))
    end = Approach(t_hi, rel.distance(t_hi))
    if end.distance < best.distance:
        best = end
    if rel.straight:
        rx, ry, wx, wy = rel.at(t_lo)[:4]
        ww = wx * wx + wy * wy
        if ww > 0.0:
            s = -(rx * wx + ry * wy) / ww
            if 0.0 < s < t_hi - t_lo:
                t = t_lo + s
                d = math.hypot(rx + wx * s, ry + wy * s)
                if d < best.distance:
                    best = Approach(t, d)
        return best

    def fn(t: float) -> tuple[float, float]:
        rx, ry, wx, wy, ax, ay = rel.at(t)[:6]
        return (2.0 * (rx * wx + ry * wy),
                2.0 * (wx * wx + wy * wy + rx * ax + ry * ay))

    lip = rel.lipschitz

    waves3 = rel.wave_bound(3)

    def bound2(m: float, w: float) -> float:
        rmax, wmax, amax, jmax = rel.local(rel.at(m), w)
        return min(6.0 * wmax * amax + 2.0 * rmax * jmax, waves3)

    scale = lip * (best.distance + lip * (t_hi - t_lo))
    flats: list[tuple[float, float]] = []
    for c in isolate_roots(fn, bound2, t_lo, t_hi, tol, 1e-13 * scale, flats):
        if c.kind >= 0:  # h' rising through zero (or touching it): a local minimum
            d = rel.distance(c.t)
            if d < best.distance:
                best = Approach(c.t, d)
    # where h' is flat at zero (an osculating contact, a formation) its one report, the
    # run's middle, can miss the minimum by more than the rounding of h': search the run
    for lo, hi in flats:
        ap = _golden_min(rel.distance, lo, hi, tol)
        if ap.distance < best.distance:
            best = ap
    return best


def _golden_min(fn: Callable[[float], float], lo: float, hi: float, tol: float) -> Approach:
    """A local minimum of fn on [lo, hi] by golden-section search, to ``tol`` s."""
    g = 0.5 * (math.sqrt(5.0) - 1.0)
    x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
    f1, f2 = fn(x1), fn(x2)
    for _ in range(200):  # (1/g)^200 far exceeds any interval over tol
        if hi - lo <= tol:
            break
        if f1 <= f2:
            hi, x2, f2 = x2, x1, f1
            x1 = hi - g * (hi - lo)
            f1 = fn(x1)
        else:
            lo, x1, f1 = x1, x2, f2
            x2 = lo + g * (hi - lo)
            f2 = fn(x2)
    return Approach(x1, f1) if f1 <= f2 else Approach(x2, f2)
