"""Exact near-miss incidents of recorded trajectories, and what sampling made of them.

A recorded run (``record=True``) keeps every aircraft's chain of exact segments
``(segment, t_start, t_end)``. :func:`exact_incidents` finds the maximal intervals in which
a pair's separation is below ``params.near_miss`` on those chains, exactly (closed form
on lines, guaranteed root isolation on arcs: :func:`ripna_events.geometry.approach.crossings`),
whatever engine flew them. :func:`compare_incidents` then tells how a sampled incident
list (the time-stepped engine's) relates to the exact one of the same trajectories.

Far pairs are skipped cheaply: every aircraft's position is evaluated at the midpoints of
a coarse grid of ``coarse`` seconds, and a grid cell can hold a separation below
near_miss only if the midpoint separation is below near_miss + (V_a + V_b) coarse / 2.
Only those cells are walked piece by piece, each piece pair again screened by the same
bound before it is solved. Units: miles, seconds.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Mapping, Sequence
from typing import NamedTuple

import numpy as np

from ..geometry.approach import crossings, min_separation
from ..geometry.roots import ENTRY, EXIT
from ..geometry.segments import Point, Segment
from ..model.metrics import Incident
from ..model.params import Params

__all__ = ["END_TOL", "REPAIR_TOL", "Chain", "Matching", "compare_incidents", "exact_incidents"]

Chain = Sequence[tuple[Segment, float, float]]

REPAIR_TOL = 1e-6  # mi: a state further off than this from the separation is corrected
END_TOL = 1e-9  # s: a pair that lasts to within this of the window end is censored


class _Track:
    """One aircraft's chain with its piece start times and coarse-grid positions."""

    __slots__ = ("chain", "starts", "t0", "t1", "v", "k0", "xs", "ys")

    def __init__(self, chain: Chain, coarse: float):
        self.chain = chain
        self.starts = [c[1] for c in chain]
        self.t0, self.t1 = chain[0][1], chain[-1][2]
        self.v = max(c[0].v for c in chain)
        self.k0 = math.floor(self.t0 / coarse)
        k1 = math.floor(self.t1 / coarse)
        xs, ys = [], []
        for k in range(self.k0, k1 + 1):
            p = self.position((k + 0.5) * coarse)  # extrapolated past the ends: still V-Lipschitz
            xs.append(p.x)
            ys.append(p.y)
        self.xs, self.ys = np.array(xs), np.array(ys)

    def piece(self, t: float) -> int:
        """Index of the piece flown at t (the later one at a junction)."""
        return max(0, min(len(self.chain) - 1, bisect.bisect_right(self.starts, t) - 1))

    def position(self, t: float) -> Point:
        """Position (mi) at t on the piece flown then (extrapolated beyond the chain)."""
        return self.chain[self.piece(t)][0].position(t)


def exact_incidents(chains: Mapping[int, Chain], params: Params, window_start: float,
                    window_end: float, coarse: float = 10.0) -> list[Incident]:
    """Return the exact near-miss incidents of recorded chains that overlap the window.

    ``chains`` maps aircraft ids to contiguous chains of (segment, t_start, t_end) as a
    recorded RunResult holds them (times in s). An incident of the pair (a < b) starts
    where its separation falls below ``params.near_miss`` (or when the later of the two
    spawns, then ``spawn_born``), ends where it rises again or when one of the pair's
    chains ends; it is ``censored`` when both chains last to ``window_end``. Its minimum
    separation is exact. Incidents are returned in (start, a, b) order, with the same
    fields as the engines record, counted as :func:`ripna_events.model.metrics.summarize` counts.

    >>> from ripna_events.geometry import Line
    >>> a = ((Line(0.0, -10.0, 0.0, 0.0, 1.0), 0.0, 20.0),)
    >>> b = ((Line(0.0, 10.0, 0.0, math.pi, 1.0), 0.0, 20.0),)
    >>> [(i.start, i.end) for i in exact_incidents({0: a, 1: b}, Params(), 0.0, 20.0)]
    [(7.5, 12.5)]
    """
    tracks = {i: _Track(c, coarse) for i, c in chains.items() if c}
    ids = sorted(tracks)
    out: list[Incident] = []
    for n, a in enumerate(ids):
        ta = tracks[a]
        for b in ids[n + 1:]:
            tb = tracks[b]
            lo, hi = max(ta.t0, tb.t0), min(ta.t1, tb.t1)
            if hi < lo:
                continue
            out.extend(_pair_incidents(a, b, ta, tb, lo, hi, params, window_end, coarse))
    out = [i for i in out if i.start < window_end and i.end > window_start]
    return sorted(out, key=lambda i: (i.start, i.a, i.b))


def _pair_incidents(a: int, b: int, ta: _Track, tb: _Track, lo: float, hi: float,
                    params: Params, window_end: float, coarse: float) -> list[Incident]:
    near = params.near_miss
    lip = ta.v + tb.v
    k_lo, k_hi = math.floor(lo / coarse), math.floor(hi / coarse)
    sa = slice(k_lo - ta.k0, k_hi - ta.k0 + 1)
    sb = slice(k_lo - tb.k0, k_hi - tb.k0 + 1)
    d = np.hypot(tb.xs[sb] - ta.xs[sa], tb.ys[sb] - ta.ys[sa])
    cells = np.flatnonzero(d - lip * 0.5 * coarse < near + REPAIR_TOL)
    if cells.size == 0:
        return []
    # runs of consecutive candidate cells, clipped to the pair's common life
    runs: list[tuple[float, float]] = []
    for c in cells.tolist():
        s = max(lo, (k_lo + c) * coarse)
        e = min(hi, (k_lo + c + 1) * coarse)
        if runs and s <= runs[-1][1]:
            runs[-1] = (runs[-1][0], e)
        else:
            runs.append((s, e))
    state = _State(a, b, params.root_tol)
    for s, e in runs:
        _walk(state, ta, tb, s, e, near, lip, lo)
    if state.open:
        censored = hi >= window_end - END_TOL
        state.close(hi, censored)
    return state.incidents


class _State:
    __slots__ = ("a", "b", "tol", "open", "start", "dmin", "tmin", "spawn_born", "incidents")

    def __init__(self, a: int, b: int, tol: float):
        self.a, self.b, self.tol = a, b, tol
        self.open = False
        self.start = self.dmin = self.tmin = 0.0
        self.spawn_born = False
        self.incidents: list[Incident] = []

    def begin(self, t: float, d: float, spawn_born: bool) -> None:
        self.open, self.start, self.dmin, self.tmin = True, t, d, t
        self.spawn_born = spawn_born

    def close(self, t: float, censored: bool) -> None:
        self.open = False
        self.incidents.append(Incident(self.a, self.b, self.start, t, self.dmin, self.tmin,
                                       self.spawn_born, censored))

    def fold(self, sa: Segment, sb: Segment, lo: float, hi: float) -> None:
        if hi > lo:
            ap = min_separation(sa, sb, lo, hi, self.tol)
            if ap.distance < self.dmin:
                self.dmin, self.tmin = ap.distance, ap.t


def _walk(st: _State, ta: _Track, tb: _Track, s: float, e: float, near: float, lip: float,
          birth: float) -> None:
    """Follow the pair over [s, e] piece by piece, opening and closing incidents."""
    ia, ib = ta.piece(s), tb.piece(s)
    t = s
    while True:
        sa, sb = ta.chain[ia][0], tb.chain[ib][0]
        nxt = min(e, ta.chain[ia][2], tb.chain[ib][2])
        pa, pb = sa.position(t), sb.position(t)
        d = math.hypot(pb.x - pa.x, pb.y - pa.y)
        # the state must agree with the separation at every piece start (a crossing that
        # rounding put on the other side of a junction is caught here)
        if st.open and d > near + REPAIR_TOL:
            st.close(t, False)
        elif not st.open and (d < near - REPAIR_TOL or (t == birth and d < near)):
            st.begin(t, d, spawn_born=(t == birth))
        mid = 0.5 * (t + nxt)
        pm, qm = sa.position(mid), sb.position(mid)
        if nxt > t and (math.hypot(qm.x - pm.x, qm.y - pm.y) - lip * (nxt - t) * 0.5
                        < near + REPAIR_TOL):
            last = t
            for c in crossings(sa, sb, near, t, nxt, st.tol):
                if c.kind == ENTRY and not st.open:
                    st.begin(c.t, near, spawn_born=False)
                    last = c.t
                elif c.kind == EXIT and st.open:
                    st.fold(sa, sb, max(last, st.start), c.t)
                    st.close(c.t, False)
                    last = c.t
            if st.open:
                st.fold(sa, sb, max(last, st.start), nxt)
        if nxt >= e:
            return
        t = nxt
        if ta.chain[ia][2] <= t and ia + 1 < len(ta.chain):
            ia += 1
        if tb.chain[ib][2] <= t and ib + 1 < len(tb.chain):
            ib += 1


class Matching(NamedTuple):
    """How sampled incidents cover exact ones (both lists of one run).

    exact / sampled: incidents compared; missed: exact incidents that no sampled incident
    of the pair overlaps in time; split: exact incidents overlapped by two or more sampled
    ones; merged: sampled incidents that overlap two or more exact ones; spurious: sampled
    incidents that overlap no exact one.
    """

    exact: int
    sampled: int
    missed: int
    split: int
    merged: int
    spurious: int


def compare_incidents(sampled: Sequence[Incident], exact: Sequence[Incident],
                      window_start: float = -math.inf,
                      window_end: float = math.inf) -> Matching:
    """Match sampled to exact incidents pair by pair by overlap of their [start, end].

    Only incidents overlapping the window count (as in the metrics). Sampling the same
    trajectories can miss an incident (no sample inside it) or merge several (no sample
    above near_miss between them) but cannot split one — every sample inside an exact
    incident is below — so ``split`` is 0 unless the two lists come from different
    trajectories.

    >>> e = [Incident(0, 1, 10.0, 12.0, 4.0, 11.0, False, False)]
    >>> compare_incidents([], e)
    Matching(exact=1, sampled=0, missed=1, split=0, merged=0, spurious=0)
    """
    def inside(i: Incident) -> bool:
        return i.start < window_end and i.end > window_start

    by_pair: dict[tuple[int, int], list[Incident]] = {}
    for i in sampled:
        by_pair.setdefault((i.a, i.b), []).append(i)
    ex = [i for i in exact if inside(i)]
    hits = [0] * len(ex)
    covered: dict[int, int] = {}
    for n, e in enumerate(ex):
        for s in by_pair.get((e.a, e.b), ()):
            if s.start <= e.end and e.start <= s.end:
                hits[n] += 1
                covered[id(s)] = covered.get(id(s), 0) + 1
    counted = [s for s in sampled if inside(s)]
    return Matching(
        exact=len(ex), sampled=len(counted),
        missed=sum(1 for h in hits if h == 0), split=sum(1 for h in hits if h > 1),
        merged=sum(1 for s in counted if covered.get(id(s), 0) > 1),
        spurious=sum(1 for s in counted if covered.get(id(s), 0) == 0))
