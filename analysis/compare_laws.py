"""Compare the guidance laws on the random-flights test case with the exact event engine.

    python -m analysis.compare_laws                              # 6 laws x 3 densities x 20 seeds
    python -m analysis.compare_laws --seeds 3 --densities 20     # quick look
    python -m analysis.compare_laws --resume                     # continue a killed comparison

Every law flies the same seeds, so the same traffic (common random numbers): no avoidance,
RIPNA with the paper's and the gradient turn rule, SGTA, MVP and VO, each with its default
parameters. The table gives, per law and density, the mean and 95 % interval over the
seeds of near misses (and how many began at a spawn), distinct pairs, pair-seconds below
the near-miss separation, the minimum separation, the mean and median efficiency, the
overdue flights and the CPU time per run, with the paper's Table I values beside RIPNA
and SGTA. As every law flies the same flights, a second table gives per density the paired
difference RIPNA (paper rule) minus each other law, seed by seed, with its 95 % interval
(``compare_laws_paired``). Both are written as markdown and CSV under --out-dir, with
every run (seed and every parameter) as a JSON line in ``runs.jsonl`` as it finishes and as
a CSV row in ``runs.csv``; ``--resume`` keeps the runs already in ``runs.jsonl`` and runs
only the rest. The figure (near misses against efficiency, one point per law and density, with 95 %
intervals) needs matplotlib; without it the data are still written.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

from ripna_events import Params, RunResult
from ripna_events.app.faults import guarded, writing
from ripna_events.app.report import fixed, interval
from ripna_events.app.store import StoreError
from ripna_events.model.params import flatten

from ._report import (
    CellRunner,
    add_resume_flags,
    error_bars,
    estimate_of,
    ints,
    paired_of,
    pyplot_or_skip,
    value,
    write_csv,
    write_json,
    write_provenance,
    write_table,
)
from .reproduce_paper import PAPER_T1, paper_pair

# (label, law, overrides by parameter name, as Params.updated takes them) of every column
CONFIGS: dict[str, tuple[str, str, dict[str, Any]]] = {
    "none": ("no avoidance", "none", {}),
    "ripna": ("RIPNA (paper rule)", "ripna", {"ripna.rule": "paper"}),
    "ripna-gradient": ("RIPNA (gradient rule)", "ripna", {"ripna.rule": "gradient"}),
    "sgta": ("SGTA", "sgta", {}),
    "mvp": ("MVP", "mvp", {}),
    "vo": ("VO", "vo", {}),
}

# per-run metrics reported, with the scale they are shown in
COLUMNS = (("near_misses", "near misses", 1.0), ("near_misses_spawn_born", "at a spawn", 1.0),
           ("distinct_pairs", "distinct pairs", 1.0), ("pair_seconds", "pair-seconds", 1.0),
           ("min_separation", "min sep. (mi)", 1.0), ("efficiency", "efficiency %", 100.0),
           ("efficiency_median", "median eff. %", 100.0),
           ("overdue_at_end", "overdue", 1.0), ("cpu_s", "CPU s", 1.0))


def _fmt(results: Sequence[RunResult], key: str, scale: float) -> str:
    """Format a metric as ``mean [low, high]``.

    Two decimals, one for pair-seconds and CPU seconds from 100 up.
    """
    e = estimate_of(results, key, scale)
    digits = 1 if key in ("pair_seconds", "cpu_s") and e.mean is not None and e.mean >= 100 else 2
    return interval(e, partial(fixed, digits=digits))


def _paper(n: int, config: str) -> tuple[str, str]:
    """Return the paper's Table I (near misses, efficiency %) for RIPNA and SGTA columns."""
    return paper_pair(PAPER_T1.get(n), config)


def table(cells: dict[tuple[int, str], list[RunResult]], seeds: int) -> tuple[list[str],
                                                                             list[list[str]]]:
    """Return the comparison table's header and rows."""
    header = ["N", "law", *[c[1] for c in COLUMNS], "paper near misses", "paper eff. %"]
    rows = []
    for (n, config), res in cells.items():
        rows.append([str(n), CONFIGS[config][0], *[_fmt(res, k, s) for k, _, s in COLUMNS],
                     *_paper(n, config)])
    return header, rows


REFERENCE = "ripna"  # the column every other law is paired against


def paired_table(cells: dict[tuple[int, str], list[RunResult]],
                 ) -> tuple[list[str], list[list[str]]]:
    """Return the header and rows of the paired differences RIPNA (paper rule) - each law.

    Per density and law, each metric's per-seed difference over the seeds both flew (the
    same flights), mean [95 % interval] by the metric's paired method; efficiencies in
    percentage points. Empty when RIPNA (paper rule) is not among the columns.
    """
    header = ["N", "difference", *[c[1] for c in COLUMNS]]
    rows = []
    for (n, config), res in cells.items():
        ref = cells.get((n, REFERENCE))
        if config == REFERENCE or ref is None:
            continue
        cols = []
        for key, _, scale in COLUMNS:
            e = paired_of(ref, res, key, scale)
            digits = 1 if key == "pair_seconds" and e.mean is not None and abs(e.mean) >= 100 else 2
            cols.append(interval(e, partial(fixed, digits=digits)))
        rows.append([str(n), f"{CONFIGS[REFERENCE][0]} - {CONFIGS[config][0]}", *cols])
    return header, rows


def write_outputs(out: Path, cells: dict[tuple[int, str], list[RunResult]], seeds: int,
                  base: Params) -> str:
    """compare_laws.md / .csv (the table), the paired differences and runs.csv (one per run).

    The paired differences against RIPNA (paper rule) are compare_laws_paired.md / .csv.
    """
    header, rows = table(cells, seeds)
    text = write_table(out, "compare_laws",
                       f"Guidance laws on the random-flights test case, event engine, {seeds} "
                       "seeds per cell (the same for every law), mean [95 % interval]",
                       header, rows)
    header, rows = paired_table(cells)
    if rows:
        text += "\n" + write_table(
            out, "compare_laws_paired",
            f"Paired differences RIPNA (paper rule) - law, seed by seed ({seeds} seeds, the "
            "same flights), mean [95 % interval]; efficiencies in percentage points",
            header, rows)
    defaults = flatten(base.to_dict())  # law options by their dotted names
    runs = []
    for (n, config), res in cells.items():
        _, law, over = CONFIGS[config]
        cell = flatten(base.updated({"density": n, **over}).to_dict())
        changed = {k: v for k, v in cell.items() if v != defaults[k]}
        runs += [[config, law, n, r.seed, *[value(r, k) for k, _, _ in COLUMNS], r.wall_s,
                  json.dumps(changed, sort_keys=True)] for r in res]
    write_csv(out / "runs.csv", ["config", "law", "density", "seed",
                                 *[k for k, _, _ in COLUMNS], "wall_s", "params_changed"], runs)
    return text


def figure(path: Path, cells: dict[tuple[int, str], list[RunResult]], seeds: int) -> None:
    """Near misses against mean efficiency, one point per law and density (95 % intervals)."""
    plt = pyplot_or_skip()
    if plt is None:
        return
    fig, ax = plt.subplots(figsize=(8, 5.5))
    markers = {20: "o", 40: "s", 60: "^"}
    colours = {c: f"C{k}" for k, c in enumerate(CONFIGS)}
    seen: set[str] = set()
    for (n, config), res in cells.items():
        nm = estimate_of(res, "near_misses")
        ef = estimate_of(res, "efficiency", 100.0)
        if nm.mean is None or ef.mean is None:
            continue
        xerr = error_bars([(ef.mean, ef.low, ef.high)], 0.0, 100.0)
        yerr = error_bars([(nm.mean, nm.low, nm.high)], 0.0)  # no count below 0
        label = CONFIGS[config][0] if config not in seen else None
        seen.add(config)
        ax.errorbar([ef.mean], [nm.mean], xerr=xerr, yerr=yerr,
                    marker=markers.get(n, "D"), color=colours[config], capsize=3, ms=6,
                    ls="none", label=label)
        ax.annotate(f"{n}", (ef.mean, nm.mean), textcoords="offset points",
                    xytext=(5, 4), fontsize=7, color=colours[config])
    # symmetric log: logarithmic above 1 near miss per run, linear from 0 to 1, so that an
    # interval reaching down to 0 is drawn whole (a log axis would cut it off)
    ax.set_yscale("symlog", linthresh=1.0, linscale=0.5)
    ax.set_ylim(bottom=0.0)
    ax.set(xlabel="mean efficiency (%)",
           ylabel="near misses per run (log scale above 1, linear below)",
           title=f"Guidance laws, random flights, {seeds} seeds per point "
                 "(label: density; 95 % intervals)")
    ax.grid(alpha=0.3, which="both")
    if seen:
        ax.legend(fontsize=8)
    fig.tight_layout()
    with writing(path):
        fig.savefig(path, dpi=120)
    plt.close(fig)
    print(f"figure written to {path}")


def main(argv: Sequence[str] | None = None) -> int:
    """Run the comparison; returns an exit code."""
    return guarded("compare_laws", lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.compare_laws",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=20, help="runs per cell (default 20)")
    ap.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--densities", default="20,40,60", help="densities (default 20,40,60)")
    ap.add_argument("--configs", default=",".join(CONFIGS),
                    help="laws, of: " + ", ".join(CONFIGS) + " (default: all)")
    ap.add_argument("--window", type=float, default=None,
                    help="measurement window, s (default: the run default, 3000 s)")
    ap.add_argument("--workers", type=int, default=None,
                    help="worker processes (default: this machine's cores)")
    ap.add_argument("--out-dir", default="results/compare_laws",
                    help="where outputs go (default results/compare_laws)")
    ap.add_argument("--figure", default=None,
                    help="figure path (default OUT_DIR/compare_laws.png)")
    ap.add_argument("--no-plot", action="store_true",
                    help="write data only, no PNG (default: a PNG where matplotlib is "
                         "installed)")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress on stderr (default: progress)")
    add_resume_flags(ap)
    ns = ap.parse_args(argv)
    configs = [c for c in ns.configs.split(",") if c]
    unknown = [c for c in configs if c not in CONFIGS]
    if unknown:
        print(f"compare_laws: unknown law column(s): {', '.join(unknown)}; known: "
              f"{', '.join(CONFIGS)}", file=sys.stderr)
        return 2
    try:
        densities = ints(ns.densities)
        base = Params() if ns.window is None else Params(window=ns.window)
        base.validate()
        for n in densities:
            replace(base, density=n).validate()
    except ValueError as exc:
        print(f"compare_laws: {exc}", file=sys.stderr)
        return 2
    if ns.seeds < 1:
        print("compare_laws: --seeds must be at least 1", file=sys.stderr)
        return 2
    out = Path(ns.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    seeds = [ns.seed + k for k in range(ns.seeds)]
    t0 = time.perf_counter()
    try:
        run = CellRunner(seeds, ns.workers, out, ns.quiet, ns.resume, "compare_laws", CONFIGS,
                         tag_width=6, overwrite=ns.overwrite)
        cells: dict[tuple[int, str], list[RunResult]] = {}
        try:
            for n in densities:
                for c in configs:
                    cells[(n, c)] = run.cell(f"N={n}", c, replace(base, density=n))
        finally:
            run.close()
    except StoreError as exc:
        print(f"compare_laws: {exc}", file=sys.stderr)
        return 2
    print(write_outputs(out, cells, len(seeds), base))
    if not ns.no_plot:
        figure(Path(ns.figure) if ns.figure else out / "compare_laws.png", cells, len(seeds))
    meta = {"seeds": seeds, "densities": densities, "configs": configs,
            "params": base.to_dict(), "elapsed_s": time.perf_counter() - t0}
    write_json(out / "meta.json", meta)
    write_provenance(out, "analysis.compare_laws", argv)
    print(f"done in {meta['elapsed_s']:.0f} s; outputs in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
