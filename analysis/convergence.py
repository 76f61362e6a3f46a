"""The event engine's tau -> 0 limit against the stepped engine's dt -> 0 limit.

Multi-aircraft encounters (:func:`ripna_events.model.scenario.ring_encounter`: 3 to 6 aircraft
launched together from a circle toward its far side, capture 0.1 mi) are flown with
both RIPNA rules by the stepped engine at a coarse, a fine and a check step and by the
event engine at a small tau. An encounter counts as *converged* when the stepped
engine's answer no longer moves over the two halvings of its step, coarse to fine and
fine to check (minimum separation within ``SEP_TOL`` mi, every flight's efficiency within
``EFF_TOL``, both times); for those, the event engine must agree with the fine stepped
answer within the same tolerances. Encounters whose stepped answer still moves are
reported and left out of the comparison. The check step (``CHECK_DT``) is flown only
where coarse and fine agree; set it to 0 for the two-step test alone. Two steps are not
enough: in chaotic encounters they can agree by chance while the next halving jumps
again (docs/validation.md).

    python -m analysis.convergence --encounters 50 --workers 2 --out-dir results/convergence
    python -m analysis.convergence --ladder 4 --out-dir results/convergence

``--ladder K`` also prints, for the first K encounters, the minimum separation over a
ladder of steps and periods (the convergence table of docs/validation.md), and writes
it to ``ladder.json``. Each case's
result is written to ``cases.jsonl`` as soon as it is known; ``--resume`` keeps the cases
already there and runs only the missing ones. ``--stepped-from FILE`` takes the stepped
answers from an earlier ``cases.jsonl`` and flies only the event engine: valid while the
stepped engine has not changed since that file was written.
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

from ripna_events.app.faults import guarded, writing
from ripna_events.app.runner import run_one
from ripna_events.app.store import StoreError
from ripna_events.model.params import REACTIONS, Params
from ripna_events.model.scenario import ring_encounter

from ._report import (
    JsonLines,
    add_resume_flags,
    markdown_table,
    read_json_lines,
    start_or_resume,
    write_json,
    write_provenance,
)

SEP_TOL = 0.02  # mi: minimum separations this close agree
EFF_TOL = 0.003  # efficiencies this close agree
RULES = ("paper", "gradient")
COARSE_DT = 0.01  # s
FINE_DT = 0.005  # s
CHECK_DT = 0.0025  # s: the second halving, which a converged answer must also survive
EVENT_TAU = 0.01  # s
RADIUS = 20.0  # mi: the launch circle of the encounters
CAPTURE = 0.1  # mi


def encounter_cases(count: int, first: int = 0) -> list[tuple[int, int, str]]:
    """(aircraft, seed, rule) of ``count`` encounters, each with both rules.

    Encounter k has 3 + k % 4 aircraft and seed k.

    >>> encounter_cases(2)
    [(3, 0, 'paper'), (3, 0, 'gradient'), (4, 1, 'paper'), (4, 1, 'gradient')]
    """
    return [(3 + k % 4, k, rule) for k in range(first, first + count) for rule in RULES]


def fly(n: int, seed: int, rule: str, engine: str, step: float,
        radius: float = RADIUS, reaction: str = "grid") -> dict[str, Any]:
    """Fly one encounter by ``engine`` with step (stepped: dt, event: tau) ``step`` s.

    ``reaction`` is the event engine's (Params.reaction).
    """
    params = Params(capture=CAPTURE, reaction=reaction, dt=step, tau=step).updated(
        {"ripna.rule": rule})
    res = run_one(params, 0, "ripna", engine, ring_encounter(n, seed, radius=radius))
    return {"min_separation": res.metrics.min_separation,
            "efficiencies": [f.efficiency for f in res.flights],
            "cpu_s": res.cpu_s}


def agree(x: dict[str, Any], y: dict[str, Any]) -> tuple[float, float]:
    """(|difference of minimum separations| mi, largest |difference of efficiencies|).

    A flight still airborne at the window's end has no efficiency: two such flights agree,
    one such flight against one that arrived differs without bound.

    >>> agree({"min_separation": 6.0, "efficiencies": [1.0, None]},
    ...       {"min_separation": 5.5, "efficiencies": [0.9, None]})
    (0.5, 0.09999999999999998)
    """
    sep = abs(x["min_separation"] - y["min_separation"])
    eff = max(_gap(a, b) for a, b in zip(x["efficiencies"], y["efficiencies"], strict=True))
    return sep, eff


def within(sep: float, eff: float) -> bool:
    """Tell whether gaps of ``sep`` mi in minimum separation and ``eff`` in efficiency agree.

    Within SEP_TOL and EFF_TOL.

    >>> within(0.01, 0.002), within(0.01, 0.004)
    (True, False)
    """
    return sep <= SEP_TOL and eff <= EFF_TOL


def _gap(a: float | None, b: float | None) -> float:
    if a is None or b is None:
        return 0.0 if a is b else math.inf
    return abs(a - b)


def compare_case(case: tuple[int, int, str], radius: float = RADIUS,
                 stepped: dict[str, Any] | None = None,
                 check_dt: float = CHECK_DT, reaction: str = "grid",
                 event_tau: float = EVENT_TAU) -> dict[str, Any]:
    """Fly one encounter by both engines and tell whether they agree.

    The stepped engine at COARSE_DT, FINE_DT and (where those two agree) ``check_dt``,
    and the event engine at ``event_tau`` with ``reaction`` (Params.reaction), on one
    encounter, with whether the stepped answer converged and the event engine agrees
    with the stepped answer at FINE_DT.

    ``stepped``, a row of an earlier run on the same case, gives the stepped answers
    ("coarse", "fine", and "check" when it has one at ``check_dt``) instead of flying
    them again; the row records that.
    """
    n, seed, rule = case
    if stepped is None:
        coarse = fly(n, seed, rule, "stepped", COARSE_DT, radius)
        fine = fly(n, seed, rule, "stepped", FINE_DT, radius)
    else:
        coarse, fine = stepped["coarse"], stepped["fine"]
    moved_sep, moved_eff = agree(coarse, fine)
    converged = within(moved_sep, moved_eff)
    check: dict[str, Any] | None = None
    check_sep = check_eff = None
    if converged and check_dt > 0.0:
        if stepped is not None and stepped.get("check_dt") == check_dt and stepped.get("check"):
            check = stepped["check"]
        else:
            check = fly(n, seed, rule, "stepped", check_dt, radius)
        check_sep, check_eff = agree(fine, check)
        converged = within(check_sep, check_eff)
    event = fly(n, seed, rule, "event", event_tau, radius, reaction)
    d_sep, d_eff = agree(event, fine)
    return {"n": n, "seed": seed, "rule": rule, "radius": radius,
            "coarse": coarse, "fine": fine, "check": check, "check_dt": check_dt,
            "event": event, "reaction": reaction, "event_tau": event_tau,
            "stepped_moved_sep": moved_sep, "stepped_moved_eff": moved_eff,
            "check_moved_sep": check_sep, "check_moved_eff": check_eff,
            "converged": converged,
            "d_sep": d_sep, "d_eff": d_eff,
            "agrees": within(d_sep, d_eff),
            "stepped_reused": stepped is not None}


# the fields of a stored case that a resumed study reads, and their kinds
# (ripna_events.app.store.RUN_FIELDS)
CASE_FIELDS = {"n": "int", "seed": "int", "rule": "str", "radius": "number",
               "reaction": "str", "event_tau": "number", "check_dt": "number",
               "coarse": "dict", "fine": "dict", "event": "dict", "converged": "bool",
               "agrees": "bool"}


def _key(row: dict[str, Any]) -> tuple[int, int, str]:
    return row["n"], row["seed"], row["rule"]


def run_cases(cases: Sequence[tuple[int, int, str]], workers: int = 1,
              radius: float = RADIUS, out: Path | None = None,
              done: Iterable[dict[str, Any]] = (),
              stepped: Iterable[dict[str, Any]] = (),
              check_dt: float = CHECK_DT, reaction: str = "grid",
              event_tau: float = EVENT_TAU) -> list[dict[str, Any]]:
    """compare_case over ``cases`` (``workers`` processes), in the order of ``cases``.

    Rows in ``done`` are kept and not run again; each new row is appended to ``out``
    (one JSON line, flushed) as soon as it is known. Rows in ``stepped`` (of the same
    launch radius) lend their stepped answers to the cases they are of.
    """
    rows = {_key(r): r for r in done}
    todo = [c for c in cases if c not in rows]
    lent = {_key(r): r for r in stepped if r["radius"] == radius}
    given = [lent.get(c) for c in todo]
    sink = JsonLines(out) if out is not None else None

    def keep(row: dict[str, Any]) -> None:
        rows[_key(row)] = row
        if sink is not None:
            sink.append(row)

    try:
        if workers <= 1:
            for c, st in zip(todo, given, strict=True):
                keep(compare_case(c, radius, st, check_dt, reaction, event_tau))
        else:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                for row in pool.map(compare_case, todo, [radius] * len(todo), given,
                                    [check_dt] * len(todo), [reaction] * len(todo),
                                    [event_tau] * len(todo)):
                    keep(row)
    finally:
        if sink is not None:
            sink.close()
    return [rows[c] for c in cases]


def summary(rows: Sequence[dict[str, Any]]) -> str:
    """Return a markdown report: counts, worst differences, and every case that disagrees."""
    conv = [r for r in rows if r["converged"]]
    bad = [r for r in conv if not r["agrees"]]
    two = [r for r in rows if within(r["stepped_moved_sep"], r["stepped_moved_eff"])]
    checks = sorted({r["check_dt"] for r in rows if r.get("check") is not None})
    reactions = sorted({r.get("reaction", "grid") for r in rows})
    taus = ", ".join(f"{t:g}" for t in sorted({r.get("event_tau", EVENT_TAU) for r in rows}))
    check_steps = ", ".join(f"{c:g}" for c in checks)
    halvings = (f"dt {COARSE_DT} vs {FINE_DT} s" if not checks else
                f"dt {COARSE_DT} vs {FINE_DT} s and {FINE_DT} vs {check_steps} s")
    lines = [
        f"{len(rows)} cases ({len(rows) // len(RULES)} encounters x {len(RULES)} rules); "
        f"stepped answer converged ({halvings}, within {SEP_TOL} mi and "
        f"{EFF_TOL}) in {len(conv)}, not in {len(rows) - len(conv)}"
        + (f" ({len(two) - len(conv)} of them agreed over the first halving and moved "
           "over the second)." if checks else "."),
        f"Event engine at tau {taus} s (reaction {', '.join(reactions)}) against the "
        f"stepped engine at dt {FINE_DT} s, converged cases: {len(conv) - len(bad)} agree, "
        f"{len(bad)} differ.",
    ]
    if conv:
        lines.append(f"Largest differences: {max(r['d_sep'] for r in conv):.4f} mi in minimum "
                     f"separation, {max(r['d_eff'] for r in conv):.4f} in efficiency.")
    checked = [agree(r["event"], r["check"]) for r in conv if r.get("check") is not None]
    if checked:
        lines.append(
            f"Against the stepped engine at the check step instead (dt {check_steps} s), "
            f"converged cases: "
            f"{sum(1 for g in checked if within(*g))} agree, "
            f"{sum(1 for g in checked if not within(*g))} differ; largest differences "
            f"{max(g[0] for g in checked):.4f} mi, {max(g[1] for g in checked):.4f}.")
    reused = sum(1 for r in rows if r.get("stepped_reused"))
    if reused:
        lines.append(f"The stepped answers of {reused} cases were taken from an earlier run "
                     "(--stepped-from); the event engine was flown anew in every case.")
    table = []
    for r in rows:
        chk = r.get("check")
        shown = f"{chk['min_separation']:.4f} ({r['check_dt']:g})" if chk else "-"
        table.append([r["n"], r["seed"], r["rule"], f"{r['coarse']['min_separation']:.4f}",
                      f"{r['fine']['min_separation']:.4f}", shown,
                      f"{r['event']['min_separation']:.4f}",
                      "yes" if r["converged"] else "no", "yes" if r["agrees"] else "no",
                      f"{r['d_eff']:.4f}"])
    lines += ["", markdown_table(
        ["aircraft", "seed", "rule", f"stepped dt {COARSE_DT:g}", f"stepped dt {FINE_DT:g}",
         "stepped check dt", f"event tau {taus}", "converged", "agrees",
         "efficiency gap, event vs fine"], table)]
    return "\n".join(lines)


def ladder(cases: Sequence[tuple[int, int, str]], dts: Sequence[float], taus: Sequence[float],
           radius: float = RADIUS) -> tuple[list[str], list[list[Any]]]:
    """Return the minimum separation (mi) of each case over steps and periods.

    Over steps ``dts`` (stepped engine) and periods ``taus`` (event engine, both
    reactions): the header and rows of a table.
    """
    head = ([f"stepped dt {d:g}" for d in dts] + [f"grid tau {t:g}" for t in taus]
            + [f"onset tau {t:g}" for t in taus])
    rows = []
    for n, seed, rule in cases:
        seps = [fly(n, seed, rule, "stepped", d, radius)["min_separation"] for d in dts]
        for reaction in ("grid", "onset"):
            seps += [fly(n, seed, rule, "event", t, radius, reaction)["min_separation"]
                     for t in taus]
        rows.append([n, seed, rule, *[f"{s:.4f}" for s in seps]])
    return ["aircraft", "seed", "rule", *head], rows


def main(argv: Sequence[str] | None = None) -> int:
    """Command line; see the module docstring."""
    return guarded("convergence", lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.convergence",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--encounters", type=int, default=50, help="encounters (default 50)")
    ap.add_argument("--seed", type=int, default=0, help="first encounter's seed (default 0)")
    ap.add_argument("--first", type=int, dest="seed", default=argparse.SUPPRESS,
                    help=argparse.SUPPRESS)  # the old name, deprecated
    ap.add_argument("--workers", type=int, default=1, help="processes (default 1)")
    ap.add_argument("--radius", type=float, default=RADIUS,
                    help=f"launch circle radius, mi (default {RADIUS:g})")
    ap.add_argument("--ladder", type=int, default=0,
                    help="also print the step ladder for the first K encounters (default 0: "
                         "no ladder)")
    ap.add_argument("--ladder-first", type=int, default=0,
                    help="seed of the first encounter of the ladder (default 0)")
    ap.add_argument("--out-dir", default="results/convergence",
                    help="output folder (default results/convergence)")
    add_resume_flags(ap, "OUT_DIR/cases.jsonl", "cases")
    ap.add_argument("--stepped-from", default=None, metavar="CASES_JSONL",
                    help="take the stepped answers from this earlier cases.jsonl (valid while "
                         "the stepped engine is unchanged) and fly only the event engine "
                         "(default: fly both)")
    ap.add_argument("--reaction", default="grid", choices=REACTIONS,
                    help="the event engine's reaction (Params.reaction; default grid)")
    ap.add_argument("--event-tau", type=float, default=EVENT_TAU,
                    help=f"the event engine's re-evaluation period tau, s (default "
                         f"{EVENT_TAU:g})")
    ap.add_argument("--check-dt", type=float, default=CHECK_DT,
                    help=f"the second halving's step, s (default {CHECK_DT:g}; 0: two steps "
                         "only)")
    ns = ap.parse_args(argv)
    if (ns.encounters < 0 or ns.workers < 1 or ns.ladder < 0 or not ns.radius > 0
            or not 0.0 <= ns.check_dt < FINE_DT or not 0.0 < ns.event_tau <= 1.0):
        print("convergence: --encounters and --ladder must be >= 0, --workers >= 1, "
              f"--radius > 0, 0 <= --check-dt < {FINE_DT:g} and 0 < --event-tau <= 1",
              file=sys.stderr)
        return 2
    out_dir = Path(ns.out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    store = out_dir / "cases.jsonl"
    try:
        same = {"radius": ns.radius, "reaction": ns.reaction, "event_tau": ns.event_tau,
                "check_dt": ns.check_dt}
        done = start_or_resume(store, ns.resume, ns.overwrite, CASE_FIELDS, same)
    except StoreError as exc:
        print(f"convergence: {exc}", file=sys.stderr)
        return 2
    lent: list[dict[str, Any]] = []
    if ns.stepped_from is not None:
        source = Path(ns.stepped_from)
        if not source.is_file():
            print(f"convergence: --stepped-from {source}: no such file", file=sys.stderr)
            return 2
        lent = read_json_lines(source)
    rows = run_cases(encounter_cases(ns.encounters, ns.seed), ns.workers, ns.radius, store, done,
                     lent, ns.check_dt, ns.reaction, ns.event_tau)
    report = summary(rows)
    if ns.ladder:
        header, lines = ladder(encounter_cases(ns.ladder, ns.ladder_first),
                               (0.04, 0.02, 0.01, 0.005), (0.1, 0.05, 0.02, 0.01), ns.radius)
        write_json(out_dir / "ladder.json", {"header": header, "rows": lines})
        report += "\n\n" + markdown_table(header, lines)
    with writing(out_dir / "convergence.md"):
        (out_dir / "convergence.md").write_text(report + "\n", encoding="utf-8")
    write_provenance(out_dir, "analysis.convergence", argv)
    print(report)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
