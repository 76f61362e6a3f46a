# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""The event queue: a binary heap with a total, deterministic order.

Events compare as tuples ``(t, kind, a, b, seq)``: time first, then the kind (a
:class:`Kind`, whose number is its priority at equal times), then the aircraft ids, then
a sequence number that makes every key unique. Stale predictions are not removed from
the queue (lazy deletion: finding them would cost more than skipping them); each carries
the version of the pair or aircraft it was predicted for, and the engine drops it on pop
when that version has moved on. Invariant: an event is live iff its version equals the
current version of its owner.
"""

from __future__ import annotations

import heapq
from enum import IntEnum
from typing import NamedTuple

import cython

if cython.compiled:
    from cython.cimports.libc.stdlib import free, realloc
    from cython.cimports.ripna_events.geometry.segments import record
else:
    from ..geometry.segments import record

__all__ = ["KINDS", "KIND_NAMES", "Event", "EventQueue", "Kind"]


class Kind(IntEnum):
    """The kinds of event. The value is the priority at equal times: lower goes first.

    Reordering or renumbering the members changes which of two simultaneous events is
    processed first, and with it the results of a run.
    """

    NEAR_OUT = 0
    NEAR_IN = 1
    SENSOR_OUT = 2
    SENSOR_IN = 3
    ARRIVAL = 4
    SPAWN = 5
    CONFLICT = 6
    DECISION = 7
    BROADPHASE = 8
    WINDOW_END = 9


KIND_NAMES = tuple(k.name.lower() for k in Kind)  # "near_out", ..., the event_counts keys
KINDS = tuple(Kind)  # the kinds by number


class Event(NamedTuple):
    """One scheduled event.

    Its time (s), kind, aircraft ids (b = -1 for one aircraft), sequence number and the
    owner's version when it was predicted.
    """

    t: float
    kind: Kind
    a: int
    b: int
    seq: int
    version: int


class EventQueue:
    """A priority queue of :class:`Event` on a binary heap.

    Keys are unique, so the order of pops is the total order of the keys, whatever the
    order of pushes. Compiled, the heap is held in C arrays, one per field of the key
    (``queue.pxd``), and compared field by field; as plain Python it is a ``heapq`` list
    of Events. The order is the same, so are the pops. Times are kept as floats.
    ``benchmarks/bench_queue.py`` measures both, and a ``sortedcontainers.SortedList``,
    on one recorded event stream (docs/design.md).

    >>> q = EventQueue()
    >>> q.push(2.0, Kind.DECISION, 1); q.push(1.0, Kind.SPAWN, 0)
    >>> q.pop().kind is Kind.SPAWN, len(q)
    (True, 1)
    """

    __slots__ = ("_heap", "_seq", "_n", "_cap", "_t", "_kind", "_a", "_b", "_sq", "_ver")
    # compiled only (C arrays, queue.pxd): entry i is (_t[i], _kind[i], ..., _ver[i])
    _n: cython.Py_ssize_t
    _cap: cython.Py_ssize_t
    _t: cython.p_double
    _kind: cython.p_long
    _a: cython.p_long
    _b: cython.p_long
    _sq: cython.p_long
    _ver: cython.p_long

    def __init__(self) -> None:
        self._heap: list[Event] = []  # plain Python only
        self._seq = 0
        if cython.compiled:
            self._n = 0
            self._cap = 0

    def __dealloc__(self) -> None:  # compiled only: a plain class never calls it
        if cython.compiled:
            free(self._t)
            free(self._kind)
            free(self._a)
            free(self._b)
            free(self._sq)
            free(self._ver)

    def push(self, t: float, kind: Kind, a: cython.long, b: cython.long = -1,
             version: cython.long = 0) -> None:
        """Schedule an event at time t (s) of ``kind`` for aircraft a (and b)."""
        self._seq += 1
        if not cython.compiled:
            heapq.heappush(self._heap, record(
                Event, (float(t), kind, a, b, self._seq, version)))  # Event(...), faster
            return
        if self._n == self._cap:
            self._grow()
        i: cython.Py_ssize_t = self._n
        self._n += 1
        k: cython.long = kind
        while i > 0:  # sift the hole up to where the new key belongs
            up: cython.Py_ssize_t = (i - 1) >> 1
            if not self._less(t, k, a, b, self._seq, up):
                break
            self._move(up, i)
            i = up
        self._set(i, t, k, a, b, self._seq, version)

    def pop(self) -> Event:
        """Remove and return the earliest event."""
        if not cython.compiled:
            return heapq.heappop(self._heap)
        if self._n == 0:
            raise IndexError("pop from an empty EventQueue")
        ev = self._event(0)
        self._remove_root()
        return ev

    def pop_fields(self) -> tuple[float, int, int, int, int, int]:
        """Remove the earliest event and return its fields (t, kind, a, b, seq, version).

        What :meth:`pop` returns, with the kind as its number; compiled, a C tuple,
        which the engine reads without building an :class:`Event`.
        """
        if not cython.compiled:
            e = heapq.heappop(self._heap)
            return e.t, int(e.kind), e.a, e.b, e.seq, e.version
        if self._n == 0:
            raise IndexError("pop from an empty EventQueue")
        out: tuple[cython.double, cython.long, cython.long, cython.long, cython.long,
                   cython.long] = (self._t[0], self._kind[0], self._a[0], self._b[0],
                                   self._sq[0], self._ver[0])
        self._remove_root()
        return out

    def peek(self) -> Event | None:
        """Return the earliest event without removing it, or None when empty."""
        if not cython.compiled:
            return self._heap[0] if self._heap else None
        return self._event(0) if self._n else None

    def __len__(self) -> int:
        if not cython.compiled:
            return len(self._heap)
        return self._n

    # ---- the compiled heap
    def _remove_root(self) -> cython.void:
        """Drop entry 0: the last entry goes where the hole left at the root sinks to."""
        self._n -= 1
        n: cython.Py_ssize_t = self._n
        if n == 0:
            return
        tt: cython.double = self._t[n]
        k: cython.long = self._kind[n]
        a: cython.long = self._a[n]
        b: cython.long = self._b[n]
        sq: cython.long = self._sq[n]
        ver: cython.long = self._ver[n]
        i: cython.Py_ssize_t = 0
        while True:
            c: cython.Py_ssize_t = 2 * i + 1
            if c >= n:
                break
            if c + 1 < n and self._earlier(c + 1, c):
                c += 1
            if self._less(tt, k, a, b, sq, c):
                break
            self._move(c, i)
            i = c
        self._set(i, tt, k, a, b, sq, ver)

    def _grow(self) -> cython.void:
        cap: cython.Py_ssize_t = max(64, 2 * self._cap)
        # an array that grew stays grown if a later one cannot (a larger block is harmless)
        self._t = cython.cast(cython.p_double,
                              _grown(self._t, cap * cython.sizeof(cython.double)))
        longs: cython.size_t = cap * cython.sizeof(cython.long)
        self._kind = cython.cast(cython.p_long, _grown(self._kind, longs))
        self._a = cython.cast(cython.p_long, _grown(self._a, longs))
        self._b = cython.cast(cython.p_long, _grown(self._b, longs))
        self._sq = cython.cast(cython.p_long, _grown(self._sq, longs))
        self._ver = cython.cast(cython.p_long, _grown(self._ver, longs))
        self._cap = cap

    def _less(self, t: cython.double, kind: cython.long, a: cython.long, b: cython.long,
              sq: cython.long, j: cython.Py_ssize_t) -> cython.bint:
        """Whether the key (t, kind, a, b, sq) comes before entry j's."""
        if t != self._t[j]:
            return t < self._t[j]
        if kind != self._kind[j]:
            return kind < self._kind[j]
        if a != self._a[j]:
            return a < self._a[j]
        if b != self._b[j]:
            return b < self._b[j]
        return sq < self._sq[j]

    def _earlier(self, i: cython.Py_ssize_t, j: cython.Py_ssize_t) -> cython.bint:
        return self._less(self._t[i], self._kind[i], self._a[i], self._b[i], self._sq[i], j)

    def _move(self, src: cython.Py_ssize_t, dst: cython.Py_ssize_t) -> cython.void:
        self._t[dst], self._kind[dst] = self._t[src], self._kind[src]
        self._a[dst], self._b[dst] = self._a[src], self._b[src]
        self._sq[dst], self._ver[dst] = self._sq[src], self._ver[src]

    def _set(self, i: cython.Py_ssize_t, t: cython.double, kind: cython.long, a: cython.long,
             b: cython.long, sq: cython.long, ver: cython.long) -> cython.void:
        self._t[i], self._kind[i], self._a[i] = t, kind, a
        self._b[i], self._sq[i], self._ver[i] = b, sq, ver

    def _event(self, i: cython.Py_ssize_t) -> Event:
        return record(Event, (self._t[i], KINDS[self._kind[i]], self._a[i], self._b[i],
                              self._sq[i], self._ver[i]))


@cython.cfunc
def _grown(block: cython.p_void, size: cython.size_t) -> cython.p_void:
    """Return ``block`` reallocated to ``size`` bytes (compiled only).

    On MemoryError ``block`` is left as it was.
    """
    grown: cython.p_void = realloc(block, size)
    if not grown:
        raise MemoryError("the event queue cannot grow")
    return grown
