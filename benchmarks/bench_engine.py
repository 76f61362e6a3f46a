"""Cost of the event-driven engine as the number of aircraft grows.

Densities 20, 40 and 60 fly the paper's random-flights geometry (outer/inner circles of
120/100 mi). Larger fleets (500 and 2,000 aircraft by default) keep the same number of
aircraft per square mile: both radii are scaled by s = sqrt(N/60), and the ramp-up
spawn interval by 1/s, so that the ramp lasts the same fraction of a flight as at
N = 60 (with the paper's 5 s a fleet of 2,000 never fills up: flights end faster than
new ones start, and the measurement window never opens).

For each N the script prints the CPU seconds of a whole run (ramp-up and window), the
CPU seconds of the window alone per simulated second, the events processed per CPU
second, and the ratio of the window cost per simulated second to the one at N = 60.
Linear scaling would give N/60 (33x at 2,000 aircraft); the goals are a density-60 run
under 5 CPU seconds and at most 60x the N = 60 cost at 2,000 aircraft.

Usage::

    python benchmarks/bench_engine.py                  # full 3000 s window, 1 seed (5 at N = 60)
    python benchmarks/bench_engine.py --window 300     # quick look
    python benchmarks/bench_engine.py --only 2000 --window 300 --seeds 2
    python benchmarks/bench_engine.py --profile 2000 --window 200   # where the time goes
    python benchmarks/bench_engine.py --against HEAD~1 --ref-seeds 10  # vs a git revision
    python benchmarks/bench_engine.py --against HEAD~1 --only 2000 --window 60 --ref-seeds 5
    python benchmarks/bench_engine.py --against HEAD~1 --queue 1000 --queue 1000000 --ref-seeds 3
    python benchmarks/bench_engine.py --process-against 8fe1459 --repeats 3  # whole CLI
    python benchmarks/bench_engine.py --pairs --only 500 --only 2000 --window 300  # why

``--against REV`` times density-60 runs (or runs of the one N of ``--only``, radii scaled
as above) of this tree and of git revision REV alternately in one invocation (each run
in a fresh process, the same seeds for both) and prints the ratio of their mean CPU
seconds, and of their least; a shared machine's drift then affects both alike. With
``--queue SIZE`` it times the event queue alone, at a heap of SIZE events.
``--process-against REV`` does the same for whole processes of the command line and also
prints the peak resident memory of each (the kernel's max RSS of that process).

This is a script, not a test: timings depend on the machine.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import pstats
import resource
import subprocess
import sys
import tarfile
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import NamedTuple

from ripna_events.engines import EventEngine, RunResult
from ripna_events.engines.event import Census
from ripna_events.engines.queue import Event, Kind
from ripna_events.model.params import Params

PAPER_N = (20, 40, 60)
LARGE_N = (500, 2000)
REFERENCE_N = 60
FULL_WINDOW = Params().window  # s, the default measurement window


def bench_params(n: int, window: float, law_params: Params | None = None) -> Params:
    """Params of the random-flights case with n aircraft (radii scaled above N = 60)."""
    p = law_params or Params()
    p = replace(p, density=n, window=window)
    if n <= REFERENCE_N:
        return p.validate()
    s = math.sqrt(n / REFERENCE_N)
    return replace(p, outer_radius=p.outer_radius * s, inner_radius=p.inner_radius * s,
                   spawn_interval=p.spawn_interval / s).validate()


def step_to_window(eng: EventEngine) -> tuple[float, int]:
    """Step ``eng`` until its window opens; return the CPU clock and events processed then.

    Stepping, not an observer, so that the rest of the run is timed as an unwatched one.
    """
    while eng.window_start is None and eng.peek() < math.inf:
        eng.step()
    return time.process_time(), eng.processed


def census_in_window(eng: EventEngine) -> list[Census]:
    """Run ``eng`` to its end, noting its census at every broad phase inside the window.

    The census counts the airborne aircraft, the pairs it tracks and the pairs within
    sensor range.
    """
    samples: list[Census] = []

    def at_broadphase(e: Event, live: bool) -> None:
        if e.kind is Kind.BROADPHASE and eng.window_start is not None:
            samples.append(eng.census())

    eng.observe(at_broadphase)
    eng.run()
    return samples


def pair_table(sizes: Sequence[int], window: float, law: str) -> str:
    """Return a table, per N (seed 0), of the work per aircraft and the cost per event.

    Aircraft airborne, tracked and sensed pairs per aircraft (means over the window's
    broad phases), and the whole run's CPU microseconds per processed event:
    whether a larger fleet costs more because each aircraft has more to do or because
    each event costs more.
    """
    lines = [f"law {law}, window {window:g} s, seed 0 (counting adds a little to the CPU time)",
             "| N | airborne | tracked pairs per aircraft | sensed pairs per aircraft "
             "| events processed | CPU s | CPU µs per event |", "|---|---|---|---|---|---|---|"]
    for n in sizes:
        eng = EventEngine(bench_params(n, window), 0, None, law)
        cpu0 = time.process_time()
        samples = census_in_window(eng)
        res = eng.run()
        cpu = time.process_time() - cpu0
        events = res.to_dict()["events"]
        k = max(len(samples), 1)
        air = sum(x[0] for x in samples) / k
        per = max(air, 1.0)
        tracked = sum(x[1] for x in samples) / k / per
        sensed = sum(x[2] for x in samples) / k / per
        lines.append(f"| {n} | {air:.0f} | {tracked:.2f} | {sensed:.3f} | {events} | "
                     f"{cpu:.1f} | {1e6 * cpu / max(events, 1):.1f} |")
        print(lines[-1], file=sys.stderr, flush=True)
    return "\n".join(lines)


@dataclass(frozen=True, slots=True)
class Sample:
    """One timed run."""

    n: int
    seed: int
    cpu_total: float  # s, whole run
    cpu_window: float  # s, from the window start to the end
    sim_window: float  # s of simulated time in the window
    events: int  # events popped, stale ones included
    events_window: int
    near_misses: int
    repairs: int


def time_run(params: Params, seed: int, law: str = "ripna") -> Sample:
    """Run once and time it with the process CPU clock."""
    cpu0 = time.process_time()
    eng = EventEngine(params, seed, None, law)
    at_window, events_at_window = step_to_window(eng)
    res: RunResult = eng.run()
    cpu1 = time.process_time()
    events = sum(v for k, v in res.event_counts.items() if k != "repairs")
    return Sample(params.density, seed, cpu1 - cpu0, cpu1 - at_window,
                  res.window_end - res.window_start, events,
                  events - events_at_window, res.metrics.near_misses,
                  res.event_counts["repairs"])


class Row(NamedTuple):
    """Means over seeds for one N."""

    n: int
    radius: float
    runs: int
    cpu_total: float
    cpu_ramp: float
    cpu_per_sim_s: float
    events_per_cpu_s: float
    events_per_sim_s: float
    near_misses: float
    repairs: int
    peak_mb: float  # the process's peak resident memory after these runs


def peak_mb() -> float:
    """Return this process's peak resident memory so far, in MB (Linux reports KB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def measure(n: int, seeds: Sequence[int], window: float, law: str) -> Row:
    """Time ``len(seeds)`` runs with n aircraft."""
    params = bench_params(n, window)
    samples = [time_run(params, s, law) for s in seeds]
    k = len(samples)
    cpu_total = sum(s.cpu_total for s in samples) / k
    cpu_win = sum(s.cpu_window for s in samples)
    sim = sum(s.sim_window for s in samples)
    ev_win = sum(s.events_window for s in samples)
    ev_all = sum(s.events for s in samples)
    cpu_ramp = sum(s.cpu_total - s.cpu_window for s in samples) / k
    return Row(n, params.outer_radius, k, cpu_total, cpu_ramp, cpu_win / sim,
               ev_all / sum(s.cpu_total for s in samples), ev_win / sim,
               sum(s.near_misses for s in samples) / k, sum(s.repairs for s in samples),
               peak_mb())


def table(rows: Sequence[Row], window: float, law: str) -> str:
    """Return the printed table: one line per N, the ratio against N = 60."""
    ref = next((r for r in rows if r.n == REFERENCE_N), None)
    lines = [
        f"event engine, law {law}, window {window:g} s (simulated), CPU seconds "
        "(process clock)",
        f"{'N':>6} {'R_out mi':>9} {'runs':>4} {'CPU s/run':>10} {'ramp CPU s':>10} "
        f"{'CPU ms/sim s':>13} "
        f"{'events/CPU s':>13} {'events/sim s':>13} {'cost/cost60':>11} {'N/60':>6} "
        f"{'near miss':>9} {'repairs':>7} {'peak MB':>8}",
    ]
    for r in rows:
        ratio = f"{r.cpu_per_sim_s / ref.cpu_per_sim_s:11.1f}" if ref else f"{'-':>11}"
        lines.append(
            f"{r.n:6d} {r.radius:9.1f} {r.runs:4d} {r.cpu_total:10.2f} {r.cpu_ramp:10.2f} "
            f"{1e3 * r.cpu_per_sim_s:13.2f} {r.events_per_cpu_s:13.0f} "
            f"{r.events_per_sim_s:13.1f} {ratio} {r.n / REFERENCE_N:6.1f} "
            f"{r.near_misses:9.2f} {r.repairs:7d} {r.peak_mb:8.1f}")
    lines.append("cost = CPU seconds of the window per simulated second; CPU s/run includes "
                 "the ramp-up")
    lines.append("peak MB = the process's peak resident memory after that N's runs (the "
                 "sizes run in ascending order, so it is the largest run's so far)")
    if ref is not None:
        full = ref.cpu_ramp + ref.cpu_per_sim_s * FULL_WINDOW
        how = "measured" if window == FULL_WINDOW else (
            f"ramp-up + {FULL_WINDOW:g} s at the window's cost, extrapolated")
        lines.append(f"goal: N = 60 run under 5 CPU s: {full:.2f} s, {how} "
                     f"({'met' if full < 5.0 else 'NOT met'})")
        big = next((r for r in rows if r.n == 2000), None)
        if big is not None:
            scale = big.cpu_per_sim_s / ref.cpu_per_sim_s
            lines.append(f"goal: cost(2000)/cost(60) <= 60: {scale:.1f} "
                         f"({'met' if scale <= 60.0 else 'NOT met'})")
    ten = next((r for r in rows if r.n == 10_000), None)
    hundred = next((r for r in rows if r.n == 100_000), None)
    if ten is not None and hundred is not None:
        growth = hundred.cpu_per_sim_s / ten.cpu_per_sim_s
        lines.append(f"goal: cost(100000)/cost(10000) <= 12: {growth:.1f} "
                     f"({'met' if growth <= 12.0 else 'NOT met'})")
        lines.append(f"goal: peak memory at 100000 <= 2048 MB: {hundred.peak_mb:.0f} MB "
                     f"({'met' if hundred.peak_mb <= 2048.0 else 'NOT met'})")
    return "\n".join(lines)


def profile(n: int, seed: int, window: float, law: str, top: int) -> str:
    """Profile one run with cProfile: the ``top`` functions by internal time."""
    params = bench_params(n, window)
    prof = cProfile.Profile()
    prof.enable()
    EventEngine(params, seed, None, law, False).run()
    prof.disable()
    out = _Capture()
    stats = pstats.Stats(prof, stream=out)  # type: ignore[arg-type]
    stats.sort_stats("tottime").print_stats(top)
    return out.text()


class _Capture:
    def __init__(self) -> None:
        self.parts: list[str] = []

    def write(self, s: str) -> int:
        self.parts.append(s)
        return len(s)

    def text(self) -> str:
        return "".join(self.parts)


_CHILD = """
import json, sys, time
from dataclasses import replace
from ripna_events import Params, simulate  # the facade: the same before and after a move
p = replace(Params(), **json.loads(sys.argv[2]))
cpu0 = time.process_time()
r = simulate(p, seed=int(sys.argv[1]), law=sys.argv[3])
print(json.dumps({"cpu": time.process_time() - cpu0, "near_misses": r.metrics.near_misses}))
"""


def _archive(root: Path, rev: str) -> bytes:
    """Return the package of git revision ``rev`` of the checkout at ``root``, as a tar archive.

    With its setup.py where it has one.
    """
    has_setup = subprocess.run(["git", "-C", str(root), "cat-file", "-e", f"{rev}:setup.py"],
                               capture_output=True, check=False).returncode == 0
    paths = ["ripna_events"] + (["setup.py"] if has_setup else [])
    archive = subprocess.run(["git", "-C", str(root), "archive", rev, *paths],
                             capture_output=True, check=False)
    if archive.returncode != 0:
        raise ValueError(f"git archive {rev!r} failed: {archive.stderr.decode().strip()}")
    return archive.stdout


def _build(tree: Path, rev: str) -> None:
    """Compile the core of the revision extracted in ``tree`` in place, if it has one.

    As its editable install would; a one-time cost, printed and not counted.
    """
    if not (tree / "setup.py").exists():
        return
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "setup.py", "-q", "build_ext", "--inplace"], cwd=tree,
                   capture_output=True, check=True)
    print(f"compiled the core of {rev} in {time.perf_counter() - t0:.1f} s (once, not "
          "counted)", file=sys.stderr, flush=True)


def scaled_fields(n: int, window: float) -> dict[str, float]:
    """Return the fields of :func:`bench_params` that differ from the defaults, by name."""
    p, base = bench_params(n, window), Params()
    return {k: getattr(p, k) for k in ("density", "window", "outer_radius", "inner_radius",
                                       "spawn_interval") if getattr(p, k) != getattr(base, k)}


def _timed_child(tree: Path, seed: int, fields: dict[str, float], law: str) -> float:
    """CPU seconds of one run with Params ``fields`` of the package found in ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    out = subprocess.run([sys.executable, "-c", _CHILD, str(seed), json.dumps(fields), law],
                         cwd=tree, env=env, capture_output=True, text=True, check=True)
    return float(json.loads(out.stdout)["cpu"])


def _alternate(rev: str, keys: Sequence[int],
               measure: Callable[[Path, int], float]) -> tuple[list[float], list[float],
                                                             list[str]]:
    """Call ``measure(tree, key)`` for each key in this tree and in git revision ``rev``.

    Alternating which goes first; returns (this tree's values, rev's values, one line per
    key).
    """
    root = Path(__file__).resolve().parents[1]
    archive = _archive(root, rev)
    mine: list[float] = []
    theirs: list[float] = []
    rows: list[str] = []
    with tempfile.TemporaryDirectory() as tmp:
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(tmp, filter="data")
        _build(Path(tmp), rev)
        for k, key in enumerate(keys):
            pair = [(root, mine), (Path(tmp), theirs)]
            for tree, into in pair if k % 2 == 0 else pair[::-1]:
                into.append(measure(tree, key))
            rows.append(f"{key:6d} {mine[-1]:8.2f} {theirs[-1]:10.2f}")
            print(rows[-1], file=sys.stderr, flush=True)
    return mine, theirs, rows


def _ratio_line(rev: str, mine: Sequence[float], theirs: Sequence[float]) -> str:
    a, b = sum(mine) / len(mine), sum(theirs) / len(theirs)
    return f"{'mean':6s} {a:8.2f} {b:10.2f}   ratio this/{rev} = {a / b:.3f}"


def against(rev: str, seeds: Sequence[int], window: float, law: str,
            n: int = REFERENCE_N) -> str:
    """CPU seconds of runs of N = n of this tree and of git revision ``rev``, alternated.

    Above N = 60 the radii are scaled as :func:`bench_params` scales them.
    """
    fields = scaled_fields(n, window)
    mine, theirs, rows = _alternate(
        rev, seeds, lambda tree, seed: _timed_child(tree, seed, fields, law))
    return "\n".join([f"density {n}, law {law}, window {window:g} s: CPU s per run, "
                      f"this tree vs {rev}", f"{'seed':>6} {'this':>8} {rev:>10}", *rows,
                      _ratio_line(rev, mine, theirs),
                      _min_line(rev, mine, theirs)])


_QUEUE_CHILD = """
import json, random, sys, time
from ripna_events.engines.queue import EventQueue, Kind
size, ops, seed = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
r = random.Random(seed)
q = EventQueue()
for i in range(size):
    q.push(r.random() * 100.0, Kind.DECISION, i % 1000)
delays = [r.random() * 100.0 for _ in range(ops)]
cpu0 = time.process_time()
for i in range(ops):  # the hold model: each pop pushes one event later
    e = q.pop()
    q.push(e.t + delays[i], Kind.DECISION, i % 1000)
print(json.dumps({"ns": (time.process_time() - cpu0) / ops * 1e9}))
"""


def queue_against(rev: str, repeats: int, size: int, ops: int = 400_000) -> str:
    """Time the event queue at a heap of ``size`` events, here and in revision ``rev``.

    Each repeat is a fresh process per tree that fills a queue with ``size`` events and
    then pops one and pushes one later, ``ops`` times (the hold model); its nanoseconds
    per pop and push include the calls from Python, the same in both trees.
    """
    def measure(tree: Path, seed: int) -> float:
        env = {**os.environ, "PYTHONPATH": str(tree)}
        out = subprocess.run([sys.executable, "-c", _QUEUE_CHILD, str(size), str(ops),
                              str(seed)], cwd=tree, env=env, capture_output=True, text=True,
                             check=True)
        return float(json.loads(out.stdout)["ns"])

    mine, theirs, rows = _alternate(rev, range(repeats), measure)
    return "\n".join([f"event queue, heap of {size} events: ns per pop and push, this tree "
                      f"vs {rev}", f"{'seed':>6} {'this':>8} {rev:>10}", *rows,
                      _ratio_line(rev, mine, theirs), _min_line(rev, mine, theirs)])


def _min_line(rev: str, mine: Sequence[float], theirs: Sequence[float]) -> str:
    """Return the least run of each side and their ratio (the least noisy on a busy machine)."""
    a, b = min(mine), min(theirs)
    return f"{'least':6s} {a:8.2f} {b:10.2f}   ratio this/{rev} = {a / b:.3f}"


def _process_cost(tree: Path, argv: Sequence[str]) -> tuple[float, float]:
    """Measure whole-process CPU seconds and peak memory of one command line.

    CPU seconds are user + system, interpreter start and imports included; peak resident
    memory in MB is the kernel's max RSS; the command is ``python -m ripna_events.run
    ARGV`` with the package found in ``tree``.
    """
    env = {**os.environ, "PYTHONPATH": str(tree)}
    child = subprocess.Popen([sys.executable, "-m", "ripna_events.run", *argv], cwd=tree,
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, usage = os.wait4(child.pid, 0)  # this child's own usage, not all children's
    child.returncode = os.waitstatus_to_exitcode(status)
    if child.returncode != 0:
        raise subprocess.CalledProcessError(child.returncode, child.args)
    return usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024.0


def process_against(rev: str, repeats: int, argv: Sequence[str]) -> str:
    """Compare whole-process CPU and peak memory of ``argv`` in this tree and in ``rev``.

    The command line ``argv`` runs in this tree and in revision ``rev``, alternated
    ``repeats`` times; returns the ratios of the means too.
    """
    peaks: dict[Path, list[float]] = {}

    def cpu(tree: Path, _: int) -> float:
        seconds, peak = _process_cost(tree, argv)
        peaks.setdefault(tree, []).append(peak)
        return seconds

    mine, theirs, rows = _alternate(rev, range(repeats), cpu)
    root = Path(__file__).resolve().parents[1]
    here = peaks.pop(root)
    there = next(iter(peaks.values()))
    command = " ".join(["python -m ripna_events.run", *argv])
    a, b = max(here), max(there)
    return "\n".join([f"whole-process CPU s of `{command}`, this tree vs {rev}",
                      f"{'repeat':>6} {'this':>8} {rev:>10}", *rows,
                      _ratio_line(rev, mine, theirs),
                      f"{'peak MB':6s} {a:8.1f} {b:10.1f}   ratio this/{rev} = {a / b:.3f} "
                      "(largest max RSS of the repeats)"])


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the arguments, run the benchmark, print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=1, help="runs per N (seeds 0..k-1)")
    ap.add_argument("--ref-seeds", type=int, default=5,
                    help="runs at N = 60, the reference of the ratio (default 5: one run's "
                         "cost varies by 2x from seed to seed)")
    ap.add_argument("--window", type=float, default=Params().window,
                    help="measurement window, simulated s (default: the run default, 3000)")
    ap.add_argument("--only", type=int, action="append", default=None, metavar="N",
                    help="time only this N (repeatable); N = 60 is added for the ratio")
    ap.add_argument("--law", default="ripna", help="guidance law (default ripna)")
    ap.add_argument("--profile", type=int, default=None, metavar="N",
                    help="instead of timing, print a cProfile of one run with N aircraft")
    ap.add_argument("--top", type=int, default=25, help="profile lines to print")
    ap.add_argument("--process-against", default=None, metavar="REV",
                    help="whole-process CPU and peak memory of `python -m ripna_events.run "
                         "--density 60 --runs 3 --workers 1` here and in git revision REV, "
                         "alternated --repeats times")
    ap.add_argument("--repeats", type=int, default=3,
                    help="alternations for --process-against (default 3)")
    ap.add_argument("--pairs", action="store_true",
                    help="instead of timing, count pairs per aircraft and CPU per event for "
                         "each N of --only (default: the usual sizes)")
    ap.add_argument("--against", default=None, metavar="REV",
                    help="compare runs (--ref-seeds of them) with git revision REV, at "
                         "N = 60 or at the one N of --only")
    ap.add_argument("--queue", type=int, action="append", default=None, metavar="SIZE",
                    help="with --against: time the event queue alone at a heap of SIZE "
                         "events (repeatable), --ref-seeds repeats")
    ns = ap.parse_args(argv)
    if ns.seeds < 1 or ns.ref_seeds < 1 or not ns.window > 0:
        print("--seeds and --ref-seeds must be >= 1 and --window > 0", file=sys.stderr)
        return 2
    if ns.profile is not None:
        print(profile(ns.profile, 0, ns.window, ns.law, ns.top))
        return 0
    if ns.process_against is not None:
        try:
            print(process_against(ns.process_against, ns.repeats,
                                  ["--density", "60", "--runs", "3", "--workers", "1"]))
        except (ValueError, subprocess.CalledProcessError) as exc:
            print(f"--process-against: {exc}", file=sys.stderr)
            return 2
        return 0
    if ns.queue and ns.against is None:
        print("--queue needs --against REV", file=sys.stderr)
        return 2
    if ns.queue and min(ns.queue) < 1:
        print("--queue SIZE must be >= 1", file=sys.stderr)
        return 2
    if ns.against is not None and ns.queue:
        try:
            print("\n\n".join(queue_against(ns.against, ns.ref_seeds, size)
                               for size in ns.queue))
        except (ValueError, subprocess.CalledProcessError) as exc:
            print(f"--against: {exc}", file=sys.stderr)
            return 2
        return 0
    if ns.against is not None:
        if ns.only and len(ns.only) > 1:
            print("--against takes at most one --only N", file=sys.stderr)
            return 2
        try:
            print(against(ns.against, range(ns.ref_seeds), ns.window, ns.law,
                          ns.only[0] if ns.only else REFERENCE_N))
        except (ValueError, subprocess.CalledProcessError) as exc:
            print(f"--against: {exc}", file=sys.stderr)
            return 2
        return 0
    sizes = sorted(set(ns.only) | {REFERENCE_N}) if ns.only else [*PAPER_N, *LARGE_N]
    if ns.pairs:
        print(pair_table(sizes, ns.window, ns.law))
        return 0
    rows = []
    for n in sizes:
        runs = max(ns.seeds, ns.ref_seeds) if n == REFERENCE_N else ns.seeds
        row = measure(n, range(runs), ns.window, ns.law)
        rows.append(row)
        print(f"N = {n}: {row.cpu_total:.2f} CPU s per run", file=sys.stderr, flush=True)
    print(table(rows, ns.window, ns.law))
    return 0


if __name__ == "__main__":
    sys.exit(main())
