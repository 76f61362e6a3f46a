"""Whether one encounter's answer is a property of the model or of its numerical edges.

For one encounter (a scenario file or ``builtin:NAME``) and one RIPNA rule this flies

* the ladder: the stepped engine at dt and the event engine at tau = 0.02, 0.01, 0.005
  and 0.0025 s (``LADDER``);
* the edges: each numerical edge of the model (``READERS``: ``zem_margin``,
  ``flat_zem``, ``flat_w``, ``w_floor``, ``straight_tol``, ``root_tol`` and
  ``ripna.tie_band``), one at a time, on each engine that reads it, at ``EDGE_STEP``.
  With ``--edges decade`` (the default) each is moved to a tenth and to ten times its
  value in the encounter's parameters (an edge at 0, an exact test, is not moved);
  ``--edges wide`` moves them instead to the fixed values of ``WIDE``, the first design;
* the probes: the model's own parameters ``r_des`` and ``speed`` moved by ``PROBE``
  (1e-4, relative) either way, on both engines at ``EDGE_STEP``. They do not enter the
  class; they tell whether the encounter sits so near a switch of the model that a
  change of its physical parameters of that size moves the answer too;

and classifies the encounter, with the tolerances of :mod:`analysis.convergence`
(``SEP_TOL`` mi of minimum separation and ``EFF_TOL`` in every flight's efficiency):

* ``regular``: on each engine the answers at the last three steps of the ladder (0.01,
  0.005, 0.0025 s) agree with its answer at the finest step, and the two engines agree
  with each other there;
* ``chaotic``: the ladder does not converge in that sense;
* ``fragile``: regular, but some edge moves an engine's answer at ``EDGE_STEP`` beyond
  the same tolerance (the edges of a chaotic encounter are not flown).

    python -m analysis.sensitivity --scenario builtin:head-on --rule gradient
    python -m analysis.sensitivity --scenario FILE --set ripna.tie_band=1e-9 --json
    python -m analysis.sensitivity --family --workers 2 --out-dir results/sensitivity

``--random-flights`` measures instead whether the ``--set`` parameters change random
flights (Table I's cells at N = 20 and 60, ``--seeds`` seeds, the paper rule): each
metric's interval with and without them, and the paired difference.

``--family`` classifies instead the generated family of symmetric encounters
(:func:`family`: crossing streams, mirrored pairs, circles, near-parallel merges) under
both rules, writing one JSON line per case to ``OUT_DIR/cases.jsonl`` as it is known
(``--resume`` keeps those already there) and a summary to ``OUT_DIR/summary.json``.
Every output records the seed, the parameters that differ from the defaults and the
tolerances.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from functools import partial
from pathlib import Path
from typing import Any

from ripna_events.app.faults import guarded, write_stdout, writing
from ripna_events.app.report import interval
from ripna_events.app.runner import run_many, run_one
from ripna_events.app.store import StoreError
from ripna_events.model.encounters import PREFIX, builtin
from ripna_events.model.params import (
    ParameterError,
    Params,
    flatten,
    legacy_values,
    parse_setting,
)
from ripna_events.model.scenario import (
    Flight,
    ScenarioError,
    load_flights,
    toward,
    validate_flights,
)

from ._report import (
    JsonLines,
    add_resume_flags,
    estimate_of,
    inside_interval,
    paired_of,
    start_or_resume,
    write_json,
    write_provenance,
)
from .convergence import EFF_TOL, SEP_TOL, agree

LADDER = (0.02, 0.01, 0.005, 0.0025)  # s: dt of the stepped engine, tau of the event engine
JUDGED = 3  # the last rungs of the ladder that must agree (two halvings)
EDGE_STEP = 0.01  # s: the step at which the edges are moved
CAPTURE = 0.1  # mi, the capture radius the encounters are flown with
RULES = ("paper", "gradient")
ENGINES = ("stepped", "event")

Moves = dict[str, tuple[tuple[float, ...], tuple[str, ...]]]  # edge -> (values, engines)

# the engines that read each numerical edge (the stepped engine reads root_tol only to
# place its sampled minima)
READERS: dict[str, tuple[str, ...]] = {
    "zem_margin": ENGINES, "flat_zem": ("event",), "flat_w": ("event",),
    "w_floor": ENGINES, "straight_tol": ENGINES, "root_tol": ("event",),
    "ripna.tie_band": ENGINES,
}
DECADE = (0.1, 10.0)  # the "decade" design: each edge at a tenth and ten times its value
# the "wide" design (the first one): fixed values two to five decades from the defaults,
# which move some edges as far as a change of the model's own parameters of 1e-4
WIDE: Moves = {
    "zem_margin": ((0.0, 1e-9, 1e-4), ENGINES),
    "flat_zem": ((0.0, 2e-5), ("event",)),
    "flat_w": ((0.0, 1e-4), ("event",)),
    "w_floor": ((1e-9, 1e-4), ENGINES),
    "straight_tol": ((1e-9, 1e-3), ENGINES),
    "root_tol": ((1e-12, 1e-7), ("event",)),
}
DESIGNS = ("decade", "wide")
# the probes: the model's own parameters moved by PROBE (relative) either way, which
# tell an encounter that sits near a switch of the model from one moved by its edges
PROBES = ("r_des", "speed")
PROBE = 1e-4


def edges_of(params: Params, design: str = "decade") -> Moves:
    """Return the edges to move and their values for an encounter flown with ``params``.

    ``decade``: every edge of READERS whose value is not 0 (an exact test has no decade)
    at DECADE times its value; ``wide``: the fixed values of WIDE.

    >>> edges_of(Params())["zem_margin"], edges_of(Params())["ripna.tie_band"][0]
    (((1e-07, 1e-05), ('stepped', 'event')), (1e-10, 1e-08))
    >>> "ripna.tie_band" in edges_of(Params().updated({"ripna.tie_band": 0.0}))
    False
    """
    if design == "wide":
        return dict(WIDE)
    values = flatten(params.to_dict())
    return {name: (tuple(float(f"{values[name] * f:.6g}") for f in DECADE), readers)
            for name, readers in READERS.items() if values[name] != 0.0}


def probes_of(params: Params) -> Moves:
    """Return the model parameters of PROBES, each moved by PROBE either way, both engines."""
    values = flatten(params.to_dict())
    return {name: ((values[name] * (1.0 - PROBE), values[name] * (1.0 + PROBE)), ENGINES)
            for name in PROBES}


class InputError(ValueError):
    """A command line or scenario that cannot be studied; the message says why."""


# ---------------------------------------------------------------------------------------
# flying and classifying one encounter
# ---------------------------------------------------------------------------------------


def fly(flights: Sequence[Flight], params: Params, engine: str, step: float,
        seed: int = 0) -> dict[str, Any]:
    """Fly ``flights`` by ``engine`` with step (stepped: dt, event: tau) ``step`` s.

    The minimum separation (mi) and every flight's efficiency (None: not arrived).
    """
    p = params.updated({"dt": step, "tau": step})
    res = run_one(p, seed, "ripna", engine, flights, checked=True)
    return {"min_separation": res.metrics.min_separation,
            "efficiencies": [f.efficiency for f in res.flights]}


def gap(x: Mapping[str, Any], y: Mapping[str, Any]) -> float:
    """Return the larger of two answers' differences, each in units of its tolerance.

    1 or less: the answers agree (:func:`analysis.convergence.within`).

    >>> gap({"min_separation": 6.0, "efficiencies": [0.9]},
    ...     {"min_separation": 6.01, "efficiencies": [0.9015]})
    0.5
    """
    sep, eff = agree(dict(x), dict(y))
    return round(max(sep / SEP_TOL, eff / EFF_TOL), 9)


def study(flights: Sequence[Flight], params: Params, seed: int = 0,
          ladder: Sequence[float] = LADDER, edges: Moves | None = None,
          edge_step: float = EDGE_STEP,
          stored: Mapping[str, Any] | None = None, design: str = "decade") -> dict[str, Any]:
    """Fly the ladder and (when it converges) the edges and probes of one encounter.

    ``ladder`` (s, coarse to fine; its last JUDGED steps are judged), ``edges`` (default
    :func:`edges_of` ``params`` in ``design``) and ``edge_step`` (one of the ladder's
    steps) default to the tool's own. The result holds the answers (``ladder``: engine ->
    one answer per step; ``edges`` and ``probes``: one row per moved value, with its gap
    to the unmoved answer), the gaps, the class, ``worst``: the edge row that moved the
    answer most, and ``worst_probe``: the probe row that did. The probes do not enter
    the class: they say how far the model's own answer moves with its parameters.

    ``stored``, an earlier result of the same study, lends its stepped engine's answers
    (ladder, edges and probes), so that only the event engine is flown: valid while the
    stepped engine is unchanged (the validation tier does this).
    """
    moves = edges_of(params, design) if edges is None else edges
    flown = {e: ([dict(a) for a in stored["ladder"]["stepped"]]
                 if stored is not None and e == "stepped"
                 else [fly(flights, params, e, s, seed) for s in ladder]) for e in ENGINES}
    lent = {(r["edge"], r["value"]): r["answer"]
            for r in [*(stored or {}).get("edges", []), *(stored or {}).get("probes", [])]
            if r["engine"] == "stepped"}
    finest = {e: flown[e][-1] for e in ENGINES}
    ladder_gap = max(gap(a, finest[e]) for e in ENGINES for a in flown[e][-JUDGED:-1])
    engines_gap = gap(finest["stepped"], finest["event"])
    regular = ladder_gap <= 1.0 and engines_gap <= 1.0
    at = list(ladder).index(edge_step)

    def moved(changes: Moves) -> list[dict[str, Any]]:
        rows: list[dict[str, Any]] = []
        for name, (values, readers) in changes.items():
            for engine in readers:
                for v in values:
                    answer = (lent[name, v] if engine == "stepped" and (name, v) in lent
                              else fly(flights, params.updated({name: v}), engine,
                                       edge_step, seed))
                    rows.append({"edge": name, "value": v, "engine": engine,
                                 "answer": answer, "gap": gap(answer, flown[engine][at])})
        return rows

    rows = moved(moves) if regular else []
    probes = moved(probes_of(params)) if regular else []
    worst = _worst(rows)
    kind = ("chaotic" if not regular
            else "fragile" if worst is not None and worst["gap"] > 1.0 else "regular")
    return {"class": kind, "design": design, "ladder": flown, "ladder_gap": ladder_gap,
            "engines_gap": engines_gap, "edges": rows, "probes": probes, "worst": worst,
            "worst_probe": _worst(probes)}


def _worst(rows: Sequence[Mapping[str, Any]]) -> dict[str, Any] | None:
    """Return the row that moved the answer most, without its answer (None: no rows)."""
    worst = max(rows, key=lambda r: r["gap"], default=None)
    return None if worst is None else {k: worst[k] for k in ("edge", "value", "engine", "gap")}


def settings(params: Params) -> dict[str, Any]:
    """Return the parameters of ``params`` that differ from the defaults, by canonical name."""
    base = flatten(Params().to_dict())
    return {k: v for k, v in flatten(params.to_dict()).items() if base.get(k) != v}


def method(design: str = "decade") -> dict[str, Any]:
    """Return what every output records of how it classified: ladder, edges, tolerances."""
    edges: dict[str, Any] = (
        {k: {"values": list(v), "engines": list(e)} for k, (v, e) in WIDE.items()}
        if design == "wide" else
        {k: {"factors": list(DECADE), "engines": list(e)} for k, e in READERS.items()})
    return {"ladder": list(LADDER), "judged_rungs": JUDGED, "edge_step": EDGE_STEP,
            "design": design, "edges": edges,
            "probes": {"names": list(PROBES), "relative": PROBE},
            "sep_tol": SEP_TOL, "eff_tol": EFF_TOL, "capture": CAPTURE}


# ---------------------------------------------------------------------------------------
# the family of symmetric encounters
# ---------------------------------------------------------------------------------------

HALF = 12.0  # mi: the lead aircraft's distance to the meeting point, and on past it
TRAIL = 8.0  # mi: spacing of the aircraft of a stream, one behind the other


def streams(k: int, angle_deg: float) -> list[Flight]:
    """Two streams of ``k`` aircraft in trail crossing at ``angle_deg`` at the origin.

    Stream A flies east along y = 0, stream B at heading ``angle_deg``; each lead starts
    HALF mi before the origin, the others TRAIL mi apart behind it, and each flies to
    its own point on the track: the lead HALF mi past the origin, the others TRAIL mi
    apart beyond it. B is A's mirror image in the bisector of the two tracks.

    >>> [(round(f.x, 3), round(f.dest_x, 3)) for f in streams(2, 90.0)][:2]
    [(-12.0, 12.0), (-20.0, 20.0)]
    """
    out = []
    for th in (0.0, math.radians(angle_deg)):
        c, s = math.cos(th), math.sin(th)
        for j in range(k):
            back = HALF + j * TRAIL
            out.append(toward(-back * c, -back * s, back * c, back * s))
    return out


def mirrored_pair(angle_deg: float, offset: float = 0.0) -> list[Flight]:
    """Two aircraft whose tracks meet at ``angle_deg`` at (0, ``offset``), mirror images.

    The mirror is the y axis: A comes from the left, B from the right, each starting
    HALF mi before the meeting point and flying to HALF mi past it.
    """
    a = math.radians((180.0 - angle_deg) / 2.0)  # A's heading above +x
    c, s = math.cos(a), math.sin(a)
    return [toward(-HALF * c, offset - HALF * s, HALF * c, offset + HALF * s),
            toward(HALF * c, offset - HALF * s, -HALF * c, offset + HALF * s)]


def head_on(offset: float) -> list[Flight]:
    """Head-on, offset ``offset`` mi: A east along y = 0, B west along y = ``offset``.

    Symmetric under the half turn about (0, offset / 2).
    """
    return [toward(-HALF, 0.0, HALF, 0.0), toward(HALF, offset, -HALF, offset)]


def circle(n: int, turn_deg: float = 0.0) -> list[Flight]:
    """``n`` aircraft evenly spaced on a circle of HALF mi, each to its antipode.

    The first at angle ``turn_deg`` from +x.
    """
    out = []
    for j in range(n):
        th = math.radians(turn_deg) + 2.0 * math.pi * j / n
        c, s = math.cos(th), math.sin(th)
        out.append(toward(HALF * c, HALF * s, -HALF * c, -HALF * s))
    return out


def merge(angle_deg: float, apart: float = 8.0) -> list[Flight]:
    """Two aircraft ``apart`` mi abreast merging at ``angle_deg``: mirror images in the x axis.

    Their tracks meet at the origin, which each reaches after flying toward it from
    ``apart`` / 2 mi off the x axis; each flies on HALF mi past it.
    """
    h = math.radians(angle_deg) / 2.0
    c, s = math.cos(h), math.sin(h)
    d = apart / 2.0 / s  # distance to the origin along the track
    return [toward(-d * c, -d * s, HALF * c, HALF * s),
            toward(-d * c, d * s, HALF * c, -HALF * s)]


def family() -> dict[str, Callable[[], list[Flight]]]:
    """Return the generated family of symmetric encounters by name (flown under both rules).

    Small encounters on short tracks, to keep the cost of the whole family (both rules,
    ladder, edges and probes) down: two streams of 2, 3 or 4 aircraft crossing at 30 to
    150 degrees, mirrored pairs at 20 to 160 degrees, head-on pairs offset by 0 to 5 mi,
    circles of 4 to 8 aircraft aimed at their centre, and near-parallel merges at 10 to
    60 degrees.

    >>> len(family())
    40
    """
    out: dict[str, Callable[[], list[Flight]]] = {}
    for angle in (30, 45, 60, 75, 90, 105, 120, 135, 150):
        out[f"streams-2x2-{angle}"] = partial(streams, 2, float(angle))
    for angle in (60, 90, 120):
        out[f"streams-3x3-{angle}"] = partial(streams, 3, float(angle))
    out["streams-4x4-90"] = partial(streams, 4, 90.0)
    for angle in (20, 30, 45, 60, 70, 90, 100, 110, 120, 135, 150, 160):
        out[f"pair-{angle}"] = partial(mirrored_pair, float(angle))
    for offset in (0.0, 1.0, 3.0, 5.0):
        out[f"head-on-{offset:g}"] = partial(head_on, offset)
    for n in (4, 5, 6, 7, 8):
        out[f"circle-{n}"] = partial(circle, n)
    for angle in (10, 15, 20, 30, 40, 60):
        out[f"merge-{angle}"] = partial(merge, float(angle))
    return out


def family_cases() -> list[tuple[str, str]]:
    """Return (encounter, rule) of every case of the family."""
    return [(name, rule) for name in family() for rule in RULES]


def study_case(case: tuple[str, str], changes: Mapping[str, Any],
               seed: int = 0, design: str = "decade") -> dict[str, Any]:
    """Study one case of the family with the parameters ``changes`` (by name)."""
    name, rule = case
    params = Params(capture=CAPTURE).updated({**changes, "ripna.rule": rule})
    flights = family()[name]()
    return {"encounter": name, "rule": rule, "aircraft": len(flights), "seed": seed,
            "settings": settings(params), "params": params.to_dict(),
            **study(flights, params, seed, design=design)}


def case_params(row: Mapping[str, Any]) -> Params:
    """Return the parameters a stored case was studied with.

    Its whole parameters where it records them. An older case records only the ones it
    set apart from the defaults of its day, which predate every move of the options
    added since: those read at their old values
    (:func:`~ripna_events.model.params.legacy_values`; ``ripna.tie_band`` 0).
    """
    if "params" in row:
        return Params.from_dict(row["params"])
    return Params().updated({**legacy_values(), **row["settings"]})


def counts(rows: Sequence[Mapping[str, Any]]) -> dict[str, int]:
    """Return how many rows there are of each class (regular, chaotic, fragile)."""
    return {k: sum(1 for r in rows if r["class"] == k) for k in ("regular", "chaotic", "fragile")}


# ---------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------


def parse_settings(items: Sequence[str]) -> dict[str, Any]:
    """Return NAME=VALUE items as parameter values of each name's type (InputError if bad).

    >>> parse_settings(["zem_margin=0", "ripna.rule=gradient"])
    {'zem_margin': 0.0, 'ripna.rule': 'gradient'}
    """
    try:
        return dict(parse_setting(item) for item in items)
    except ParameterError as exc:
        raise InputError(f"--set: {exc}") from None


def _flights(scenario: str, params: Params) -> list[Flight]:
    try:
        flights = (builtin(scenario.removeprefix(PREFIX)) if scenario.startswith(PREFIX)
                   else load_flights(scenario))
        validate_flights(flights, params)
    except ScenarioError as exc:
        raise InputError(str(exc)) from None
    if not flights:
        raise InputError(f"{scenario}: no flights")
    return flights


def _params(changes: Mapping[str, Any], rule: str | None, design: str) -> Params:
    try:
        params = Params(capture=CAPTURE).updated(changes)
        if rule is not None:
            params = params.updated({"ripna.rule": rule})
        moves = {**edges_of(params, design), **probes_of(params)}
        for name, (values, _) in moves.items():  # every moved value must be valid too
            for v in values:
                params.updated({name: v}).validate()
        return params.validate()
    except ParameterError as exc:
        raise InputError(str(exc)) from None


def render(result: Mapping[str, Any]) -> str:
    """Return a short text report of one study."""
    lines = [f"{result['scenario']} ({result['rule']} rule): {result['class']}"]
    for e in ENGINES:
        seps = ", ".join(f"{a['min_separation']:.4f}" for a in result["ladder"][e])
        lines.append(f"  {e:8s} min separation at {', '.join(f'{s:g}' for s in LADDER)} s: "
                     f"{seps} mi")
    lines.append(f"  ladder gap {result['ladder_gap']:.3g}, engines gap "
                 f"{result['engines_gap']:.3g} (1 = the tolerance: {SEP_TOL} mi, {EFF_TOL})")
    w = result["worst"]
    if w is not None:
        lines.append(f"  largest edge effect: {w['edge']}={w['value']:g} on the {w['engine']} "
                     f"engine, gap {w['gap']:.3g}")
    w = result.get("worst_probe")
    if w is not None:
        lines.append(f"  largest probe effect: {w['edge']}={w['value']:.9g} on the "
                     f"{w['engine']} engine, gap {w['gap']:.3g}")
    return "\n".join(lines)


DENSITIES = (20, 60)  # Table I's cells that random_flights measures
METRICS = ("near_misses", "efficiency", "min_separation")


def random_flights(changes: Mapping[str, Any], seeds: int,
                   workers: int = 1) -> dict[str, Any]:
    """Table I's cells (paper rule) with and without ``changes``: intervals and paired gaps.

    Per density of DENSITIES and metric of METRICS: the estimate without and with the
    changes, the paired difference (with minus without) and whether each mean lies in the
    other's interval.
    """
    cells = []
    for density in DENSITIES:
        base = Params(density=density)
        plain = run_many(base, range(seeds), workers=workers)
        moved = run_many(base.updated(changes), range(seeds), workers=workers)
        for key in METRICS:
            a, b = estimate_of(plain, key), estimate_of(moved, key)
            cells.append({"density": density, "metric": key, "without": a.to_dict(),
                          "with": b.to_dict(), "paired": paired_of(moved, plain, key).to_dict(),
                          "inside": inside_interval(b.mean, a.to_dict())
                          and inside_interval(a.mean, b.to_dict())})
    return {"changes": dict(changes), "seeds": seeds, "rule": "paper", "cells": cells}


def render_random(report: Mapping[str, Any]) -> str:
    """Return the text report of :func:`random_flights`."""
    changes = ", ".join(f"{k}={v}" for k, v in report["changes"].items())
    lines = [f"Table I cells, {report['seeds']} seeds, paper rule: without and with {changes}"]
    for c in report["cells"]:
        lines.append(f"  N = {c['density']:3d} {c['metric']:15s} {interval(c['without'])} | "
                     f"{interval(c['with'])} | paired {interval(c['paired'])} | "
                     f"{'each mean inside the other interval' if c['inside'] else 'OUTSIDE'}")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line; see the module docstring."""
    return guarded("sensitivity", lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.sensitivity",
                                 description=__doc__.split("\n\n")[0])
    what = ap.add_mutually_exclusive_group(required=True)
    what.add_argument("--scenario", metavar="FILE",
                      help="the encounter: a .json, .csv or .scn file, or builtin:NAME")
    what.add_argument("--family", action="store_true",
                      help="classify the generated family of symmetric encounters instead")
    what.add_argument("--random-flights", action="store_true",
                      help="compare Table I's cells at N = 20 and 60 with and without --set")
    ap.add_argument("--seeds", type=int, default=20,
                    help="seeds per cell for --random-flights (default 20)")
    ap.add_argument("--rule", choices=RULES, default=None,
                    help="RIPNA's rule for --scenario (default: the parameters' rule, paper)")
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="a parameter of every run (repeatable)")
    ap.add_argument("--seed", type=int, default=0, help="the runs' seed (default 0)")
    ap.add_argument("--json", action="store_true", help="print the result as JSON")
    ap.add_argument("--out", default=None, metavar="FILE",
                    help="also write the --scenario or --random-flights result as JSON to "
                         "FILE (--random-flights: and provenance.json beside it)")
    ap.add_argument("--edges", choices=DESIGNS, default="decade",
                    help="how the edges are moved: decade (a tenth and ten times each "
                         "value) or wide (the first design's fixed values); default decade")
    ap.add_argument("--workers", type=int, default=1, help="processes for --family (default 1)")
    ap.add_argument("--out-dir", default="results/sensitivity",
                    help="output folder of --family (default results/sensitivity)")
    add_resume_flags(ap, "OUT_DIR/cases.jsonl", "cases")
    ns = ap.parse_args(argv)
    try:
        if ns.workers < 1 or ns.seed < 0:
            raise InputError("--workers must be >= 1 and --seed >= 0")
        changes = parse_settings(ns.set)
        params = _params(changes, ns.rule, ns.edges)
        if ns.random_flights:
            if not changes or ns.seeds < 2:
                raise InputError("--random-flights compares with --set NAME=VALUE, over "
                                 "--seeds >= 2")
            report = random_flights(changes, ns.seeds, ns.workers)
            if ns.out is not None:  # its folder gets the provenance too
                write_json(Path(ns.out), report)
                write_provenance(Path(ns.out).parent, "analysis.sensitivity", argv)
            write_stdout(json.dumps(report, indent=1, sort_keys=True) if ns.json
                         else render_random(report))
            return 0
        if ns.family:
            if ns.rule is not None or ns.out is not None:
                raise InputError("--rule and --out are not for --family (it flies both "
                                 "rules into --out-dir)")
            return _family(ns, changes, argv)
        flights = _flights(ns.scenario, params)
    except InputError as exc:
        print(f"sensitivity: {exc}", file=sys.stderr)
        return 2
    rule = flatten(params.to_dict())["ripna.rule"]
    result = {"scenario": ns.scenario, "rule": rule, "seed": ns.seed,
              "aircraft": len(flights), "settings": settings(params),
              "method": method(ns.edges), "params": params.to_dict(),
              **study(flights, params, ns.seed, design=ns.edges)}
    if ns.out is not None:
        write_json(Path(ns.out), result)
    write_stdout(json.dumps(result, indent=1, sort_keys=True) if ns.json else render(result))
    return 0


def _family(ns: argparse.Namespace, changes: Mapping[str, Any],
            argv: Sequence[str] | None) -> int:
    out_dir = Path(ns.out_dir)
    store = out_dir / "cases.jsonl"
    with writing(out_dir):
        out_dir.mkdir(parents=True, exist_ok=True)
    done: list[dict[str, Any]] = []
    try:
        done = start_or_resume(store, ns.resume, ns.overwrite,
                               {"encounter": "str", "rule": "str", "class": "str",
                                "settings": "dict", "seed": "int"}, {"seed": ns.seed})
        done = [r for r in done if r.get("design", "wide") == ns.edges
                and case_params(r) == Params(capture=CAPTURE).updated(
                    {**changes, "ripna.rule": r["rule"]})]
    except StoreError as exc:
        print(f"sensitivity: {exc}", file=sys.stderr)
        return 2
    rows = {(r["encounter"], r["rule"]): r for r in done}
    todo = [c for c in family_cases() if c not in rows]
    sink = JsonLines(store)
    try:
        if ns.workers == 1:
            for c in todo:
                rows[c] = study_case(c, changes, ns.seed, ns.edges)
                sink.append(rows[c])
        else:
            with ProcessPoolExecutor(max_workers=ns.workers) as pool:
                for c, row in zip(todo, pool.map(study_case, todo, [changes] * len(todo),
                                                          [ns.seed] * len(todo),
                                                          [ns.edges] * len(todo)),
                                  strict=True):
                    rows[c] = row
                    sink.append(row)
    finally:
        sink.close()
    ordered = [rows[c] for c in family_cases()]
    summary = {"counts": counts(ordered), "seed": ns.seed, "changes": dict(changes),
               "method": method(ns.edges),
               "cases": [{"encounter": r["encounter"], "rule": r["rule"], "class": r["class"],
                          "worst": r["worst"], "worst_probe": r.get("worst_probe")}
                         for r in ordered]}
    write_json(out_dir / "summary.json", summary)
    write_provenance(out_dir, "analysis.sensitivity", argv)
    c = summary["counts"]
    write_stdout(f"{len(ordered)} cases: {c['regular']} regular, {c['chaotic']} chaotic, "
                 f"{c['fragile']} fragile")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
