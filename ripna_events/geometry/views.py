# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""A pair's conflict predicate in time, and how the onset search runs.

A :class:`View` says whether a pair is in conflict at a time t (s): the law's own view
from the two poses (:class:`LawView`, bit for bit the law's :func:`.zem.in_conflict` of
its :func:`.zem.relative_state`), the predicate on a :class:`.relative.Relative`, or a
plain function. :class:`Search` holds the predicate's thresholds (mi, mi/s), the
search's tolerance (s) and the grid a law is sampled on. The search itself, which
decides by a view, is :func:`.conflict.first_conflict`.
"""

from __future__ import annotations

from collections.abc import Callable

import cython

from .segments import Segment
from .zem import FLAT_W, FLAT_ZEM, W_FLOOR, ZEM_MARGIN

if cython.compiled:
    from cython.cimports.ripna_events.geometry.relative import Relative
    from cython.cimports.ripna_events.geometry.segments import Track
    from cython.cimports.ripna_events.geometry.zem import in_conflict, relative_state
else:
    from .relative import Relative
    from .segments import Track
    from .zem import in_conflict, relative_state

__all__ = ["LawView", "Search", "View"]


class View:
    """A conflict predicate of a pair in time (:meth:`holds`).

    The onset search :func:`first_conflict` decides by it. Subclass it, or pass a plain
    function.
    """

    def holds(self, t: cython.double) -> cython.bint:
        """Whether the pair is in conflict at t."""
        raise NotImplementedError


class _FunctionView(View):
    """A plain function t -> bool as a :class:`View`."""

    fn: Callable[[float], bool]

    def __init__(self, fn: Callable[[float], bool]) -> None:
        self.fn = fn

    @cython.ccall
    def holds(self, t: cython.double) -> cython.bint:
        return bool(self.fn(t))


class _RelativeView(View):
    """:func:`in_conflict` on the relative state of the search's own :class:`Relative`."""

    rel: Relative
    r_des: float
    w_floor: float
    zem_margin: float

    def __init__(self, rel: Relative, r_des: float, w_floor: float,
                 zem_margin: float) -> None:
        self.rel = rel
        self.r_des, self.w_floor, self.zem_margin = r_des, w_floor, zem_margin

    @cython.ccall
    def holds(self, t: cython.double) -> cython.bint:
        k = self.rel.at(t)
        return in_conflict(k[0], k[1], k[2], k[3], self.r_des, self.w_floor,
                           self.zem_margin)


class Search:
    """How a conflict-onset search runs: the law's thresholds, its tolerance, its grid.

    ``r_des`` (mi), ``w_floor`` (mi/s) and ``zem_margin`` are the conflict predicate's
    (:func:`~ripna_events.geometry.zem.in_conflict`); ``tol`` (s) the search's time
    tolerance; ``flat_zem``, ``flat_w`` the relative widths of the sliding boundaries;
    ``grid_tau`` > 0 the period of a grid ``grid_t0 + k grid_tau`` (s) on which the law
    is sampled, 0 for none. A value, built once per run; compiled, read-only.

    >>> Search(3.0).r_des, Search(3.0).grid_tau
    (3.0, 0.0)
    """

    __slots__ = ("flat_w", "flat_zem", "grid_t0", "grid_tau", "r_des", "tol", "w_floor",
                 "zem_margin")

    def __init__(self, r_des: float, tol: float = 1e-9, zem_margin: float = ZEM_MARGIN,
                 w_floor: float = W_FLOOR, flat_zem: float = FLAT_ZEM, flat_w: float = FLAT_W,
                 grid_t0: float = 0.0, grid_tau: float = 0.0) -> None:
        self.r_des, self.tol, self.zem_margin, self.w_floor = r_des, tol, zem_margin, w_floor
        self.flat_zem, self.flat_w = flat_zem, flat_w
        self.grid_t0, self.grid_tau = grid_t0, grid_tau


class LawView(View):
    """A pair's conflict predicate as a law computes it from the two poses.

    The :func:`in_conflict` of the :func:`relative_state` of segments ``sa`` and ``sb``
    (speeds ``va``, ``vb``) at t, bit for bit.
    """

    ta: Track
    tb: Track
    va: float
    vb: float
    r_des: float
    w_floor: float
    zem_margin: float

    def __init__(self, sa: Segment, sb: Segment, va: float, vb: float, r_des: float,
                 w_floor: float, zem_margin: float) -> None:
        _set_view(self, Track(sa), Track(sb), va, vb, r_des, w_floor, zem_margin)

    def holds(self, t: cython.double) -> cython.bint:
        """Tell whether the law sees the pair in conflict at t (s)."""
        a = self.ta.pose(t)
        b = self.tb.pose(t)
        k = relative_state(a[0], a[1], a[2], self.va, b[0], b[1], b[2], self.vb)
        return in_conflict(k[0], k[1], k[2], k[3], self.r_des, self.w_floor,
                           self.zem_margin)


@cython.cfunc
def law_view(ta: Track, tb: Track, va: cython.double, vb: cython.double,
             search: Search) -> LawView:
    """Return the :class:`LawView` of two segments from their :class:`Track` s.

    The predicate's thresholds are the search's. A caller that keeps one :class:`Track`
    per segment builds each only once.
    """
    view: LawView = LawView.__new__(LawView)
    _set_view(view, ta, tb, va, vb, search.r_des, search.w_floor, search.zem_margin)
    return view


@cython.cfunc
def _set_view(view: LawView, ta: Track, tb: Track, va: cython.double, vb: cython.double,
              r_des: cython.double, w_floor: cython.double,
              zem_margin: cython.double) -> cython.void:
    view.ta, view.tb = ta, tb
    view.va, view.vb = va, vb
    view.r_des, view.w_floor, view.zem_margin = r_des, w_floor, zem_margin
