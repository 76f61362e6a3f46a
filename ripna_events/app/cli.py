"""Command line: ``python -m ripna_events.run --density 60`` (or ``ripna-events``).

Runs the random-flights test case (or a scenario file) and prints near misses and
efficiency. ``--json`` prints exactly one JSON document on stdout; ``--out FILE.jsonl``
writes one line per run as each finishes (ripna_events.app.store), and ``--resume`` completes
a killed sweep from that file; ``--replay FILE.html`` writes an exact replay page of
each run (one file per seed when there are several). Every input is checked before the
first run: bad input gets one line on stderr and exit code 2. Progress goes to stderr
(``--quiet``: none).

The flags and the parameters they set are declared in :mod:`.flags` (whose public names
this module re-exports); the flags of a law's own options come from its options block
(``LawOptions.FLAGS``, :func:`law_flags`), so neither module names a law. A flag or
``--set`` that the chosen law, engine or test case does not read gets one warning line
on stderr.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any

from ..engines.common import RunResult, SimulationError
from ..laws import LAWS
from ..model.encounters import PREFIX, builtin
from ..model.params import (
    ParameterError,
    Params,
    legacy_values,
    unit_of,
)
from ..model.scenario import Flight, ScenarioError, load_flights, validate_flights
from . import scn
from .faults import OutputError, guarded, write_stdout

# re-exported (``X as X``): their users import them from here
from .flags import LawFlag as LawFlag
from .flags import UsageError as UsageError
from .flags import build_parser, check_types, shown, validate_params
from .flags import law_flags as law_flags
from .flags import list_params as list_params
from .flags import list_scenarios as list_scenarios
from .flags import not_applicable as not_applicable
from .flags import params_from_args as params_from_args
from .progress import RunProgress, SweepProgress
from .report import bounds, general
from .runner import (
    SUMMARY_FIELDS,
    run_many,
    run_one,
    summarize_paired,
    summarize_rows,
    validate_run,
)
from .store import (
    Plan,
    RunStore,
    StoreError,
    check_rows,
    json_ready,
    normalized,
    read_rows,
    resume_plan,
)

__all__ = [
    "DETAIL", "RUNS_MAX", "SCHEDULER", "SEED_MAX", "WORKERS_MAX", "main", "replay_paths",
    "stored_run", "table",
]


_LABELS = {
    "near_misses": "near misses (incidents < {near_miss} mi)",
    "near_misses_spawn_born": "  of which began at a spawn",
    "distinct_pairs": "distinct pairs in near miss",
    "pair_seconds": "pair-seconds below {near_miss} mi (s)",
    "min_separation": "minimum separation (mi)",
    "efficiency": "efficiency, mean of t_ideal/t_actual",
    "efficiency_median": "efficiency, median",
    "flights_counted": "flights arrived in the window",
    "airborne_at_end": "still airborne at window end",
    "overdue_at_end": "  of which flying > 2 x ideal time",
    "events": "events processed",
    "stale_events": "  stale events skipped",
    "wall_s": "wall time per run (s)",
    "cpu_s": "CPU time per run (s)",
}


def _law_options(params: Params, law: str) -> str:
    """Return the chosen law's own options as the header shows them: ``(rule paper, lam 0.5)``.

    An option added since the digests were first taken is shown only away from the
    value that behaves as before it (:func:`~ripna_events.model.params.legacy_values`).
    """
    spec = LAWS[law]
    if spec.options is None:
        return ""
    block = getattr(params, law)
    since = legacy_values()
    parts = []
    for f in fields(block):
        name = f"{law}.{f.name}"
        if name in since and since[name] == getattr(block, f.name):
            continue
        unit = unit_of(f"{law}.{f.name}")
        parts.append(f"{f.name} {shown(getattr(block, f.name))}"
                     f"{'' if unit == '-' else ' ' + unit}")
    return f" ({', '.join(parts)})"


def _head(params: Params, laws: str, engine: str, seeds: Sequence[int],
          scenario: str | None) -> str:
    """Return the table's first line: the law(s) with their options, the engine, the runs."""
    runs = f"{len(seeds)} run{'' if len(seeds) == 1 else 's'}"
    if scenario and not params.noisy:  # every seed flies the same: name the file only
        what = f"scenario {scenario}, {runs}"
    else:
        what = (f"scenario {scenario}" if scenario
                else f"random flights, density {params.density}")
        which = (f"seed {seeds[0]}" if len(seeds) == 1
                 else f"seeds {seeds[0]}..{seeds[-1]}")
        what += f", {runs}, {which}"
    clock = f"dt {params.dt:g} s" if engine == "stepped" else f"tau {params.tau:g} s"
    return f"ripna_events: law {laws}, engine {engine} {clock}, {what}"


def _label(params: Params, name: str) -> str:
    """Return the table's label of metric ``name``, with the near-miss threshold filled in."""
    return _LABELS[name].format(near_miss=f"{params.near_miss:g}")


def _paired_table(params: Params, law: str, vs: str, engine: str, seeds: Sequence[int],
                  summary: dict[str, dict[str, Any]], other: dict[str, dict[str, Any]],
                  paired: dict[str, dict[str, Any]], scenario: str | None) -> str:
    """Both laws' means and the paired difference (law - vs) with its interval, per metric."""
    laws = f"{law}{_law_options(params, law)} vs {vs}{_law_options(params, vs)}"
    head = _head(params, laws, engine, seeds, scenario)
    diff = f"{law} - {vs}"
    w, dw = max(10, len(law), len(vs)), max(10, len(diff))
    lines = [head, f"paired by seed (the same flights for both laws): {diff}, seed by seed",
             f"{'metric':42s} {law:>{w}s} {vs:>{w}s} {diff:>{dw}s}   {'95% interval':24s} "
             "method"]
    for name in SUMMARY_FIELDS:
        lines.append(f"{_label(params, name):42s} {general(summary[name]['mean']):>{w}s} "
                     f"{general(other[name]['mean']):>{w}s} {_cells(paired[name], dw)}")
    return "\n".join(lines)


def table(params: Params, law: str, engine: str, seeds: Sequence[int],
          summary: dict[str, dict[str, Any]], scenario: str | None) -> str:
    """Return the table the command line prints for ``summary`` (:func:`summarize_rows`)."""
    head = _head(params, f"{law}{_law_options(params, law)}", engine, seeds, scenario)
    lines = [head, f"{'metric':42s} {'mean':>10s}   {'95% interval':24s} method"]
    for name in SUMMARY_FIELDS:
        lines.append(f"{_label(params, name):42s} {_cells(summary[name])}")
    return "\n".join(lines)


def _cells(est: dict[str, Any], width: int = 10) -> str:
    """Return the mean, the interval and its method; without an interval, the note why."""
    mean = f"{general(est['mean']):>{width}s}"
    if est["mean"] is None:
        return mean
    if est["low"] is None or est["high"] is None:  # one run: plainly no interval to explain
        return mean + (f"   ({est['note']})" if est["n"] > 1 else "")
    return f"{mean}   {bounds(est):24s} {est['method']}"


SCHEDULER = re.compile(r"^(local|[a-z][a-z0-9+.-]*://[^\s/]+|[^\s/:]+:\d{1,5})$")
SEED_MAX = 2**63 - 1  # numpy seeds any non-negative integer; this keeps them 64-bit
RUNS_MAX = 1_000_000
WORKERS_MAX = 1024
DETAIL = ("params", "code", "incidents", "flights")  # keys of a stored line beyond to_dict()


def _check_counts(ns: argparse.Namespace) -> None:
    if not 0 <= ns.seed <= SEED_MAX:
        raise UsageError(f"--seed must be in [0, 2**63 - 1], got {ns.seed}")
    if not 1 <= ns.runs <= RUNS_MAX:
        raise UsageError(f"--runs must be in [1, {RUNS_MAX}], got {ns.runs}")
    if ns.seed + ns.runs - 1 > SEED_MAX:
        raise UsageError("--seed + --runs - 1 must not exceed 2**63 - 1")
    if ns.workers is not None and not 1 <= ns.workers <= WORKERS_MAX:
        raise UsageError(f"--workers must be in [1, {WORKERS_MAX}], got {ns.workers}")
    if ns.scheduler is not None and not SCHEDULER.match(ns.scheduler):
        raise UsageError(f"--scheduler must be 'local' or an address such as "
                         f"tcp://host:8786, got {ns.scheduler!r}")
    if ns.resume and not ns.out:
        raise UsageError("--resume needs --out FILE.jsonl (the sweep file to continue)")
    if ns.overwrite and (ns.resume or not ns.out):
        raise UsageError("--overwrite needs --out FILE.jsonl, and not --resume")
    if ns.vs is not None:
        if ns.vs not in LAWS:
            raise UsageError(f"--vs: unknown law {ns.vs!r}; known laws: "
                             f"{', '.join(sorted(LAWS))}")
        if ns.vs == ns.law:
            raise UsageError(f"--vs must name another law than --law ({ns.law})")
        for flag, value in (("--out", ns.out), ("--resume", ns.resume),
                            ("--replay", ns.replay)):
            if value:
                raise UsageError(f"--vs cannot be combined with {flag}; run each law on its "
                                 "own for that")


def _flights(scenario: str, band: tuple[float, float] | None = None) -> list[Flight]:
    """Return the flights of ``--scenario``: a built-in one (``builtin:NAME``) or a file's.

    ``band`` is a BlueSky file's altitude band, ft (:func:`load_flights`).
    """
    if scenario.startswith(PREFIX):
        return builtin(scenario.removeprefix(PREFIX))
    return load_flights(scenario, band)


def _digest(path: str) -> str:
    import hashlib  # here, not at the top: its OpenSSL costs ~3.6 MB that a run need not pay

    if path.startswith(PREFIX):  # a built-in scenario: the digest of its flights
        return hashlib.sha256(repr(_flights(path)).encode()).hexdigest()
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as exc:
        raise ScenarioError(f"cannot read scenario file {path}: {exc.strerror}") from None


def _t_end_guess(params: Params, flights: Sequence[Flight] | None) -> float:
    """Return where a run should end (s).

    Random flights ramp up for density x spawn interval before their window; explicit
    flights open it at their first spawn.
    """
    if flights is None:
        return params.density * params.spawn_interval + params.window
    return min(f.spawn_time for f in flights) + params.window


def _note_plain_core() -> None:
    """Say in one line on stderr that the core is not compiled, and why (if it is not).

    An edited source already got its warning when the package was imported.
    """
    from ..core import _STALE, compiled

    reason = compiled().reason
    if reason is not None and not _STALE:
        print(f"ripna_events: note: {reason}", file=sys.stderr, flush=True)


def _is_file(path: str) -> bool:
    """Whether ``path`` is a file; False for a path that cannot even be looked at."""
    try:
        return Path(path).is_file()
    except OSError:  # RunStore.open says why
        return False


def _error(exc: BaseException | str) -> int:
    print(f"ripna_events: error: {exc}", file=sys.stderr)
    return 2


def replay_paths(path: str, seeds: Sequence[int]) -> dict[int, Path]:
    """Return where ``--replay path`` writes each seed's page.

    ``path`` itself for one run, else ``stem-seedN`` plus the suffix beside it. Raises
    UsageError for a folder or a missing parent folder.

    >>> {k: str(v) for k, v in replay_paths("run.html", [3, 4]).items()}
    {3: 'run-seed3.html', 4: 'run-seed4.html'}
    """
    base = Path(path)
    if len(seeds) == 1:
        paths = {seeds[0]: base}
    else:
        paths = {s: base.with_name(f"{base.stem}-seed{s}{base.suffix}") for s in seeds}
    for target in paths.values():
        try:
            if target.is_dir() or not base.name:
                raise UsageError(f"--replay: {target} is a folder; give a file name such as "
                                 "run.html")
            if not target.parent.is_dir():
                raise UsageError(f"--replay: folder {target.parent} does not exist")
        except OSError as exc:  # a name too long, a loop of links: unwritable for anyone
            raise UsageError(f"--replay: cannot write {target}: {exc.strerror}") from None
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code (0 ok, 2 bad input, 1 a failed run or output).

    An output that cannot be written (a full disk, a locked path) is one line on stderr
    and exit 1; a closed stdout ends quietly (:func:`ripna_events.app.faults.guarded`).
    """
    return guarded("ripna_events", lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    try:
        parser = build_parser()
        ns = parser.parse_args(argv)
        if ns.list_params or ns.list_scenarios:
            print(list_params() if ns.list_params else list_scenarios())
            return 0
        check_types(parser, ns)
        params = params_from_args(ns)
        validate_params(ns, params)
        _check_counts(ns)
        flights = scn.load(ns, _flights)
        if flights is not None:
            validate_flights(flights, params)
        if ns.vs is not None:
            validate_run(params, ns.vs, ns.engine)
        seeds = [ns.seed + k for k in range(ns.runs)]
        record = {**params.to_dict(), "law": ns.law, "engine": ns.engine, "seeds": seeds,
                  "scenario": ns.scenario,
                  "scenario_sha256": _digest(ns.scenario) if ns.scenario else None}
        plan = Plan({}, list(seeds))
        if ns.resume and _is_file(ns.out):
            # check the stored runs before the file is touched
            contents = read_rows(ns.out)
            check_rows(ns.out, contents)
            plan = resume_plan(contents.rows, record, seeds)
        replays = replay_paths(ns.replay, seeds) if ns.replay else {}
        if ns.replay and Path(ns.replay).suffix.lower() in (".mp4", ".gif"):
            from .movie import problem

            if why := problem(ns.replay, ns.movie_range, ns.movie_speed):
                raise UsageError(why)
        elif ns.movie_range is not None or ns.movie_speed is not None:
            raise UsageError("--movie-range and --movie-speed need --replay FILE.mp4 or .gif")
        store = (RunStore.open(ns.out, resume=ns.resume, overwrite=ns.overwrite)
                 if ns.out else None)
    except (UsageError, ParameterError, ScenarioError, StoreError) as exc:
        return _error(exc)
    ignored = not_applicable(ns)
    if ignored:
        print(f"ripna_events: warning: not used by law {ns.law} on the {ns.engine} engine, "
              f"ignored: {', '.join(ignored)}", file=sys.stderr)
    if ns.resume and not ns.quiet:
        print(f"ripna_events: {ns.out}: kept {len(plan.done)} of {len(seeds)} runs, "
              f"running {len(plan.missing)}", file=sys.stderr, flush=True)
    _note_plain_core()
    if store is not None and store.torn:
        print(f"ripna_events: {store.torn_note}", file=sys.stderr)
    rows: dict[int, dict[str, Any]] = {s: stored_run(row) for s, row in plan.done.items()}
    # a line holds its own seed; the sweep's list of seeds would make lines grow with it
    line_params = {k: v for k, v in record.items() if k != "seeds"}

    def keep(res: RunResult) -> None:
        if res.seed in replays:
            _write_replay(res, replays[res.seed], ns, params)
        if ns.export_scn:
            scn.export(ns, params, flights, res)
        if store is not None:
            rows[res.seed] = stored_run(store.append({"params": line_params,
                                                    **res.to_dict(detail=True)}))
        else:
            rows[res.seed] = normalized(res.to_dict())

    vs_rows: dict[int, dict[str, Any]] = {}

    def keep_vs(res: RunResult) -> None:
        vs_rows[res.seed] = normalized(res.to_dict())

    try:
        try:
            _run(ns, params, plan, seeds, flights, keep, record=bool(replays))
            if ns.vs is not None:
                other = argparse.Namespace(**{**vars(ns), "law": ns.vs})
                _run(other, params, Plan({}, list(seeds)), seeds, flights, keep_vs)
        finally:
            if store is not None:
                store.close()
    except (ScenarioError, UsageError) as exc:
        return _error(exc)
    except ParameterError as exc:
        return _error(exc)
    except StoreError as exc:
        print(f"ripna_events: output failed: {exc}", file=sys.stderr)
        return 1
    except (SimulationError, RuntimeError) as exc:
        print(f"ripna_events: simulation failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        where = f"; the finished runs are in {ns.out} (--resume continues)" if ns.out else ""
        print(f"ripna_events: interrupted{where}", file=sys.stderr)
        return 130
    runs = [rows[s] for s in seeds]
    summary = summarize_rows(runs)
    if ns.vs is not None:
        others = [vs_rows[s] for s in seeds]
        vs = {"law": ns.vs, "runs": others, "summary": summarize_rows(others)}
        paired = summarize_paired(runs, others)
        if ns.json:
            doc = {"params": record, "runs": runs, "summary": summary, "vs": vs,
                   "paired": paired}
            write_stdout(json.dumps(json_ready(doc), sort_keys=True, indent=1))
        else:
            write_stdout(_paired_table(params, ns.law, ns.vs, ns.engine, seeds, summary,
                                       vs["summary"], paired, ns.scenario))
        return 0
    if ns.json:
        doc = {"params": record, "runs": runs, "summary": summary}
        write_stdout(json.dumps(json_ready(doc), sort_keys=True, indent=1))
    else:
        write_stdout(table(params, ns.law, ns.engine, seeds, summary, ns.scenario))
    return 0


def stored_run(row: dict[str, Any]) -> dict[str, Any]:
    """Return a stored line without the detail that ``--json``'s runs leave out."""
    return {k: v for k, v in row.items() if k not in DETAIL}


def _write_replay(res: RunResult, path: Path, ns: argparse.Namespace, params: Params) -> None:
    """Write the replay page of a recorded run; OutputError when the file cannot be written."""
    from .viewer import write_replay

    title = (f"ripna_events replay: {ns.scenario or f'density {params.density}'}, "
             f"law {ns.law}, {ns.engine} engine, seed {res.seed}")
    try:
        if path.suffix.lower() in (".mp4", ".gif"):
            from .movie import SPEED, parse_range, write_movie

            write_movie(res, path, *parse_range(ns.movie_range), speed=ns.movie_speed or SPEED,
                        title=title.removeprefix("ripna_events replay: "),
                        progress=None if ns.quiet else sys.stderr)
        else:
            write_replay(res, path, title)
    except OSError as exc:
        raise OutputError(f"--replay: cannot write {path}: {exc.strerror or exc}") from None
    if not ns.quiet:
        what = "movie" if path.suffix.lower() in (".mp4", ".gif") else "replay"
        print(f"{what} written to {path}", file=sys.stderr, flush=True)


def _run(ns: argparse.Namespace, params: Params, plan: Plan, seeds: Sequence[int],
         flights: Sequence[Flight] | None, keep: Callable[[RunResult], None],
         record: bool = False) -> None:
    """Run the missing seeds of ``plan``, handing each result to ``keep`` as it comes.

    ``record`` keeps the segment chains (for replays).
    """
    if not plan.missing:
        return
    if len(plan.missing) == 1 and ns.scheduler is None:  # one run: progress within it
        bar = None if ns.quiet else RunProgress(sys.stderr, _t_end_guess(params, flights),
                                                f"seed {plan.missing[0]}")
        try:
            keep(run_one(params, plan.missing[0], ns.law, ns.engine, flights, record=record,
                         progress=bar, checked=True))
        finally:
            if bar is not None:
                bar.close()
        if not ns.quiet and len(seeds) > 1:
            print(f"run {len(seeds)}/{len(seeds)} done (seed {plan.missing[0]})",
                  file=sys.stderr, flush=True)
        return
    sweep = None if ns.quiet else SweepProgress(sys.stderr, len(seeds), len(plan.done))

    def finished(done: int, total: int, res: RunResult) -> None:
        keep(res)
        if sweep is not None:
            sweep(done, total, res)

    try:
        run_many(params, plan.missing, ns.law, ns.engine, flights, ns.workers, ns.scheduler,
                 finished, record=record, checked=True)
    finally:
        if sweep is not None:
            sweep.close()


if __name__ == "__main__":
    sys.exit(main())
