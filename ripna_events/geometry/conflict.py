# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""The onset of a conflict (ZEM < R_des with t_go > 0) while at least one aircraft turns.

Units: miles and seconds. The predicate itself is closed form (:func:`.zem.in_conflict`);
here the first time it holds on a pair of segments is searched by guaranteed bounds on
f1 = (r x w)^2 - R_des^2 |w|^2 and f2 = r.w, with the root isolation tools of
:mod:`.roots`.

This module is compiled (Cython in pure-Python mode) when the package is built with a C
compiler, and runs as plain Python otherwise: the ``cython`` annotations are C types for
the compiler and no-ops for the interpreter, and both give the same results bit for bit
(docs/design.md, "The compiled core").
"""

from __future__ import annotations

from collections.abc import Callable

import cython
from cython.cimports.libc.math import ceil

from .roots import MAX_NODES, IsolationError
from .segments import Segment
from .zem import FLAT_W, FLAT_ZEM, W_FLOOR, ZEM_MARGIN

if cython.compiled:
    from cython.cimports.ripna_events.geometry.relative import Relative, hypot
    from cython.cimports.ripna_events.geometry.roots import Smooth, _newton_bracketed
    from cython.cimports.ripna_events.geometry.views import (
        Search,
        View,
        _FunctionView,
        _RelativeView,
    )
else:
    from .relative import Relative, hypot
    from .roots import Smooth, _newton_bracketed
    from .views import Search, View, _FunctionView, _RelativeView

__all__ = ["TICKS_MAX", "first_conflict", "tick_index"]

_Onset = float | None  # a conflict's start (s) or None: to Cython a Python object, as the .pxd says
_MAX_NODES = cython.declare(cython.long, MAX_NODES)
TICKS_MAX = 2.0**50
"""The most ticks :func:`tick_index` counts from t0; also tau * TICKS_MAX must reach |t0|
and |t|, so that each tick is at least two units in the last place from the next."""
_TICKS_MAX = cython.declare(cython.double, TICKS_MAX)
_STACK = cython.declare(cython.int, 256)  # intervals held at once (depth ~ log2(span / tol))


@cython.final
@cython.cclass
class _F1(Smooth):
    """f1 = (r x w)^2 - rd2 |w|^2: ZEM^2 against the threshold, times |w|^2."""

    rel = cython.declare(Relative)
    rd2 = cython.declare(cython.double)

    def __init__(self, rel: Relative, rd2: float) -> None:
        self.rel = rel
        self.rd2 = rd2

    @cython.ccall
    def value(self, t: cython.double) -> cython.double:
        f: cython.double
        f, self.slope = _f1(self.rel, t, self.rd2)
        return f


@cython.final
@cython.cclass
class _F2(Smooth):
    """f2 = r.w: negative while the pair closes (t_go > 0)."""

    rel = cython.declare(Relative)

    def __init__(self, rel: Relative) -> None:
        self.rel = rel

    @cython.ccall
    def value(self, t: cython.double) -> cython.double:
        k = self.rel.at(t)
        self.slope = k[2] * k[2] + k[3] * k[3] + k[0] * k[4] + k[1] * k[5]
        return k[0] * k[2] + k[1] * k[3]


@cython.cfunc
def _onset(fn: Smooth, view: View, lo: cython.double, hi: cython.double,
           tol: cython.double) -> tuple[cython.bint, cython.double]:
    """Return (found, t): the first conflict at or just after a root of fn in [lo, hi].

    The root is one at which fn falls.
    """
    f_lo: cython.double = fn.value(lo)
    f_hi: cython.double = fn.value(hi)
    if f_hi >= 0.0:
        return False, 0.0
    root: cython.double = _newton_bracketed(fn, lo, hi, f_lo, f_hi, tol) if f_lo > 0.0 else lo
    probe: cython.double
    for probe in (root, root + 0.25 * tol, root + tol):
        if probe <= hi and view.holds(probe):
            return True, probe
    return False, 0.0  # rounding at the root: halving the interval settles it


def first_conflict(sa: Segment, sb: Segment, r_des: float, t_lo: float, t_hi: float,
                   tol: float = 1e-9, *, rel: Relative | None = None,
                   w_floor: float = W_FLOOR, zem_margin: float = ZEM_MARGIN,
                   flat_zem: float = FLAT_ZEM, flat_w: float = FLAT_W,
                   holds: View | Callable[[float], bool] | None = None) -> float | None:
    """Return the first time in [t_lo, t_hi] at which the pair is in conflict, or None.

    Conflict is the RIPNA predicate (docs/model.md, 'Collision prediction') on the true
    states (:func:`in_conflict`): f1 = (r x w)^2 - r_des^2 |w|^2 < 0, f2 = r.w < 0 and
    |w| >= w_floor. The interval is searched in time order; a sub-interval is discarded
    when f1 > 0 or f2 > 0 on all of it (from Taylor bounds, see :func:`_range_f1`) or
    |w| < w_floor on all of it. Where
    |w| >= w_floor throughout, one of f1, f2 is negative throughout and the other falls
    monotonically through zero, the onset is that root, found by safeguarded Newton;
    otherwise the interval is
    halved, down to ``tol`` seconds. The time returned is one at which the predicate
    holds, at most ``tol`` after the onset; a conflict lasting less than ``tol`` may be
    missed. An interval on which ZEM^2 stays within ``flat_zem`` (relative) of the
    threshold, or |w| within ``flat_w`` (relative) of ``w_floor``, is the boundary itself
    and holds no onset (docs/model.md).

    ``holds``, when given, is the predicate that decides (a :class:`View`, or a function
    of t): the search returns only a time at which it is true. The engine passes the
    law's own view of the pair (from the segments' poses through
    :func:`relative_state`), so that the law, asked at that time, sees the conflict
    whatever the rounding of r and w here.
    """
    if rel is None:  # callers that query one pair several times pass it in
        rel = Relative(sa, sb)
    view: View
    if holds is None:
        view = _RelativeView(rel, r_des, w_floor, zem_margin)
    elif isinstance(holds, View):
        view = holds
    else:
        view = _FunctionView(holds)
    return _first_conflict(rel, view, Search(r_des, tol, zem_margin, w_floor, flat_zem,
                                             flat_w), t_lo, t_hi)


@cython.cfunc
def _first_conflict(rel: Relative, view: View, search: Search, t_lo: cython.double,
                    t_hi: cython.double) -> _Onset:
    """Run :func:`first_conflict` with its predicate as a :class:`View`, as ``search`` says.

    ``search.grid_tau`` > 0 is the period of a grid t0 + k tau on which the law is
    sampled (see the flat case).
    """
    if view.holds(t_lo):
        return t_lo
    if rel.straight or not t_hi > t_lo:
        return None  # ZEM is constant and t_go only decreases: no onset
    rd: cython.double = search.r_des * (1.0 - search.zem_margin)
    rd2: cython.double = rd * rd
    snap: cython.double = rel.snap
    # f2 = (|r|^2)' / 2: for two arcs its derivatives are bounded by the waves of |r|^2
    waves3: cython.double
    waves4: cython.double
    waves3, waves4 = rel.wave_bounds(3, 4)
    waves3, waves4 = 0.5 * waves3, 0.5 * waves4
    s_lo: cython.double[256]
    s_hi: cython.double[256]
    if not cython.compiled:  # C arrays when compiled, lists when not
        s_lo, s_hi = [0.0] * 256, [0.0] * 256
    s_lo[0], s_hi[0] = t_lo, t_hi
    top: cython.int = 1
    nodes: cython.long = 0
    lo: cython.double
    hi: cython.double
    m: cython.double
    hw: cython.double
    rmax: cython.double
    wmax: cython.double
    amax: cython.double
    jmax: cython.double
    wmin: cython.double
    f1: cython.double
    s1: cython.double
    f2: cython.double
    s2: cython.double
    falling1: cython.bint
    falling2: cython.bint
    found: cython.bint
    tc: cython.double
    while top:
        nodes += 1
        if nodes > _MAX_NODES:
            raise IsolationError(f"conflict search on [{t_lo!r}, {t_hi!r}] did not converge")
        top -= 1
        lo, hi = s_lo[top], s_hi[top]
        m = 0.5 * (lo + hi)
        hw = 0.5 * (hi - lo)
        k = rel.at(m)
        rmax, wmax, amax, jmax = rel.local(k, hw)
        if wmax < search.w_floor:
            continue
        wmin = max(hypot(k[2], k[3]) - amax * hw, rel.speed_floor)
        if (wmax <= search.w_floor * (1.0 + search.flat_w)
                and wmin >= search.w_floor * (1.0 - search.flat_w)):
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
        if abs(f1) + s1 <= search.flat_zem * rd2 * wmax * wmax:
            # ZEM equals the threshold to 1e-7 on the whole interval (a sliding pair, or
            # mirror-image turns that keep it constant): the boundary itself, where
            # ZEM < r_des holds only by the rounding of the law's own test. A law sampled
            # on a grid meets that rounding at its ticks: the first tick at which its
            # view holds is the onset. Without a grid there is none.
            if search.grid_tau > 0.0:
                found, tc = _first_tick(view, lo, hi, search.grid_t0, search.grid_tau)
                if found:
                    return tc
            continue
        if wmin > search.w_floor:  # |w| >= w_floor throughout
            found = False
            if f2 + s2 < 0.0 and falling1:
                # closing throughout, ZEM falls through r_des
                found, tc = _onset(_F1(rel, rd2), view, lo, hi, search.tol)
            elif f1 + s1 < 0.0 and falling2:
                # ZEM below r_des throughout, starts closing
                found, tc = _onset(_F2(rel), view, lo, hi, search.tol)
            if found:
                return tc
        if hw < 0.5 * search.tol:
            if view.holds(hi):
                return hi
            continue
        if top + 2 > _STACK:
            raise IsolationError(f"conflict search on [{t_lo!r}, {t_hi!r}] is too deep")
        s_lo[top], s_hi[top] = m, hi
        s_lo[top + 1], s_hi[top + 1] = lo, m
        top += 2
    return None


@cython.ccall
def tick_index(t0: cython.double, tau: cython.double, t: cython.double) -> cython.long:
    """Return the least k with t0 + k tau >= t, the tick computed in exactly that form.

    Every tick of a grid is computed as ``t0 + k * tau`` from its integer k, never as
    a neighbour tick plus or minus tau (which can round to another float), so a time
    found at a tick is recognised as that tick.

    A grid whose ticks the floats near t0 and t cannot tell apart (tau below about
    four units in the last place there, or more than :data:`TICKS_MAX` ticks from t0)
    raises ValueError: its k would not fit a C long, or the search below would step
    through ticks that round to one float. Both builds refuse alike (the parameter
    ranges keep every run far from this).

    >>> k = tick_index(0.0, 0.01, 83.71); (k, 0.0 + k * 0.01)
    (8371, 83.71000000000001)
    >>> tick_index(0.0, 1e-17, 1000.0)
    Traceback (most recent call last):
    ...
    ValueError: tick_index: ticks of 1e-17 s from 0.0 s are not distinct floats near 1000.0 s
    """
    ratio: cython.double = 0.0
    if tau > 0.0:
        ratio = (t - t0) / tau
    # written so that nan fails too
    if not (tau > 0.0 and -_TICKS_MAX <= ratio <= _TICKS_MAX
            and tau * _TICKS_MAX >= max(abs(t0), abs(t))):
        raise ValueError(f"tick_index: ticks of {tau!r} s from {t0!r} s are not distinct "
                         f"floats near {t!r} s")
    k: cython.long = cython.cast(cython.long, ceil(ratio))
    while t0 + k * tau < t:
        k += 1
    while t0 + (k - 1) * tau >= t:
        k -= 1
    return k


@cython.cfunc
def _first_tick(view: View, lo: cython.double, hi: cython.double, t0: cython.double,
                tau: cython.double) -> tuple[cython.bint, cython.double]:
    """Return (True, tick) for the first tick t0 + k tau in [lo, hi] at which ``view`` holds.

    (False, 0.0) if there is none.
    """
    k: cython.long = tick_index(t0, tau, lo)
    tick: cython.double = t0 + k * tau
    while tick <= hi:
        if view.holds(tick):
            return True, tick
        k += 1
        tick = t0 + k * tau
    return False, 0.0


@cython.ccall
def _range_f1(k: tuple[cython.double, cython.double, cython.double, cython.double,
                       cython.double, cython.double, cython.double, cython.double],
              rmax: cython.double, wmax: cython.double, amax: cython.double,
              jmax: cython.double, snap: cython.double, rd2: cython.double,
              hw: cython.double) -> tuple[cython.double, cython.double, cython.bint]:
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
    rx, ry, wx, wy, ax, ay, jx, jy = k  # C doubles, as k's items are
    # c = r x w: c' = r x a, c'' = w x a + r x j, c''' = 2 w x j + r x s;
    # (|w|^2)' = 2 w.a, (|w|^2)'' = 2 (|a|^2 + w.j), (|w|^2)''' = 2 (3 a.j + w.s)
    c: cython.double = rx * wy - ry * wx
    dc: cython.double = rx * ay - ry * ax
    f1: cython.double = c * c - rd2 * (wx * wx + wy * wy)
    df1: cython.double = 2.0 * c * dc - 2.0 * rd2 * (wx * ax + wy * ay)
    c_max: cython.double = rmax * wmax
    dc_max: cython.double = rmax * amax
    d2c_max: cython.double = wmax * amax + rmax * jmax
    m2: cython.double = (2.0 * dc_max * dc_max + 2.0 * c_max * d2c_max
                         + 2.0 * rd2 * (amax * amax + wmax * jmax))
    hw2: cython.double = hw * hw
    spread: cython.double = abs(df1) * hw + 0.5 * m2 * hw2
    if f1 - spread > 0.0:
        return f1, spread, False
    d2c: cython.double = wx * ay - wy * ax + rx * jy - ry * jx
    d2f1: cython.double = (2.0 * dc * dc + 2.0 * c * d2c
                           - 2.0 * rd2 * (ax * ax + ay * ay + wx * jx + wy * jy))
    m3: cython.double = (6.0 * dc_max * d2c_max + 2.0 * c_max * (2.0 * wmax * jmax + rmax * snap)
                         + 2.0 * rd2 * (3.0 * amax * jmax + wmax * snap))
    spread = min(spread, abs(df1) * hw + 0.5 * abs(d2f1) * hw2 + m3 * hw2 * hw / 6.0)
    falling: cython.bint = df1 + min(m2 * hw, abs(d2f1) * hw + 0.5 * m3 * hw2) < 0.0
    return f1, spread, falling


@cython.ccall
def _range_f2(k: tuple[cython.double, cython.double, cython.double, cython.double,
                       cython.double, cython.double, cython.double, cython.double],
              rmax: cython.double, wmax: cython.double, amax: cython.double,
              jmax: cython.double, snap: cython.double, waves3: cython.double,
              waves4: cython.double,
              hw: cython.double) -> tuple[cython.double, cython.double, cython.bint]:
    """Bounds of f2 = r.w on [m - hw, m + hw], as :func:`_range_f1` does for f1.

    ``waves3``/``waves4`` bound f2'' and f2''' (infinite unless both segments are arcs).
    """
    rx, ry, wx, wy, ax, ay, jx, jy = k  # C doubles, as k's items are
    # f2' = |w|^2 + r.a, f2'' = 3 w.a + r.j, f2''' = 3 |a|^2 + 4 w.j + r.s
    f2: cython.double = rx * wx + ry * wy
    df2: cython.double = wx * wx + wy * wy + rx * ax + ry * ay
    n2: cython.double = min(3.0 * wmax * amax + rmax * jmax, waves3)
    hw2: cython.double = hw * hw
    spread: cython.double = abs(df2) * hw + 0.5 * n2 * hw2
    if f2 - spread > 0.0:
        return f2, spread, False
    d2f2: cython.double = 3.0 * (wx * ax + wy * ay) + rx * jx + ry * jy
    n3: cython.double = min(3.0 * amax * amax + 4.0 * wmax * jmax + rmax * snap, waves4)
    spread = min(spread, abs(df2) * hw + 0.5 * abs(d2f2) * hw2 + n3 * hw2 * hw / 6.0)
    falling: cython.bint = df2 + min(n2 * hw, abs(d2f2) * hw + 0.5 * n3 * hw2) < 0.0
    return f2, spread, falling


@cython.cfunc
def _f1(rel: Relative, t: cython.double,
        rd2: cython.double) -> tuple[cython.double, cython.double]:
    """f1 = (r x w)^2 - rd2 |w|^2 and its derivative at t."""
    k = rel.at(t)
    rx: cython.double = k[0]
    ry: cython.double = k[1]
    wx: cython.double = k[2]
    wy: cython.double = k[3]
    ax: cython.double = k[4]
    ay: cython.double = k[5]
    c: cython.double = rx * wy - ry * wx
    dc: cython.double = rx * ay - ry * ax
    return c * c - rd2 * (wx * wx + wy * wy), 2.0 * c * dc - 2.0 * rd2 * (wx * ax + wy * ay)
