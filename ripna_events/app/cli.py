"""Command line: ``python -m ripna_events.run --density 60`` (or ``ripna-events``).

Runs the random-flights test case (or a scenario file) and prints near misses and
efficiency. ``--json`` prints exactly one JSON document on stdout; ``--out FILE.jsonl``
writes one line per run as each finishes (ripna_events.app.store), and ``--resume`` completes
a killed sweep from that file; ``--replay FILE.html`` writes an exact replay page of
each run (one file per seed when there are several). Every input is checked before the
first run: bad input gets one line on stderr and exit code 2. Progress goes to stderr
(``--quiet``: none).
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, NoReturn, cast

from ..engines.common import RunResult, SimulationError
from ..laws import LAWS
from ..laws.ripna import RULES, RipnaOptions
from ..model.params import MPH, ParameterError, Params, canonical_name, default_value
from ..model.scenario import Flight, ScenarioError, validate_flights
from . import scn
from .progress import RunProgress, SweepProgress
from .report import bounds, general
from .runner import ENGINES, SUMMARY_FIELDS, run_many, run_one, summarize_rows, validate_run
from .store import Plan, RunStore, StoreError, json_ready, normalized, read_rows, resume_plan

__all__ = [
    "DETAIL", "RUNS_MAX", "SCHEDULER", "SEED_MAX", "WORKERS_MAX", "UsageError", "main",
    "params_from_args", "replay_paths",
]


class UsageError(Exception):
    """Bad command-line input."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m ripna_events.run",
        description="Exact event-driven simulation of the random-flights collision-avoidance "
                    "test case (George & Ghose). Units: miles, seconds; noise in miles and "
                    "degrees; speeds in mph where stated.",
    )
    d = Params()
    ripna = cast(RipnaOptions, d.ripna)
    p.add_argument("--density", type=int, default=d.density,
                   help=f"aircraft airborne during the window (default {d.density})")
    p.add_argument("--law", default="ripna", help=f"guidance law: {', '.join(sorted(LAWS))}")
    p.add_argument("--rule", default=ripna.rule,
                   help=f"RIPNA turn-direction rule ripna.rule: {', '.join(RULES)} "
                        f"(default {ripna.rule})")
    p.add_argument("--engine", default="event",
                   help=f"engine: {', '.join(ENGINES)} (default event)")
    p.add_argument("--dt", type=float, default=d.dt,
                   help=f"time step of the stepped engine, s (default {d.dt})")
    p.add_argument("--runs", type=int, default=1, help="number of runs (default 1)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the first run; run k uses seed + k (default 0)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: this machine's cores)")
    p.add_argument("--scheduler", default=None,
                   help="run on a Dask cluster: scheduler address, or 'local' (needs the "
                        "'cluster' extra)")
    p.add_argument("--pos-noise", type=float, default=d.pos_noise,
                   help="std dev of position noise per observed coordinate, mi (default 0)")
    p.add_argument("--heading-noise", type=float, default=d.heading_noise_deg,
                   help="std dev of observed heading noise, degrees (default 0)")
    p.add_argument("--tau", type=float, default=d.tau,
                   help=f"re-evaluation period of the reactive law, s (default {d.tau})")
    p.add_argument("--capture", type=float, default=d.capture,
                   help=f"arrival capture radius, mi (default {d.capture})")
    p.add_argument("--window", type=float, default=d.window,
                   help=f"measurement window, s (default {d.window:g})")
    p.add_argument("--r-sen", type=float, default=d.r_sen,
                   help=f"sensor range, mi (default {d.r_sen:g})")
    p.add_argument("--r-des", type=float, default=d.r_des,
                   help=f"desired separation, mi (default {d.r_des:g})")
    p.add_argument("--lam", type=float, default=ripna.lam,
                   help=f"RIPNA's lambda of eq. 5, ripna.lam (default {ripna.lam})")
    p.add_argument("--speed", type=float, default=None,
                   help="aircraft speed, mph (default 500)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="set any other parameter by name: a shared one such as r_sen, "
                        "or a law's option as LAW.OPTION, such as sgta.q or ripna.rule "
                        "(the older flat names such as sgta_q work too); internal units: "
                        "mi, s, rad; may be repeated")
    p.add_argument("--scenario", default=None, metavar="FILE",
                   help="fly the flights of a .json, .csv or BlueSky .scn file instead of "
                        "random flights")
    scn.add_arguments(p)
    p.add_argument("--out", default=None, metavar="FILE.jsonl",
                   help="write one JSON line per run (with incidents and flights) as each "
                        "run finishes")
    p.add_argument("--replay", default=None, metavar="FILE.html",
                   help="write a self-contained HTML replay of the run (exact segments, "
                        "opens offline); with several runs one file per seed, "
                        "FILE-seedN.html")
    p.add_argument("--resume", action="store_true",
                   help="with --out: keep the runs already in FILE.jsonl (same parameters "
                        "required), run only the missing seeds and append them")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (params, runs, summary) on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    return p


def _coerce(name: str, text: str) -> Any:
    """``text`` as a value of parameter ``name``'s type (the type of its default)."""
    kind = type(default_value(name))
    if kind is bool:
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise UsageError(f"--set {name}: expected true or false, got {text!r}")
    try:
        return kind(text)
    except ValueError:
        raise UsageError(f"--set {name}: expected a {kind.__name__}, got {text!r}") from None


def _check_types(parser: argparse.ArgumentParser, ns: argparse.Namespace) -> None:
    """Every option holds a value of its type (argparse turns ``--seed=--`` into [])."""
    for action in parser._actions:
        value = getattr(ns, action.dest, None)
        if value is None or not action.option_strings or action.nargs == 0:
            continue  # unset, or a switch such as --json
        want: type = action.type if isinstance(action.type, type) else str
        items = value if isinstance(action, argparse._AppendAction) else [value]
        if not isinstance(items, list) or not all(isinstance(v, want) for v in items):
            raise UsageError(f"argument {action.option_strings[0]}: expected one value")


def params_from_args(ns: argparse.Namespace) -> Params:
    """Return the Params that a parsed command line asks for (validated)."""
    if ns.density is None or ns.density < 1:
        raise UsageError(f"--density must be a whole number >= 1, got {ns.density}")
    values: dict[str, Any] = {
        "density": ns.density, "ripna.rule": ns.rule, "dt": ns.dt, "pos_noise": ns.pos_noise,
        "heading_noise_deg": ns.heading_noise, "tau": ns.tau, "capture": ns.capture,
        "window": ns.window, "r_sen": ns.r_sen, "r_des": ns.r_des, "ripna.lam": ns.lam,
    }
    if ns.speed is not None:
        if not (math.isfinite(ns.speed) and 0.0 < ns.speed <= 3600.0):
            raise UsageError(f"--speed must be in (0, 3600] mph, got {ns.speed}")
        values["speed"] = ns.speed * MPH
    for item in ns.set:
        name, sep, text = item.partition("=")
        name = name.strip()
        try:
            canonical = canonical_name(name) if sep else ""
        except ParameterError:
            canonical = ""
        if not canonical:
            raise UsageError("--set expects NAME=VALUE with a parameter name such as r_sen "
                             f"or sgta.q, got {item!r}")
        values[canonical] = _coerce(name, text.strip())  # a later setting wins
    return Params().updated(values).validate()


_LABELS = {
    "near_misses": "near misses (incidents < near_miss mi)",
    "near_misses_spawn_born": "  of which began at a spawn",
    "distinct_pairs": "distinct pairs in near miss",
    "pair_seconds": "pair-seconds below near_miss (s)",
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


def _table(params: Params, law: str, engine: str, seeds: Sequence[int],
           summary: dict[str, dict[str, Any]], scenario: str | None) -> str:
    what = f"scenario {scenario}" if scenario else f"random flights, density {params.density}"
    rule = cast(RipnaOptions, params.ripna).rule
    head = (f"ripna_events: law {law} (rule {rule}), engine {engine}"
            f"{f' dt {params.dt:g} s' if engine == 'stepped' else f' tau {params.tau:g} s'}, "
            f"{what}, {len(seeds)} run(s), seeds {seeds[0]}..{seeds[-1]}")
    lines = [head, f"{'metric':42s} {'mean':>10s}   95% interval"]
    for name in SUMMARY_FIELDS:
        est = summary[name]
        lines.append(f"{_LABELS[name]:42s} {general(est['mean']):>10s}   {bounds(est)}")
    return "\n".join(lines)


SCHEDULER = re.compile(r"^(local|[a-z][a-z0-9+.-]*://[^\s/]+|[^\s/:]+:\d{1,5})$")
SEED_MAX = 2**63 - 1  # numpy seeds any non-negative integer; this keeps them 64-bit
RUNS_MAX = 1_000_000
WORKERS_MAX = 1024
DETAIL = ("params", "incidents", "flights")  # keys of a stored line beyond RunResult.to_dict()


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


def _digest(path: str) -> str:
    import hashlib  # here, not at the top: its OpenSSL costs ~3.6 MB that a run need not pay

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
        if target.is_dir() or not base.name:
            raise UsageError(f"--replay: {target} is a folder; give a file name such as run.html")
        if not target.parent.is_dir():
            raise UsageError(f"--replay: folder {target.parent} does not exist")
    return paths


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; returns the exit code (0 ok, 2 bad input, 1 simulation failure)."""
    try:
        parser = _parser()
        ns = parser.parse_args(argv)
        _check_types(parser, ns)
        params = params_from_args(ns)
        validate_run(params, ns.law, ns.engine)
        _check_counts(ns)
        flights = scn.load(ns)
        if flights is not None:
            validate_flights(flights, params)
        seeds = [ns.seed + k for k in range(ns.runs)]
        record = {**params.to_dict(), "law": ns.law, "engine": ns.engine, "seeds": seeds,
                  "scenario": ns.scenario,
                  "scenario_sha256": _digest(ns.scenario) if ns.scenario else None}
        plan = Plan({}, list(seeds))
        if ns.resume and Path(ns.out).is_file():
            # check the stored runs before the file is touched
            plan = resume_plan(read_rows(ns.out).rows, record, seeds)
        replays = replay_paths(ns.replay, seeds) if ns.replay else {}
        store = RunStore.open(ns.out, resume=ns.resume) if ns.out else None
    except (UsageError, ParameterError, ScenarioError, StoreError) as exc:
        return _error(exc)
    if store is not None and store.torn:
        print(f"ripna_events: {store.torn_note}", file=sys.stderr)
    rows: dict[int, dict[str, Any]] = {s: _run_row(row) for s, row in plan.done.items()}
    # a line holds its own seed; the sweep's list of seeds would make lines grow with it
    line_params = {k: v for k, v in record.items() if k != "seeds"}

    def keep(res: RunResult) -> None:
        if res.seed in replays:
            _write_replay(res, replays[res.seed], ns, params)
        if ns.export_scn:
            scn.export(ns, params, flights, res)
        if store is not None:
            rows[res.seed] = _run_row(store.append({"params": line_params,
                                                    **res.to_dict(detail=True)}))
        else:
            rows[res.seed] = normalized(res.to_dict())

    try:
        try:
            _run(ns, params, plan, seeds, flights, keep, record=bool(replays))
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
    if ns.json:
        doc = {"params": record, "runs": runs, "summary": summary}
        print(json.dumps(json_ready(doc), sort_keys=True, indent=1))
    else:
        print(_table(params, ns.law, ns.engine, seeds, summary, ns.scenario))
    return 0


def _run_row(row: dict[str, Any]) -> dict[str, Any]:
    """Return a stored line without the detail that ``--json``'s runs leave out."""
    return {k: v for k, v in row.items() if k not in DETAIL}


def _write_replay(res: RunResult, path: Path, ns: argparse.Namespace, params: Params) -> None:
    """Write the replay page of a recorded run; UsageError when the file cannot be written."""
    from .viewer import write_replay

    title = (f"ripna_events replay: {ns.scenario or f'density {params.density}'}, "
             f"law {ns.law}, {ns.engine} engine, seed {res.seed}")
    try:
        write_replay(res, path, title)
    except OSError as exc:
        raise UsageError(f"--replay: cannot write {path}: {exc.strerror or exc}") from None
    if not ns.quiet:
        print(f"replay written to {path}", file=sys.stderr, flush=True)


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
                         progress=bar))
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
                 finished, record=record)
    finally:
        if sweep is not None:
            sweep.close()


if __name__ == "__main__":
    sys.exit(main())
