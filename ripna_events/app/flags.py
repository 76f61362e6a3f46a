"""The command line's flags: the parser, and the parameters a parsed command line sets.

:func:`build_parser` declares every flag: the run's (law, engine, seeds, outputs), the
shared parameters' own flags and those of each law's options, which come from the law's
options block (``LawOptions.FLAGS``, :func:`law_flags`), so that this module names no
law. :func:`params_from_args` turns a parsed command line into :class:`Params`,
:func:`validate_params` checks them once, and :func:`not_applicable` tells which flags
the chosen law, engine or test case does not read. Bad input is a :class:`UsageError`
(the command line prints its one line and exits 2). :mod:`.cli` re-exports the public
names.
"""

from __future__ import annotations

import argparse
import math
from typing import Any, NamedTuple, NoReturn

from ..laws import LAWS
from ..model.encounters import BUILTIN, PREFIX, describe
from ..model.params import (
    MPH,
    RANGES,
    ParameterError,
    Params,
    canonical_name,
    choices_of,
    default_value,
    option_ranges,
    parameter_names,
    unit_of,
)
from . import scn
from .runner import ENGINE_ONLY, ENGINES, validate_run

__all__ = [
    "LawFlag", "UsageError", "build_parser", "check_types", "law_flags", "list_params",
    "list_scenarios", "not_applicable", "params_from_args", "shown", "validate_params",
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


def shown(value: Any) -> str:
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
                 f"{_accepted(lf.name)} (default {shown(default)})")


def build_parser() -> argparse.ArgumentParser:
    """Return the command line's parser (its errors raise :class:`UsageError`)."""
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
                       help=f"{text} (default {shown(default)})")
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
    rows += [(name, unit_of(name), shown(default_value(name)), _accepted(name))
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


def check_types(parser: argparse.ArgumentParser, ns: argparse.Namespace) -> None:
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


def validate_params(ns: argparse.Namespace, params: Params) -> None:
    """Validate the run once (:func:`validate_run`); a bad --speed is told in mph."""
    try:
        validate_run(params, ns.law, ns.engine)
    except ParameterError as exc:
        if ns.speed is not None and str(exc).startswith("speed "):
            low, high, _ = RANGES["speed"]
            raise UsageError(f"--speed must be in ({low / MPH:g}, {high / MPH:g}] mph, "
                             f"got {ns.speed} mph") from None
        raise


_RANDOM_ONLY = ("density", "outer_radius", "inner_radius", "spawn_interval",
                "spawn_wait")  # not for a scenario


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
