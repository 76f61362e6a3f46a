"""Command line: ``python -m ripna_events.run --density 60`` (or ``ripna-events``).

Runs the random-flights test case (or a scenario file) and prints near misses and
efficiency. ``--json`` prints exactly one JSON document on stdout; ``--out FILE.jsonl``
writes one line per run as each finishes (ripna_events.app.store), and ``--resume`` completes
a killed sweep from that file; ``--replay FILE.html`` writes an exact replay page of
each run (one file per seed when there are several). Every input is checked before the
first run: bad input gets one line on stderr and exit code 2. Progress goes to stderr
(``--quiet``: none).

The flags of a law's own options come from its options block (``LawOptions.FLAGS``,
:func:`law_flags`), so this module names no law. A flag or ``--set`` that the chosen law,
engine or test case does not read gets one warning line on stderr.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import fields
from pathlib import Path
from typing import Any, NamedTuple, NoReturn

from ..engines.common import RunResult, SimulationError
from ..laws import LAWS
from ..model.encounters import BUILTIN, PREFIX, builtin, describe
from ..model.params import (
    MPH,
    RANGES,
    ParameterError,
    Params,
    canonical_name,
    choices_of,
    default_value,
    legacy_values,
    option_ranges,
    parameter_names,
    unit_of,
)
from ..model.scenario import Flight, ScenarioError, load_flights, validate_flights
from . import scn
from .faults import OutputError, guarded, write_stdout
from .progress import RunProgress, SweepProgress
from .report import bounds, general
from .runner import (
    ENGINE_ONLY,
    ENGINES,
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
    "DETAIL", "RUNS_MAX", "SCHEDULER", "SEED_MAX", "WORKERS_MAX", "LawFlag", "UsageError",
    "law_flags", "list_params", "list_scenarios", "main", "not_applicable", "params_from_args",
    "replay_paths", "stored_run", "table",
]


class UsageError(Exception):
    """Bad command-line input."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:
        raise UsageError(message)


# the flags that set a shared parameter: flag -> (parameter, help without its default)
_PARAM_FLAGS = {
    "--density": ("density", "aircraft airborne at once during the window"),
    "--dt": ("dt", "time step of the stepped engine, s"),
    "--pos-noise": ("pos_noise", "std dev of position noise per observed coordinate, mi"),
    "--heading-noise": ("heading_noise_deg", "std dev of observed heading noise, degrees"),
    "--tau": ("tau", "re-evaluation period of the reactive law, s"),
    "--capture": ("capture", "arrival capture radius, mi"),
    "--window": ("window", "measurement window, s"),
    "--r-sen": ("r_sen", "sensor range, mi"),
    "--r-des": ("r_des", "desired separation, mi"),
}


class LawFlag(NamedTuple):
    """A command-line flag of one law's option: ``--rule`` sets ``ripna.rule``."""

    flag: str
    name: str  # the dotted parameter name
    law: str
    help: str  # from the block's FLAGS


def law_flags() -> list[LawFlag]:
    """Return the flags of every registered law's options, as their blocks declare them.

    A block's ``FLAGS`` names the options with a flag of their own: ``--`` and the flat
    name for a law with a ``FLAT_PREFIX`` (RIPNA's ``--rule`` and ``--lam``), else
    ``--LAW-OPTION``; underscores become hyphens.

    >>> [f.flag for f in law_flags() if f.law == "ripna"]
    ['--rule', '--lam']
    """
    out = []
    for law, spec in sorted(LAWS.items()):
        kind = spec.options
        if kind is None:
            continue
        for option, text in kind.FLAGS.items():
            stem = (f"{kind.FLAT_PREFIX}{option}" if kind.FLAT_PREFIX is not None
                    else f"{law}_{option}")
            out.append(LawFlag("--" + stem.replace("_", "-"), f"{law}.{option}", law, text))
    return out


def _dest(name: str) -> str:
    """Return the argparse destination of the flag of parameter ``name``."""
    return "param:" + name


def _accepted(name: str) -> str:
    """Return what parameter ``name`` accepts: a range, names or true/false (as docs/cli.md)."""
    choices = choices_of(name)
    if choices is not None:
        return " or ".join(choices)
    if isinstance(default_value(name), bool):
        return "true or false"
    bounds = option_ranges().get(canonical_name(name))
    if bounds is None:
        return "any"
    low, high, closed = bounds
    top = "pi/2" if math.isclose(high, math.pi / 2) else f"{high:g}"
    return f"{'[' if closed else '('}{low:g}, {top}{')' if name == 'epsilon' else ']'}"


def _shown(value: Any) -> str:
    """Return a parameter's value as the command line writes it (true/false, 0.5, paper)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    return f"{value:g}" if isinstance(value, float) else str(value)


def _add_law_flags(p: argparse.ArgumentParser) -> None:
    """Add the flags of every law's own options (:func:`law_flags`)."""
    group = p.add_argument_group(
        "options of one law (another law ignores them, with a warning)")
    for lf in law_flags():
        default = default_value(lf.name)
        kind = type(default)
        unit = unit_of(lf.name)
        group.add_argument(
            lf.flag, dest=_dest(lf.name), default=None,
            type=str if kind is bool else kind,
            metavar="NAME" if choices_of(lf.name) else kind.__name__.upper(),
            help=f"{lf.help}, {lf.name}{'' if unit == '-' else f', {unit}'}: "
                 f"{_accepted(lf.name)} (default {_shown(default)})")


def _parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog="python -m ripna_events.run",
        description="Exact event-driven simulation of the random-flights collision-avoidance "
                    "test case (George & Ghose). Units: miles, seconds; noise in miles and "
                    "degrees; speeds in mph where stated.",
        epilog="--list-params lists every parameter --set accepts, with its unit, default "
               "and range; --list-scenarios the built-in scenarios.",
    )
    d = Params()
    p.add_argument("--law", default="ripna",
                   help=f"guidance law: {', '.join(sorted(LAWS))} (default ripna)")
    p.add_argument("--vs", default=None, metavar="LAW",
                   help="also fly LAW on the same seeds and print, per metric, both laws and "
                        "the paired difference (--law minus LAW) with its 95%% interval")
    p.add_argument("--engine", default="event",
                   help=f"engine: {', '.join(ENGINES)} (default event)")
    for flag, (name, text) in _PARAM_FLAGS.items():
        default = default_value(name)
        p.add_argument(flag, dest=_dest(name), type=type(default), default=None,
                       help=f"{text} (default {_shown(default)})")
    p.add_argument("--runs", type=int, default=1, help="number of runs (default 1)")
    p.add_argument("--seed", type=int, default=0,
                   help="seed of the first run; run k uses seed + k (default 0)")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: this machine's cores)")
    p.add_argument("--scheduler", default=None,
                   help="run on a Dask cluster: scheduler address, or 'local' (needs the "
                        "'cluster' extra; default: none, a local process pool)")
    p.add_argument("--speed", type=float, default=None,
                   help=f"aircraft speed, mph (default {d.speed / MPH:g})")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="set any other parameter by name: a shared one such as r_sen, "
                        "or a law's option as LAW.OPTION, such as sgta.q or ripna.rule "
                        "(the older flat names such as sgta_q work too); internal units: "
                        "mi, s, rad; may be repeated; --list-params lists the names")
    p.add_argument("--scenario", default=None, metavar="FILE",
                   help="fly the flights of a .json, .csv or BlueSky .scn file, or a built-in "
                        "scenario builtin:NAME (--list-scenarios), instead of random flights")
    scn.add_arguments(p)
    p.add_argument("--out", default=None, metavar="FILE.jsonl",
                   help="write one JSON line per run (with incidents and flights) as each "
                        "run finishes (default: none)")
    p.add_argument("--replay", default=None, metavar="FILE.html",
                   help="write a self-contained HTML replay of the run (exact segments, "
                        "opens offline), or a movie: FILE.mp4 or FILE.gif (the 'movie' "
                        "extra); with several runs one file per seed, FILE-seedN.html "
                        "(default: none)")
    p.add_argument("--movie-range", default=None, metavar="T0:T1",
                   help="a movie's time range, s; either end may be left out "
                        "(default: the whole run)")
    p.add_argument("--movie-speed", type=float, default=None, metavar="X",
                   help="a movie's speed-up, simulated seconds per second of video "
                        "(default 60)")
    p.add_argument("--resume", action="store_true",
                   help="with --out: keep the runs already in FILE.jsonl (same parameters "
                        "required), run only the missing seeds and append them")
    p.add_argument("--overwrite", action="store_true",
                   help="with --out: replace a file that already holds runs (without it, "
                        "and without --resume, such a file is refused)")
    p.add_argument("--json", action="store_true",
                   help="print one JSON document (params, runs, summary) on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress on stderr")
    p.add_argument("--list-params", action="store_true",
                   help="list every parameter (for --set) with its unit, default and range, "
                        "and exit")
    p.add_argument("--list-scenarios", action="store_true",
                   help="list the built-in scenarios (--scenario builtin:NAME) and exit")
    _add_law_flags(p)
    return p


def list_params() -> str:
    """Return the table ``--list-params`` prints: every parameter's unit, default, range."""
    rows = [("parameter", "unit", "default", "accepted")]
    rows += [(name, unit_of(name), _shown(default_value(name)), _accepted(name))
             for name in parameter_names()]
    width = [max(len(r[k]) for r in rows) for k in range(3)]
    return "\n".join(f"{a:{width[0]}s}  {b:{width[1]}s}  {c:>{width[2]}s}  {d}"
                     for a, b, c, d in rows)


def list_scenarios() -> str:
    """Return what ``--list-scenarios`` prints: each built-in scenario and its geometry."""
    width = max(len(name) for name in BUILTIN) + len(PREFIX)
    return "\n".join(f"{PREFIX + name:{width}s}  {describe(name)}" for name in BUILTIN)


def _coerce(name: str, text: str, label: str | None = None) -> Any:
    """``text`` as a value of parameter ``name``'s type (the type of its default).

    ``label`` names the input in errors (default ``--set NAME``).
    """
    kind = type(default_value(name))
    label = label or f"--set {name}"
    if kind is bool:
        if text.lower() in ("1", "true", "yes", "on"):
            return True
        if text.lower() in ("0", "false", "no", "off"):
            return False
        raise UsageError(f"{label}: expected true or false, got {text!r}")
    try:
        return kind(text)
    except ValueError:
        raise UsageError(f"{label}: expected a {kind.__name__}, got {text!r}") from None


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


def _given(ns: argparse.Namespace) -> dict[str, Any]:
    """Return the parameters the command line sets, by name, as given (flags, then --set)."""
    flags = {_dest(name): flag for flag, (name, _) in _PARAM_FLAGS.items()}
    flags.update({_dest(lf.name): lf.flag for lf in law_flags()})
    values: dict[str, Any] = {}
    for dest, flag in flags.items():
        value = getattr(ns, dest, None)
        if value is None:
            continue
        name = dest.removeprefix("param:")
        if isinstance(value, str) and not isinstance(default_value(name), str):
            value = _coerce(name, value, flag)  # a switch, given as true or false
        values[name] = value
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
    return values


def params_from_args(ns: argparse.Namespace) -> Params:
    """Return the Params that a parsed command line asks for (validated by :func:`_validate`)."""
    values = _given(ns)
    if ns.speed is not None:
        values.setdefault("speed", ns.speed * MPH)
    return Params().updated(values)


def _validate(ns: argparse.Namespace, params: Params) -> None:
    """Validate the run once (:func:`validate_run`); a bad --speed is told in mph."""
    try:
        validate_run(params, ns.law, ns.engine)
    except ParameterError as exc:
        if ns.speed is not None and str(exc).startswith("speed "):
            low, high, _ = RANGES["speed"]
            raise UsageError(f"--speed must be in ({low / MPH:g}, {high / MPH:g}] mph, "
                             f"got {ns.speed} mph") from None
        raise


_RANDOM_ONLY = ("density", "outer_radius", "inner_radius", "spawn_interval")  # not for a scenario


def not_applicable(ns: argparse.Namespace) -> list[str]:
    """Return the flags and ``--set`` names of this command line that no part of the run reads.

    Those are another law's options (``--law sgta --rule gradient``), a shared parameter
    that only the other engine reads (``--engine event --dt 0.2``), and the random
    flights' parameters with ``--scenario``; each written as the user wrote it.
    """
    spelled = {name: flag for flag, (name, _) in _PARAM_FLAGS.items()}
    spelled.update({lf.name: lf.flag for lf in law_flags()})
    used: dict[str, str] = {}
    for name in spelled:
        if getattr(ns, _dest(name), None) is not None:
            used[name] = spelled[name]
    for item in ns.set:
        name = item.partition("=")[0].strip()
        used.setdefault(canonical_name(name), f"--set {name}")
    out = []
    for name, how in used.items():
        law, _, _ = name.rpartition(".")
        if law and law != ns.law:
            out.append(f"{how} (law {law} only)")
        elif name in ENGINE_ONLY and ENGINE_ONLY[name] != ns.engine:
            out.append(f"{how} ({ENGINE_ONLY[name]} engine only)")
        elif ns.scenario and name in _RANDOM_ONLY:
            out.append(f"{how} (random flights only)")
    return out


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
    shown = []
    for f in fields(block):
        name = f"{law}.{f.name}"
        if name in since and since[name] == getattr(block, f.name):
            continue
        unit = unit_of(f"{law}.{f.name}")
        shown.append(f"{f.name} {_shown(getattr(block, f.name))}"
                     f"{'' if unit == '-' else ' ' + unit}")
    return f" ({', '.join(shown)})"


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
        parser = _parser()
        ns = parser.parse_args(argv)
        if ns.list_params or ns.list_scenarios:
            print(list_params() if ns.list_params else list_scenarios())
            return 0
        _check_types(parser, ns)
        params = params_from_args(ns)
        _validate(ns, params)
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
