"""Event-driven against time-stepped: the same runs, their answers, their cost.

Over S seeds at each density, RIPNA is flown by the event engine at several
re-evaluation periods tau and by the time-stepped engine at several steps dt (common
random numbers: seed k gives the same flights to every configuration). For each
configuration the script reports near misses, distinct pairs, pair-seconds below 5 mi,
minimum separation and mean and median efficiency, each with its 95 % interval, and the
wall and CPU seconds per run; and, replaying the stepped runs' own recorded trajectories
exactly (ripna_events.app.replay), how many exact incidents the stepped sampling missed,
split or merged.

"Match" is defined as follows. A stepped configuration dt *matches* the event engine at
tau when, at every density and for every metric above, each engine's mean lies inside
the other's 95 % interval ("interval match"). A stricter test uses the pairing of the
runs: the 95 % interval of the per-seed difference stepped - event contains 0 for every
metric ("paired match"). The dt the stepped engine needs is the largest tested dt at and
below which every tested dt matches; the equal-accuracy cost ratio is the stepped CPU
time per run at that dt over the event engine's at tau. The paired differences themselves,
stepped minus event per seed with their 95 % intervals, are tabulated for every density,
tau and dt (``paired`` in the JSON).

Usage::

    python -m analysis.compare_engines --seeds 6 --densities 20,40 --window 1500
    python -m analysis.compare_engines --probe --window 300   # cost of one run each
    python -m analysis.compare_engines --from-json results/compare/compare_engines.json

Outputs (with the seeds and every parameter) go to ``--out-dir``: a markdown table, a CSV
of the summary, a JSON file of every run, and a figure when matplotlib (the ``plot``
extra) is installed. Every run is also written to ``runs.jsonl`` there as it finishes;
``--resume`` keeps the runs already in that file and runs only the missing ones, so a
killed comparison continues where it stopped and ends with the same tables (timings
aside). Units: miles, seconds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any, cast

from ripna_events.app.faults import guarded, writing
from ripna_events.app.replay import compare_incidents, exact_incidents
from ripna_events.app.report import adaptive, fixed, interval
from ripna_events.app.runner import run_many, run_one, summarize_paired
from ripna_events.app.store import RUN_FIELDS, RunStore, StoreError, resume_plan
from ripna_events.engines import RunResult
from ripna_events.laws.ripna import RipnaOptions
from ripna_events.model.metrics import MIN_RUNS, estimate, method_of
from ripna_events.model.params import Params

from ._report import (
    PlotUnavailable,
    add_resume_flags,
    error_bars,
    floats,
    group_runs,
    ints,
    markdown_table,
    match_table,
    open_runs,
    pyplot,
    write_dict_csv,
    write_json,
    write_provenance,
)

METRICS = ("near_misses", "distinct_pairs", "pair_seconds", "min_separation", "efficiency",
           "efficiency_median")
# the fields every stored row holds, and their kinds (ripna_events.app.store.RUN_FIELDS)
ROW_FIELDS = {"params": "dict", "density": "int", "engine": "str", "setting": "number",
              "seed": "int", "wall_s": "number", "cpu_s": "number",
              **{m: RUN_FIELDS[m] for m in (*METRICS, "flights_counted", "airborne_at_end")},
              "longest_incident_s": "number", "censored_incidents": "int"}
LABELS = {"near_misses": "near misses", "distinct_pairs": "distinct pairs",
          "pair_seconds": "pair-s < 5 mi", "min_separation": "min sep (mi)",
          "efficiency": "eff. mean", "efficiency_median": "eff. median"}
# the figure's panel titles
PANELS = {"near_misses": "near misses per run", "distinct_pairs": "distinct pairs per run",
          "pair_seconds": "pair-seconds below 5 mi per run", "min_separation":
          "minimum separation (mi)", "efficiency": "efficiency, mean (%)",
          "efficiency_median": "efficiency, median (%)"}
# each metric's range, to which the figure clips its error bars; efficiencies are in %
RANGE = {"near_misses": (0.0, None), "distinct_pairs": (0.0, None),
         "pair_seconds": (0.0, None), "min_separation": (0.0, None),
         "efficiency": (0.0, 100.0), "efficiency_median": (0.0, 100.0)}
REPLAY = ("exact", "missed", "split", "merged", "spurious")
LAW = "ripna"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m analysis.compare_engines",
        description="Compare the event-driven engine (several tau) with the time-stepped "
                    "engine (several dt) on the random-flights case. Times in s.")
    p.add_argument("--seeds", type=int, default=20, help="runs per configuration (default 20)")
    p.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    p.add_argument("--seed0", type=int, dest="seed", default=argparse.SUPPRESS,
                   help=argparse.SUPPRESS)  # the old name, deprecated
    p.add_argument("--densities", type=ints, default=[20, 40, 60],
                   help="comma-separated densities (default 20,40,60)")
    p.add_argument("--window", type=float, default=Params().window,
                   help="measurement window, s (default 3000)")
    p.add_argument("--taus", type=floats, default=[0.1, 0.25, 0.5, 1.0],
                   help="event-engine re-evaluation periods, s (default 0.1,0.25,0.5,1)")
    p.add_argument("--dts", type=floats, default=[0.05, 0.1, 0.2, 0.5, 1.0],
                   help="stepped-engine steps, s (default 0.05,0.1,0.2,0.5,1)")
    p.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    p.add_argument("--out-dir", default="results/compare",
                   help="output folder (default results/compare)")
    p.add_argument("--no-replay", action="store_true",
                   help="skip the exact replay of the stepped runs (default: replay them)")
    p.add_argument("--from-json", default=None, metavar="FILE",
                   help="re-analyse the runs of an earlier compare_engines.json instead of "
                        "running (its seeds, densities, taus, dts and window are used; "
                        "default: run)")
    p.add_argument("--no-plot", action="store_true",
                   help="write data only, no figure (default: a figure where matplotlib "
                        "is installed)")
    add_resume_flags(p)
    p.add_argument("--probe", action="store_true",
                   help="only time one run (the first seed) per configuration and project "
                        "the cost of the full comparison (default: the full comparison)")
    return p


# ---------------------------------------------------------------------------------------
# running
# ---------------------------------------------------------------------------------------

def _row(res: Any, density: int, engine: str, setting: float) -> dict[str, Any]:
    m = res.metrics
    row: dict[str, Any] = {"density": density, "engine": engine, "setting": setting,
                           "seed": res.seed, "wall_s": res.wall_s, "cpu_s": res.cpu_s}
    for name in METRICS:
        row[name] = getattr(m, name)
    row["flights_counted"] = m.flights_counted
    row["airborne_at_end"] = m.airborne_at_end
    inside = [i for i in res.incidents if i.start < res.window_end and i.end > res.window_start]
    row["longest_incident_s"] = max((min(i.end, res.window_end) - max(i.start, res.window_start)
                                     for i in inside), default=0.0)
    row["censored_incidents"] = sum(1 for i in inside if i.censored)
    return row


def _stepped_job(args: tuple[Params, int, bool]) -> tuple[Any, dict[str, Any]]:
    """Make one stepped run, recorded, and (optionally) check its incidents.

    The check sets its sampled incidents against the exact incidents of its own
    trajectories. The chains stay in the worker.
    """
    params, seed, replay = args
    res = run_one(params, seed, LAW, "stepped", record=True)
    extra: dict[str, Any] = {}
    if replay and res.chains is not None:
        t0 = time.perf_counter()
        exact = exact_incidents(res.chains, params, res.window_start, res.window_end)
        m = compare_incidents(res.incidents, exact, res.window_start, res.window_end)
        extra = {**m._asdict(), "replay_s": time.perf_counter() - t0}
    return replace(res, chains=None), extra


def _plan(store: RunStore, key: str, record: dict[str, Any],
          seeds: Sequence[int]) -> tuple[dict[int, dict[str, Any]], list[int]]:
    """Return the stored rows of configuration ``key`` by seed, and the seeds still to run."""
    plan = resume_plan(store.rows, record, seeds, ignore=(),
                       belongs=lambda r: r.get("config") == key)
    return {s: _stored_row(r) for s, r in plan.done.items()}, plan.missing


def _stored_row(row: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in row.items() if k not in ("config", "params")}


def run_all(densities: Sequence[int], taus: Sequence[float], dts: Sequence[float],
            seeds: Sequence[int], window: float, workers: int, replay: bool,
            log: Any = sys.stderr, store: RunStore | None = None,
            ) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Every run; returns the per-run rows and the parameters of every configuration.

    With ``store`` each run's row is appended to it as the run finishes, and the runs
    it already holds (same configuration, same parameters) are not run again. Rows are
    returned as they read back from the store, fresh or kept alike.
    """
    rows: list[dict[str, Any]] = []
    configs: dict[str, Any] = {}

    def keep(key: str, record: dict[str, Any], row: dict[str, Any]) -> None:
        if store is not None:
            row = _stored_row(store.append({"config": key, "params": record, **row}))
        rows.append(row)

    for d in densities:
        for tau in taus:
            p = Params(density=d, window=window, tau=tau).validate()
            key = f"event d={d} tau={tau:g}"
            configs[key] = p.to_dict()
            record = {**p.to_dict(), "engine": "event", "law": LAW}
            done, missing = _plan(store, key, record, seeds) if store else ({}, list(seeds))
            rows.extend(done.values())
            t0 = time.perf_counter()
            if missing:
                def kept(k: int, n: int, r: RunResult, d: int = d, tau: float = tau,
                         key: str = key, record: dict[str, Any] = record) -> None:
                    keep(key, record, _row(r, d, "event", tau))

                run_many(p, missing, LAW, "event", workers=workers, progress=kept)
            print(f"event   density {d} tau {tau:g}: {len(missing)} runs in "
                  f"{time.perf_counter() - t0:.0f} s ({len(done)} kept)", file=log, flush=True)
    jobs: list[tuple[int, float, str, dict[str, Any], tuple[Params, int, bool]]] = []
    for d in densities:
        for dt in sorted(dts):  # smallest (slowest) first keeps the workers busy
            p = Params(density=d, window=window, dt=dt).validate()
            key = f"stepped d={d} dt={dt:g}"
            configs[key] = p.to_dict()
            record = {**p.to_dict(), "engine": "stepped", "law": LAW, "replay": replay}
            done, missing = _plan(store, key, record, seeds) if store else ({}, list(seeds))
            rows.extend(done.values())
            jobs.extend((d, dt, key, record, (p, s, replay)) for s in missing)
    t0 = time.perf_counter()
    count = 0
    if jobs:
        with ProcessPoolExecutor(max_workers=max(1, workers)) as pool:
            futures = {pool.submit(_stepped_job, job): (d, dt, key, record)
                       for d, dt, key, record, job in jobs}
            for fut in as_completed(futures):
                d, dt, key, record = futures[fut]
                res, extra = fut.result()
                keep(key, record, {**_row(res, d, "stepped", dt), **extra})
                count += 1
                print(f"stepped density {d} dt {dt:g} seed {res.seed}: {res.wall_s:.1f} s "
                      f"({count}/{len(jobs)}, {time.perf_counter() - t0:.0f} s)", file=log,
                      flush=True)
    rows.sort(key=lambda r: (r["density"], r["engine"], r["setting"], r["seed"]))
    return rows, configs


# ---------------------------------------------------------------------------------------
# summaries (the match statistics are in analysis/_report.py)
# ---------------------------------------------------------------------------------------

def summarize(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Summarize the runs, one summary per (density, engine, setting).

    Each holds the mean and 95 % interval of each metric, mean wall and CPU seconds per
    run, and replay totals for stepped runs.
    """
    out = []
    for (d, engine, setting), group in sorted(group_runs(rows).items()):
        s: dict[str, Any] = {"density": d, "engine": engine, "setting": setting,
                             "runs": len(group)}
        for name in (*METRICS, "wall_s", "cpu_s"):
            s[name] = estimate((r[name] for r in group), method_of(name)).to_dict()
        if all("longest_incident_s" in r for r in group):
            s["longest_incident_s"] = max(r["longest_incident_s"] for r in group)
            s["censored_incidents"] = sum(r["censored_incidents"] for r in group)
        if engine == "stepped" and all("exact" in r for r in group):
            for name in REPLAY:
                s[name] = sum(r[name] for r in group)
            s["replay_s"] = sum(r["replay_s"] for r in group) / len(group)
        out.append(s)
    return out


def _cpu_ratio(summaries: Sequence[dict[str, Any]], d: int, dt: float, tau: float) -> float:
    summ = {(s["density"], s["engine"], s["setting"]): s for s in summaries}
    stepped, event = summ[(d, "stepped", dt)], summ[(d, "event", tau)]
    return float(stepped["cpu_s"]["mean"] / event["cpu_s"]["mean"])


# ---------------------------------------------------------------------------------------
# output
# ---------------------------------------------------------------------------------------

def _cell(est: dict[str, Any], metric: str = "") -> str:
    """``mean [low, high]``: efficiencies to 4 decimals, the rest to suit their size."""
    return interval(est, partial(fixed, digits=4) if metric.startswith("efficiency")
                    else adaptive)


def markdown(summaries: Sequence[dict[str, Any]], replay: bool) -> str:
    """Return the summary as a markdown table (95 % intervals in brackets)."""
    head = ["N", "engine", "tau / dt (s)", *[LABELS[m] for m in METRICS], "wall s/run",
            "CPU s/run"]
    extras = all("longest_incident_s" in s for s in summaries)
    if extras:
        head += ["longest inc. (s)", "censored"]
    if replay:
        head += ["exact inc.", "missed", "split", "merged"]
    rows = []
    for s in summaries:
        cells = [str(s["density"]), s["engine"], f"{s['setting']:g}",
                 *[_cell(s[m], m) for m in METRICS], adaptive(s["wall_s"]["mean"]),
                 adaptive(s["cpu_s"]["mean"])]
        if extras:
            cells += [adaptive(s["longest_incident_s"]), str(s["censored_incidents"])]
        if replay:
            cells += [str(s.get(k, "")) if s["engine"] == "stepped" else ""
                      for k in ("exact", "missed", "split", "merged")]
        rows.append(cells)
    return markdown_table(head, rows)


def match_markdown(match: dict[str, Any], densities: Sequence[int]) -> str:
    """Which dt matches which tau, the dt needed and the cost ratio, as markdown."""
    lines = []
    for kind, title in (("interval", "interval match (each mean inside the other's 95 % "
                                     "interval, every metric)"),
                        ("paired", "paired match (95 % interval of the per-seed "
                                   "difference contains 0, every metric)")):
        lines.append(f"\n{title}; one flag per density {', '.join(map(str, densities))}:\n")
        dts = list(next(iter(match.values()))[kind]["match"])
        rows = []
        for tau, per in match.items():
            m = per[kind]
            flags = ["".join("y" if f else "n" for f in m["match"][dt]) for dt in dts]
            need = "none" if m["dt_needed"] is None else f"{m['dt_needed']:g}"
            ratio = "-" if m["cost_ratio"] is None else ", ".join(
                f"N={d}: {r:.2f}" for d, r in m["cost_ratio"].items())
            rows.append([tau, *flags, need, ratio])
        lines.append(markdown_table(["event tau (s)", *[f"dt {dt}" for dt in dts], "dt needed",
                                     "CPU ratio stepped/event"], rows))
    return "\n".join(lines)


def metric_markdown(match: dict[str, Any], summaries: Sequence[dict[str, Any]],
                    densities: Sequence[int]) -> str:
    """Return the metric-by-metric comparison (interval definition).

    The dt needed for each tau, its CPU ratio, and every (tau, dt, density) at which a
    metric fails.
    """
    taus = list(match)
    rows = []
    for m in METRICS:
        cells = []
        for tau in taus:
            need = match[tau]["dt_needed_by_metric"][m]
            if need is None:
                cells.append("none")
            else:
                ratios = "/".join(f"{_cpu_ratio(summaries, d, need, float(tau)):.2f}"
                                  for d in densities)
                cells.append(f"{need:g} ({ratios})")
        rows.append([LABELS[m], *cells])
    lines = ["\n\ninterval match metric by metric: the largest dt at and below which every "
             "tested dt matches at every density (CPU ratio stepped/event at that dt, per "
             "density):\n",
             markdown_table(["metric", *[f"tau {t}" for t in taus]], rows)]
    failures = [f"tau {tau} dt {dt} N={d}: {', '.join(LABELS[m] for m in ms)}"
                for tau in taus for dt, per_d in match[tau]["interval_failures"].items()
                for d, ms in per_d.items() if ms]
    lines.append("\ninterval failures: " + ("; ".join(failures) if failures else "none"))
    return "\n".join(lines)


def paired_differences(rows: Sequence[dict[str, Any]], densities: Sequence[int],
                       taus: Sequence[float], dts: Sequence[float]) -> list[dict[str, Any]]:
    """Return, per density, tau and dt, each metric's paired difference stepped - event.

    The mean and 95 % interval of the per-seed differences (the metric's paired method,
    ripna_events.model.metrics.method_of), as ``{"density", "tau", "dt", metric: estimate}``.
    """
    groups = group_runs(rows)
    out = []
    for d in densities:
        for tau in taus:
            for dt in dts:
                diff = summarize_paired(groups[(d, "stepped", dt)], groups[(d, "event", tau)],
                                        (*METRICS, "cpu_s"))
                out.append({"density": d, "tau": tau, "dt": dt, **diff})
    return out


def paired_markdown(paired: Sequence[dict[str, Any]]) -> str:
    """Return the paired differences stepped - event as markdown (95 % intervals)."""
    rows = [[str(p["density"]), f"{p['tau']:g}", f"{p['dt']:g}",
             *[_cell(p[m], m) for m in METRICS], _cell(p["cpu_s"])] for p in paired]
    return ("\n\npaired differences stepped (dt) - event (tau), per seed (the same flights), "
            "mean [95 % interval]:\n\n"
            + markdown_table(["N", "event tau (s)", "stepped dt (s)",
                              *[LABELS[m] for m in METRICS], "CPU s/run"], rows))


def write_csv(path: Path, summaries: Sequence[dict[str, Any]], seeds: Sequence[int],
              window: float) -> None:
    """Return the summary, one row per configuration, with its seeds and window."""
    fields = ["density", "engine", "setting", "runs", "seeds", "window", "law"]
    for m in (*METRICS, "wall_s", "cpu_s"):
        fields += [f"{m}_mean", f"{m}_low", f"{m}_high"]
    fields += [*REPLAY, "replay_s"]
    rows = []
    for s in summaries:
        row: dict[str, Any] = {k: s[k] for k in ("density", "engine", "setting", "runs")}
        row.update(seeds=" ".join(map(str, seeds)), window=window, law=LAW)
        for m in (*METRICS, "wall_s", "cpu_s"):
            for part in ("mean", "low", "high"):
                row[f"{m}_{part}"] = s[m][part]
        for k in (*REPLAY, "replay_s"):
            row[k] = s.get(k)
        rows.append(row)
    write_dict_csv(path, fields, rows)


def clipped(metric: str, est: dict[str, Any]) -> tuple[float, float | None, float | None]:
    """Return (mean, low, high) of ``est`` as the figure draws it.

    Efficiencies are in %, and the interval is clipped to the metric's range
    (:data:`RANGE`: no count below 0, no efficiency above 100 %).

    >>> clipped("near_misses", {"mean": 0.5, "low": -0.2, "high": 1.2})
    (0.5, 0.0, 1.2)
    >>> clipped("efficiency", {"mean": 0.99, "low": 0.97, "high": 1.01})
    (99.0, 97.0, 100.0)
    """
    scale = 100.0 if metric.startswith("efficiency") else 1.0
    bottom, top = RANGE[metric]
    mean = est["mean"] * scale
    low = None if est["low"] is None else max(est["low"] * scale, bottom)
    high = None if est["high"] is None else est["high"] * scale
    if high is not None and top is not None:
        high = min(high, top)
    return mean, low, high


def plot(path: Path, summaries: Sequence[dict[str, Any]], title: str) -> None:
    """Plot each metric against tau (event) and dt (stepped), per density, under ``title``.

    Each series is drawn a little to the side of the others (the same x on a log axis,
    shifted by a few per cent), so that none hides another where tau equals dt; event
    series have filled markers and solid lines, stepped ones open markers and dashes.
    Error bars are 95 % intervals clipped to each metric's range. Raises PlotUnavailable
    without matplotlib.
    """
    plt = pyplot()
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), constrained_layout=True)
    densities = sorted({s["density"] for s in summaries})
    series = [(e, d) for e in ("event", "stepped") for d in densities]
    for ax, m in zip(axes.flat, METRICS, strict=True):
        for k, (engine, d) in enumerate(series):
            pts = [s for s in summaries if s["engine"] == engine and s["density"] == d
                   and s[m]["mean"] is not None]
            if not pts:
                continue
            shift = 10.0 ** (0.025 * (k - (len(series) - 1) / 2))
            x = [s["setting"] * shift for s in pts]
            drawn = [clipped(m, s[m]) for s in pts]
            colour = f"C{densities.index(d)}"
            ax.errorbar(x, [t[0] for t in drawn], yerr=error_bars(drawn),
                        fmt="o-" if engine == "event" else "s--", color=colour,
                        mfc=colour if engine == "event" else "white", capsize=3, ms=5,
                        label=f"{engine} engine, N = {d}")
        ax.set_xscale("log")
        ax.set_xlabel("tau (event engine) / dt (stepped engine), s")
        ax.set_title(PANELS[m])
        ax.grid(alpha=0.3, which="both")
    axes.flat[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    with writing(path):
        fig.savefig(path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
# entry points
# ---------------------------------------------------------------------------------------

def probe(ns: argparse.Namespace) -> int:
    """Time one run per configuration and project the full comparison's cost."""
    seed = ns.seed
    total = 0.0
    print(f"one run (seed {seed}, window {ns.window:g} s) per configuration; projection "
          f"for {ns.seeds} seeds on {ns.workers} workers, same window")
    print("| N | engine | tau / dt (s) | wall s | CPU s | replay s |")
    print("|---|---|---|---|---|---|")
    for d in ns.densities:
        for tau in ns.taus:
            r = run_one(Params(density=d, window=ns.window, tau=tau), seed, LAW, "event")
            total += r.wall_s
            print(f"| {d} | event | {tau:g} | {r.wall_s:.2f} | {r.cpu_s:.2f} | |", flush=True)
        for dt in ns.dts:
            res, extra = _stepped_job((Params(density=d, window=ns.window, dt=dt), seed,
                                       not ns.no_replay))
            rep = extra.get("replay_s", 0.0)
            total += res.wall_s + rep
            print(f"| {d} | stepped | {dt:g} | {res.wall_s:.2f} | {res.cpu_s:.2f} | "
                  f"{rep:.2f} |", flush=True)
    print(f"projected: {total * ns.seeds / max(1, ns.workers) / 60:.1f} min")
    return 0


def _options() -> str:
    """Return RIPNA's options as this comparison flies them: ``rule paper, lam 0.5``."""
    opts = cast(RipnaOptions, Params().ripna)
    return f"rule {opts.rule}, lam {opts.lam:g}"


def figure_title(seeds: Sequence[int], window: float) -> str:
    """Return the figure's title (two lines): the law with its options, the seeds, the window."""
    return (f"RIPNA ({_options()}) flown by the event engine (tau) and the time-stepped "
            f"engine (dt)\nseeds {seeds[0]}..{seeds[-1]} ({len(seeds)} runs per point, the "
            f"same flights for every point), window {window:g} s; 95 % intervals")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the comparison, print the tables, write the outputs; returns the exit code."""
    return guarded("compare_engines", lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ns = _parser().parse_args(argv)
    if ns.seeds < MIN_RUNS:
        print(f"compare_engines: --seeds must be >= {MIN_RUNS} for intervals", file=sys.stderr)
        return 2
    if ns.workers < 1:
        print("compare_engines: --workers must be >= 1", file=sys.stderr)
        return 2
    if ns.probe:
        return probe(ns)
    argv_list = list(argv) if argv is not None else sys.argv[1:]
    command = argv_list
    if ns.from_json:
        old = json.loads(Path(ns.from_json).read_text(encoding="utf-8"))
        rows, configs, seeds = old["runs"], old["params"], old["seeds"]
        ns.densities, ns.taus, ns.dts, ns.window = (old["densities"], old["taus"], old["dts"],
                                                    old["window"])
        elapsed, command = old["elapsed_s"], old["command"]
        ns.workers = old.get("workers", ns.workers)
        replay = all("exact" in r for r in rows if r["engine"] == "stepped")
    else:
        seeds = list(range(ns.seed, ns.seed + ns.seeds))
        replay = not ns.no_replay
        t0 = time.perf_counter()
        out = Path(ns.out_dir)
        try:
            out.mkdir(parents=True, exist_ok=True)
            store = open_runs(out / "runs.jsonl", ns.resume, "compare_engines", ns.overwrite,
                              ROW_FIELDS)
        except (OSError, StoreError) as exc:
            print(f"compare_engines: {exc}", file=sys.stderr)
            return 2
        try:
            rows, configs = run_all(ns.densities, ns.taus, ns.dts, seeds, ns.window,
                                    ns.workers, replay, store=store)
        except StoreError as exc:
            print(f"compare_engines: {exc}", file=sys.stderr)
            return 2
        finally:
            store.close()
        elapsed = time.perf_counter() - t0
    summaries = summarize(rows)
    match = match_table(rows, summaries, ns.densities, ns.taus, ns.dts, METRICS)

    header = (f"RIPNA ({_options()}), event engine tau {', '.join(map(str, ns.taus))} s "
              f"vs stepped engine dt {', '.join(map(str, ns.dts))} s; densities "
              f"{', '.join(map(str, ns.densities))}; window {ns.window:g} s; seeds "
              f"{seeds[0]}..{seeds[-1]} ({len(seeds)} per configuration); other "
              f"parameters at their defaults; {elapsed / 60:.1f} min on {ns.workers} workers")
    table = markdown(summaries, replay)
    paired = paired_differences(rows, ns.densities, ns.taus, ns.dts)
    matches = (match_markdown(match, ns.densities)
               + metric_markdown(match, summaries, ns.densities) + paired_markdown(paired))
    print(header)
    print()
    print(table)
    print(matches)
    if replay:
        print("\nreplay: exact = exact incidents (overlapping the window) of the stepped runs' "
              "own trajectories, summed over seeds; missed = no sampled incident of the pair "
              "overlaps it; split = overlapped by two or more; merged = sampled incidents "
              "covering two or more exact ones")

    out = Path(ns.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    with writing(out / "compare_engines.md"):
        (out / "compare_engines.md").write_text(
            f"{header}\n\ncommand: python -m analysis.compare_engines {' '.join(command)}\n\n"
            f"{table}\n{matches}\n", encoding="utf-8")
    write_csv(out / "compare_engines.csv", summaries, seeds, ns.window)
    doc = {"command": command, "seeds": seeds, "densities": ns.densities,
           "taus": ns.taus, "dts": ns.dts, "window": ns.window, "law": LAW,
           "params": configs, "summary": summaries, "match": match, "paired": paired,
           "runs": rows,
           "elapsed_s": elapsed, "workers": ns.workers,
           **({"reanalysed_with": argv_list} if ns.from_json else {})}
    write_json(out / "compare_engines.json", doc)
    write_provenance(out, "analysis.compare_engines", argv)
    if not ns.no_plot:
        try:
            plot(out / "compare_engines.png", summaries, figure_title(seeds, ns.window))
            print(f"\nfigure: {out / 'compare_engines.png'}")
        except PlotUnavailable as exc:
            print(f"\n{exc}: no figure")
    print(f"outputs in {out}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())
