"""What the analysis scripts share.

That is option lists, figures, tables and files, stored cells of runs, and the engine
comparison's match statistics.

Number and interval formatting (``mean [low, high]``) lives in the package, in
:mod:`ripna_events.app.report`, because the command line uses it too; this module builds on
it and on :mod:`ripna_events.app.store`, and the package never imports it. Everything here
but :class:`CellRunner` is pure or writes only the file it is given. Units: miles,
seconds.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import shlex
import subprocess
import sys
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import IO, Any, Protocol

from ripna_events import Estimate, Params, RunResult, estimate, method_of, run_many
from ripna_events.app.faults import OutputError, writing
from ripna_events.app.runner import result_from_row
from ripna_events.app.store import (
    RUN_FIELDS,
    RunStore,
    StoreError,
    check_rows,
    read_rows,
    resume_plan,
)
from ripna_events.core import code_identity

# ---------------------------------------------------------------------------------------
# option lists
# ---------------------------------------------------------------------------------------


def floats(text: str) -> list[float]:
    """Return the numbers of a comma-separated list; empty items are skipped.

    >>> floats("0.1, 0.5,,1")
    [0.1, 0.5, 1.0]
    """
    return [float(v) for v in text.split(",") if v.strip()]


def ints(text: str) -> list[int]:
    """Return the whole numbers of a comma-separated list; empty items are skipped.

    >>> ints("20,40,")
    [20, 40]
    """
    return [int(v) for v in text.split(",") if v.strip()]


# ---------------------------------------------------------------------------------------
# figures
# ---------------------------------------------------------------------------------------

MISSING_PLOT = "matplotlib is not installed (pip install 'ripna_events[plot]')"


class PlotUnavailable(ImportError):
    """matplotlib (the ``plot`` extra) is not installed; the message says how to get it."""


def pyplot() -> Any:
    """Return ``matplotlib.pyplot`` on the file-only Agg backend.

    It is imported on first use so that the scripts run, and write their data, without
    the ``plot`` extra.

    Raises :class:`PlotUnavailable` when matplotlib is missing.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:
        raise PlotUnavailable(MISSING_PLOT) from exc
    return plt


def pyplot_or_skip(consequence: str = "figure skipped, data written as CSV") -> Any:
    """Return :func:`pyplot`, or None after one line on stderr if matplotlib is missing.

    The line says that matplotlib is missing and what follows (``consequence``).
    """
    try:
        return pyplot()
    except PlotUnavailable as exc:
        print(f"{exc}: {consequence}", file=sys.stderr)
        return None


def error_bars(estimates: Iterable[Sequence[float | None]], bottom: float | None = None,
               top: float | None = None) -> list[list[float]]:
    """Return matplotlib's ``yerr`` (or ``xerr``) for (mean, low, high) triples.

    These are the distances below and above each mean, 0 where there is no interval (or
    no mean). ``bottom`` and ``top`` clip the interval to the metric's range (a count's
    interval stops at 0, an efficiency's at 100 %).

    >>> error_bars([(2.0, 1.5, 3.0), (1.0, None, None)])
    [[0.5, 0.0], [1.0, 0.0]]
    >>> error_bars([(0.5, -0.2, 1.2)], bottom=0.0)
    [[0.5], [0.7]]
    """
    below, above = [], []
    for mean, low, high in estimates:
        if low is not None and bottom is not None:
            low = max(low, bottom)
        if high is not None and top is not None:
            high = min(high, top)
        below.append(0.0 if mean is None or low is None else mean - low)
        above.append(0.0 if mean is None or high is None else high - mean)
    return [below, above]


# ---------------------------------------------------------------------------------------
# tables and files
# ---------------------------------------------------------------------------------------


def markdown_table(header: Sequence[Any], rows: Iterable[Sequence[Any]]) -> str:
    """Return a markdown table (no trailing newline); every cell is written with ``str``.

    >>> print(markdown_table(["N", "law"], [[20, "ripna"]]))
    | N | law |
    |---|---|
    | 20 | ripna |
    """
    lines = ["| " + " | ".join(str(c) for c in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def write_csv(path: Path, header: Sequence[Any], rows: Iterable[Sequence[Any]]) -> None:
    """Write a CSV file of a header line and ``rows`` (None is written as an empty field)."""
    with writing(path), path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def write_dict_csv(path: Path, fields: Sequence[str],
                   rows: Iterable[Mapping[str, Any]]) -> None:
    """Write a CSV file with the columns ``fields``, one line per mapping in ``rows``."""
    with writing(path), path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)


def write_table(out: Path, name: str, title: str, header: Sequence[Any],
                rows: Sequence[Sequence[Any]]) -> str:
    """Write ``name.md`` and ``name.csv`` in folder ``out``; return the markdown text.

    ``name.md`` holds the bold title, a blank line and the table; ``name.csv`` the same
    cells.
    """
    text = f"**{title}**\n\n{markdown_table(header, rows)}\n"
    with writing(out / f"{name}.md"):
        (out / f"{name}.md").write_text(text, encoding="utf-8")
    write_csv(out / f"{name}.csv", header, rows)
    return text


def write_json(path: Path, doc: Mapping[str, Any]) -> None:
    """Write ``doc`` as indented JSON with sorted keys.

    Values JSON lacks are written as strings. This is how every script records its seeds
    and parameters.
    """
    with writing(path):
        path.write_text(json.dumps(doc, indent=1, sort_keys=True, default=str),
                        encoding="utf-8")


ROOT = Path(__file__).resolve().parent.parent  # the project's folder


def commit() -> str:
    """Return the checkout's commit (short hash), ``+dirty`` if the package differs from it.

    Only the package and its build count: what computes the results and their timings.
    ``unknown`` outside a git checkout.
    """
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, check=True,
                              capture_output=True, text=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no",
                                "--", "ripna_events", "setup.py"], cwd=ROOT,
                               check=True, capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def machine() -> dict[str, Any]:
    """Return the machine a measurement runs on: cores, Python version and platform."""
    return {"cores": os.cpu_count(), "python": platform.python_version(),
            "platform": platform.platform(terse=True)}


def provenance(command: str) -> dict[str, Any]:
    """Return what a stored output records of how it was made: commit, command, machine."""
    return {"commit": commit(), "command": command, "machine": machine(),
            "date": time.strftime("%Y-%m-%d", time.gmtime())}


def write_provenance(out: Path, prog: str, argv: Sequence[str] | None) -> None:
    """Write ``out/provenance.json``: the commit, the command ``python -m PROG ARGV``, the machine.

    ``argv`` None stands for the process's own arguments.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    write_json(out / "provenance.json", provenance(f"python -m {prog} {shlex.join(args)}"))


class JsonLines:
    """A JSON-lines file that rows are appended to, each line flushed as it is written.

    Unlike :class:`ripna_events.app.store.RunStore` it writes rows exactly as :mod:`json`
    does, inf and nan included (convergence rows carry an unbounded efficiency gap), and
    keeps what the file already holds. Use it as a context manager or call ``close``.
    """

    def __init__(self, path: Path) -> None:
        self.path = path
        with writing(path):
            self._fh: IO[str] = path.open("a", encoding="utf-8")
        self._failed = False

    def append(self, row: Mapping[str, Any]) -> None:
        """Write ``row`` and this code's ``code`` as one line (keys sorted) and flush it."""
        try:
            with writing(self.path):
                line = json.dumps({**row, "code": code_identity()}, sort_keys=True)
                self._fh.write(line + "\n")
                self._fh.flush()
        except OutputError:
            self._failed = True
            raise

    def close(self) -> None:
        """Close the file (a second failure after a failed append is not reported)."""
        try:
            with writing(self.path):
                self._fh.close()
        except OutputError:
            if not self._failed:
                raise

    def __enter__(self) -> JsonLines:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def resumable_lines(path: Path, kinds: Mapping[str, str],
                    same: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Return the rows of a JSON-lines file that a resumed study keeps: all, or none.

    As :func:`ripna_events.app.store.check_rows` does for sweep files: every row must be
    of this code (``code``), hold the fields of ``kinds`` and equal ``same`` on its
    keys (the study's settings); otherwise :class:`StoreError` names the first line that
    is not. A torn last line (no newline: a kill mid-write) is dropped with a note on
    stderr, as :func:`read_json_lines` does.
    """
    contents = read_rows(path)
    if contents.torn:
        print(f"{path}: dropped an incomplete last line", file=sys.stderr)
    check_rows(path, contents, kinds)
    for line, row in zip(contents.lines, contents.rows, strict=True):
        for name, want in same.items():
            if row.get(name) != want:
                raise StoreError(f"{path}: line {line}: {name} is {row.get(name)!r}, not "
                                 f"{want!r} as now; the file was left as it is")
    return [dict(r) for r in contents.rows]


def refuse_to_replace(path: Path) -> None:
    """Raise :class:`StoreError` if ``path`` holds lines.

    A study neither resumed nor overwritten must not silently replace one.
    """
    if path.is_file() and path.stat().st_size > 0:
        held = sum(1 for line in path.read_bytes().splitlines() if line.strip())
        raise StoreError(f"{path} already holds {held} line(s): --resume continues that "
                         "study, --overwrite replaces it")


def start_or_resume(path: Path, resume: bool, overwrite: bool, kinds: Mapping[str, str],
                    same: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Return the rows a resumed study keeps from ``path``, or [] for a study started afresh.

    With ``resume`` and a file, its rows (:func:`resumable_lines`, with ``kinds`` and
    ``same``). Otherwise a file that holds lines is refused (:class:`StoreError`) unless
    ``overwrite`` says to replace it, and a study not resumed starts from an empty file.
    """
    if resume and path.is_file():
        return resumable_lines(path, kinds, same)
    if not overwrite:
        refuse_to_replace(path)
    if not resume:
        path.parent.mkdir(parents=True, exist_ok=True)
        with writing(path):
            path.write_text("", encoding="utf-8")
    return []


def read_json_lines(path: Path) -> list[Any]:
    """Return the rows of a JSON-lines file.

    A line that does not parse (torn by a kill) is dropped, with a note on stderr, so
    that its row is made again.
    """
    rows = []
    for line in path.read_text(encoding="utf-8").splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:
            print(f"{path}: dropped an incomplete line", file=sys.stderr)
    return rows


# ---------------------------------------------------------------------------------------
# metrics of runs, and cells of runs kept in runs.jsonl
# ---------------------------------------------------------------------------------------


def value(result: RunResult, key: str) -> float | None:
    """Return metric ``key`` of a run as a float, None where the run has none.

    ``key`` is a :class:`ripna_events.model.metrics.Metrics` field, or a field of the result
    such as ``cpu_s``.
    """
    metrics = result.metrics.to_dict()
    v = metrics[key] if key in metrics else getattr(result, key)
    return None if v is None else float(v)


def estimate_of(results: Iterable[RunResult], key: str, scale: float = 1.0) -> Estimate:
    """Mean and 95 % interval over runs of metric ``key`` times ``scale`` (> 0).

    The interval is that of the metric's own method (:func:`method_of`), on the metric's
    own scale (an efficiency in [0, 1]), then scaled.
    """
    return estimate((value(r, key) for r in results), method_of(key)).scaled(scale)


def paired_of(results: Sequence[RunResult], others: Sequence[RunResult], key: str,
              scale: float = 1.0) -> Estimate:
    """Mean and 95 % interval of the per-seed difference ``results - others`` of ``key``.

    Seeds in only one of the two, and missing values, are left out; the method is the
    metric's paired one (:func:`method_of` with ``paired=True``), then scaled.
    """
    by_seed = {r.seed: value(r, key) for r in others}
    diffs = []
    for r in results:
        a, b = value(r, key), by_seed.get(r.seed)
        if a is not None and b is not None:
            diffs.append(a - b)
    return estimate(diffs, method_of(key, paired=True)).scaled(scale)


def add_resume_flags(ap: argparse.ArgumentParser, file: str = "OUT_DIR/runs.jsonl",
                     what: str = "runs") -> None:
    """Add ``--overwrite`` and ``--resume``, the flags of a resumable output ``file``.

    ``what`` names what each of its lines holds (runs, cases), as the help says it.
    """
    ap.add_argument("--overwrite", action="store_true",
                    help=f"replace an {file} that already holds {what} (without it, and "
                         "without --resume, such a file is refused; default: refuse)")
    ap.add_argument("--resume", action="store_true",
                    help=f"keep the {what} already in {file} and run only the rest "
                         "(default: start afresh)")


def open_runs(path: Path, resume: bool, prog: str, overwrite: bool = False,
              kinds: Mapping[str, str] = RUN_FIELDS) -> RunStore:
    """:meth:`RunStore.open`, telling stderr (as ``prog``) when a torn line was dropped.

    As on the command line, a file that holds runs is refused unless ``resume`` (then
    every row must be of this code and hold the fields of ``kinds``) or ``overwrite``.
    """
    store = RunStore.open(path, resume=resume, overwrite=overwrite, kinds=kinds)
    if store.torn:
        print(f"{prog}: {store.torn_note}", file=sys.stderr)
    return store


class Cells(Protocol):
    """Where a study's tables get their cells: a :class:`CellRunner` or :class:`StoredCells`."""

    seeds: list[int]

    @property
    def out(self) -> Path | None:
        """Where the tables are written; None: they are only returned."""
        ...

    def cell(self, tag: str, config: str, params: Params) -> list[RunResult]:
        """Every seed of column ``config`` at ``params`` (its overrides applied)."""
        ...


class StoredCells:
    """The cells of a study read back from its ``runs.jsonl``; nothing is run.

    This is how the docs re-render a study's tables from the data kept under docs/data.
    ``out`` is None: the tables are returned, not written. A cell that the file does not
    hold in full raises :class:`KeyError` naming it.
    """

    def __init__(self, path: Path, seeds: Sequence[int],
                 configs: Mapping[str, tuple[str, str, dict[str, Any]]]) -> None:
        self.path = path
        self.seeds = list(seeds)
        self.configs = configs
        self.rows = read_rows(path).rows

    @property
    def out(self) -> Path | None:
        """None: a stored study's tables are returned, not written."""
        return None

    def cell(self, tag: str, config: str, params: Params) -> list[RunResult]:
        """Return every seed of column ``config`` at ``params``, as stored."""
        _, law, over = self.configs[config]
        record = {**params.updated(over).to_dict(), "law": law}
        plan = resume_plan(self.rows, record, self.seeds, ignore=(),
                           belongs=lambda r: r.get("cell") == tag and r.get("config") == config)
        if plan.missing:
            raise KeyError(f"{self.path}: cell {tag!r} column {config!r} lacks seeds "
                           f"{list(plan.missing)}")
        return [result_from_row(plan.done[s]) for s in self.seeds]


class CellRunner:
    """Runs cells of a study on the event engine.

    A cell is every seed of one column at one set of parameters. Each run is written to
    ``out/runs.jsonl`` as it finishes; resuming, the runs already there (same cell,
    column and parameters) are kept and not run again.

    ``configs`` maps each column to its (label, law, parameter overrides).
    """

    def __init__(self, seeds: Sequence[int], workers: int | None, out: Path, quiet: bool,
                 resume: bool, prog: str, configs: Mapping[str, tuple[str, str, dict[str, Any]]],
                 tag_width: int = 24, overwrite: bool = False) -> None:
        self.seeds = list(seeds)
        self.workers = workers
        self.out = out
        self.quiet = quiet
        self.configs = configs
        self.tag_width = tag_width
        self.store = open_runs(out / "runs.jsonl", resume, prog, overwrite)

    def cell(self, tag: str, config: str, params: Params) -> list[RunResult]:
        """Return every seed of column ``config`` at ``params`` (its overrides applied).

        The runs are the rows read back from runs.jsonl, fresh or kept alike; ``tag``
        names the cell.
        """
        label, law, over = self.configs[config]
        p = params.updated(over)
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
            print(f"  {tag:{self.tag_width}s} {label:22s} {len(self.seeds)} runs{kept} "
                  f"{time.perf_counter() - t0:6.1f} s", file=sys.stderr, flush=True)
        return [result_from_row(rows[s]) for s in self.seeds]

    def close(self) -> None:
        """Close runs.jsonl (every row is already on disk)."""
        self.store.close()


# ---------------------------------------------------------------------------------------
# the engine comparison's match statistics
# ---------------------------------------------------------------------------------------
# A row is one run: {"density", "engine" ("event" or "stepped"), "setting" (tau or dt, s),
# "seed", one value per metric}. A summary is one configuration: {"density", "engine",
# "setting", and per metric and for "cpu_s" an estimate {"mean", "low", "high"}}.

TIE = 1e-9  # relative: values this close count as equal


def inside_interval(x: float | None, est: Mapping[str, Any]) -> bool:
    """Return whether ``x`` lies in the 95 % interval of ``est``, up to a relative ``TIE``.

    A single run's estimate has no interval: then ``x`` must equal its mean.

    >>> inside_interval(1.0, {"mean": 2.0, "low": 1.0, "high": 3.0})
    True
    """
    if x is None or est["mean"] is None:
        return False
    slack = TIE * max(1.0, abs(est["mean"]))  # rounding: 1 - 4e-16 is 1
    if est["low"] is None:
        return bool(abs(x - est["mean"]) <= slack)
    return bool(est["low"] - slack <= x <= est["high"] + slack)


def interval_failures(a: Mapping[str, Any], b: Mapping[str, Any],
                      metrics: Sequence[str]) -> list[str]:
    """Return the metrics for which one summary's mean lies outside the other's 95 % interval."""
    return [m for m in metrics
            if not (inside_interval(a[m]["mean"], b[m]) and inside_interval(b[m]["mean"], a[m]))]


def interval_match(a: Mapping[str, Any], b: Mapping[str, Any], metrics: Sequence[str]) -> bool:
    """Each summary's mean inside the other's 95 % interval, for every metric."""
    return not interval_failures(a, b, metrics)


def paired_match(rows_a: Sequence[Mapping[str, Any]], rows_b: Sequence[Mapping[str, Any]],
                 metrics: Sequence[str]) -> bool:
    """Return whether the 95 % interval of the per-seed differences a - b contains 0.

    That is up to an absolute ``TIE``, for every metric; seeds in only one of the two, and
    missing values, are left out, and a metric left with no difference fails.
    """
    by_seed = {r["seed"]: r for r in rows_b}
    for m in metrics:
        diffs = [ra[m] - by_seed[ra["seed"]][m] for ra in rows_a
                 if ra["seed"] in by_seed and ra[m] is not None
                 and by_seed[ra["seed"]][m] is not None]
        est = estimate(diffs, method_of(m, paired=True))
        if est.mean is None:
            return False
        lo = est.low if est.low is not None else est.mean
        hi = est.high if est.high is not None else est.mean
        if not lo - TIE <= 0.0 <= hi + TIE:
            return False
    return True


def group_runs(rows: Iterable[Mapping[str, Any]],
               ) -> dict[tuple[int, str, float], list[Mapping[str, Any]]]:
    """Group the rows by (density, engine, setting), each group in the order of ``rows``."""
    out: dict[tuple[int, str, float], list[Mapping[str, Any]]] = {}
    for r in rows:
        out.setdefault((r["density"], r["engine"], r["setting"]), []).append(r)
    return out


def _largest_prefix(flags: Mapping[float, bool]) -> float | None:
    """Return the largest setting at and below which every setting's flag is set."""
    needed = None
    for setting in sorted(flags):
        if not flags[setting]:
            break
        needed = setting
    return needed


def match_table(rows: Sequence[Mapping[str, Any]], summaries: Sequence[Mapping[str, Any]],
                densities: Sequence[int], taus: Sequence[float], dts: Sequence[float],
                metrics: Sequence[str]) -> dict[str, Any]:
    """Tabulate how the stepped engine's step dt matches the event engine's period tau.

    For every event period tau and stepped step dt: whether they match at each density
    (both definitions), the dt each definition needs (the largest tested dt at and below
    which every tested dt matches at every density), and the equal-accuracy cost ratio
    (stepped CPU seconds per run at that dt over the event engine's at tau, per density).

    Keys are ``f"{tau:g}"`` and, inside, ``f"{dt:g}"``; ``interval_failures`` lists the
    metrics that fail the interval match for each dt and density, and
    ``dt_needed_by_metric`` the dt that the interval match needs metric by metric.
    """
    groups = group_runs(rows)
    summ = {(s["density"], s["engine"], s["setting"]): s for s in summaries}
    out: dict[str, Any] = {}
    for tau in taus:
        per: dict[str, Any] = {}
        for kind in ("interval", "paired"):
            ok = {}
            for dt in dts:
                flags = []
                for d in densities:
                    e, s = ("event", tau), ("stepped", dt)
                    if kind == "interval":
                        flags.append(interval_match(summ[(d, *e)], summ[(d, *s)], metrics))
                    else:
                        flags.append(paired_match(groups[(d, *s)], groups[(d, *e)], metrics))
                ok[dt] = flags
            needed = _largest_prefix({dt: all(flags) for dt, flags in ok.items()})
            ratios = None
            if needed is not None:
                ratios = {d: summ[(d, "stepped", needed)]["cpu_s"]["mean"]
                          / summ[(d, "event", tau)]["cpu_s"]["mean"] for d in densities}
            per[kind] = {"match": {f"{dt:g}": v for dt, v in ok.items()},
                         "dt_needed": needed, "cost_ratio": ratios}
        fails = {f"{dt:g}": {str(d): interval_failures(summ[(d, "event", tau)],
                                                       summ[(d, "stepped", dt)], metrics)
                             for d in densities} for dt in dts}
        per["interval_failures"] = fails
        per["dt_needed_by_metric"] = {
            m: _largest_prefix({dt: not any(m in fails[f"{dt:g}"][str(d)] for d in densities)
                                for dt in dts})
            for m in metrics}
        out[f"{tau:g}"] = per
    return out
