"""Reproduce George & Ghose's Tables I-IV and Figs. 4-5 with ripna_events.

    python -m analysis.reproduce_paper                 # everything, 20 seeds per cell
    python -m analysis.reproduce_paper --tables 1 --seeds 5 --densities 20,40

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
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

from ripna_events import LAWS, Params, RunResult, estimate, method_of
from ripna_events.app.faults import guarded, writing
from ripna_events.app.report import fixed, interval
from ripna_events.app.store import StoreError
from ripna_events.engines import EventEngine

from ._report import (
    CellRunner,
    Cells,
    add_resume_flags,
    error_bars,
    estimate_of,
    floats,
    ints,
    markdown_table,
    paired_of,
    pyplot_or_skip,
    write_csv,
    write_json,
    write_provenance,
    write_table,
)

# paper values: Table I (near misses, efficiency %), Table II (s per run), III, IV
PAPER_T1 = {  # N: (SGTA nm, RIPNA nm, SGTA eff, RIPNA eff)
    20: (1.95, 1.35, 99.45, 99.09), 40: (7.05, 3.75, 97.94, 97.64),
    60: (17.85, 12.65, 94.38, 96.39)}
PAPER_T2 = {20: (673, 68), 40: (1711, 200), 60: (3009, 396)}  # N: (SGTA s, RIPNA s)
PAPER_T3 = {0.0: (1.95, 1.35, 99.45, 99.09), 0.1: (8.65, 1.35, 99.58, 98.99),
            0.2: (12.50, 1.55, 99.79, 99.08), 0.3: (14.10, 1.95, 99.44, 99.02)}
PAPER_T4 = {0.0: (1.95, 1.35, 99.45, 99.09), 5.0: (10.40, 1.80, 99.92, 99.01),
            10.0: (13.30, 1.85, 99.96, 99.08), 15.0: (14.60, 2.25, 99.99, 99.06)}

# (label, law, overrides by parameter name, as Params.updated takes them) of the columns
CONFIGS: dict[str, tuple[str, str, dict[str, Any]]] = {
    "ripna": ("RIPNA (paper rule)", "ripna", {"ripna.rule": "paper"}),
    "ripna-gradient": ("RIPNA (gradient rule)", "ripna", {"ripna.rule": "gradient"}),
    "sgta": ("SGTA", "sgta", {}),
    "none": ("no avoidance", "none", {}),
}


def _est(results: Sequence[RunResult], key: str, scale: float = 1.0) -> str:
    return interval(estimate_of(results, key, scale), fixed)


def _avoidable(results: Sequence[RunResult]) -> str:
    """Near misses that did not begin at a spawn, ``mean [low, high]``."""
    e = estimate((r.metrics.near_misses - r.metrics.near_misses_spawn_born for r in results),
                 method_of("near_misses"))
    assert e.mean is not None
    return interval(e, fixed)


def _write(out: Path | None, name: str, header: Sequence[str], rows: Sequence[Sequence[Any]],
           title: str) -> str:
    """Write and print table ``name`` in folder ``out``; with ``out`` None only return it."""
    if out is None:
        return f"**{title}**\n\n{markdown_table(header, rows)}\n"
    text = write_table(out, name, title, header, rows)
    print(text)
    return text


def paper_pair(values: tuple[float, float, float, float] | None,
               config: str) -> tuple[str, str]:
    """Return the paper's (near misses, efficiency %) for a column.

    ``values`` is (SGTA nm, RIPNA nm, SGTA eff, RIPNA eff); "-" where the paper has no
    such column.
    """
    if values is None:
        return "-", "-"
    if config.startswith("ripna"):
        return f"{values[1]:.2f}", f"{values[3]:.2f}"
    if config == "sgta":
        return f"{values[0]:.2f}", f"{values[2]:.2f}"
    return "-", "-"


def table1(run: Cells, base: Params, densities: Sequence[int], configs: Sequence[str],
           ) -> tuple[dict[tuple[int, str], list[RunResult]], str]:
    """Table I (near misses, efficiency) and the data for Table II: (cells, the table).

    Every law flies the same seeds, so each law's row also gives its paired difference
    from SGTA, seed by seed (this law minus SGTA), where SGTA is among ``configs``.
    """
    cells = {(n, c): run.cell(f"table1 N={n}", c, replace(base, density=n))
             for n in densities for c in configs}
    rows = []
    for n in densities:
        for c in configs:
            res = cells[(n, c)]
            p_nm, p_eff = paper_pair(PAPER_T1.get(n), c)
            sgta = cells.get((n, "sgta")) if c != "sgta" else None
            rows.append([n, CONFIGS[c][0], p_nm, _est(res, "near_misses"), _avoidable(res),
                         p_eff, _est(res, "efficiency", 100.0),
                         _est(res, "efficiency_median", 100.0),
                         _paired(res, sgta, "near_misses"),
                         _paired(res, sgta, "efficiency", 100.0)])
    text = _write(run.out, "table1",
           ["N", "law", "paper near misses", "near misses", "not spawn-born",
            "paper eff. %", "efficiency %", "median eff. %", "near misses - SGTA (paired)",
            "eff. % - SGTA (paired)"], rows,
           f"Table I: random flights, {len(run.seeds)} runs per cell (mean [95 % interval]; "
           "the paired columns: this law minus SGTA, seed by seed)")
    return cells, text


def _paired(results: Sequence[RunResult], others: Sequence[RunResult] | None, key: str,
            scale: float = 1.0) -> str:
    """Return the paired difference ``results - others`` of ``key`` as ``mean [low, high]``.

    Without ``others`` (SGTA's own row, or no SGTA in the table), ``-``.
    """
    return "-" if others is None else interval(paired_of(results, others, key, scale), fixed)


def table2(run: Cells, cells: dict[tuple[int, str], list[RunResult]],
           densities: Sequence[int]) -> str:
    """Table II: computation time per run (from the Table I runs); returns the table."""
    rows = []
    for n in densities:
        row: list[Any] = [n]
        paper = PAPER_T2.get(n, ("-", "-"))
        cpu = {}
        for c in ("sgta", "ripna"):
            res = cells.get((n, c))
            cpu[c] = estimate_of(res, "cpu_s").mean if res else None
            row += [paper[0] if c == "sgta" else paper[1],
                    _est(res, "wall_s") if res else "-", _est(res, "cpu_s") if res else "-"]
        ratio = (cpu["sgta"] / cpu["ripna"]) if cpu["sgta"] and cpu["ripna"] else None
        row.append("-" if ratio is None else f"{ratio:.2f}")
        rows.append(row)
    return _write(run.out, "table2",
                  ["N", "paper SGTA s", "SGTA wall s", "SGTA CPU s", "paper RIPNA s",
                   "RIPNA wall s", "RIPNA CPU s", "SGTA/RIPNA CPU"], rows,
                  "Table II: computation time per run (wall and CPU seconds, this machine)")


def noise_table(run: Cells, base: Params, field: str, levels: Sequence[float],
                paper: dict[float, tuple[float, float, float, float]], name: str,
                unit: str, configs: Sequence[str],
                done: dict[tuple[int, str], list[RunResult]]) -> str:
    """Tables III (position noise) and IV (heading noise) at N = 20.

    The noise-free row reuses the Table I runs at N = 20 when they were made (``done``).
    Returns the table.
    """
    rows = []
    for lev in levels:
        for c in configs:
            res = done.get((20, c)) if lev == 0.0 else None
            if res is None:
                res = run.cell(f"{name} {field}={lev:g}", c,
                               base.updated({"density": 20, field: lev}))
            p_nm, p_eff = paper_pair(paper.get(lev), c)
            rows.append([f"{lev:g}", CONFIGS[c][0], p_nm, _est(res, "near_misses"),
                         _avoidable(res), p_eff, _est(res, "efficiency", 100.0)])
    title = {"table3": "Table III: position noise", "table4": "Table IV: heading noise"}[name]
    return _write(run.out, name,
                  [f"sigma ({unit})", "law", "paper near misses", "near misses",
                   "not spawn-born", "paper eff. %", "efficiency %"], rows,
                  f"{title}, N = 20, {len(run.seeds)} runs per cell")


# (label, column, overrides): RIPNA, one change from the defaults
SENSITIVITY: tuple[tuple[str, str, dict[str, Any]], ...] = (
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


def sensitivity(run: Cells, base: Params, densities: Sequence[int]) -> str:
    """RIPNA's answers under each unstated choice, one change at a time; returns the table."""
    rows = []
    for n in densities:
        for label, column, over in SENSITIVITY:
            # the column's own overrides (its rule) apply first; a row may not reset them
            assert not set(over) & set(CONFIGS[column][2]), label
            res = run.cell(f"sens N={n} {label[:14]}", column,
                           base.updated({"density": n, **over}))
            rows.append([n, label, _est(res, "near_misses"), _avoidable(res),
                         _est(res, "efficiency", 100.0), _est(res, "efficiency_median", 100.0),
                         _est(res, "overdue_at_end"), _est(res, "min_separation"),
                         _est(res, "cpu_s")])
    return _write(run.out, "sensitivity",
                  ["N", "RIPNA setting", "near misses", "not spawn-born", "efficiency %",
                   "median eff. %", "overdue at end", "min sep. (mi)", "CPU s"], rows,
                  f"Sensitivity of RIPNA to the choices the paper leaves open, "
                  f"{len(run.seeds)} runs per cell")


def fig4(run: CellRunner, base: Params, r_sens: Sequence[float], r_dess: Sequence[float],
         plot: bool) -> None:
    """Fig. 4: near misses and efficiency against R_sen and R_des (N = 20, lambda = 0.5)."""
    rows = []
    for rd in r_dess:
        for rs in r_sens:
            res = run.cell(f"fig4 Rsen={rs:g} Rdes={rd:g}", "ripna",
                           base.updated({"density": 20, "r_sen": rs, "r_des": rd,
                                         "ripna.lam": 0.5}))
            nm = estimate_of(res, "near_misses")
            ef = estimate_of(res, "efficiency", 100.0)
            rows.append([rs, rd, nm.mean, nm.low, nm.high, ef.mean, ef.low, ef.high])
    header = ["r_sen", "r_des", "near_misses", "nm_low", "nm_high", "efficiency_pct",
              "eff_low", "eff_high"]
    write_csv(run.out / "fig4.csv", header, rows)
    print(f"Fig. 4 data written to {run.out / 'fig4.csv'}")
    if not plot:
        return
    plt = pyplot_or_skip()
    if plt is None:
        return
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for rd in r_dess:
        pts = [r for r in rows if r[1] == rd]
        xs = [r[0] for r in pts]
        axes[0].errorbar(xs, [r[2] for r in pts], yerr=error_bars((p[2:5] for p in pts), 0.0),
                         marker="o", capsize=3, label=f"R_des = {rd:g} mi")
        axes[1].errorbar(xs, [r[5] for r in pts],
                         yerr=error_bars((p[5:8] for p in pts), 0.0, 100.0),
                         marker="o", capsize=3, label=f"R_des = {rd:g} mi")
    axes[0].set(xlabel="R_sen (mi)", ylabel="near misses per run", title="(a) near misses")
    axes[1].set(xlabel="R_sen (mi)", ylabel="efficiency (%)", title="(b) efficiency")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"N = 20, lambda = 0.5, {len(run.seeds)} runs per point (95 % intervals)")
    if NEAR_MISS in r_dess:
        fig.text(0.5, 0.01, FIG4_NOTE, ha="center", va="bottom", fontsize=8, wrap=True)
    fig.tight_layout(rect=(0.0, 0.08 if NEAR_MISS in r_dess else 0.0, 1.0, 1.0))
    with writing(run.out / "fig4.png"):
        fig.savefig(run.out / "fig4.png", dpi=120)
    print(f"Fig. 4 written to {run.out / 'fig4.png'}")


NEAR_MISS = Params().near_miss  # mi
FIG4_NOTE = (
    f"R_des = {NEAR_MISS:g} mi equals the near-miss threshold: pairs that slide along "
    f"ZEM = R_des pass a few thousandths of a mile below {NEAR_MISS:g} mi, again and "
    "again,\nand each dip counts as a near-miss incident of its own, hence more near "
    "misses than with R_des = 4 mi (docs/validation.md, Fig. 4).")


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
    write_csv(out / "fig5.csv", ["seed", "t", "ident", "x", "y", "heading", "mode"],
              ([seed, t, *r] for r in rows))
    print(f"Fig. 5 snapshot at t = {t:.1f} s (seed {seed}): {len(rows)} aircraft, "
          f"{sum(1 for r in rows if r[4] == 'avoid')} avoiding; data in {out / 'fig5.csv'}")
    if not plot:
        return
    plt = pyplot_or_skip()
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
    with writing(out / "fig5.png"):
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


def main(argv: Sequence[str] | None = None) -> int:
    """Run the selected tables and figures; returns an exit code."""
    return guarded("reproduce_paper", lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.reproduce_paper",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="runs per cell (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--tables", default="1,2,3,4", help="which tables (default 1,2,3,4)")
    ap.add_argument("--figs", default="4,5", help="which figures (default 4,5)")
    ap.add_argument("--densities", default="20,40,60",
                    help="Table I densities (default 20,40,60)")
    ap.add_argument("--configs", default=None,
                    help="columns: " + ", ".join(CONFIGS) + " (default: all available)")
    ap.add_argument("--r-sen", default="6,8,10,12,15",
                    help="Fig. 4 sensor ranges, mi (default 6,8,10,12,15)")
    ap.add_argument("--r-des", default="4,5,6,7",
                    help="Fig. 4 desired separations, mi (default 4,5,6,7)")
    ap.add_argument("--sensitivity", action="store_true",
                    help="also run the sensitivity table (rule, tau, capture, epsilon, ...; "
                         "default: not)")
    ap.add_argument("--sens-densities", default="20,40",
                    help="sensitivity densities (default 20,40)")
    ap.add_argument("--workers", type=int, default=None,
                    help="worker processes (default: this machine's cores)")
    ap.add_argument("--out-dir", default="results/paper",
                    help="where outputs go (default results/paper)")
    ap.add_argument("--no-plot", action="store_true",
                    help="write data only, no PNGs (default: PNGs where matplotlib is "
                         "installed)")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress on stderr (default: progress)")
    add_resume_flags(ap)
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
        run = CellRunner(seeds, ns.workers, out, ns.quiet, ns.resume, "reproduce_paper", CONFIGS,
                         overwrite=ns.overwrite)
    except StoreError as exc:
        print(f"reproduce_paper: {exc}", file=sys.stderr)
        return 2
    tables = set(ns.tables.split(",")) if ns.tables else set()
    figs = set(ns.figs.split(",")) if ns.figs else set()
    densities = ints(ns.densities)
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
    write_json(out / "meta.json", meta)
    write_provenance(out, "analysis.reproduce_paper", argv)
    print(f"done in {meta['elapsed_s']:.0f} s; outputs in {out}")
    return 0


def _tables(run: CellRunner, base: Params, tables: set[str], densities: Sequence[int],
            configs: Sequence[str], ns: argparse.Namespace) -> None:
    """Every table, the sensitivity study and Fig. 4, as the command line asks."""
    figs = set(ns.figs.split(",")) if ns.figs else set()
    cells: dict[tuple[int, str], list[RunResult]] = {}
    if "1" in tables or "2" in tables:
        cells, _ = table1(run, base, densities, configs)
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
        sensitivity(run, base, ints(ns.sens_densities))
    if "4" in figs:
        fig4(run, base, floats(ns.r_sen), floats(ns.r_des), not ns.no_plot)


if __name__ == "__main__":
    sys.exit(main())
