"""The docs' sentences that carry measured figures, written from the stored runs.

A sentence such as "the paper's N = 40 value lies inside our interval" is as much a
measured result as the table it reads; these functions write such sentences from the
cells of Table I (analysis.reproduce_paper) and of the laws' comparison
(analysis.compare_laws), so that they change with the data and ``python -m analysis.docs
--check`` catches a page that no longer says what its data say.

>>> where(1.0, Estimate(2.0, 1.5, 2.5, 20))
'below our interval'
>>> spread([1.0, 1.5])
'1.0-1.5'
"""

from __future__ import annotations

import functools
import statistics
import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

from ripna_events.app.report import fixed
from ripna_events.engines import RunResult
from ripna_events.model.metrics import Estimate, estimate

from ._report import estimate_of, paired_of, value
from .reproduce_paper import PAPER_T1

__all__ = ["engines_words", "fig4_words", "glance", "laws_words", "noise_words",
           "paired_words", "sensitivity_words", "spread", "table1_words", "where", "wrap"]

Cells = Mapping[tuple[int, str], Sequence[RunResult]]


def where(paper: float, ours: Estimate) -> str:
    """Say where the paper's value lies against our interval."""
    if ours.low is None or ours.high is None:
        return "against our mean (no interval)"
    if paper < ours.low:
        return "below our interval"
    if paper > ours.high:
        return "above our interval"
    return "inside our interval"


def spread(values: Sequence[float], digits: int = 1) -> str:
    """Write the range of ``values`` as ``low-high`` (one value when they round alike)."""
    low, high = f"{min(values):.{digits}f}", f"{max(values):.{digits}f}"
    return low if low == high else f"{low}-{high}"


def wrap(text: str, width: int = 90) -> str:
    """Fill each paragraph of ``text`` to ``width``, a bullet's lines indented under it."""
    out = []
    for para in text.split("\n"):
        indent = "  " if para.startswith("* ") else ""
        out.append(textwrap.fill(para, width, subsequent_indent=indent,
                                 break_long_words=False, break_on_hyphens=False)
                   if para else "")
    return "\n".join(out)


def _slash(values: Sequence[float | None]) -> str:
    return " / ".join(fixed(v) for v in values)


def _mean(cells: Cells, n: int, config: str, key: str, scale: float = 1.0) -> float:
    mean = estimate_of(cells[(n, config)], key, scale).mean
    if mean is None:
        raise ValueError(f"no {key} in the cell N = {n}, {config}")
    return mean


def _count(r: RunResult, key: str) -> float:
    v = value(r, key)
    if v is None:
        raise ValueError(f"run {r.seed} has no {key}")
    return v


def _every(ns: Sequence[int], holds: Sequence[bool]) -> str:
    if all(holds):
        return "at every density"
    if not any(holds):
        return "at no density"
    return "at N = " + ", ".join(str(n) for n, h in zip(ns, holds, strict=True) if h)


def table1_words(cells: Cells, ns: Sequence[int]) -> str:
    """Write the paragraphs under Table I: where we match the paper and where we do not."""
    nm = {n: estimate_of(cells[(n, "ripna")], "near_misses") for n in ns}
    places = [f"its N = {n} value lies {where(PAPER_T1[n][1], nm[n])}" for n in ns]
    sgta_more = [_mean(cells, n, "sgta", "near_misses") > _mean(cells, n, "ripna", "near_misses")
                 for n in ns]
    eff = [_mean(cells, n, "ripna", "efficiency", 100.0) for n in ns]
    gap = [PAPER_T1[n][3] - e for n, e in zip(ns, eff, strict=True)]
    sgta_eff = [_mean(cells, n, "sgta", "efficiency", 100.0) for n in ns]
    sgta_better = [s > r for s, r in zip(sgta_eff, eff, strict=True)]
    paper_sgta_better = [PAPER_T1[n][2] > PAPER_T1[n][3] for n in ns]
    avoidable = [statistics.fmean(_count(r, "near_misses") - _count(r, "near_misses_spawn_born")
                                  for r in cells[(n, "ripna")]) for n in ns]
    grad = [_mean(cells, n, "ripna-gradient", "near_misses") / _mean(cells, n, "ripna",
                                                                      "near_misses")
            for n in ns]
    grad_eff = [_mean(cells, n, "ripna-gradient", "efficiency", 100.0) - e
                for n, e in zip(ns, eff, strict=True)]
    median = [_mean(cells, n, "ripna", "efficiency_median", 100.0) for n in ns]
    overdue = _mean(cells, ns[0], "ripna", "overdue_at_end")
    sides = "below" if all(g > 0 for g in gap) else "from"
    return wrap("\n".join([
        f"**Where we match.** With the paper's turn rule, RIPNA's near misses are "
        f"{_slash([nm[n].mean for n in ns])} per run at N = {' / '.join(map(str, ns))}, "
        f"against the paper's {_slash([PAPER_T1[n][1] for n in ns])}: "
        f"{', '.join(places)}. SGTA has more near misses than RIPNA (paper rule) "
        f"{_every(ns, sgta_more)} (ours "
        f"{_slash([_mean(cells, n, 'sgta', 'near_misses') for n in ns])}, the paper's "
        f"{_slash([PAPER_T1[n][0] for n in ns])}).",
        "",
        f"**Where we do not.** Our mean efficiencies are {spread([abs(g) for g in gap])} "
        f"points {sides} the paper's for RIPNA ({_slash(eff)} % against "
        f"{_slash([PAPER_T1[n][3] for n in ns])} %). Our SGTA is more efficient than our "
        f"RIPNA {_every(ns, sgta_better)}; the paper's SGTA is more efficient than its RIPNA "
        f"{_every(ns, paper_sgta_better)}.",
        "",
        "**What drives the differences, measured:**",
        "",
        f"* *Spawn-born incidents.* Most of our RIPNA near misses began at a spawn — a new "
        f"aircraft appearing within 5 mi of another on the outer circle: only "
        f"{_slash(avoidable)} per run are not spawn-born. The paper does not say whether it "
        f"counted these.",
        f"* *The turn rule.* The `gradient` rule (which turns the other way for a threat "
        f"behind the beam) has {spread(grad)} times as many near misses and "
        f"{spread(grad_eff)} points more efficiency. The `paper` rule's low near-miss count "
        f"has a price: pairs that meet side by side can lock into formation flight, each "
        f"keeping the other's ZEM at R_des, and fly on away from their destinations. Such "
        f"flights never arrive, so they do not lower the mean efficiency; the \"overdue at "
        f"end\" metric counts them ({fixed(overdue)} per run at N = {ns[0]}).",
        f"* *A few long detours dominate the mean efficiency*: the median is "
        f"{_slash(median)} %. Flights that end up sliding along ZEM = R_des around another "
        f"aircraft near their destination take minutes longer.",
        "* *The capture radius and t_ideal*, below (sensitivity).",
    ]))


def _apart(a: Estimate, b: Estimate) -> bool:
    if a.low is None or a.high is None or b.low is None or b.high is None:
        return False
    return a.high < b.low or b.high < a.low


def glance(paper: Cells, ns: Sequence[int], laws: Cells, law_ns: Sequence[int],
           names: Mapping[str, str]) -> str:
    """Write the README's results at a glance from Table I's cells and the laws' comparison."""
    nm = [_mean(paper, n, "ripna", "near_misses") for n in ns]
    eff = [_mean(paper, n, "ripna", "efficiency", 100.0) for n in ns]
    born = sum(_count(r, "near_misses_spawn_born") for n in ns for r in paper[(n, "ripna")])
    total = sum(_count(r, "near_misses") for n in ns for r in paper[(n, "ripna")])
    pairs = [paired_of(paper[(n, "sgta")], paper[(n, "ripna")], "near_misses") for n in ns]
    more = [p.low is not None and p.low > 0 for p in pairs]
    top = max(law_ns)
    mvp_vs = [paired_of(laws[(n, "mvp")], laws[(n, "ripna")], "near_misses") for n in law_ns]
    told = [p.low is not None and p.high is not None and (p.low > 0 or p.high < 0)
            for p in mvp_vs]
    effs = {c: estimate_of(laws[(top, c)], "efficiency", 100.0)
            for c in names if c != "none"}
    best = max(effs, key=lambda c: effs[c].mean or 0.0)
    least = [min((c for c in names if c != "none"),
                 key=functools.partial(_lowest_key, laws, n)) for n in law_ns]
    rivals = [c for c in effs if c != best]
    apart = all(_apart(effs[best], effs[c]) for c in rivals)
    mvp_sentence = ("cannot be told from RIPNA's (paper rule) at any density"
                    if not any(told) else
                    f"differ from RIPNA's (paper rule) {_every(law_ns, told)}")
    worst = (f"{names[least[0]]} is the least efficient law at every density"
             if len(set(least)) == 1 else
             "the least efficient law changes with the density ("
             + ", ".join(f"{names[c]} at {n}" for n, c in zip(law_ns, least, strict=True))
             + ")")
    return wrap(
        f"Against the paper's Table I ({len(paper[(ns[0], 'ripna')])} seeds per cell, the "
        f"paper's value in brackets), RIPNA with the paper's turn rule has "
        + ", ".join(f"{fixed(a)} ({fixed(PAPER_T1[n][1])})" for n, a in zip(ns, nm, strict=True))
        + f" near misses per run at {', '.join(map(str, ns))} aircraft, "
        f"{100.0 * born / total:.0f} % of them begun at a spawn, and mean efficiencies of "
        + ", ".join(f"{a:.1f} ({PAPER_T1[n][3]:.1f})" for n, a in zip(ns, eff, strict=True))
        + f" %. SGTA has more near misses than RIPNA, seed by seed with a 95 % interval "
        f"above 0, {_every(ns, more)}. On the same traffic MVP's near misses {mvp_sentence} "
        f"({fixed(_mean(laws, top, 'mvp', 'near_misses'))} against "
        f"{fixed(_mean(laws, top, 'ripna', 'near_misses'))} per run at {top} aircraft). At "
        f"{top} aircraft {names[best]} has the highest mean efficiency "
        f"({fixed(effs[best].mean)} %"
        + (", its 95 % interval apart from every other law's)" if apart else ")")
        + f"; {worst}.")


def _est(cells: Cells, n: int, c: str, key: str, scale: float = 1.0) -> Estimate:
    return estimate_of(cells[(n, c)], key, scale)


def _lowest_key(cells: Cells, n: int, c: str) -> float:
    return _mean(cells, n, c, "efficiency")


def laws_words(cells: Cells, ns: Sequence[int], names: Mapping[str, str]) -> str:
    """Write the bullets under the laws' comparison: near misses, efficiency and cost."""
    laws = [c for c in names if c != "none"]
    top, upper = max(ns), [n for n in ns if n != min(ns)]
    pair = [paired_of(cells[(n, "mvp")], cells[(n, "ripna")], "near_misses") for n in ns]
    same = [p.low is not None and p.high is not None and p.low <= 0.0 <= p.high for p in pair]
    values = ", ".join(f"{fixed(_mean(cells, n, 'mvp', 'near_misses'))} and "
                       f"{fixed(_mean(cells, n, 'ripna', 'near_misses'))}" for n in ns)
    above = {n: [names[c] for c in laws if c not in ("mvp", "ripna") and all(
        _apart(_est(cells, n, c, "near_misses"), _est(cells, n, b, "near_misses"))
        and (_mean(cells, n, c, "near_misses") > _mean(cells, n, b, "near_misses"))
        for b in ("mvp", "ripna"))] for n in ns}
    born = [sum(_count(r, "near_misses_spawn_born") for n in upper for r in cells[(n, c)])
            / sum(_count(r, "near_misses") for n in upper for r in cells[(n, c)])
            for c in ("mvp", "ripna")]
    better = [_mean(cells, n, "mvp", "efficiency") > _mean(cells, n, "ripna", "efficiency")
              and _apart(_est(cells, n, "mvp", "efficiency"), _est(cells, n, "ripna",
                                                                    "efficiency"))
              for n in ns]
    eff = {c: _mean(cells, top, c, "efficiency", 100.0) for c in laws}
    best = max(eff, key=lambda c: eff[c])
    lowest = {min(laws, key=functools.partial(_lowest_key, cells, n)) for n in ns}
    cpu = {c: _mean(cells, top, c, "cpu_s") for c in laws}
    ratio = _mean(cells, top, best, "near_misses") / _mean(cells, top, "ripna", "near_misses")
    lines = [
        f"* **Near misses.** MVP's and RIPNA's (paper rule) near misses, seed by seed, differ "
        f"by a 95 % interval that holds 0 {_every(ns, same)} ({values} per run at N = "
        f"{' / '.join(map(str, ns))}). "
        + "Laws whose intervals lie wholly above both: "
        + "; ".join(f"{', '.join(above[n]) or 'none'} at {n} aircraft" for n in ns) + "."
        + f" Of MVP's and RIPNA's near misses at {' and '.join(map(str, upper))} aircraft, "
        f"{100 * born[0]:.0f} % and {100 * born[1]:.0f} % began at a spawn.",
        f"* **Efficiency.** MVP flies more efficiently than RIPNA with the paper's rule, "
        f"intervals apart, {_every(ns, better)} ("
        + ", ".join(f"{fixed(_mean(cells, n, 'mvp', 'efficiency', 100.0))} against "
                    f"{fixed(_mean(cells, n, 'ripna', 'efficiency', 100.0))} %" for n in ns)
        + f"), and leaves {fixed(_mean(cells, top, 'mvp', 'overdue_at_end'))} flights overdue "
        f"per run at {top} against RIPNA's {fixed(_mean(cells, top, 'ripna', 'overdue_at_end'))}. "
        f"{names[best]} has the highest mean efficiency at {top} aircraft ({fixed(eff[best])} %) "
        f"with {ratio:.1f} times RIPNA's near misses. "
        + (f"{names[next(iter(lowest))]} has the lowest efficiency at every density."
           if len(lowest) == 1 else "No one law has the lowest efficiency at every density.")
        + " VO turns early and far (to the edge of a cone built with R_des = 6 mi and a "
        "two-minute look-ahead); how much of its loss comes from the formation flights along "
        "R_des that model.md describes for crossing pairs was not measured.",
        f"* **Cost.** With RIPNA's law in the compiled core and MVP's and VO's in plain Python, "
        f"MVP costs {cpu['mvp'] / cpu['ripna']:.1f} times RIPNA's CPU per run at {top} "
        f"aircraft ({fixed(cpu['mvp'])} against {fixed(cpu['ripna'])} s) and VO "
        f"{cpu['vo'] / cpu['ripna']:.1f} times ({fixed(cpu['vo'])} s), at the commit under the "
        f"table. Both are asked every τ while they have neighbours (their `sensor` trigger), "
        f"and VO builds every neighbour's intervals each time.",
    ]
    return wrap("\n".join(lines))


def fig4_words(rows: Sequence[Mapping[str, float]], none_near_misses: float) -> str:
    """Write the four regimes of Fig. 4 from its stored cells (fig4.csv's rows)."""
    def at(r_sen: float | None = None, r_des: float | None = None) -> list[Mapping[str, float]]:
        return [r for r in rows if (r_sen is None or r["r_sen"] == r_sen)
                and (r_des is None or r["r_des"] == r_des)]

    def nm(cells: Sequence[Mapping[str, float]]) -> str:
        return spread([c["near_misses"] for c in cells], 0)

    r_sens = sorted({r["r_sen"] for r in rows})
    r_deses = sorted({r["r_des"] for r in rows})
    good = [r for r in rows if r["r_sen"] >= 8 and r["r_des"] >= 6]
    ends = [(d, at(8.0, d)[0], at(r_sens[-1], d)[0]) for d in r_deses if d >= 6]
    sens = "; ".join(f"at R_des = {d:g} mi from {fixed(lo['near_misses'])} to "
                     f"{fixed(hi['near_misses'])} near misses and from "
                     f"{fixed(lo['efficiency_pct'])} to {fixed(hi['efficiency_pct'])} % "
                     f"efficiency" for d, lo, hi in ends)
    return wrap("\n".join([
        f"* R_des = 4 mi, below the 5 mi near-miss bound, protects nothing: {nm(at(r_des=4.0))} "
        f"near misses per run, against {fixed(none_near_misses)} with no avoidance at all "
        f"(Table I).",
        f"* R_des = 5 mi, *equal* to the near-miss bound, has {nm(at(r_des=5.0))} near misses "
        f"per run. Pairs that slide along ZEM = R_des pass a few thousandths of a mile below "
        f"R_des when conflicts are answered on the τ grid (the head-on pair passes inside "
        f"R_des at τ = 0.5 s, the sensitivity section below), so their separation dips below "
        f"5 mi again and again, and every dip is an incident of its own: the metric counts "
        f"maximal intervals ([model.md](model.md#metrics-metricspy)).",
        f"* R_sen = {r_sens[0]:g} mi leaves too little time to turn: {nm(at(r_sen=r_sens[0]))} "
        f"near misses for every R_des.",
        f"* From R_sen = 8 mi and R_des = 6 mi on, near misses are "
        f"{spread([c['near_misses'] for c in good])} per run. From R_sen = 8 to "
        f"{r_sens[-1]:g} mi they go {sens} (20 runs a cell: a change inside the cells' "
        f"intervals is noise). The paper remarks that a larger sensor range *lowers* "
        f"efficiency (a reactive law avoids more neighbours, not better).",
    ]))


def _inside(x: float | None, e: Estimate) -> bool:
    return (x is not None and e.low is not None and e.high is not None
            and e.low <= x <= e.high)


def noise_words(free: Mapping[str, Sequence[RunResult]],
                noisy: Mapping[str, Sequence[tuple[str, Sequence[RunResult]]]],
                names: Mapping[str, str], limits: str) -> str:
    """Write how each law fares under noise.

    ``free`` holds each law's noise-free runs, ``noisy`` each noise level's (label, runs).
    """
    ripna = [c for c in free if c.startswith("ripna")]
    what = {"near_misses": "near misses", "efficiency": "efficiency"}
    out = [f"{names[c]} at {label} ({what[key]})" for c in ripna for label, res in noisy[c]
           for key in what
           if not _inside(estimate_of(res, key).mean, estimate_of(free[c], key))]
    sgta_free = estimate_of(free["sgta"], "near_misses").mean
    means = [m for _, res in noisy["sgta"]
             if (m := estimate_of(res, "near_misses").mean) is not None]
    return wrap(
        f"With {limits}, RIPNA's mean near misses and efficiency "
        + ("stay within the noise-free intervals for both rules" if not out else
           f"stay within the noise-free intervals in all but {len(out)} of "
           f"{2 * len(ripna) * len(noisy[ripna[0]])} cells: " + "; ".join(out))
        + f". SGTA's near misses are {fixed(sgta_free)} per run without noise and "
        f"{spread(means, 2)} with it.")


def sensitivity_words(cells: Mapping[str, Sequence[RunResult]]) -> str:
    """Write the capture, ε and t_ideal bullets from the sensitivity cells, keyed by label."""
    base_label = next(k for k in cells if k.startswith("defaults"))
    base = cells[base_label]
    eff = estimate_of(base, "efficiency", 100.0)

    def shift(label: str) -> float:
        return (estimate_of(cells[label], "efficiency", 100.0).mean or 0.0) - (eff.mean or 0.0)

    captures = [k for k in cells if k.startswith("capture")]
    inside = all(_inside(estimate_of(cells[k], "efficiency", 100.0).mean, eff) for k in captures)
    eps = [k for k in cells if k.startswith("epsilon")]
    eps_same = all(_inside(estimate_of(cells[k], key).mean, estimate_of(base, key))
                   for k in eps for key in ("near_misses", "efficiency"))
    centre = next(k for k in cells if "centre" in k)
    median = estimate_of(cells[centre], "efficiency_median", 100.0).mean
    return wrap("\n".join([
        "* **capture radius** "
        + " / ".join(k.split()[1] for k in captures) + " mi moves the mean efficiency by "
        + " / ".join(f"{shift(k):+.1f}" for k in captures) + " points, "
        + ("both inside the defaults' interval" if inside else "not all inside the "
           "defaults' interval")
        + ": a larger capture circle ends the loiter around a destination earlier.",
        f"* **ε** ({', '.join(k.split()[1] for k in eps)} rad) "
        + ("moves neither near misses nor efficiency outside the defaults' intervals"
           if eps_same else "moves a mean outside the defaults' intervals")
        + ": with ε = 0 the exact engine flies the pure Dubins CS path and switches at the "
        "exact tangent point, with no chattering. The handover matters only for a "
        "time-stepped simulation.",
        f"* **t_ideal to the destination's centre** (the literal formula) instead of to the "
        f"capture circle lifts the mean efficiency by {shift(centre):.1f} points and puts "
        f"the median at {fixed(median)} %, which is why it is not the default "
        f"([model.md](model.md)).",
    ]))


def engines_words(doc: Mapping[str, Any]) -> str:
    """Write what the stored engine comparison shows (compare_engines.json), in bullets."""
    ns, taus, dts = list(doc["densities"]), list(doc["taus"]), list(doc["dts"])
    top = max(ns)
    summ = {(s["density"], s["engine"], float(s["setting"])): s for s in doc["summary"]}

    def mean(n: int, engine: str, step: float, key: str) -> float:
        return float(summ[(n, engine, float(step))][key]["mean"])

    def agree(tau: float) -> list[float]:
        got = doc["match"][f"{tau:g}"]["interval"]["match"]
        return [dt for dt in dts if all(got[f"{dt:g}"])]

    def steps(values: Sequence[float]) -> str:
        return ", ".join(f"{v:g}" for v in values) + " s" if values else "no dt"

    coarse = max(taus)
    fails = [dt for dt in dts if not doc["match"][f"{coarse:g}"]["interval"]["match"][
        f"{dt:g}"][ns.index(top)]]
    failing = "; ".join(
        f"against dt = {dt:g} s it has {fixed(mean(top, 'event', coarse, 'near_misses'))} "
        f"near misses per run against {fixed(mean(top, 'stepped', dt, 'near_misses'))} and "
        f"a mean efficiency of {mean(top, 'event', coarse, 'efficiency'):.4f} against "
        f"{mean(top, 'stepped', dt, 'efficiency'):.4f}" for dt in fails)
    runs = [r for r in doc["runs"] if r["engine"] == "stepped"]
    losses = [f"dt = {dt:g} s at N = {n}: {sum(r['missed'] for r in cell)} missed, "
              f"{sum(r['split'] for r in cell)} split and {sum(r['merged'] for r in cell)} "
              f"merged of {sum(r['exact'] for r in cell)}"
              for dt in dts for n in ns
              if (cell := [r for r in runs if r["density"] == n and float(r["setting"]) == dt])
              and any(r["missed"] or r["split"] or r["merged"] for r in cell)]
    sampling = ("none is missed, split or merged at any step" if not losses else
                "none is missed, split or merged except at " + "; ".join(losses))
    need = []
    for kind, what in (("interval", "the interval match"),
                       ("paired", "the paired match (the per-seed difference's interval "
                                  "holds 0)")):
        m = doc["match"][f"{min(taus):g}"][kind]
        if m["dt_needed"] is not None and m["cost_ratio"]:
            need.append(f"for {what} against τ = {min(taus):g} s the stepped engine needs "
                        f"dt = {m['dt_needed']:g} s and costs " + " and ".join(
                            f"{r:.2f} (N = {d})" for d, r in m["cost_ratio"].items())
                        + " times the event engine")
    equal = [t for t in taus if t in dts]
    cost = "; ".join(
        f"N = {n}, {t:g} s: {fixed(mean(n, 'event', t, 'cpu_s'))} against "
        f"{fixed(mean(n, 'stepped', t, 'cpu_s'))} CPU s per run "
        f"({mean(n, 'stepped', t, 'cpu_s') / mean(n, 'event', t, 'cpu_s'):.1f} times less)"
        for n in ns for t in equal)
    return wrap("\n".join([
        "* **Agreement within the intervals** (each mean inside the other's 95 % interval, "
        "every metric, at every density): " + "; ".join(
            f"the event engine at τ = {t:g} s agrees with the stepped engine at "
            f"{steps(agree(t))}" for t in taus) + ".",
        f"* **τ is the law's sampling period, in both engines.** At N = {top} the event "
        f"engine at τ = {coarse:g} s fails against {steps(fails)}"
        + (f": {failing}" if fails else "")
        + ". RIPNA sampled every 0.5 s is a slightly different controller from RIPNA "
        "sampled every 0.05 s; the exact engine removes the error of finding events, not "
        "that of sampling the law.",
        f"* **Sampling the metrics.** Of the exact incidents of the stepped engine's own "
        f"trajectories, its sampled incidents: {sampling}.",
        f"* **Cost at equal τ = dt**: {cost}. The stepped engine is plain Python and the "
        f"event engine's core is compiled, so this compares the two as they ship"
        + ("; " + "; ".join(need) if need else "") + ". What the "
        "exact engine buys besides speed: every near miss found at its exact time, with "
        "exact start, end and least separation.",
    ]))


def _iv(e: Mapping[str, Any], digits: int = 2) -> str:
    if e.get("low") is None or e.get("high") is None:
        return f"{e['mean']:.{digits}f}"
    return f"{e['mean']:.{digits}f} [{e['low']:.{digits}f}, {e['high']:.{digits}f}]"


def paired_words(three: Mapping[str, Any], vs: Mapping[str, Any],
                 commands: Mapping[str, Sequence[str]]) -> str:
    """Write docs/model.md's two examples from the command line's stored --json documents.

    ``three``: a three-run sample, whose plain t interval shows the range problem; ``vs``:
    a paired comparison of two laws.
    """
    runs = three["runs"]
    plain = {k: estimate([r[k] for r in runs], "t") for k in ("near_misses", "efficiency")}
    nm, eff = plain["near_misses"], plain["efficiency"]
    own, other, diff = vs["summary"], vs["vs"]["summary"], vs["paired"]
    law, peer = vs["params"].get("law", "ripna").upper(), vs["vs"]["law"].upper()
    return wrap("\n".join([
        f"* **The plain t interval leaves the range.** `python -m ripna_events.run "
        f"{' '.join(commands['three'])}` gives near misses [{fixed(nm.low)}, "
        f"{fixed(nm.high)}] and efficiencies up to {eff.high:.3f} with it (the interval its "
        f"table prints instead is {_iv(three['summary']['near_misses'])} near misses).",
        f"* **A paired comparison.** `python -m ripna_events.run "
        f"{' '.join(commands['vs'])} --json` gives near misses "
        f"{_iv(own['near_misses'])} for {law} and {_iv(other['near_misses'])} for {peer}, "
        f"and the paired difference {_iv(diff['near_misses'])}; CPU seconds per run "
        f"{_iv(own['cpu_s'], 3)} and {_iv(other['cpu_s'], 3)}, difference "
        f"{_iv(diff['cpu_s'], 3)} (timings on a shared machine).",
    ]))
