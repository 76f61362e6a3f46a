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


class Event(NamedTuple):
    """One scheduled event: time (s), kind, aircraft ids (b = -1 for one aircraft),
    sequence number and the owner's version when it was predicted."""

    t: float
    kind: Kind
    a: int
    b: int
    seq: int
    version: int


class EventQueue:
    """A priority queue of :class:`Event` on a binary heap (``heapq``); compiled, a class
    with C fields and methods (``queue.pxd``).

    Keys are unique, so the order of pops is the total order of the keys, whatever the
    order of pushes. ``benchmarks/bench_queue.py`` measures it against a
    ``sortedcontainers.SortedList`` of the same events (docs/design.md).

    >>> q = EventQueue()
    >>> _ = q.push(2.0, Kind.DECISION, 1); _ = q.push(1.0, Kind.SPAWN, 0)
    >>> q.pop().kind is Kind.SPAWN, len(q)
    (True, 1)
    """

    __slots__ = ("_heap", "_seq")

    def __init__(self) -> None:
        self._heap: list[Event] = []
        self._seq = 0

    def push(self, t: float, kind: Kind, a: int, b: int = -1, version: int = 0) -> Event:
        """Schedule an event and return it."""
        self._seq += 1
        ev = tuple.__new__(Event, (t, kind, a, b, self._seq, version))  # Event(...), faster
        heapq.heappush(self._heap, ev)
        return ev

    def pop(self) -> Event:
        """Remove and return the earliest event."""
        return heapq.heappop(self._heap)

    def peek(self) -> Event | None:
        """The earliest event without removing it, or None when empty."""
        return self._heap[0] if self._heap else None

    def __len__(self) -> int:
        return len(self._heap)
