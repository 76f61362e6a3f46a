# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""The event queue: a heap with a total, deterministic order.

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


class _PlainEntry:
    """The fields of the compiled heap's entry, a C struct that queue.pxd declares."""

    t: float
    kind: int
    a: int
    b: int
    sq: int
    ver: int


if not cython.compiled:
    Entry = _PlainEntry  # compiled, Entry is the C struct itself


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
    """A priority queue of :class:`Event` on a heap.

    Keys are unique, so the order of pops is the total order of the keys, whatever the
    order of pushes and whatever the heap's shape. Compiled, it is a 4-ary heap in one C
    array of ``Entry`` structs (``queue.pxd``), whose keys are compared field by
    field: a sift touches half the levels of a binary heap, and each entry's fields lie
    together; as plain Python it is a binary ``heapq`` list of Events. The order is the
    same, so are the pops. Times are kept as floats.
    ``benchmarks/bench_queue.py`` measures both, and a ``sortedcontainers.SortedList``,
    on one recorded event stream (docs/design.md).

    >>> q = EventQueue()
    >>> q.push(2.0, Kind.DECISION, 1); q.push(1.0, Kind.SPAWN, 0)
    >>> q.pop().kind is Kind.SPAWN, len(q)
    (True, 1)
    """

    __slots__ = ("_heap", "_seq", "_n", "_cap", "_e")
    # compiled only (a C array of Entry structs, queue.pxd): entry i is _e[i]
    _n: cython.Py_ssize_t
    _cap: cython.Py_ssize_t
    _e: cython.pointer[Entry]

    def __init__(self) -> None:
        self._heap: list[Event] = []  # plain Python only
        self._seq = 0
        if cython.compiled:
            self._n = 0
            self._cap = 0

    def __dealloc__(self) -> None:  # compiled only: a plain class never calls it
        if cython.compiled:
            free(self._e)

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
        new = cython.declare(Entry)
        new.t, new.kind, new.a, new.b, new.sq, new.ver = t, kind, a, b, self._seq, version
        e = self._e
        i: cython.Py_ssize_t = self._n
        self._n += 1
        while i > 0:  # sift the hole up to where the new key belongs
            up: cython.Py_ssize_t = (i - 1) >> 2
            if not _before(cython.address(new), e + up):
                break
            e[i] = e[up]
            i = up
        e[i] = new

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
        root = self._e[0]
        out: tuple[cython.double, cython.long, cython.long, cython.long, cython.long,
                   cython.long] = (root.t, root.kind, root.a, root.b, root.sq, root.ver)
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
        e = self._e
        last = cython.declare(Entry, e[n])
        i: cython.Py_ssize_t = 0
        while True:
            first: cython.Py_ssize_t = 4 * i + 1
            if first >= n:
                break
            c: cython.Py_ssize_t = first  # the earliest of the (up to four) children
            for j in range(first + 1, min(first + 4, n)):
                if _before(e + j, e + c):
                    c = j
            if _before(cython.address(last), e + c):
                break
            e[i] = e[c]
            i = c
        e[i] = last

    def _grow(self) -> cython.void:
        cap: cython.Py_ssize_t = max(64, 2 * self._cap)
        self._e = cython.cast(cython.pointer[Entry],
                              _grown(self._e, cap * cython.sizeof(Entry)))
        self._cap = cap

    def _event(self, i: cython.Py_ssize_t) -> Event:
        x = self._e[i]
        return record(Event, (x.t, KINDS[x.kind], x.a, x.b, x.sq, x.ver))


@cython.cfunc
@cython.inline
@cython.exceptval(check=False)
def _before(x: cython.pointer[Entry], y: cython.pointer[Entry]) -> cython.bint:
    """Whether entry x's key (t, kind, a, b, sq) comes before entry y's (compiled only)."""
    u, v = x[0], y[0]
    if u.t != v.t:
        return u.t < v.t
    if u.kind != v.kind:
        return u.kind < v.kind
    if u.a != v.a:
        return u.a < v.a
    if u.b != v.b:
        return u.b < v.b
    return u.sq < v.sq


@cython.cfunc
def _grown(block: cython.p_void, size: cython.size_t) -> cython.p_void:
    """Return ``block`` reallocated to ``size`` bytes (compiled only).

    On MemoryError ``block`` is left as it was.
    """
    grown: cython.p_void = realloc(block, size)
    if not grown:
        raise MemoryError("the event queue cannot grow")
    return grown
