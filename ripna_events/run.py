"""Command line: ``python -m ripna_events.run --density 60`` (or ``ripna-events``).

Runs the random-flights test case (or a scenario file) and prints near misses and
efficiency. ``--json`` prints exactly one JSON document on stdout; ``--out FILE.jsonl``
writes one line per run; ``--replay FILE.html`` writes an exact replay page of each run
(one file per seed when there are several). Bad input gets one line on stderr and exit
code 2.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from .engine import RunResult, SimulationError
from .laws import LAWS
from .params import MPH, RULES, ParameterError, Params
from .runner import ENGINES, SUMMARY_FIELDS, json_ready, run_many, summarize_runs
from .scenario import ScenarioError, load_flights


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
    p.add_argument("--density", type=int, default=d.density,
                   help=f"aircraft airborne during the window (default {d.density})")
    p.add_argument("--law", default="ripna", help=f"guidance law: {', '.join(sorted(LAWS))}")
    p.add_argument("--rule", default=d.rule,
                   help=f"RIPNA turn-direction rule: {', '.join(RULES)} (default {d.rule})")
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
    p.add_argument("--lam", type=float, default=d.lam, help=f"lambda of eq. 5 (default {d.lam})")
    p.add_argument("--speed", type=float, default=None,
                   help="aircraft speed, mph (default 500)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="set any other parameter by its name in ripna_events.Params "
                        "(internal units: mi, s, rad); may be repeated")
    p.add_argument("--scenario", default=None, metavar="FILE",
                   help="fly the flights of a .json or .csv file instead of random flights")
    p.add_argument("--out", default=None, metavar="FILE.jsonl",
                   help="write one JSON line per run (with incidents and flights)")
    p.add_argument("--replay", default=None, metavar="FILE.html",
                   help="write a self-contained HTML replay of the run (exact segments, "
                        "opens offline); with several runs one file per seed, "
                        "FILE-seedN.html")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (params, runs, summary) on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    return p


def _coerce(field: dataclasses.Field[Any], text: str) -> Any:
    kind = type(getattr(Params(), field.name))
    if kind is bool:
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise UsageError(f"--set {field.name}: expected true or false, got {text!r}")
    try:
        return kind(text)
    except ValueError:
        raise UsageError(f"--set {field.name}: expected a {kind.__name__}, got {text!r}") from None


def params_from_args(ns: argparse.Namespace) -> Params:
    """The Params that a parsed command line asks for (validated)."""
    if ns.density is None or ns.density < 1:
        raise UsageError(f"--density must be a whole number >= 1, got {ns.density}")
    values: dict[str, Any] = {
        "density": ns.density, "rule": ns.rule, "dt": ns.dt, "pos_noise": ns.pos_noise,
        "heading_noise_deg": ns.heading_noise, "tau": ns.tau, "capture": ns.capture,
        "window": ns.window, "r_sen": ns.r_sen, "r_des": ns.r_des, "lam": ns.lam,
    }
    if ns.speed is not None:
        values["speed"] = ns.speed * MPH
    fields = {f.name: f for f in dataclasses.fields(Params)}
    for item in ns.set:
        name, sep, text = item.partition("=")
        name = name.strip()
        if not sep or name not in fields:
            raise UsageError(f"--set expects NAME=VALUE with a Params field name, got {item!r}")
        values[name] = _coerce(fields[name], text.strip())
    return Params(**values).validate()


def _fmt(v: Any, digits: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)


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
    head = (f"ripna_events: law {law} (rule {params.rule}), engine {engine}"
            f"{f' dt {params.dt:g} s' if engine == 'stepped' else f' tau {params.tau:g} s'}, "
            f"{what}, {len(seeds)} run(s), seeds {seeds[0]}..{seeds[-1]}")
    lines = [head, f"{'metric':42s} {'mean':>10s}   95% interval"]
    for name in SUMMARY_FIELDS:
        est = summary[name]
        ci = "" if est["low"] is None else f"[{_fmt(est['low'])}, {_fmt(est['high'])}]"
        lines.append(f"{_LABELS[name]:42s} {_fmt(est['mean']):>10s}   {ci}")
    return "\n".join(lines)


def replay_paths(path: str, seeds: Sequence[int]) -> dict[int, Path]:
    """Where ``--replay path`` writes each seed's page: ``path`` itself for one run, else
    ``stem-seedN`` plus the suffix beside it. Raises UsageError for a folder or a missing
    parent folder.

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
        ns = _parser().parse_args(argv)
        params = params_from_args(ns)
        if ns.law not in LAWS:
            raise UsageError(f"unknown law {ns.law!r}; known laws: {', '.join(sorted(LAWS))}")
        if ns.engine not in ENGINES:
            raise UsageError(f"unknown engine {ns.engine!r}; known engines: {', '.join(ENGINES)}")
        if ns.seed < 0:
            raise UsageError(f"--seed must be >= 0, got {ns.seed}")
        if ns.runs < 1:
            raise UsageError(f"--runs must be >= 1, got {ns.runs}")
        if ns.workers is not None and ns.workers < 1:
            raise UsageError(f"--workers must be >= 1, got {ns.workers}")
        flights = load_flights(ns.scenario) if ns.scenario else None
        if flights is not None:
            from .scenario import validate_flights

            validate_flights(flights, params)
        seeds = [ns.seed + k for k in range(ns.runs)]
        out_file = Path(ns.out) if ns.out else None
        if out_file is not None and not out_file.parent.exists():
            raise UsageError(f"--out: folder {out_file.parent} does not exist")
        replays = replay_paths(ns.replay, seeds) if ns.replay else {}
    except (UsageError, ParameterError, ScenarioError) as exc:
        print(f"ripna_events: error: {exc}", file=sys.stderr)
        return 2

    def progress(done: int, total: int, res: RunResult) -> None:
        if res.seed in replays:
            from .viewer import write_replay

            title = f"ripna_events replay: {ns.scenario or f'density {params.density}'}, " \
                    f"law {ns.law}, {ns.engine} engine, seed {res.seed}"
            try:
                write_replay(res, replays[res.seed], title)
            except OSError as exc:
                raise UsageError(f"--replay: cannot write {replays[res.seed]}: "
                                 f"{exc.strerror or exc}") from None
            if not ns.quiet:
                print(f"replay written to {replays[res.seed]}", file=sys.stderr, flush=True)
        if total > 1 and not ns.quiet:
            print(f"run {done}/{total} done (seed {res.seed}, {res.wall_s:.1f} s)",
                  file=sys.stderr, flush=True)

    try:
        results = run_many(params, seeds, ns.law, ns.engine, flights, ns.workers,
                           ns.scheduler, progress, record=bool(replays))
    except (ScenarioError, UsageError) as exc:
        print(f"ripna_events: error: {exc}", file=sys.stderr)
        return 2
    except (SimulationError, RuntimeError) as exc:
        print(f"ripna_events: simulation failed: {exc}", file=sys.stderr)
        return 1
    summary = summarize_runs(results)
    record = {**params.to_dict(), "law": ns.law, "engine": ns.engine, "seeds": seeds,
              "scenario": ns.scenario}
    if out_file is not None:
        with out_file.open("w", encoding="utf-8") as fh:
            for res in results:
                row = {"params": record, **res.to_dict(detail=True)}
                fh.write(json.dumps(json_ready(row), sort_keys=True) + "\n")
    if ns.json:
        doc = {"params": record, "runs": [r.to_dict() for r in results], "summary": summary}
        print(json.dumps(json_ready(doc), sort_keys=True, indent=1))
    else:
        print(_table(params, ns.law, ns.engine, seeds, summary, ns.scenario))
    return 0


if __name__ == "__main__":
    sys.exit(main())
