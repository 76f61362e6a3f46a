"""The onset of a conflict (ZEM < R_des with t_go > 0) while at least one aircraft turns.

Units: miles and seconds. The predicate itself is closed form (:func:`.zem.in_conflict`);
here the first time it holds on a pair of segments is searched by guaranteed bounds on
f1 = (r x w)^2 - R_des^2 |w|^2 and f2 = r.w, with the root isolation tools of
:mod:`.roots`.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .relative import Relative
from .roots import MAX_NODES, Fn, IsolationError, _newton_bracketed
from .segments import Segment
from .zem import FLAT_W, FLAT_ZEM, W_FLOOR, ZEM_MARGIN, in_conflict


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
