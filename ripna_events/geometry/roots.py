"""Generic guaranteed root isolation of a smooth function on an interval.

Units: seconds for times. For a smooth f on [a, b] with midpoint m and half-width w,

    |f(t) - f(m) - f'(m)(t - m)| <= M w^2 / 2,   M >= sup |f''| on [a, b],

so the interval holds no root when |f(m)| > |f'(m)| w + M w^2/2, and f is monotone on it
when |f'(m)| > M w. Intervals that are neither are halved. Monotone intervals with a sign
change are solved by safeguarded Newton. Intervals that shrink below ``tol`` seconds
without being resolved are tangencies: they are reported as a *touch* (a double root, or
a dip shorter than ``tol`` seconds), never silently lost (docs/design.md). The caller
supplies f, f' and the bound M; :mod:`.approach` and :mod:`.conflict` build them from the
segments' speeds, accelerations (v^2/R) and jerks (v^3/R^2).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

ENTRY = -1  # separation falls below the radius
EXIT = 1  # separation rises above the radius
TOUCH = 0  # separation reaches the radius without crossing it (within tolerance)


class Crossing(NamedTuple):
    """A time t (s) at which a separation function crosses its threshold, and the kind.

    ``kind`` is ENTRY (-1: from outside to inside), EXIT (+1) or TOUCH (0).
    """

    t: float
    kind: int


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
