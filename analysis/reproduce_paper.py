"""Reproduce George & Ghose's Tables I-IV and Figs. 4-5 with ripna_events.

    python analysis/reproduce_paper.py                 # everything, 20 seeds per cell
    python analysis/reproduce_paper.py --tables 1 --seeds 5 --densities 20,40

Every cell runs the same seeds for every law (common random numbers) on the exact event
engine. Each table prints the paper's value beside ours (mean and 95 % interval) and is
also written as markdown and CSV under --out-dir, with all per-run results (seed and
every parameter) as JSON lines in ``runs.jsonl``, one line as each run finishes. A
killed reproduction continues with ``--resume``: the runs already in ``runs.jsonl`` are
kept, only the missing ones run, and the tables come out as an uninterrupted
reproduction's (timings aside). Figures need the optional ``plot`` extra (matplotlib);
without it their data are still written as CSV.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from ripna_events import LAWS, Params, RunResult, estimate, run_many
from ripna_events.engines import EventEngine
from ripna_events.runner import result_from_row
from ripna_events.store import RunStore, StoreError, resume_plan

# paper values: Table I (near misses, efficiency %), Table II (s per run), III, IV
PAPER_T1 = {  # N: (SGTA nm, RIPNA nm, SGTA eff, RIPNA eff)
    20: (1.95, 1.35, 99.45, 99.09), 40: (7.05, 3.75, 97.94, 97.64),
    60: (17.85, 12.65, 94.38, 96.39)}
PAPER_T2 = {20: (673, 68), 40: (1711, 200), 60: (3009, 396)}  # N: (SGTA s, RIPNA s)
PAPER_T3 = {0.0: (1.95, 1.35, 99.45, 99.09), 0.1: (8.65, 1.35, 99.58, 98.99),
            0.2: (12.50, 1.55, 99.79, 99.08), 0.3: (14.10, 1.95, 99.44, 99.02)}
PAPER_T4 = {0.0: (1.95, 1.35, 99.45, 99.09), 5.0: (10.40, 1.80, 99.92, 99.01),
            10.0: (13.30, 1.85, 99.96, 99.08), 15.0: (14.60, 2.25, 99.99, 99.06)}

# (label, law, overrides) of the columns we run
CONFIGS = {
    "ripna": ("RIPNA (paper rule)", "ripna", {"rule": "paper"}),
    "ripna-gradient": ("RIPNA (gradient rule)", "ripna", {"rule": "gradient"}),
    "sgta": ("SGTA", "sgta", {}),
    "none": ("no avoidance", "none", {}),
}


class Runner:
    """Runs cells, writing every run to ``runs.jsonl`` as it finishes.

    Resuming, it reuses the runs already there.
    """

    def __init__(self, seeds: Sequence[int], workers: int | None, out: Path, quiet: bool,
                 resume: bool = False):
        self.seeds = list(seeds)
        self.workers = workers
        self.out = out
        self.quiet = quiet
        self.store = RunStore.open(out / "runs.jsonl", resume=resume)
        if self.store.torn:
            print(f"reproduce_paper: {self.store.path}: dropped a torn last line (a run cut "
                  "off mid-write); that run is done again", file=sys.stderr)

    def cell(self, tag: str, config: str, params: Params) -> list[RunResult]:
        """Return the runs of cell ``tag``: ``config`` over ``params``."""
        label, law, over = CONFIGS[config]
        p = replace(params, **over)
        record = {**p.to_dict(), "law": law}
        plan = resume_plan(self.store.rows, record, self.seeds, ignore=(),
                           belongs=lambda r: r.get("cell") == tag and r.get("config") == config)
        rows = dict(plan.done)

        def finished(done: int, total: int, r: RunResult) -> None:
            rows[r.seed] = self.store.append({"cell": tag, "config": config, "params": record,
                                              **r.to_dict()})

        t0 = time.perf_counter()
        if plan.missing:
            run_many(p, plan.missing, law, "event", workers=self.workers, progress=finished)
        if not self.quiet:
            kept = f" ({len(plan.done)} kept)" if plan.done else ""
            print(f"  {tag:24s} {label:22s} {len(self.seeds)} runs{kept} "
                  f"{time.perf_counter() - t0:6.1f} s", file=sys.stderr, flush=True)
        # every table is computed from the rows as stored, fresh or resumed alike
        return [result_from_row(rows[s]) for s in self.seeds]

    def close(self) -> None:
        """Close runs.jsonl (each row is already on disk)."""
        self.store.close()


def _est(results: Sequence[RunResult], key: str, scale: float = 1.0) -> str:
    vals = []
    for r in results:
        v = r.metrics.to_dict()[key] if key in r.metrics.to_dict() else getattr(r, key)
        vals.append(None if v is None else v * scale)
    e = estimate(vals)
    if e.mean is None:
        return "-"
    if e.low is None:
        return f"{e.mean:.2f}"
    return f"{e.mean:.2f} [{e.low:.2f}, {e.high:.2f}]"


def _avoidable(results: Sequence[RunResult]) -> str:
    vals = [r.metrics.near_misses - r.metrics.near_misses_spawn_born for r in results]
    e = estimate(vals)
    assert e.mean is not None
    return f"{e.mean:.2f}" if e.low is None else f"{e.mean:.2f} [{e.low:.2f}, {e.high:.2f}]"


def _write(out: Path, name: str, header: Sequence[str], rows: Sequence[Sequence[Any]],
           title: str) -> str:
    md = [f"**{title}**", "", "| " + " | ".join(header) + " |",
          "|" + "---|" * len(header)]
    md += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    text = "\n".join(md) + "\n"
    (out / f"{name}.md").write_text(text, encoding="utf-8")
    with (out / f"{name}.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    print(text)
    return text


def _paper_pair(values: tuple[float, float, float, float] | None,
                config: str) -> tuple[str, str]:
    """Return the paper's (near misses, efficiency %) for a column.

    From (SGTA nm, RIPNA nm, SGTA eff, RIPNA eff); "-" where the paper has no such
    column.
    """
    if values is None:
        return "-", "-"
    if config.startswith("ripna"):
        return f"{values[1]:.2f}", f"{values[3]:.2f}"
    if config == "sgta":
        return f"{values[0]:.2f}", f"{values[2]:.2f}"
    return "-", "-"


def table1(run: Runner, base: Params, densities: Sequence[int], configs: Sequence[str],
           ) -> dict[tuple[int, str], list[RunResult]]:
    """Table I (near misses, efficiency) and the data for Table II."""
    cells: dict[tuple[int, str], list[RunResult]] = {}
    rows = []
    for n in densities:
        for c in configs:
            res = run.cell(f"table1 N={n}", c, replace(base, density=n))
            cells[(n, c)] = res
            p_nm, p_eff = _paper_pair(PAPER_T1.get(n), c)
            rows.append([n, CONFIGS[c][0], p_nm, _est(res, "near_misses"), _avoidable(res),
                         p_eff, _est(res, "efficiency", 100.0),
                         _est(res, "efficiency_median", 100.0)])
    _write(run.out, "table1",
           ["N", "law", "paper near misses", "near misses", "not spawn-born",
            "paper eff. %", "efficiency %", "median eff. %"], rows,
           f"Table I: random flights, {len(run.seeds)} runs per cell (mean [95 % interval])")
    return cells


def table2(run: Runner, cells: dict[tuple[int, str], list[RunResult]],
           densities: Sequence[int]) -> None:
    """Table II: computation time per run (from the Table I runs)."""
    rows = []
    for n in densities:
        row: list[Any] = [n]
        paper = PAPER_T2.get(n, ("-", "-"))
        cpu = {}
        for c in ("sgta", "ripna"):
            res = cells.get((n, c))
            cpu[c] = estimate(r.cpu_s for r in res).mean if res else None
            row += [paper[0] if c == "sgta" else paper[1],
                    _est(res, "wall_s") if res else "-", _est(res, "cpu_s") if res else "-"]
        ratio = (cpu["sgta"] / cpu["ripna"]) if cpu["sgta"] and cpu["ripna"] else None
        row.append("-" if ratio is None else f"{ratio:.2f}")
        rows.append(row)
    _write(run.out, "table2",
           ["N", "paper SGTA s", "SGTA wall s", "SGTA CPU s", "paper RIPNA s", "RIPNA wall s",
            "RIPNA CPU s", "SGTA/RIPNA CPU"], rows,
           "Table II: computation time per run (wall and CPU seconds, this machine)")


def noise_table(run: Runner, base: Params, field: str, levels: Sequence[float],
                paper: dict[float, tuple[float, float, float, float]], name: str,
                unit: str, configs: Sequence[str],
                done: dict[tuple[int, str], list[RunResult]]) -> None:
    """Tables III (position noise) and IV (heading noise) at N = 20.

    The noise-free row reuses the Table I runs at N = 20 when they were made (``done``).
    """
    rows = []
    for lev in levels:
        for c in configs:
            res = done.get((20, c)) if lev == 0.0 else None
            if res is None:
                res = run.cell(f"{name} {field}={lev:g}", c,
                               replace(base, density=20, **{field: lev}))
            p_nm, p_eff = _paper_pair(paper.get(lev), c)
            rows.append([f"{lev:g}", CONFIGS[c][0], p_nm, _est(res, "near_misses"),
                         _avoidable(res), p_eff, _est(res, "efficiency", 100.0)])
    title = {"table3": "Table III: position noise", "table4": "Table IV: heading noise"}[name]
    _write(run.out, name,
           [f"sigma ({unit})", "law", "paper near misses", "near misses", "not spawn-born",
            "paper eff. %", "efficiency %"], rows,
           f"{title}, N = 20, {len(run.seeds)} runs per cell")


SENSITIVITY = (  # (label, column, overrides): RIPNA, one change from the SPEC defaults
    ("defaults (rule paper, tau 0.5 s, capture 1 mi, eps 0.05 rad)", "ripna", {}),
    ("rule gradient", "ripna-gradient", {}),
    ("tau 0.1 s", "ripna", {"tau": 0.1}),
    ("tau 0.25 s", "ripna", {"tau": 0.25}),
    ("tau 1 s", "ripna", {"tau": 1.0}),
    ("capture 0.5 mi", "ripna", {"capture": 0.5}),
    ("capture 2 mi", "ripna", {"capture": 2.0}),
    ("epsilon 0 (exact Dubins CS)", "ripna", {"epsilon": 0.0}),
    ("epsilon 0.1 rad", "ripna", {"epsilon": 0.1}),
    ("t_ideal to D's centre", "ripna", {"ideal_time": "centre"}),
)


def sensitivity(run: Runner, base: Params, densities: Sequence[int]) -> None:
    """RIPNA's answers under each unstated choice, one change at a time."""
    rows = []
    for n in densities:
        for label, column, over in SENSITIVITY:
            # the column's own overrides (its rule) apply first; a row may not reset them
            assert not set(over) & set(CONFIGS[column][2]), label
            res = run.cell(f"sens N={n} {label[:14]}", column,
                           replace(base, density=n, **over))
            rows.append([n, label, _est(res, "near_misses"), _avoidable(res),
                         _est(res, "efficiency", 100.0), _est(res, "efficiency_median", 100.0),
                         _est(res, "overdue_at_end"), _est(res, "min_separation"),
                         _est(res, "cpu_s")])
    _write(run.out, "sensitivity",
           ["N", "RIPNA setting", "near misses", "not spawn-born", "efficiency %",
            "median eff. %", "overdue at end", "min sep. (mi)", "CPU s"], rows,
           f"Sensitivity of RIPNA to the choices the paper leaves open, "
           f"{len(run.seeds)} runs per cell")


def fig4(run: Runner, base: Params, r_sens: Sequence[float], r_dess: Sequence[float],
         plot: bool) -> None:
    """Fig. 4: near misses and efficiency against R_sen and R_des (N = 20, lambda = 0.5)."""
    rows = []
    for rd in r_dess:
        for rs in r_sens:
            res = run.cell(f"fig4 Rsen={rs:g} Rdes={rd:g}", "ripna",
                           replace(base, density=20, r_sen=rs, r_des=rd, lam=0.5))
            nm = estimate(r.metrics.near_misses for r in res)
            ef = estimate(None if r.metrics.efficiency is None else 100 * r.metrics.efficiency
                          for r in res)
            rows.append([rs, rd, nm.mean, nm.low, nm.high, ef.mean, ef.low, ef.high])
    header = ["r_sen", "r_des", "near_misses", "nm_low", "nm_high", "efficiency_pct",
              "eff_low", "eff_high"]
    with (run.out / "fig4.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    print(f"Fig. 4 data written to {run.out / 'fig4.csv'}")
    if not plot:
        return
    plt = _pyplot()
    if plt is None:
        return
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for rd in r_dess:
        pts = [r for r in rows if r[1] == rd]
        xs = [r[0] for r in pts]
        axes[0].errorbar(xs, [r[2] for r in pts], yerr=_err(pts, 2), marker="o",
                         capsize=3, label=f"R_des = {rd:g} mi")
        axes[1].errorbar(xs, [r[5] for r in pts], yerr=_err(pts, 5), marker="o",
                         capsize=3, label=f"R_des = {rd:g} mi")
    axes[0].set(xlabel="R_sen (mi)", ylabel="near misses per run", title="(a) near misses")
    axes[1].set(xlabel="R_sen (mi)", ylabel="efficiency (%)", title="(b) efficiency")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"N = 20, lambda = 0.5, {len(run.seeds)} runs per point (95 % intervals)")
    fig.tight_layout()
    fig.savefig(run.out / "fig4.png", dpi=120)
    print(f"Fig. 4 written to {run.out / 'fig4.png'}")


def _err(pts: Sequence[Sequence[Any]], k: int) -> list[list[float]]:
    lo = [0.0 if p[k + 1] is None else p[k] - p[k + 1] for p in pts]
    hi = [0.0 if p[k + 2] is None else p[k + 2] - p[k] for p in pts]
    return [lo, hi]


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (pip install 'ripna_events[plot]'): "
              "figure skipped, data written as CSV", file=sys.stderr)
        return None
    return plt


def fig5(out: Path, base: Params, seed: int, at: float | None, plot: bool) -> None:
    """Fig. 5: a snapshot of a density-40 run: circles, aircraft, sensor discs, tracks."""
    params = replace(base, density=40)
    eng = EventEngine(params, seed, None, "ripna", record=True)
    res = eng.run()
    t = at if at is not None else res.window_start + 0.5 * (res.window_end - res.window_start)
    chains = res.chains or {}
    modes = res.modes or {}
    rows = []
    for ident, chain in chains.items():
        for seg, t0, t1 in chain:
            if t0 <= t <= t1:
                p = seg.position(t)
                mode = _mode_at(modes.get(ident, ()), t)
                rows.append((ident, p.x, p.y, seg.heading(t), mode))
    with (out / "fig5.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(["seed", "t", "ident", "x", "y", "heading", "mode"])
        for r in rows:
            w.writerow([seed, t, *r])
    print(f"Fig. 5 snapshot at t = {t:.1f} s (seed {seed}): {len(rows)} aircraft, "
          f"{sum(1 for r in rows if r[4] == 'avoid')} avoiding; data in {out / 'fig5.csv'}")
    if not plot:
        return
    plt = _pyplot()
    if plt is None:
        return
    fig, ax = plt.subplots(figsize=(7, 7))
    for radius in (params.outer_radius, params.inner_radius):
        ax.add_patch(plt.Circle((0, 0), radius, fill=False, ls="--", color="0.5"))
    for ident, x, y, _, mode in rows:
        track = [seg.position(s) for seg, t0, t1 in chains[ident]
                 for s in _times(max(t0, t - 300.0), min(t1, t)) if t1 >= t - 300.0]
        ax.plot([q.x for q in track], [q.y for q in track], lw=0.8,
                color="tab:red" if mode == "avoid" else "tab:blue")
        ax.add_patch(plt.Circle((x, y), params.r_sen, fill=False, lw=0.4, color="0.6"))
        ax.plot([x], [y], marker="o", ms=4, color="tab:red" if mode == "avoid" else "k")
    ax.set_aspect("equal")
    ax.set(xlim=(-130, 130), ylim=(-130, 130), xlabel="x (mi)", ylabel="y (mi)",
           title=f"Random flights, N = 40, t = {t:.0f} s (red: avoiding; tracks: last 300 s)")
    fig.tight_layout()
    fig.savefig(out / "fig5.png", dpi=120)
    print(f"Fig. 5 written to {out / 'fig5.png'}")


def _times(a: float, b: float, step: float = 5.0) -> list[float]:
    if b < a:
        return []
    n = max(1, int((b - a) / step))
    return [a + (b - a) * k / n for k in range(n + 1)]


def _mode_at(log: Sequence[tuple[float, str, int]], t: float) -> str:
    mode = "?"
    for t0, m, _ in log:
        if t0 <= t:
            mode = m
        else:
            break
    return mode


def _floats(text: str) -> list[float]:
    return [float(x) for x in text.split(",") if x.strip()]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the selected tables and figures; returns an exit code."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="runs per cell (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--tables", default="1,2,3,4", help="which tables (default 1,2,3,4)")
    ap.add_argument("--figs", default="4,5", help="which figures (default 4,5)")
    ap.add_argument("--densities", default="20,40,60", help="Table I densities")
    ap.add_argument("--configs", default=None,
                    help="columns: " + ", ".join(CONFIGS) + " (default: all available)")
    ap.add_argument("--r-sen", default="6,8,10,12,15", help="Fig. 4 sensor ranges (mi)")
    ap.add_argument("--r-des", default="4,5,6,7", help="Fig. 4 desired separations (mi)")
    ap.add_argument("--sensitivity", action="store_true",
                    help="also run the sensitivity table (rule, tau, capture, epsilon, ...)")
    ap.add_argument("--sens-densities", default="20,40", help="sensitivity densities")
    ap.add_argument("--workers", type=int, default=None, help="worker processes")
    ap.add_argument("--out-dir", default="results/paper", help="where outputs go")
    ap.add_argument("--no-plot", action="store_true", help="write data only, no PNGs")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--resume", action="store_true",
                    help="keep the runs already in OUT_DIR/runs.jsonl and run only the rest")
    ns = ap.parse_args(argv)
    configs = ns.configs.split(",") if ns.configs else [
        c for c in CONFIGS if CONFIGS[c][1] in LAWS]
    unknown = [c for c in configs if c not in CONFIGS or CONFIGS[c][1] not in LAWS]
    if unknown:
        print(f"reproduce_paper: unknown or unavailable column(s): {', '.join(unknown)}",
              file=sys.stderr)
        return 2
    out = Path(ns.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seeds = [ns.seed + k for k in range(ns.seeds)]
    base = Params()
    try:
        run = Runner(seeds, ns.workers, out, ns.quiet, ns.resume)
    except StoreError as exc:
        print(f"reproduce_paper: {exc}", file=sys.stderr)
        return 2
    tables = set(ns.tables.split(",")) if ns.tables else set()
    figs = set(ns.figs.split(",")) if ns.figs else set()
    densities = [int(x) for x in ns.densities.split(",")]
    t0 = time.perf_counter()
    try:
        _tables(run, base, tables, densities, configs, ns)
    except StoreError as exc:
        print(f"reproduce_paper: {exc}", file=sys.stderr)
        return 2
    finally:
        run.close()
    if "5" in figs:
        fig5(out, base, ns.seed, None, not ns.no_plot)
    meta = {"seeds": seeds, "tables": sorted(tables), "figs": sorted(figs),
            "sensitivity": ns.sensitivity,
            "densities": densities, "configs": configs, "params": base.to_dict(),
            "elapsed_s": time.perf_counter() - t0}
    (out / "meta.json").write_text(json.dumps(meta, indent=1, sort_keys=True), "utf-8")
    print(f"done in {meta['elapsed_s']:.0f} s; outputs in {out}")
    return 0


def _tables(run: Runner, base: Params, tables: set[str], densities: Sequence[int],
            configs: Sequence[str], ns: argparse.Namespace) -> None:
    """Every table, the sensitivity study and Fig. 4, as the command line asks."""
    figs = set(ns.figs.split(",")) if ns.figs else set()
    cells: dict[tuple[int, str], list[RunResult]] = {}
    if "1" in tables or "2" in tables:
        cells = table1(run, base, densities, configs)
    if "2" in tables:
        table2(run, cells, densities)
    noisy = [c for c in configs if c != "none"]
    if "3" in tables:
        noise_table(run, base, "pos_noise", [0.0, 0.1, 0.2, 0.3], PAPER_T3, "table3", "mi",
                    noisy, cells)
    if "4" in tables:
        noise_table(run, base, "heading_noise_deg", [0.0, 5.0, 10.0, 15.0], PAPER_T4,
                    "table4", "deg", noisy, cells)
    if ns.sensitivity:
        sensitivity(run, base, [int(x) for x in ns.sens_densities.split(",")])
    if "4" in figs:
        fig4(run, base, _floats(ns.r_sen), _floats(ns.r_des), not ns.no_plot)


if __name__ == "__main__":
    sys.exit(main())
