# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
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

This module is compiled (Cython in pure-Python mode) when the package is built with a C
compiler, and runs as plain Python otherwise: the ``cython`` annotations are C types for
the compiler and no-ops for the interpreter, and both give the same results bit for bit
(docs/design.md, "The compiled core"). Its C declarations are in ``roots.pxd``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import cython

__all__ = [
    "ENTRY", "EXIT", "MAX_NODES", "TOUCH", "Bound", "Crossing", "Fn", "IsolationError", "Smooth",
    "isolate_roots",
]

ENTRY = -1  # separation falls below the radius
EXIT = 1  # separation rises above the radius
TOUCH = 0  # separation reaches the radius without crossing it (within tolerance)


class Crossing(NamedTuple):
    """A time t (s) at which a separation function crosses its threshold, and the kind.

    ``kind`` is ENTRY (-1: from outside to inside), EXIT (+1) or TOUCH (0).
    """

    t: float
    kind: int
_NAN = math.nan
_STACK = cython.declare(cython.int, 256)  # intervals held at once (depth ~ log2(span / tol))


Fn = Callable[[float], tuple[float, float]]
Bound = Callable[[float, float], float]
_Flat = tuple[float, float]  # a run (start, end) in s on which f is flat at zero


@cython.cclass
class Smooth:
    """A smooth f as root isolation sees it.

    f and f' at t (:meth:`value`), and a bound on |f''| over [m - w, m + w]
    (:meth:`bound2`). The searches of this module subclass it; :func:`isolate_roots`
    wraps two plain functions in one.
    """

    def __init__(self) -> None:
        self.slope = 0.0  # f' at the last t given to value()

    @cython.ccall
    def value(self, t: cython.double) -> cython.double:
        """f(t); leaves f'(t) in :attr:`slope`."""
        raise NotImplementedError

    @cython.ccall
    def bound2(self, m: cython.double, w: cython.double) -> cython.double:
        """Return a bound on |f''| over [m - w, m + w]."""
        raise NotImplementedError


@cython.final
@cython.cclass
class _Functions(Smooth):
    """Two plain functions (fn, bound2) as a :class:`Smooth`."""

    fn: Fn
    bound: Bound

    def __init__(self, fn: Fn, bound2: Bound) -> None:
        self.fn = fn
        self.bound = bound2

    @cython.ccall
    def value(self, t: cython.double) -> cython.double:
        f: cython.double
        f, self.slope = self.fn(t)
        return f

    @cython.ccall
    def bound2(self, m: cython.double, w: cython.double) -> cython.double:
        return self.bound(m, w)


@cython.cfunc
def _newton_bracketed(fn: Smooth, lo: cython.double, hi: cython.double,
                      flo: cython.double, fhi: cython.double,
                      tol: cython.double) -> cython.double:
    """Root of fn in [lo, hi] where fn(lo) = flo and fn(hi) = fhi differ in sign."""
    # keep the invariant: sign(f(lo)) == sign(flo) and the root lies in (lo, hi]. Start
    # from the secant point. A Newton step that leaves the bracket means the root lies
    # within rounding or curvature of the end it overshot (typical: a root at an end,
    # f there zero to 1e-17): probe just inside that end, which either closes the
    # bracket to tol at once or moves the end; two such steps in a row bisect instead.
    t: cython.double = lo + flo / (flo - fhi) * (hi - lo) if flo != fhi else hi
    probed: cython.bint = False
    f: cython.double
    df: cython.double
    nxt: cython.double
    if not lo < t < hi:
        t, probed = _near_end(t, lo, hi, tol), True
    for _ in range(200):
        f = fn.value(t)
        df = fn.slope
        if f == 0.0:
            return t
        if (f > 0.0) == (flo > 0.0):
            lo = t
        else:
            hi = t
        if hi - lo <= tol * 0.5 + 4e-16 * abs(hi):
            break
        nxt = t - f / df if df != 0.0 else _NAN
        if abs(nxt - t) < 0.125 * tol and lo <= nxt <= hi:
            return nxt  # Newton has converged (to within an ulp, nxt may equal t)
        if lo < nxt < hi:
            t, probed = nxt, False
        elif probed or nxt != nxt:
            t, probed = 0.5 * (lo + hi), False
        else:
            t, probed = _near_end(nxt, lo, hi, tol), True
    return 0.5 * (lo + hi)


@cython.cfunc
@cython.inline
def _near_end(t: cython.double, lo: cython.double, hi: cython.double,
              tol: cython.double) -> cython.double:
    """Return a point a quarter tol inside the end of [lo, hi] that t lies beyond (or at)."""
    mid: cython.double = 0.5 * (lo + hi)
    return min(lo + 0.25 * tol, mid) if t <= lo else max(hi - 0.25 * tol, mid)


MAX_NODES = 200_000  # intervals a search may examine
_MAX_NODES = cython.declare(cython.long, MAX_NODES)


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
    return _isolate(_Functions(fn, bound2), a, b, tol, ftol, flats)


@cython.cfunc
def _isolate(fn: Smooth, a: cython.double, b: cython.double, tol: cython.double,
             ftol: cython.double, flats: list[_Flat] | None) -> list[Crossing]:
    """:func:`isolate_roots` of a :class:`Smooth`."""
    out: list[Crossing] = []
    if not b > a:
        return out
    # stack of (lo, hi, f(lo), f(hi)); pop the earliest first so output is time-ordered
    s_lo: cython.double[256]
    s_hi: cython.double[256]
    s_flo: cython.double[256]
    s_fhi: cython.double[256]
    if not cython.compiled:  # C arrays when compiled, lists when not
        s_lo, s_hi, s_flo, s_fhi = [0.0] * 256, [0.0] * 256, [0.0] * 256, [0.0] * 256
    top: cython.int = 0
    s_lo[0], s_hi[0], s_flo[0], s_fhi[0] = a, b, fn.value(a), fn.value(b)
    top = 1
    # (t, |f|) of a run of leaf tangencies
    touch: cython.bint = False
    touch_t: cython.double = 0.0
    touch_f: cython.double = 0.0
    # (lo, hi, f(lo), f(hi)) of a flat run
    flat: cython.bint = False
    flat_lo: cython.double = 0.0
    flat_hi: cython.double = 0.0
    flat_flo: cython.double = 0.0
    flat_fhi: cython.double = 0.0
    nodes: cython.long = 0
    lo: cython.double
    hi: cython.double
    flo: cython.double
    fhi: cython.double
    m: cython.double
    w: cython.double
    fm: cython.double
    dfm: cython.double
    big: cython.double
    spread: cython.double
    changes: cython.bint
    while top:
        nodes += 1
        if nodes > _MAX_NODES:
            raise IsolationError(f"root isolation on [{a!r}, {b!r}] did not converge")
        top -= 1
        lo, hi, flo, fhi = s_lo[top], s_hi[top], s_flo[top], s_fhi[top]
        m = 0.5 * (lo + hi)
        w = 0.5 * (hi - lo)
        fm = fn.value(m)
        dfm = fn.slope
        big = fn.bound2(m, w)
        spread = abs(dfm) * w + 0.5 * big * w * w
        changes = (flo > 0.0) != (fhi > 0.0)
        # no root in [lo, hi]; a sign change at its ends (rounding near zero) still counts
        if abs(fm) > spread and not changes:
            continue
        if abs(fm) + spread <= ftol:  # flat at zero: extend or start a run
            if flat and flat_hi == lo:
                flat_hi, flat_fhi = hi, fhi
            else:
                if flat:
                    out.append(_flat_report(flat_lo, flat_hi, flat_flo, flat_fhi, flats))
                flat = True
                flat_lo, flat_hi, flat_flo, flat_fhi = lo, hi, flo, fhi
            continue
        if abs(dfm) > big * w:  # monotone on [lo, hi]
            if changes:
                t = _newton_bracketed(fn, lo, hi, flo, fhi, tol)
                out.append(Crossing(t, 1 if fhi > 0.0 else -1))
            continue
        if w < 0.5 * tol:
            if changes:
                out.append(Crossing(m, 1 if fhi > 0.0 else -1))
            elif not touch or m - touch_t > 4.0 * tol:
                if touch:
                    out.append(Crossing(touch_t, TOUCH))
                touch, touch_t, touch_f = True, m, abs(fm)
            elif abs(fm) < touch_f:
                touch_t, touch_f = m, abs(fm)
            continue
        if top + 2 > _STACK:
            raise IsolationError(f"root isolation on [{a!r}, {b!r}] is too deep")
        s_lo[top], s_hi[top], s_flo[top], s_fhi[top] = m, hi, fm, fhi
        s_lo[top + 1], s_hi[top + 1], s_flo[top + 1], s_fhi[top + 1] = lo, m, flo, fm
        top += 2
    if touch:
        out.append(Crossing(touch_t, TOUCH))
    if flat:
        out.append(_flat_report(flat_lo, flat_hi, flat_flo, flat_fhi, flats))
    out.sort()
    return _merge_shallow(fn, out, ftol)


@cython.cfunc
def _merge_shallow(fn: Smooth, out: list[Crossing], ftol: cython.double) -> list[Crossing]:
    """Merge each pair of opposite crossings with |f| <= ftol between them into a TOUCH."""
    if ftol <= 0.0 or len(out) < 2:
        return out
    merged: list[Crossing] = []
    m: cython.double
    w: cython.double
    fm: cython.double
    dfm: cython.double
    for c in out:
        if merged and c.kind != TOUCH and merged[-1].kind == -c.kind:
            m, w = 0.5 * (merged[-1].t + c.t), 0.5 * (c.t - merged[-1].t)
            fm = fn.value(m)
            dfm = fn.slope
            if abs(fm) + abs(dfm) * w + 0.5 * fn.bound2(m, w) * w * w <= ftol:
                merged[-1] = Crossing(m, TOUCH)
                continue
        merged.append(c)
    return merged


@cython.cfunc
def _flat_report(lo: cython.double, hi: cython.double, flo: cython.double,
                 fhi: cython.double, flats: list[_Flat] | None) -> Crossing:
    """Return the one report of a run [lo, hi] on which f is flat at zero (noted in flats)."""
    if flats is not None:
        flats.append((lo, hi))
    m: cython.double = 0.5 * (lo + hi)
    if (flo > 0.0) != (fhi > 0.0):
        return Crossing(m, 1 if fhi > 0.0 else -1)
    return Crossing(m, TOUCH)
