"""The event queue's cost: a binary heap against a sorted list, on one stream of events.

Replays the pushes and pops of one recorded density-60 run (by default a 600 s window)
through ``heapq`` (the engine's queue) and through ``sortedcontainers.SortedList`` (the
queue it replaced), alternately, and prints the microseconds per operation of each and
their ratio. Both pop the same events in the same order (checked).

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

from ripna_events.engines import queue as queue_module
from ripna_events.engines.event import EventEngine
from ripna_events.params import Params

Op = tuple[int, tuple | None]  # (1, event) a push, (0, None) a pop


def record(window: float, seed: int) -> list[Op]:
    """The queue operations of one run, in order."""
    ops: list[Op] = []

    class Recording(queue_module.EventQueue):
        def push(self, *args, **kwargs):  # type: ignore[no-untyped-def]
            ev = super().push(*args, **kwargs)
            ops.append((1, tuple(ev)))
            return ev

        def pop(self):  # type: ignore[no-untyped-def]
            ops.append((0, None))
            return super().pop()

    engine = EventEngine(replace(Params(), window=window), seed)
    engine.q = Recording()
    engine.run()
    return ops


def run_heap(ops: Sequence[Op]) -> list[tuple]:
    heap: list[tuple] = []
    out = []
    for push, ev in ops:
        if push:
            heapq.heappush(heap, ev)
        else:
            out.append(heapq.heappop(heap))
    return out


def run_sorted(ops: Sequence[Op]) -> list[tuple]:
    items = SortedList()
    out = []
    for push, ev in ops:
        if push:
            items.add(ev)
        else:
            out.append(items.pop(0))
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--window", type=float, default=600.0, help="measurement window (s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=5)
    ns = ap.parse_args(argv)
    ops = record(ns.window, ns.seed)
    if run_heap(ops) != run_sorted(ops):
        raise SystemExit("the two queues popped different events")
    times: dict[str, list[float]] = {"heapq": [], "SortedList": []}
    for _ in range(ns.repeats):
        for name, fn in (("heapq", run_heap), ("SortedList", run_sorted)):
            t0 = time.perf_counter()
            fn(ops)
            times[name].append(time.perf_counter() - t0)
    print(f"{len(ops)} queue operations of a density-60 run (window {ns.window:g} s, "
          f"seed {ns.seed}), median of {ns.repeats} alternating repeats:")
    med = {k: statistics.median(v) for k, v in times.items()}
    for name, m in med.items():
        print(f"  {name:10s} {1e6 * m / len(ops):6.3f} us per operation")
    print(f"  SortedList / heapq = {med['SortedList'] / med['heapq']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
