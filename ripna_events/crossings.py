"""When two exact segments come to a given separation, and how close they get.

Units: miles and seconds. The separation of two aircraft a, b is |r(t)| with
r = p_b - p_a. For two lines |r|^2 is a quadratic in t and everything is closed form.
Whenever an arc is involved we use *guaranteed root isolation* (docs/design.md): for a
smooth f on [a, b] with midpoint m and half-width w,

    |f(t) - f(m) - f'(m)(t - m)| <= M w^2 / 2,   M >= sup |f''| on [a, b],

so the interval holds no root when |f(m)| > |f'(m)| w + M w^2/2, and f is monotone on it
when |f'(m)| > M w. Intervals that are neither are halved. Monotone intervals with a sign
change are solved by safeguarded Newton. Intervals that shrink below ``tol`` seconds
without being resolved are tangencies: they are reported as a *touch* (a double root, or
a dip shorter than ``tol`` seconds), never silently lost. The bound M comes from the
speeds, accelerations (v^2/R) and jerks (v^3/R^2) of the two segments.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

from .geometry import Arc, Segment, fixed_point, wrap_angle

PHASE_SLACK = 1e-12  # rad: allowance for rounding in a phase difference
ENTRY = -1  # separation falls below the radius
EXIT = 1  # separation rises above the radius
TOUCH = 0  # separation reaches the radius without crossing it (within tolerance)


class Crossing(NamedTuple):
    """A time t (s) at which a separation function crosses its threshold, and the kind.

    ``kind`` is ENTRY (-1: from outside to inside), EXIT (+1) or TOUCH (0).
    """

    t: float
    kind: int


class Approach(NamedTuple):
    """The closest approach over an interval: time t (s) and distance (mi)."""

    t: float
    distance: float


class Relative:
    """Relative motion r(t) = p_b(t) - p_a(t) of two segments, with derivative bounds.

    Global bounds: lipschitz >= |r'|, accel >= |r''|, jerk >= the third derivative,
    snap >= the fourth, speed_floor <= |r'|. :meth:`local` tightens them on an interval
    from the values at its midpoint, which keeps isolation cheap when two aircraft fly
    nearly in formation.
    For two arcs, :meth:`wave_bound` bounds the derivatives of |r|^2 directly.
    """

    __slots__ = ("a", "b", "lipschitz", "accel", "jerk", "snap", "straight", "speed_floor",
                 "_k")

    def __init__(self, a: Segment, b: Segment, ma: Motion | None = None,
                 mb: Motion | None = None) -> None:
        # ma, mb: motion(a), motion(b) when the caller keeps them (the engine does)
        ma = ma or motion(a)
        mb = mb or motion(b)
        self.a = a
        self.b = b
        self.lipschitz = ma[0] + mb[0]
        self.accel = ma[1] + mb[1]
        self.jerk = ma[2] + mb[2]
        self.snap = ma[3] + mb[3]
        self.straight = self.accel == 0.0  # neither turns
        self._k = ma[4:] + mb[4:]
        self.speed_floor = 0.0  # <= |r'| everywhere
        if ma[9] and mb[9] and ma[11] == mb[11]:
            self._in_step(ma, mb, ma[11])

    def _in_step(self, ma: Motion, mb: Motion, om: float) -> None:
        """Tighten the bounds of two arcs turning at one rate ``om`` (rad/s).

        Then r(t) = C + Rot(theta_a(t)) D with D = R_b e(delta) - R_a e(0) fixed (delta
        the constant phase difference), so |r^(k)| = |om|^k |D| exactly for k >= 1 (and
        |r'| has a floor as well as a ceiling). Two
        aircraft flying the same turn side by side (a formation) have |D| near zero,
        where the sums of the two accelerations, jerks and snaps overestimate the
        relative ones by orders of magnitude and the searches halve intervals deeply.
        """
        ra, rb = ma[9], mb[9]
        delta = abs(wrap_angle((mb[10] - ma[10]) - om * (mb[8] - ma[8])))
        half = min(0.5 * delta + PHASE_SLACK, 0.5 * math.pi)
        d = math.sqrt((rb - ra) ** 2 + 4.0 * ra * rb * math.sin(half) ** 2) * (1.0 + 1e-9)
        half = min(max(0.5 * delta - PHASE_SLACK, 0.0), 0.5 * math.pi)
        d_lo = math.sqrt((rb - ra) ** 2 + 4.0 * ra * rb * math.sin(half) ** 2) * (1.0 - 1e-9)
        w = abs(om)
        self.speed_floor = w * d_lo
        self.lipschitz = min(self.lipschitz, w * d)
        self.accel = min(self.accel, w * w * d)
        self.jerk = min(self.jerk, w * w * w * d)
        self.snap = min(self.snap, w * w * w * w * d)

    def wave_bound(self, k: int) -> float:
        """Bound on the k-th time derivative (k >= 1) of |r|^2 for two arcs, else inf."""
        return self.wave_bounds(k, k)[0]

    def wave_bounds(self, k: int, k2: int) -> tuple[float, float]:
        """wave_bound(k) and wave_bound(k2) in one call."""
        # two arcs: |r|^2 is a constant plus three sinusoids, of frequencies |omega_b|,
        # |omega_a| and |omega_b - omega_a| and amplitudes 2|C| r_b, 2|C| r_a, 2 r_a r_b
        # (C the offset of the centres). Their sum bounds every derivative and vanishes
        # when both turn at one rate about one centre, where the bounds from |w|, |a|
        # and |j| cannot see that the terms cancel.
        kk = self._k
        ra, oa, rb, ob = kk[5], kk[7], kk[13], kk[15]
        if not (ra and rb):
            return math.inf, math.inf
        cc = math.hypot(kk[8] - kk[0], kk[9] - kk[1])
        fa, fb, fd = abs(oa), abs(ob), abs(ob - oa)
        amp_a, amp_b, amp_d = 2.0 * cc * ra, 2.0 * cc * rb, 2.0 * ra * rb
        return (amp_b * fb ** k + amp_a * fa ** k + amp_d * fd ** k,
                amp_b * fb ** k2 + amp_a * fa ** k2 + amp_d * fd ** k2)

    def at(self, t: float) -> tuple[float, float, float, float, float, float, float, float]:
        """(rx, ry, wx, wy, ax, ay, jx, jy): relative position, velocity, accel and jerk."""
        # hot path: both segments written as p(t) = P + V (t - t0) + R (cos th, sin th)
        pxa, pya, vxa, vya, t0a, ra, tha, oma, pxb, pyb, vxb, vyb, t0b, rb, thb, omb = self._k
        da, db = t - t0a, t - t0b
        rx = pxb + vxb * db - pxa - vxa * da
        ry = pyb + vyb * db - pya - vya * da
        wx, wy = vxb - vxa, vyb - vya
        ax = ay = jx = jy = 0.0
        if ra:
            th = tha + oma * da
            c, s = math.cos(th), math.sin(th)
            rc, rs = ra * c, ra * s
            rx -= rc
            ry -= rs
            wx += oma * rs
            wy -= oma * rc
            o2 = oma * oma
            ax += o2 * rc
            ay += o2 * rs
            o3 = o2 * oma
            jx -= o3 * rs
            jy += o3 * rc
        if rb:
            th = thb + omb * db
            c, s = math.cos(th), math.sin(th)
            rc, rs = rb * c, rb * s
            rx += rc
            ry += rs
            wx -= omb * rs
            wy += omb * rc
            o2 = omb * omb
            ax -= o2 * rc
            ay -= o2 * rs
            o3 = o2 * omb
            jx += o3 * rs
            jy -= o3 * rc
        return rx, ry, wx, wy, ax, ay, jx, jy

    def local(self, k: tuple[float, ...], hw: float) -> tuple[float, float, float, float]:
        """Bounds on |r|, |w|, |a|, |j| over [m - hw, m + hw], from k = self.at(m)."""
        rx, ry, wx, wy, ax, ay, jx, jy = k
        jmax = min(self.jerk, math.hypot(jx, jy) + self.snap * hw)
        amax = min(self.accel, math.hypot(ax, ay) + jmax * hw)
        wmax = min(self.lipschitz, math.hypot(wx, wy) + amax * hw)
        rmax = math.hypot(rx, ry) + wmax * hw
        return rmax, wmax, amax, jmax

    def distance(self, t: float) -> float:
        """Separation |r(t)| in miles."""
        return _distance(self._k, t)


def _distance(k: tuple[float, ...], t: float) -> float:
    """|r(t)| from the 16 numbers of Relative._k (the forms of both segments)."""
    pxa, pya, vxa, vya, t0a, ra, tha, oma, pxb, pyb, vxb, vyb, t0b, rb, thb, omb = k
    da, db = t - t0a, t - t0b
    rx = pxb + vxb * db - pxa - vxa * da
    ry = pyb + vyb * db - pya - vya * da
    if ra:
        th = tha + oma * da
        rx -= ra * math.cos(th)
        ry -= ra * math.sin(th)
    if rb:
        th = thb + omb * db
        rx += rb * math.cos(th)
        ry += rb * math.sin(th)
    return math.hypot(rx, ry)


Motion = tuple[float, float, float, float, float, float, float, float, float, float, float,
               float]


def motion(seg: Segment) -> Motion:
    """What :class:`Relative` needs of one segment, computed once per segment.

    (v, |a|, |j|, |s|, Px, Py, Vx, Vy, t0, R, th0, omega): the speed and the magnitudes
    of acceleration, jerk and snap (v^2/R, v^3/R^2, v^4/R^3 on an arc, 0 on a line),
    then the form p(t) = P + V (t - t0) + R (cos th, sin th), th = th0 + omega (t - t0).
    """
    if isinstance(seg, Arc):
        v, r = seg.v, seg.r
        return (v, v * v / r, v * v * v / (r * r), v ** 4 / r ** 3,
                seg.cx, seg.cy, 0.0, 0.0, seg.t0, r, seg.phase0, seg.sense * v / r)
    v = seg.v
    return (v, 0.0, 0.0, 0.0, seg.x0, seg.y0, v * math.cos(seg.psi), v * math.sin(seg.psi),
            seg.t0, 0.0, 0.0, 0.0)


def separation(ma: Motion, mb: Motion, t: float) -> float:
    """|r(t)| in miles from motion(a), motion(b): Relative(a, b).distance(t) bit for bit,
    without building the Relative."""
    return _distance(ma[4:] + mb[4:], t)


# ---------------------------------------------------------------------------------------
# generic guaranteed root isolation
# ---------------------------------------------------------------------------------------

Fn = Callable[[float], tuple[float, float]]
Bound = Callable[[float, float], float]


def _newton_bracketed(fn: Fn, lo: float, hi: float, flo: float, fhi: float,
                      tol: float) -> float:
    """Root of fn in [lo, hi] where fn(lo) = flo and fn(hi) = fhi differ in sign."""
    # keep the invariant: sign(f(lo)) == sign(flo) and the root lies in (lo, hi]. Start
    # from the secant point. A Newton step that leaves the bracket means the root lies
    # within rounding or curvature of the end it overshot (typical: a root at an end,
    # f there zero to 1e-17): probe just inside that end, which either closes the
    # bracket to tol at once or moves the end; two such steps in a row bisect instead.
    t = lo + flo / (flo - fhi) * (hi - lo) if flo != fhi else hi
    probed = False
    if not lo < t < hi:
        t, probed = _near_end(t, lo, hi, tol), True
    for _ in range(200):
        f, df = fn(t)
        if f == 0.0:
            return t
        if (f > 0.0) == (flo > 0.0):
            lo = t
        else:
            hi = t
        if hi - lo <= tol * 0.5 + 4e-16 * abs(hi):
            break
        nxt = t - f / df if df != 0.0 else math.nan
        if abs(nxt - t) < 0.125 * tol and lo <= nxt <= hi:
            return nxt  # Newton has converged (to within an ulp, nxt may equal t)
        if lo < nxt < hi:
            t, probed = nxt, False
        elif probed or nxt != nxt:
            t, probed = 0.5 * (lo + hi), False
        else:
            t, probed = _near_end(nxt, lo, hi, tol), True
    return 0.5 * (lo + hi)


def _near_end(t: float, lo: float, hi: float, tol: float) -> float:
    """A point a quarter tol inside the end of [lo, hi] that t lies beyond (or at)."""
    mid = 0.5 * (lo + hi)
    return min(lo + 0.25 * tol, mid) if t <= lo else max(hi - 0.25 * tol, mid)


MAX_NODES = 200_000


class IsolationError(RuntimeError):
    """Root isolation exceeded its work budget (a bug or a non-finite input)."""


def isolate_roots(fn: Fn, bound2: Bound, a: float, b: float, tol: float,
                  ftol: float, flats: list[tuple[float, float]] | None = None
                  ) -> list[Crossing]:
    """All sign changes and touches of a smooth f on [a, b], in time order.

    ``fn(t)`` returns (f(t), f'(t)); ``bound2(m, w)`` bounds |f''| on [m - w, m + w].
    A sign change is reported as a Crossing with kind +1 when f goes from <= 0 to > 0 and
    -1 when it goes from > 0 to <= 0 (zero counts with the negatives, so f = 0 exactly at a
    tangency from below is no crossing). An unresolved tangency narrower than ``tol`` is
    a TOUCH at its best estimate. Where |f| <= ``ftol`` over a run of adjacent intervals
    (f flat at zero: a grazing contact within rounding, or two aircraft flying in
    formation) the run is one report at its middle: a crossing if f changes sign across
    it, else a TOUCH; likewise two opposite sign changes between which |f| <= ``ftol``
    provably (a dip within rounding) are one TOUCH. Every other sign change between
    evaluated points is reported, so the crossings alternate in kind even where rounding
    makes f noisy near zero. When ``flats`` is a list, each flat run's (start, end) is
    appended to it.
    """
    out: list[Crossing] = []
    if not b > a:
        return out
    fa = fn(a)[0]
    fb = fn(b)[0]
    # stack of (lo, hi, f(lo), f(hi)); pop the earliest first so output is time-ordered
    stack = [(a, b, fa, fb)]
    pending_touch: tuple[float, float] | None = None  # (t, |f|) of a run of leaf tangencies
    flat: tuple[float, float, float, float] | None = None  # (lo, hi, f(lo), f(hi)) of a flat run
    nodes = 0
    while stack:
        nodes += 1
        if nodes > MAX_NODES:
            raise IsolationError(f"root isolation on [{a!r}, {b!r}] did not converge")
        lo, hi, flo, fhi = stack.pop()
        m = 0.5 * (lo + hi)
        w = 0.5 * (hi - lo)
        fm, dfm = fn(m)
        big = bound2(m, w)
        spread = abs(dfm) * w + 0.5 * big * w * w
        changes = (flo > 0.0) != (fhi > 0.0)
        # no root in [lo, hi]; a sign change at its ends (rounding near zero) still counts
        if abs(fm) > spread and not changes:
            continue
        if abs(fm) + spread <= ftol:  # flat at zero: extend or start a run
            if flat is not None and flat[1] == lo:
                flat = (flat[0], hi, flat[2], fhi)
            else:
                if flat is not None:
                    out.append(_flat_report(*flat, flats))
                flat = (lo, hi, flo, fhi)
            continue
        if abs(dfm) > big * w:  # monotone on [lo, hi]
            if changes:
                t = _newton_bracketed(fn, lo, hi, flo, fhi, tol)
                out.append(Crossing(t, 1 if fhi > 0.0 else -1))
            continue
        if w < 0.5 * tol:
            if changes:
                out.append(Crossing(m, 1 if fhi > 0.0 else -1))
            elif pending_touch is None or m - pending_touch[0] > 4.0 * tol:
                if pending_touch is not None:
                    out.append(Crossing(pending_touch[0], TOUCH))
                pending_touch = (m, abs(fm))
            elif abs(fm) < pending_touch[1]:
                pending_touch = (m, abs(fm))
            continue
        stack.append((m, hi, fm, fhi))
        stack.append((lo, m, flo, fm))
    if pending_touch is not None:
        out.append(Crossing(pending_touch[0], TOUCH))
    if flat is not None:
        out.append(_flat_report(*flat, flats))
    out.sort()
    return _merge_shallow(fn, bound2, out, ftol)


def _merge_shallow(fn: Fn, bound2: Bound, out: list[Crossing], ftol: float) -> list[Crossing]:
    """Merge each pair of opposite crossings with |f| <= ftol between them into a TOUCH."""
    if ftol <= 0.0 or len(out) < 2:
        return out
    merged: list[Crossing] = []
    for c in out:
        if merged and c.kind != TOUCH and merged[-1].kind == -c.kind:
            m, w = 0.5 * (merged[-1].t + c.t), 0.5 * (c.t - merged[-1].t)
            fm, dfm = fn(m)
            if abs(fm) + abs(dfm) * w + 0.5 * bound2(m, w) * w * w <= ftol:
                merged[-1] = Crossing(m, TOUCH)
                continue
        merged.append(c)
    return merged


def _flat_report(lo: float, hi: float, flo: float, fhi: float,
                 flats: list[tuple[float, float]] | None) -> Crossing:
    """The one report of a run [lo, hi] on which f is flat at zero (noted in flats)."""
    if flats is not None:
        flats.append((lo, hi))
    m = 0.5 * (lo + hi)
    if (flo > 0.0) != (fhi > 0.0):
        return Crossing(m, 1 if fhi > 0.0 else -1)
    return Crossing(m, TOUCH)


# ---------------------------------------------------------------------------------------
# separation crossings and closest approach
# ---------------------------------------------------------------------------------------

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


# ---------------------------------------------------------------------------------------
# conflict (ZEM < R_des with t_go > 0) entry while at least one aircraft turns
# ---------------------------------------------------------------------------------------

W_FLOOR = 1e-6  # mi/s: default floor of the relative speed of a conflict (Params.w_floor)
ZEM_MARGIN = 1e-6  # relative: a ZEM this close to r_des counts as r_des (no conflict)
FLAT_ZEM = 2e-7  # relative width of ZEM^2 around the threshold treated as the boundary
FLAT_W = 1e-6  # relative width of |w| around w_floor treated as the boundary


def in_conflict(rx: float, ry: float, wx: float, wy: float, r_des: float,
                w_floor: float = W_FLOOR, zem_margin: float = ZEM_MARGIN) -> bool:
    """True when straight-line extrapolation predicts ZEM < r_des with t_go > 0.

    With c = r x w this is ``c^2 < r_des^2 |w|^2 and r.w < 0``. A relative speed below
    ``w_floor`` (mi/s; Params.w_floor, by default W_FLOOR = 1e-6; w = 0 always) is never a
    conflict: such a pair moves less than 0.003 mi relative to each other in a 3000 s
    run, and for two aircraft flying the same turn side by side t_go and ZEM turn with
    the last digits of the headings (docs/model.md). A ZEM within ``zem_margin``
    (relative; Params.zem_margin, by default ZEM_MARGIN = 1e-6) of r_des counts as equal
    to it: mirror-image encounters can hold ZEM at exactly r_des for a long time, where
    the sign of the test would be rounding noise.

    >>> in_conflict(10.0, 3.0, -1.0, 0.0, 6.0), in_conflict(10.0, 7.0, -1.0, 0.0, 6.0)
    (True, False)
    """
    dot = rx * wx + ry * wy
    if dot >= 0.0:
        return False
    ww = wx * wx + wy * wy
    if ww < w_floor * w_floor:
        return False
    c = rx * wy - ry * wx
    rd = r_des * (1.0 - zem_margin)
    return c * c < rd * rd * ww


def relative_state(xa: float, ya: float, psi_a: float, va: float, xb: float, yb: float,
                   psi_b: float, vb: float) -> tuple[float, float, float, float]:
    """(rx, ry, wx, wy): b's position and velocity relative to a's, from their states.

    Positions in mi, headings in rad, speeds in mi/s. This is the arithmetic by which a
    law sees a neighbour and by which the engine checks that the law will see a
    conflict, so the two agree to the last bit (and a's view of b is exactly the
    negative of b's view of a).

    >>> relative_state(0.0, 0.0, 0.0, 1.0, 3.0, 4.0, math.pi, 1.0)
    (3.0, 4.0, -2.0, 1.2246467991473532e-16)
    """
    return (xb - xa, yb - ya, vb * math.cos(psi_b) - va * math.cos(psi_a),
            vb * math.sin(psi_b) - va * math.sin(psi_a))


def first_conflict(sa: Segment, sb: Segment, r_des: float, t_lo: float, t_hi: float,
                   tol: float = 1e-9, *, rel: Relative | None = None,
                   w_floor: float = W_FLOOR, zem_margin: float = ZEM_MARGIN,
                   flat_zem: float = FLAT_ZEM, flat_w: float = FLAT_W,
                   holds: Callable[[float], bool] | None = None) -> float | None:
    """The first time in [t_lo, t_hi] at which the pair is in conflict, or None.

    Conflict is the RIPNA predicate of SPEC §4 on the true states (:func:`in_conflict`):
    f1 = (r x w)^2 - r_des^2 |w|^2 < 0, f2 = r.w < 0 and |w| >= w_floor. The interval is
    searched in time order; a sub-interval is discarded when f1 > 0 or f2 > 0 on all of it
    (from Taylor bounds, see :func:`_range_f1`) or |w| < w_floor on all of it. Where
    |w| >= w_floor throughout, one of f1, f2 is negative throughout and the other falls
    monotonically through zero, the onset is that root, found by safeguarded Newton;
    otherwise the interval is
    halved, down to ``tol`` seconds. The time returned is one at which the predicate
    holds, at most ``tol`` after the onset; a conflict lasting less than ``tol`` may be
    missed. An interval on which ZEM^2 stays within ``flat_zem`` (relative) of the
    threshold, or |w| within ``flat_w`` (relative) of ``w_floor``, is the boundary itself
    and holds no onset (docs/model.md).

    ``holds(t)``, when given, is the predicate that decides: the search returns only a
    time at which it is true. The engine passes the law's own view of the pair (from the
    segments' poses through :func:`relative_state`), so that the law, asked at that
    time, sees the conflict whatever the rounding of r and w here.
    """
    if rel is None:  # callers that query one pair several times pass it in
        rel = Relative(sa, sb)

    def own_view(t: float) -> bool:
        rx, ry, wx, wy = rel.at(t)[:4]
        return in_conflict(rx, ry, wx, wy, r_des, w_floor, zem_margin)

    conflict_at = holds or own_view
    if conflict_at(t_lo):
        return t_lo
    if rel.straight or not t_hi > t_lo:
        return None  # ZEM is constant and t_go only decreases: no onset
    rd = r_des * (1.0 - zem_margin)
    rd2 = rd * rd
    snap = rel.snap
    # f2 = (|r|^2)' / 2: for two arcs its derivatives are bounded by the waves of |r|^2
    waves3, waves4 = rel.wave_bounds(3, 4)
    waves3, waves4 = 0.5 * waves3, 0.5 * waves4

    def onset(fn: Fn, lo: float, hi: float) -> float | None:
        """The first conflict at or just after the root of a falling fn in [lo, hi]."""
        f_lo, f_hi = fn(lo)[0], fn(hi)[0]
        if f_hi >= 0.0:
            return None
        root = _newton_bracketed(fn, lo, hi, f_lo, f_hi, tol) if f_lo > 0.0 else lo
        for probe in (root, root + 0.25 * tol, root + tol):
            if probe <= hi and conflict_at(probe):
                return probe
        return None  # rounding at the root: halving the interval settles it

    def f1_at(t: float) -> tuple[float, float]:
        return _f1(rel, t, rd2)

    def f2_at(t: float) -> tuple[float, float]:
        rx, ry, wx, wy, ax, ay = rel.at(t)[:6]
        return rx * wx + ry * wy, wx * wx + wy * wy + rx * ax + ry * ay

    stack = [(t_lo, t_hi)]
    nodes = 0
    while stack:
        nodes += 1
        if nodes > MAX_NODES:
            raise IsolationError(f"conflict search on [{t_lo!r}, {t_hi!r}] did not converge")
        lo, hi = stack.pop()
        m = 0.5 * (lo + hi)
        hw = 0.5 * (hi - lo)
        k = rel.at(m)
        rmax, wmax, amax, jmax = rel.local(k, hw)
        if wmax < w_floor:
            continue
        wmin = max(math.hypot(k[2], k[3]) - amax * hw, rel.speed_floor)
        if wmax <= w_floor * (1.0 + flat_w) and wmin >= w_floor * (1.0 - flat_w):
            # |w| equals the floor to 1e-6 on the whole interval: two aircraft flying the
            # same turn side by side settle there (RIPNA turns until |w| drops below it),
            # the boundary itself, whose sign is rounding
            continue
        f2, s2, falling2 = _range_f2(k, rmax, wmax, amax, jmax, snap, waves3, waves4, hw)
        if f2 - s2 > 0.0:
            continue
        f1, s1, falling1 = _range_f1(k, rmax, wmax, amax, jmax, snap, rd2, hw)
        if f1 - s1 > 0.0:
            continue
        if abs(f1) + s1 <= flat_zem * rd2 * wmax * wmax:
            # ZEM equals the threshold to 1e-7 on the whole interval (mirror-image turns
            # keep it constant): the boundary itself, where ZEM < r_des does not hold
            continue
        if wmin > w_floor:  # |w| >= w_floor throughout
            tc = None
            if f2 + s2 < 0.0 and falling1:
                tc = onset(f1_at, lo, hi)  # closing throughout, ZEM falls through r_des
            elif f1 + s1 < 0.0 and falling2:
                tc = onset(f2_at, lo, hi)  # ZEM below r_des throughout, starts closing
            if tc is not None:
                return tc
        if hw < 0.5 * tol:
            if conflict_at(hi):
                return hi
            continue
        stack.append((m, hi))
        stack.append((lo, m))
    return None


def _range_f1(k: tuple[float, ...], rmax: float, wmax: float, amax: float, jmax: float,
              snap: float, rd2: float, hw: float) -> tuple[float, float, bool]:
    """Bounds of f1 = (r x w)^2 - rd2 |w|^2 on [m - hw, m + hw]: (f1(m), spread, falling).

    ``k`` is Relative.at(m); (rmax, wmax, amax, jmax) bound |r|, |w|, |a|, |j| on the
    interval and ``snap`` the fourth derivative. |f1(t) - f1(m)| <= spread on the
    interval, and ``falling`` means f1' < 0 on all of it. The spread is the better of a
    second-order bound (f(m), f'(m), sup |f''|) and a third-order one (f''(m) exact,
    sup |f'''|). Magnitude bounds on f'' overestimate it by orders of magnitude where ZEM
    stays near r_des (the sliding mode), where f1 is tiny and flat; the third-order term
    shrinks as hw^3 and clears such intervals near the top of the search tree. When the
    second-order bound already proves f1 > 0 the rest is skipped (``falling`` False).
    """
    rx, ry, wx, wy, ax, ay, jx, jy = k
    # c = r x w: c' = r x a, c'' = w x a + r x j, c''' = 2 w x j + r x s;
    # (|w|^2)' = 2 w.a, (|w|^2)'' = 2 (|a|^2 + w.j), (|w|^2)''' = 2 (3 a.j + w.s)
    c = rx * wy - ry * wx
    dc = rx * ay - ry * ax
    f1 = c * c - rd2 * (wx * wx + wy * wy)
    df1 = 2.0 * c * dc - 2.0 * rd2 * (wx * ax + wy * ay)
    c_max, dc_max, d2c_max = rmax * wmax, rmax * amax, wmax * amax + rmax * jmax
    m2 = 2.0 * dc_max * dc_max + 2.0 * c_max * d2c_max + 2.0 * rd2 * (amax * amax + wmax * jmax)
    hw2 = hw * hw
    spread = abs(df1) * hw + 0.5 * m2 * hw2
    if f1 - spread > 0.0:
        return f1, spread, False
    d2c = wx * ay - wy * ax + rx * jy - ry * jx
    d2f1 = 2.0 * dc * dc + 2.0 * c * d2c - 2.0 * rd2 * (ax * ax + ay * ay + wx * jx + wy * jy)
    m3 = (6.0 * dc_max * d2c_max + 2.0 * c_max * (2.0 * wmax * jmax + rmax * snap)
          + 2.0 * rd2 * (3.0 * amax * jmax + wmax * snap))
    spread = min(spread, abs(df1) * hw + 0.5 * abs(d2f1) * hw2 + m3 * hw2 * hw / 6.0)
    falling = df1 + min(m2 * hw, abs(d2f1) * hw + 0.5 * m3 * hw2) < 0.0
    return f1, spread, falling


def _range_f2(k: tuple[float, ...], rmax: float, wmax: float, amax: float, jmax: float,
              snap: float, waves3: float, waves4: float, hw: float) -> tuple[float, float, bool]:
    """Bounds of f2 = r.w on [m - hw, m + hw], as :func:`_range_f1` does for f1.

    ``waves3``/``waves4`` bound f2'' and f2''' (infinite unless both segments are arcs).
    """
    rx, ry, wx, wy, ax, ay, jx, jy = k
    # f2' = |w|^2 + r.a, f2'' = 3 w.a + r.j, f2''' = 3 |a|^2 + 4 w.j + r.s
    f2 = rx * wx + ry * wy
    df2 = wx * wx + wy * wy + rx * ax + ry * ay
    n2 = min(3.0 * wmax * amax + rmax * jmax, waves3)
    hw2 = hw * hw
    spread = abs(df2) * hw + 0.5 * n2 * hw2
    if f2 - spread > 0.0:
        return f2, spread, False
    d2f2 = 3.0 * (wx * ax + wy * ay) + rx * jx + ry * jy
    n3 = min(3.0 * amax * amax + 4.0 * wmax * jmax + rmax * snap, waves4)
    spread = min(spread, abs(df2) * hw + 0.5 * abs(d2f2) * hw2 + n3 * hw2 * hw / 6.0)
    falling = df2 + min(n2 * hw, abs(d2f2) * hw + 0.5 * n3 * hw2) < 0.0
    return f2, spread, falling


def _f1(rel: Relative, t: float, rd2: float) -> tuple[float, float]:
    """f1 = (r x w)^2 - rd2 |w|^2 and its derivative at t."""
    rx, ry, wx, wy, ax, ay = rel.at(t)[:6]
    c = rx * wy - ry * wx
    dc = rx * ay - ry * ax
    return c * c - rd2 * (wx * wx + wy * wy), 2.0 * c * dc - 2.0 * rd2 * (wx * ax + wy * ay)
