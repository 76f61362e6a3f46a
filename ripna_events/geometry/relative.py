# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""Relative motion of two exact segments, with bounds on its derivatives.

Units: miles and seconds. For aircraft a, b flying segments sa, sb the relative position
is r(t) = p_b(t) - p_a(t). :class:`Relative` evaluates r and its first three derivatives
in closed form and bounds them (globally, and on an interval from its midpoint): the
bounds that the root searches of :mod:`.approach` and :mod:`.conflict` rest on. Nothing
here searches for roots.

This module is compiled (Cython in pure-Python mode) when the package is built with a C
compiler, and runs as plain Python otherwise: the ``cython`` annotations are C types for
the compiler and no-ops for the interpreter, and both give the same results bit for bit
(docs/design.md, "The compiled core"). Its C declarations are in ``relative.pxd``.
"""

from __future__ import annotations

import math

import cython
from cython.cimports.libc.math import cos, sin, sqrt

from .segments import Segment, wrap_angle

if cython.compiled:
    from cython.cimports.ripna_events.geometry.segments import Track, track_of
else:
    from .segments import Track, track_of

__all__ = ["PHASE_SLACK", "Motion", "Relative", "far_apart", "hypot", "motion", "separation"]

PHASE_SLACK = 1e-12  # rad: allowance for rounding in a phase difference
_PHASE_SLACK = cython.declare(cython.double, PHASE_SLACK)  # the same, as C numbers
_HALF_PI = cython.declare(cython.double, 0.5 * math.pi)
_NAN = cython.declare(cython.double, math.nan)
_SPLIT = cython.declare(cython.double, 134217729.0)  # 2**27 + 1: splits a double in two
_py_hypot = math.hypot

if cython.compiled:
    from cython.cimports.libc.math import NAN, fabs, ilogb, isinf, isnan, ldexp
    from cython.cimports.libc.string import memcpy


@cython.cfunc
@cython.exceptval(check=False)  # it raises nothing
def _power_of_two(k: cython.int) -> cython.double:
    """Return 2**k, as ldexp(1.0, k) does, built from its bits where it is a normal number.

    Compiled only (it needs memcpy); the bits of a normal 2**k are its biased exponent
    alone, which is cheaper to write than ldexp's general scaling.
    """
    if k < -1022 or k > 1023:
        return ldexp(1.0, k)
    bits: cython.ulonglong = cython.cast(cython.ulonglong, k + 1023) << 52
    out: cython.double = 0.0
    memcpy(cython.address(out), cython.address(bits), 8)
    return out


@cython.ccall
def hypot(x: cython.double, y: cython.double) -> cython.double:
    """Return math.hypot(x, y), bit for bit, and not the C library's hypot.

    That way the compiled and the plain module give the same bits. Plain, this is
    math.hypot itself; compiled, it is :func:`_exact_hypot`, CPython's own algorithm,
    without a call into the interpreter.
    """
    return _exact_hypot(x, y) if cython.compiled else _py_hypot(x, y)


@cython.cfunc
@cython.cdivision(True)  # its divisors are positive
@cython.exceptval(check=False)  # it raises nothing
def _exact_hypot(x: cython.double, y: cython.double) -> cython.double:
    """Return sqrt(x**2 + y**2) within one rounding, as CPython's math.hypot computes it.

    The larger magnitude m is scaled by the power of two that puts it in [0.5, 1); each
    coordinate is split into halves whose products are exact (Veltkamp), and the squares
    are summed onto 1.0 with the rounding error of each addition kept. One Newton step on
    the square root, with the same exact arithmetic, corrects it. tests/test_core.py
    checks the bits against the running interpreter's math.hypot. Compiled only: it
    needs C's ilogb.
    """
    ax: cython.double = fabs(x)
    ay: cython.double = fabs(y)
    big: cython.double = 0.0  # the larger magnitude that is not a NaN
    if ax > big:
        big = ax
    if ay > big:
        big = ay
    if isinf(big):
        return big
    if isnan(ax) or isnan(ay):
        return NAN
    if big == 0.0:
        return big
    exponent: cython.int = ilogb(big) + 1  # big = f * 2**exponent, 0.5 <= f < 1
    csum: cython.double = 1.0
    frac1: cython.double = 0.0
    if exponent < -1023:  # 2**-exponent would overflow: divide by big instead
        for v in (ax, ay):
            v = v / big
            v = v * v
            old = csum
            csum += v
            frac1 += (old - csum) + v
        return big * sqrt(csum - 1.0 + frac1)
    scale: cython.double = _power_of_two(-exponent)
    frac2: cython.double = 0.0
    frac3: cython.double = 0.0
    for v in (ax, ay):
        v *= scale
        t = v * _SPLIT
        hi = t - (t - v)
        lo = v - hi
        sq = hi * hi
        old = csum
        csum += sq
        frac1 += (old - csum) + sq
        cross = 2.0 * hi * lo
        old = csum
        csum += cross
        frac2 += (old - csum) + cross
        frac3 += lo * lo
    h: cython.double = sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * _SPLIT  # h squared exactly, subtracted from the sum: the residual
    hi = t - (t - h)
    lo = h - hi
    sq = -hi * hi
    old = csum
    csum += sq
    frac1 += (old - csum) + sq
    cross = -2.0 * hi * lo
    old = csum
    csum += cross
    frac2 += (old - csum) + cross
    sq = -lo * lo
    old = csum
    csum += sq
    frac3 += (old - csum) + sq
    residual: cython.double = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + residual / (2.0 * h)) / scale


@cython.final
@cython.cclass
class Motion:
    """What :class:`Relative` needs of one segment, computed once per segment.

    The speed v and the magnitudes of acceleration, jerk and snap (v^2/R, v^3/R^2,
    v^4/R^3 on an arc, 0 on a line), then the form
    p(t) = P + V (t - t0) + R (cos th, sin th), th = th0 + om (t - t0).
    """

    v: float
    acc: float
    jerk: float
    snap: float
    px: float
    py: float
    vx: float
    vy: float
    t0: float
    r: float
    th0: float
    om: float
    last_t: float  # the last angle's time, cosine and sine (_turn)
    last_cos: float
    last_sin: float

    def __init__(self, v: cython.double, acc: cython.double, jerk: cython.double,
                 snap: cython.double, px: cython.double, py: cython.double,
                 vx: cython.double, vy: cython.double, t0: cython.double, r: cython.double,
                 th0: cython.double, om: cython.double) -> None:
        _set_motion(self, v, acc, jerk, snap, px, py, vx, vy, t0, r, th0, om)


@cython.cfunc
def _set_motion(m: Motion, v: cython.double, acc: cython.double, jerk: cython.double,
                snap: cython.double, px: cython.double, py: cython.double,
                vx: cython.double, vy: cython.double, t0: cython.double, r: cython.double,
                th0: cython.double, om: cython.double) -> cython.void:
    m.v, m.acc, m.jerk, m.snap = v, acc, jerk, snap
    m.px, m.py, m.vx, m.vy = px, py, vx, vy
    m.t0, m.r, m.th0, m.om = t0, r, th0, om
    m.last_t = _NAN  # no angle computed yet (_turn)


@cython.cfunc
def _new_motion(v: cython.double, acc: cython.double, jerk: cython.double,
                snap: cython.double, px: cython.double, py: cython.double,
                vx: cython.double, vy: cython.double, t0: cython.double, r: cython.double,
                th0: cython.double, om: cython.double) -> Motion:
    """Motion(v, ...), compiled without the Python-level call of the constructor."""
    m: Motion = Motion.__new__(Motion)
    _set_motion(m, v, acc, jerk, snap, px, py, vx, vy, t0, r, th0, om)
    return m


@cython.ccall
def motion(seg: Segment) -> Motion:
    """Return the :class:`Motion` of one segment."""
    return motion_of(track_of(seg))


@cython.cfunc
def motion_of(track: Track) -> Motion:
    """Return the :class:`Motion` of the segment held by ``track``, from its fields.

    A Track holds an arc's cx, cy, phase0 and a line's x0, y0, psi as x, y, angle.
    """
    v: cython.double = track.v
    r: cython.double = track.r
    if track.arc:
        return _new_motion(v, v * v / r, v * v * v / (r * r), v ** 4 / r ** 3, track.x,
                           track.y, 0.0, 0.0, track.t0, r, track.angle, track.sense * v / r)
    psi: cython.double = track.angle
    return _new_motion(v, 0.0, 0.0, 0.0, track.x, track.y, v * cos(psi), v * sin(psi),
                       track.t0, 0.0, 0.0, 0.0)


@cython.cfunc
def _distance(ma: Motion, mb: Motion, t: cython.double) -> cython.double:
    """|r(t)| from the forms of both segments."""
    da: cython.double = t - ma.t0
    db: cython.double = t - mb.t0
    rx: cython.double = mb.px + mb.vx * db - ma.px - ma.vx * da
    ry: cython.double = mb.py + mb.vy * db - ma.py - ma.vy * da
    if ma.r:
        _turn(ma, t, da)
        rx -= ma.r * ma.last_cos
        ry -= ma.r * ma.last_sin
    if mb.r:
        _turn(mb, t, db)
        rx += mb.r * mb.last_cos
        ry += mb.r * mb.last_sin
    return hypot(rx, ry)


@cython.cfunc
@cython.exceptval(check=False)  # it raises nothing
def _turn(m: Motion, t: cython.double, dt: cython.double) -> cython.void:
    """Set m.last_cos, m.last_sin to cos and sin of the arc's angle at t (dt = t - m.t0).

    Kept from the last call at the same t (the engine measures one aircraft against
    each of its pairs at one instant); not at t = 0, where -0.0 == 0.0.
    """
    if t == m.last_t and t != 0.0:
        return
    th: cython.double = m.th0 + m.om * dt
    m.last_t, m.last_cos, m.last_sin = t, cos(th), sin(th)


@cython.ccall
def far_apart(ma: Motion, mb: Motion, t: cython.double, radius: cython.double) -> cython.bint:
    """Tell whether the separation at t is surely above ``radius`` (mi), without trigonometry.

    An arc's point is within its radius of the centre, a line's is exact; the test keeps a
    margin (1e-9 relative, 1e-6 mi) far above the rounding of :func:`separation`, so
    True means that :func:`separation` is above ``radius`` too. False says nothing.
    """
    ax: cython.double = ma.px + ma.vx * (t - ma.t0)  # an arc's centre, a line's point
    ay: cython.double = ma.py + ma.vy * (t - ma.t0)
    bx: cython.double = mb.px + mb.vx * (t - mb.t0)
    by: cython.double = mb.py + mb.vy * (t - mb.t0)
    gap: cython.double = radius * (1.0 + 1e-9) + 1e-6 + ma.r + mb.r
    return (bx - ax) * (bx - ax) + (by - ay) * (by - ay) > gap * gap


@cython.ccall
def separation(ma: Motion, mb: Motion, t: cython.double) -> cython.double:
    """Return |r(t)| in miles from motion(a), motion(b).

    Relative(a, b).distance(t) bit for bit, without building the Relative.
    """
    return _distance(ma, mb, t)


@cython.final
@cython.cclass
class Relative:
    """Relative motion r(t) = p_b(t) - p_a(t) of two segments, with derivative bounds.

    Global bounds: lipschitz >= |r'|, accel >= |r''|, jerk >= the third derivative,
    snap >= the fourth, speed_floor <= |r'|. :meth:`local` tightens them on an interval
    from the values at its midpoint, which keeps isolation cheap when two aircraft fly
    nearly in formation.
    For two arcs, :meth:`wave_bound` bounds the derivatives of |r|^2 directly.
    """

    def __init__(self, a: Segment, b: Segment, ma: Motion | None = None,
                 mb: Motion | None = None) -> None:
        # ma, mb: motion(a), motion(b) when the caller keeps them (the engine does)
        self._fill(a, b, ma if ma is not None else motion(a),
                   mb if mb is not None else motion(b))

    @cython.cfunc
    def _fill(self, a: Segment, b: Segment, ma: Motion, mb: Motion) -> cython.void:
        """Set the fields for segments a, b of motions ma, mb (:func:`relative_of`)."""
        self.a = a
        self.b = b
        self.ma = ma
        self.mb = mb
        self.lipschitz = self.ma.v + self.mb.v
        self.accel = self.ma.acc + self.mb.acc
        self.jerk = self.ma.jerk + self.mb.jerk
        self.snap = self.ma.snap + self.mb.snap
        self.straight = self.accel == 0.0  # neither turns
        self.speed_floor = 0.0  # <= |r'| everywhere
        if self.ma.r and self.mb.r and self.ma.om == self.mb.om:
            self._in_step(self.ma.om)

    @cython.cfunc
    def _in_step(self, om: cython.double) -> cython.void:
        """Tighten the bounds of two arcs turning at one rate ``om`` (rad/s).

        Then r(t) = C + Rot(theta_a(t)) D with D = R_b e(delta) - R_a e(0) fixed (delta
        the constant phase difference), so |r^(k)| = |om|^k |D| exactly for k >= 1 (and
        |r'| has a floor as well as a ceiling). Two
        aircraft flying the same turn side by side (a formation) have |D| near zero,
        where the sums of the two accelerations, jerks and snaps overestimate the
        relative ones by orders of magnitude and the searches halve intervals deeply.
        """
        ra: cython.double = self.ma.r
        rb: cython.double = self.mb.r
        delta: cython.double = abs(wrap_angle((self.mb.th0 - self.ma.th0)
                                              - om * (self.mb.t0 - self.ma.t0)))
        half: cython.double = min(0.5 * delta + _PHASE_SLACK, _HALF_PI)
        d: cython.double = (sqrt((rb - ra) ** 2 + 4.0 * ra * rb * sin(half) ** 2)
                            * (1.0 + 1e-9))
        half = min(max(0.5 * delta - _PHASE_SLACK, 0.0), _HALF_PI)
        d_lo: cython.double = (sqrt((rb - ra) ** 2 + 4.0 * ra * rb * sin(half) ** 2)
                               * (1.0 - 1e-9))
        w: cython.double = abs(om)
        self.speed_floor = w * d_lo
        self.lipschitz = min(self.lipschitz, w * d)
        self.accel = min(self.accel, w * w * d)
        self.jerk = min(self.jerk, w * w * w * d)
        self.snap = min(self.snap, w * w * w * w * d)

    def wave_bound(self, k: int) -> float:
        """Bound on the k-th time derivative (k >= 1) of |r|^2 for two arcs, else inf."""
        return self.wave_bounds(k, k)[0]

    @cython.ccall
    def wave_bounds(self, k: cython.int, k2: cython.int
                    ) -> tuple[cython.double, cython.double]:
        """wave_bound(k) and wave_bound(k2) in one call."""
        # two arcs: |r|^2 is a constant plus three sinusoids, of frequencies |omega_b|,
        # |omega_a| and |omega_b - omega_a| and amplitudes 2|C| r_b, 2|C| r_a, 2 r_a r_b
        # (C the offset of the centres). Their sum bounds every derivative and vanishes
        # when both turn at one rate about one centre, where the bounds from |w|, |a|
        # and |j| cannot see that the terms cancel.
        ra: cython.double = self.ma.r
        oa: cython.double = self.ma.om
        rb: cython.double = self.mb.r
        ob: cython.double = self.mb.om
        if not (ra and rb):
            return math.inf, math.inf
        cc: cython.double = hypot(self.mb.px - self.ma.px, self.mb.py - self.ma.py)
        fa: cython.double = abs(oa)
        fb: cython.double = abs(ob)
        fd: cython.double = abs(ob - oa)
        amp_a: cython.double = 2.0 * cc * ra
        amp_b: cython.double = 2.0 * cc * rb
        amp_d: cython.double = 2.0 * ra * rb
        return (amp_b * fb ** k + amp_a * fa ** k + amp_d * fd ** k,
                amp_b * fb ** k2 + amp_a * fa ** k2 + amp_d * fd ** k2)

    @cython.ccall
    def at(self, t: cython.double) -> tuple[cython.double, cython.double, cython.double,
                                             cython.double, cython.double, cython.double,
                                             cython.double, cython.double]:
        """(rx, ry, wx, wy, ax, ay, jx, jy): relative position, velocity, accel and jerk."""
        # hot path: both segments written as p(t) = P + V (t - t0) + R (cos th, sin th)
        ma: Motion = self.ma
        mb: Motion = self.mb
        da: cython.double = t - ma.t0
        db: cython.double = t - mb.t0
        rx: cython.double = mb.px + mb.vx * db - ma.px - ma.vx * da
        ry: cython.double = mb.py + mb.vy * db - ma.py - ma.vy * da
        wx: cython.double = mb.vx - ma.vx
        wy: cython.double = mb.vy - ma.vy
        ax: cython.double = 0.0
        ay: cython.double = 0.0
        jx: cython.double = 0.0
        jy: cython.double = 0.0
        th: cython.double
        c: cython.double
        s: cython.double
        rc: cython.double
        rs: cython.double
        o2: cython.double
        o3: cython.double
        om: cython.double
        if ma.r:
            om = ma.om
            th = ma.th0 + om * da
            c, s = cos(th), sin(th)
            rc, rs = ma.r * c, ma.r * s
            rx -= rc
            ry -= rs
            wx += om * rs
            wy -= om * rc
            o2 = om * om
            ax += o2 * rc
            ay += o2 * rs
            o3 = o2 * om
            jx -= o3 * rs
            jy += o3 * rc
        if mb.r:
            om = mb.om
            th = mb.th0 + om * db
            c, s = cos(th), sin(th)
            rc, rs = mb.r * c, mb.r * s
            rx += rc
            ry += rs
            wx -= om * rs
            wy += om * rc
            o2 = om * om
            ax -= o2 * rc
            ay -= o2 * rs
            o3 = o2 * om
            jx += o3 * rs
            jy -= o3 * rc
        return rx, ry, wx, wy, ax, ay, jx, jy

    @cython.ccall
    def local(self, k: tuple[cython.double, cython.double, cython.double, cython.double,
                             cython.double, cython.double, cython.double, cython.double],
              hw: cython.double
              ) -> tuple[cython.double, cython.double, cython.double, cython.double]:
        """Bounds on |r|, |w|, |a|, |j| over [m - hw, m + hw], from k = self.at(m)."""
        rx, ry, wx, wy, ax, ay, jx, jy = k  # C doubles, as k's items are
        jmax: cython.double = min(self.jerk, hypot(jx, jy) + self.snap * hw)
        amax: cython.double = min(self.accel, hypot(ax, ay) + jmax * hw)
        wmax: cython.double = min(self.lipschitz, hypot(wx, wy) + amax * hw)
        rmax: cython.double = hypot(rx, ry) + wmax * hw
        return rmax, wmax, amax, jmax

    @cython.ccall
    def distance(self, t: cython.double) -> cython.double:
        """Separation |r(t)| in miles."""
        return _distance(self.ma, self.mb, t)


@cython.cfunc
def relative_of(a: Segment, b: Segment, ma: Motion, mb: Motion) -> Relative:
    """Return ``Relative(a, b, ma, mb)``; ma and mb are the motions of a and b.

    Compiled, built at C level, without the constructor's argument parsing.
    """
    rel: Relative = Relative.__new__(Relative)
    rel._fill(a, b, ma, mb)
    return rel
