"""Relative motion of two exact segments, with bounds on its derivatives.

Units: miles and seconds. For aircraft a, b flying segments sa, sb the relative position
is r(t) = p_b(t) - p_a(t). :class:`Relative` evaluates r and its first three derivatives
in closed form and bounds them (globally, and on an interval from its midpoint): the
bounds that the root searches of :mod:`.approach` and :mod:`.conflict` rest on. Nothing
here searches for roots.
"""

from __future__ import annotations

import math

from .segments import Arc, Segment, wrap_angle

PHASE_SLACK = 1e-12  # rad: allowance for rounding in a phase difference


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
