"""The event queue's cost: binary heaps against a sorted list, on one stream of events.

Replays the pushes and pops of one recorded density-60 run (by default a 600 s window)
through the engine's own ``EventQueue`` (a heap in C arrays where the core is compiled),
through ``heapq`` on a list of event tuples (the queue as plain Python) and through
``sortedcontainers.SortedList`` (the queue the heap replaced), alternately, and prints
the microseconds per operation of each and their ratios. All three pop the same events
in the same order (checked).

Usage::

    python benchmarks/bench_queue.py
    python benchmarks/bench_queue.py --window 3000 --repeats 5

This is a script, not a test: timings depend on the machine.
"""

from __future__ import annotations

import argparse
import heapq
import statistics
import time
from collections.abc import Sequence
from dataclasses import replace

from sortedcontainers import SortedList

import ripna_events
from ripna_events.engines import queue as queue_module
from ripna_events.engines.event import EventEngine
from ripna_events.model.params import Params

Key = tuple[float, queue_module.Kind, int, int, int, int]  # an Event's fields
Op = tuple[int, Key | None]  # (1, event) a push, (0, None) a pop


def record(window: float, seed: int) -> list[Op]:
    """Return the queue operations of one run, in order."""
    ops: list[Op] = []
    pushed = 0

    class Recording(queue_module.EventQueue):
        def push(self, t, kind, a, b=-1, version=0):  # type: ignore[no-untyped-def]
            nonlocal pushed
            super().push(t, kind, a, b, version)
            pushed += 1  # the queue's own sequence number
            ops.append((1, (float(t), kind, a, b, pushed, version)))

        def pop(self):  # type: ignore[no-untyped-def]
            ops.append((0, None))
            return super().pop()

    EventEngine(replace(Params(), density=60, window=window), seed, queue=Recording()).run()
    return ops


def run_heap(ops: Sequence[Op]) -> list[queue_module.Event]:
    """Replay ``ops`` through ``heapq`` on a list of events; return the events popped."""
    heap: list[queue_module.Event] = []
    out = []
    event = queue_module.Event
    for push, ev in ops:
        if push:  # an Event built per push, as the queue does in plain Python
            assert ev is not None
            heapq.heappush(heap, tuple.__new__(event, ev))
        else:
            out.append(heapq.heappop(heap))
    return out


def run_queue(ops: Sequence[Op]) -> list[queue_module.Event]:
    """Replay ``ops`` through the engine's ``EventQueue``; return the events popped."""
    q = queue_module.EventQueue()
    out = []
    for push, ev in ops:
        if push:
            assert ev is not None
            q.push(ev[0], ev[1], ev[2], ev[3], ev[5])
        else:
            out.append(q.pop())
    return out


def run_sorted(ops: Sequence[Op]) -> list[Key]:
    """Replay ``ops`` through a ``SortedList`` of event keys; return the keys popped."""
    items: SortedList[Key] = SortedList()
    out = []
    for push, ev in ops:
        if push:
            assert ev is not None
            items.add(ev)
        else:
            out.append(items.pop(0))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Time the three queues on the operations of one run and print the results."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--window", type=float, default=600.0, help="measurement window (s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=5)
    ns = ap.parse_args(argv)
    ops = record(ns.window, ns.seed)
    if not run_queue(ops) == run_heap(ops) == run_sorted(ops):
        raise SystemExit("the queues popped different events")
    runs = (("EventQueue", run_queue), ("heapq", run_heap), ("SortedList", run_sorted))
    times: dict[str, list[float]] = {name: [] for name, _ in runs}
    for _ in range(ns.repeats):
        for name, fn in runs:
            t0 = time.perf_counter()
            fn(ops)
            times[name].append(time.perf_counter() - t0)
    print(f"{len(ops)} queue operations of a density-60 run (window {ns.window:g} s, "
          f"seed {ns.seed}), median of {ns.repeats} alternating repeats:")
    med = {k: statistics.median(v) for k, v in times.items()}
    for name, m in med.items():
        print(f"  {name:10s} {1e6 * m / len(ops):6.3f} us per operation")
    print(f"  SortedList / heapq = {med['SortedList'] / med['heapq']:.2f}, "
          f"heapq / EventQueue = {med['heapq'] / med['EventQueue']:.2f} "
          f"(EventQueue compiled: {ripna_events.compiled()['ripna_events.engines.queue']})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
