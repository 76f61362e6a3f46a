"""Which documented reading of the random-flights test case gives the paper's Table I.

    python -m analysis.paper_gap --workers 2          # the whole study, 20 seeds per cell
    python -m analysis.paper_gap --quick              # a small version, in seconds
    python -m analysis.paper_gap --resume             # complete a study that was stopped

The paper leaves open how near misses are counted, whether a new aircraft may appear next
to another, what the measurement window holds, how arrival and efficiency are defined and
how often the aircraft sense. Each of these is a named *reading*, and a reading is one of
two kinds:

* an **engine reading** changes what is flown, so it is a run parameter
  (:class:`Variant`): the turn rule, ``near_miss_hysteresis``, ``spawn_wait``, the
  capture radius, and sensing at a 1 s step (the stepped engine at dt = 1 s: every
  aircraft then decides from a snapshot of the true states taken every second);
* a **counting reading** is computed from the run's own records (its incidents and
  flights, :func:`readings`), so every run gives all of them at once: near misses as
  maximal intervals, distinct pairs, aircraft involved or runs of samples at a 1 s step;
  spawn-born incidents counted or left out; the window alone or with the ramp-up;
  efficiency as the mean of ratios, the ratio of sums, or with the flights still airborne
  at the end; the ideal time to the capture circle or to the centre.

Every run flies 20 seeds (common random numbers: the same flights for every reading) at
N = 20, 40 and 60 for RIPNA and SGTA, and Fig. 4's R_des = 5 mi row at N = 20 under a
ladder of hysteresis. A reading's score (:func:`score`) is the sum, over the six Table I
cells of its law, of the squared standardized difference between its mean and the
paper's, the standard error holding our own sampling noise and the paper's (its 20-run
means, whose spread is estimated by ours). Each run is one line of ``runs.jsonl`` as it
finishes; ``--resume`` keeps them.
"""

from __future__ import annotations

import argparse
import itertools
import math
import resource
import sys
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ripna_events import Params, RunResult
from ripna_events.app.faults import guarded
from ripna_events.app.report import fixed, interval
from ripna_events.app.runner import run_one, validate_run
from ripna_events.app.store import StoreError
from ripna_events.model.metrics import Estimate, estimate
from ripna_events.model.params import ParameterError

from ._report import (
    JsonLines,
    add_resume_flags,
    ints,
    markdown_table,
    start_or_resume,
    write_csv,
    write_json,
    write_provenance,
)
from .reproduce_paper import PAPER_T1

PROG = "analysis.paper_gap"
DENSITIES = (20, 40, 60)
LAWS = ("ripna", "sgta")
PAPER_RUNS = 20  # the paper's runs per cell
EFF_SD_FLOOR = 0.01  # percentage points: the least per-run spread an efficiency is given
Z95 = 1.959964  # two-sided 95 % normal quantile
CHI2_95 = {1: 3.841, 2: 5.991, 3: 7.815, 4: 9.488, 5: 11.070, 6: 12.592}
"""The 95 % quantile of chi-square by degrees of freedom: a score below it is what
sampling noise alone gives about 19 times in 20 when the reading is the paper's."""

PAPER: dict[str, dict[str, dict[int, float]]] = {
    "ripna": {"nm": {n: v[1] for n, v in PAPER_T1.items()},
              "eff": {n: v[3] for n, v in PAPER_T1.items()}},
    "sgta": {"nm": {n: v[0] for n, v in PAPER_T1.items()},
             "eff": {n: v[2] for n, v in PAPER_T1.items()}},
}
"""Table I of the paper: near misses per run and efficiency in %, by law and N."""

# ---------------------------------------------------------------------------------------
# the readings
# ---------------------------------------------------------------------------------------

COUNTINGS = ("intervals", "pairs", "aircraft", "samples")
SPAWNS = ("all", "not-spawn-born")
WINDOWS = ("window", "with-ramp")
AGGREGATIONS = ("mean", "ratio-of-sums", "with-airborne")
IDEALS = ("capture", "centre")
SAMPLE_STEP = 1.0  # s, the step of the "samples" counting
NM_READINGS = tuple(f"{c}|{s}|{w}" for c in COUNTINGS for s in SPAWNS for w in WINDOWS)
EFF_READINGS = tuple(f"{a}|{i}|{w}" for a in AGGREGATIONS for i in IDEALS for w in WINDOWS)
BASE_NM = "intervals|all|window"
BASE_EFF = "mean|capture|window"

COUNTING_TEXT = {
    "intervals": "maximal intervals below 5 mi (today)",
    "pairs": "distinct pairs with an incident",
    "aircraft": "distinct aircraft in an incident",
    "samples": "runs of 1 s samples below 5 mi",
}


def _counted(incidents: Sequence[Any], lo: float, hi: float, spawn: str) -> list[Any]:
    return [i for i in incidents if i.start < hi and i.end > lo
            and not (spawn == "not-spawn-born" and i.spawn_born)]


def sampled_runs(incidents: Iterable[Any], lo: float, hi: float, spawn: str,
                 step: float = SAMPLE_STEP, closed: bool = False) -> int:
    """Count the near misses a sampler at t = k step would see in [lo, hi].

    A pair's separation is below 5 mi exactly inside its incidents (open intervals; a
    spawn-born one from its start), so the samples below are the grid times inside them.
    A sampled incident is a maximal run of consecutive samples below, counted when one of
    its samples lies in [lo, hi]; one that holds a sample of a spawn-born incident is
    spawn-born. Incidents that no sample falls in are missed, as a sampler misses them.
    ``closed``: every incident is below from its start on (the stepped engine's, which
    begin at a sample).

    >>> from ripna_events.model.metrics import Incident
    >>> a = Incident(0, 1, 0.2, 2.5, 4.0, 1.0, False, False)   # samples 1, 2
    >>> b = Incident(0, 1, 2.7, 4.1, 4.0, 3.0, False, False)   # samples 3, 4: joins a
    >>> c = Incident(0, 1, 6.2, 6.9, 4.9, 6.5, False, False)   # no sample: missed
    >>> sampled_runs([a, b, c], 0.0, 10.0, "all")
    1
    """
    spans: dict[tuple[int, int], list[tuple[int, int, bool]]] = {}
    for inc in incidents:
        from_start = closed or inc.spawn_born
        k_lo = math.ceil(inc.start / step) if from_start else math.floor(inc.start / step) + 1
        k_hi = math.ceil(inc.end / step) - 1
        if k_lo <= k_hi:
            spans.setdefault((inc.a, inc.b), []).append((k_lo, k_hi, inc.spawn_born))
    count = 0
    for runs in spans.values():
        runs.sort()
        merged: list[list[Any]] = []
        for k_lo, k_hi, born in runs:
            if merged and k_lo <= merged[-1][1] + 1:
                merged[-1][1] = max(merged[-1][1], k_hi)
                merged[-1][2] = merged[-1][2] or born
            else:
                merged.append([k_lo, k_hi, born])
        for k_lo, k_hi, born in merged:
            if (k_hi * step >= lo and k_lo * step <= hi
                    and not (spawn == "not-spawn-born" and born)):
                count += 1
    return count


def near_miss_readings(result: RunResult) -> list[int]:
    """Return the run's near-miss count under every reading of :data:`NM_READINGS`."""
    out = []
    for counting, spawn, window in itertools.product(COUNTINGS, SPAWNS, WINDOWS):
        lo = result.window_start if window == "window" else 0.0
        hi = result.window_end
        if counting == "samples":
            out.append(sampled_runs(result.incidents, lo, hi, spawn,
                                    closed=result.engine == "stepped"))
            continue
        counted = _counted(result.incidents, lo, hi, spawn)
        if counting == "intervals":
            out.append(len(counted))
        elif counting == "pairs":
            out.append(len({(i.a, i.b) for i in counted}))
        else:
            out.append(len({i.a for i in counted} | {i.b for i in counted}))
    return out


def efficiency_readings(result: RunResult) -> list[float | None]:
    """Return the run's efficiency (a fraction) under every reading of :data:`EFF_READINGS`.

    ``mean``: the mean of t_ideal / t_actual over the flights that arrived in the window
    (today's); ``ratio-of-sums``: their sum of t_ideal over their sum of t_actual;
    ``with-airborne``: the mean of ratios, with every flight still airborne at the end
    that has flown longer than its ideal time counted at t_ideal / (elapsed time), the
    most it can still score. ``centre`` adds capture / V to every t_ideal (the ideal time
    to the destination itself). None where no flight counts.
    """
    capture = float(result.params["capture"])
    out: list[float | None] = []
    for agg, ideal, window in itertools.product(AGGREGATIONS, IDEALS, WINDOWS):
        lo = result.window_start if window == "window" else 0.0
        hi = result.window_end
        pairs: list[tuple[float, float]] = []  # (t_ideal, t_actual)
        for f in result.flights:
            t_ideal = f.t_ideal + (capture / f.speed if ideal == "centre" else 0.0)
            if f.arrival is not None and lo <= f.arrival <= hi:
                pairs.append((t_ideal, f.arrival - f.spawn_time))
            elif agg == "with-airborne" and f.arrival is None and hi - f.spawn_time > t_ideal:
                pairs.append((t_ideal, hi - f.spawn_time))
        if not pairs:
            out.append(None)
        elif agg == "ratio-of-sums":
            out.append(sum(p for p, _ in pairs) / sum(q for _, q in pairs))
        else:  # np.mean, as model.metrics.summarize takes it: today's value to the bit
            out.append(float(np.mean([p / q for p, q in pairs])))
    return out


# ---------------------------------------------------------------------------------------
# the engine readings
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Variant:
    """One engine reading: what is flown. ``sensing`` "1s" flies the stepped engine at dt = 1 s."""

    law: str = "ripna"
    rule: str = "paper"  # RIPNA's turn rule; "-" for SGTA
    hysteresis: float = 0.0  # mi, near_miss_hysteresis
    spawn_wait: str = "none"
    capture: float = 1.0  # mi
    sensing: str = "exact"  # "exact": the event engine; "1s": the stepped engine, dt = 1 s
    r_des: float = 6.0  # mi
    r_sen: float = 10.0  # mi
    densities: tuple[int, ...] = field(default=DENSITIES)

    @property
    def key(self) -> str:
        """The variant's name in runs.jsonl and the tables."""
        law = f"ripna/{self.rule}" if self.law == "ripna" else self.law
        return (f"{law} h={self.hysteresis:g} wait={self.spawn_wait} cap={self.capture:g} "
                f"sense={self.sensing} rdes={self.r_des:g} rsen={self.r_sen:g}")

    @property
    def engine(self) -> str:
        """The engine it flies on."""
        return "stepped" if self.sensing == "1s" else "event"

    def params(self, density: int, window: float) -> Params:
        """Return the run parameters of this variant at ``density``."""
        over: dict[str, Any] = {
            "density": density, "window": window, "near_miss_hysteresis": self.hysteresis,
            "spawn_wait": self.spawn_wait, "capture": self.capture, "r_des": self.r_des,
            "r_sen": self.r_sen}
        if self.sensing == "1s":
            over["dt"] = 1.0
        if self.law == "ripna":
            over["ripna.rule"] = self.rule
        return Params().updated(over)

    def changes(self) -> dict[str, Any]:
        """Return the fields that differ from the law's baseline, by name."""
        base = baseline(self.law)
        return {k: v for k, v in asdict(self).items()
                if k not in ("law", "densities") and asdict(base)[k] != v}


def baseline(law: str) -> Variant:
    """Today's reading of law ``law``."""
    return Variant(law=law, rule="paper" if law == "ripna" else "-")


ENGINE_FACTORS: dict[str, tuple[Any, ...]] = {
    "rule": ("paper", "gradient"),
    "hysteresis": (0.0, 0.1, 1.0),
    "spawn_wait": ("none", "r_sen", "near_miss"),
    "capture": (1.0, 0.1, 2.0),
    "sensing": ("exact", "1s"),
}
"""Each engine factor's levels, today's first."""

FIG4_R_SEN = (6.0, 8.0, 10.0, 12.0, 15.0)
FIG4_HYSTERESIS = (0.0, 0.01, 0.1, 1.0)


COMBINATIONS = ("all", "ripna", "none")


def design(quick: bool = False, combinations: str = "all") -> list[Variant]:
    """Every variant of the study, in the order it is flown: singles first, then combinations.

    Full: for each law today's reading, then each engine factor alone, then Fig. 4's
    R_des = 5 row (N = 20) under each hysteresis, then the combinations: for RIPNA
    every rule x hysteresis (0, 0.1) x spawn wait x capture, and every rule x spawn wait
    sensing at 1 s; for SGTA every spawn wait x capture, and each spawn wait with a
    hysteresis of 0.1 mi and with sensing at 1 s. ``combinations`` cuts the design:
    "ripna" flies only RIPNA's combinations, "none" none. Quick: a few of the singles and
    one Fig. 4 cell, at N = 20 only.
    """
    if quick:
        d20 = (20,)
        return [replace(baseline("ripna"), densities=d20),
                replace(baseline("ripna"), densities=d20, spawn_wait="r_sen"),
                replace(baseline("ripna"), densities=d20, hysteresis=0.1),
                replace(baseline("sgta"), densities=d20),
                Variant(r_des=5.0, densities=d20),
                Variant(r_des=5.0, hysteresis=0.1, densities=d20)]
    out: list[Variant] = []
    for law in LAWS:
        out.append(baseline(law))
        for name, levels in ENGINE_FACTORS.items():
            if name == "rule" and law != "ripna":
                continue
            out.extend(replace(baseline(law), **{name: level}) for level in levels[1:])
    out.extend(Variant(r_des=5.0, r_sen=rs, hysteresis=h, densities=(20,))
               for rs in FIG4_R_SEN for h in FIG4_HYSTERESIS)
    if combinations == "none":
        return out
    for rule, h, wait, cap in itertools.product(("paper", "gradient"), (0.0, 0.1),
                                                ENGINE_FACTORS["spawn_wait"],
                                                ENGINE_FACTORS["capture"]):
        out.append(Variant(rule=rule, hysteresis=h, spawn_wait=wait, capture=cap))
    for rule, wait in itertools.product(("paper", "gradient"), ENGINE_FACTORS["spawn_wait"]):
        out.append(Variant(rule=rule, spawn_wait=wait, sensing="1s"))
    sgta = baseline("sgta")
    if combinations == "ripna":
        return _unique(out)
    out.extend(replace(sgta, spawn_wait=w, capture=c) for w, c in itertools.product(
        ENGINE_FACTORS["spawn_wait"], ENGINE_FACTORS["capture"]))
    out.extend(replace(sgta, spawn_wait=w, hysteresis=0.1) for w in ENGINE_FACTORS["spawn_wait"])
    out.extend(replace(sgta, spawn_wait=w, sensing="1s") for w in ENGINE_FACTORS["spawn_wait"])
    return _unique(out)


def _unique(variants: Iterable[Variant]) -> list[Variant]:
    """Return ``variants`` without repeats, in their order."""
    seen: set[str] = set()
    unique = []
    for v in variants:
        if v.key not in seen:
            seen.add(v.key)
            unique.append(v)
    return unique


def variant_of(record: Mapping[str, Any]) -> Variant:
    """Return the variant that ``record`` (meta.json's form of one) describes."""
    return Variant(law=str(record["law"]), rule=str(record["rule"]),
                   hysteresis=float(record["hysteresis"]), spawn_wait=str(record["spawn_wait"]),
                   capture=float(record["capture"]), sensing=str(record["sensing"]),
                   r_des=float(record["r_des"]), r_sen=float(record["r_sen"]),
                   densities=tuple(int(n) for n in record["densities"]))


def is_fig4(v: Variant) -> bool:
    """Whether ``v`` is one of Fig. 4's R_des = 5 cells rather than a Table I reading."""
    return v.r_des != 6.0 or v.r_sen != 10.0


# ---------------------------------------------------------------------------------------
# the runs
# ---------------------------------------------------------------------------------------

ROW_KINDS = {"variant": "str", "density": "int", "seed": "int", "nm": "dict", "eff": "dict",
             "settings": "dict"}


def fly(job: tuple[Variant, int, int, float]) -> dict[str, Any]:
    """Fly one run and return its row: the variant, density, seed and every reading."""
    variant, density, seed, window = job
    params = variant.params(density, window)
    res = run_one(params, seed, variant.law, variant.engine, checked=True)
    nm = near_miss_readings(res)
    eff = efficiency_readings(res)
    return {"variant": variant.key, "law": variant.law, "engine": variant.engine,
            "density": density, "seed": seed,
            "params": {k: v for k, v in params.to_dict().items()
                       if k in ("density", "window", "near_miss_hysteresis", "spawn_wait",
                                "capture", "r_des", "r_sen", "dt")}
            | ({"ripna.rule": variant.rule} if variant.law == "ripna" else {}),
            "nm": dict(zip(NM_READINGS, nm, strict=True)),
            "eff": dict(zip(EFF_READINGS, eff, strict=True)),
            "wall_s": res.wall_s, "cpu_s": res.cpu_s}


def jobs_of(variants: Sequence[Variant], seeds: Sequence[int], window: float,
            done: set[tuple[str, int, int]]) -> list[tuple[Variant, int, int, float]]:
    """Every (variant, density, seed) run not yet in ``done``, in design order."""
    return [(v, n, s, window) for v in variants for n in v.densities for s in seeds
            if (v.key, n, s) not in done]


def run_study(variants: Sequence[Variant], seeds: Sequence[int], window: float,
              out: Path, workers: int, resume: bool, overwrite: bool, quiet: bool,
              settings: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Fly every missing run into ``out/runs.jsonl`` and return all its rows."""
    path = out / "runs.jsonl"
    rows = start_or_resume(path, resume, overwrite, ROW_KINDS, {"settings": dict(settings)})
    for v in variants:  # validated once, before any run
        for n in v.densities:
            validate_run(v.params(n, window), v.law, v.engine)
    done = {(r["variant"], r["density"], r["seed"]) for r in rows}
    todo = jobs_of(variants, seeds, window, done)
    if not quiet:
        print(f"{PROG}: {len(done)} runs kept, {len(todo)} to fly", file=sys.stderr)
    t0 = time.perf_counter()
    with JsonLines(path) as sink:
        def keep(row: dict[str, Any]) -> None:
            row = {**row, "settings": dict(settings)}
            sink.append(row)
            rows.append(row)
            if not quiet and len(rows) % 100 == 0:
                print(f"{PROG}: {len(rows)} runs, {time.perf_counter() - t0:.0f} s",
                      file=sys.stderr, flush=True)

        if workers <= 1:
            for job in todo:
                keep(fly(job))
        elif todo:
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futures: list[Future[dict[str, Any]]] = [pool.submit(fly, j) for j in todo]
                for fut in as_completed(futures):
                    keep(fut.result())
    return rows


# ---------------------------------------------------------------------------------------
# the score
# ---------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Cell:
    """One Table I cell of one reading: our per-seed values and how they meet the paper's.

    ``values`` by seed (near misses per run, or efficiency in %); ``z`` the standardized
    difference (ours - paper) / sqrt(s^2/n + s^2/20), s our per-run standard deviation
    standing in for the paper's too; None without a spread.
    """

    values: dict[int, float]
    paper: float
    kind: str  # "nm" or "eff"

    @property
    def est(self) -> Estimate:
        """Our mean and 95 % interval (log-t for counts, logit-t for a fraction)."""
        if self.kind == "nm":
            return estimate(self.values.values(), "log-t")
        return estimate((v / 100.0 for v in self.values.values()), "logit-t").scaled(100.0)

    @property
    def sd(self) -> float | None:
        """Our per-run standard deviation (None below two runs)."""
        xs = list(self.values.values())
        if len(xs) < 2:
            return None
        m = sum(xs) / len(xs)
        return math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1))

    @property
    def mean(self) -> float:
        """Our mean over the seeds."""
        return sum(self.values.values()) / len(self.values)

    def variances(self) -> tuple[float, float] | None:
        """Return the per-run variances (ours, the paper's) of the standard error.

        Both are our sample variance, floored: a count's at its mean (a count of
        incidents is at least as spread as a Poisson count: ours at our mean, the
        paper's at its value), an efficiency's at EFF_SD_FLOOR^2. None below two runs.
        """
        sd = self.sd
        if sd is None:
            return None
        if self.kind == "nm":
            return max(sd * sd, self.mean), max(sd * sd, self.paper)
        floor = max(sd, EFF_SD_FLOOR) ** 2
        return floor, floor

    @property
    def z(self) -> float | None:
        """(ours - paper) over the standard error of the difference of the two means.

        Our mean over n runs and the paper's over 20, each run spread as
        :meth:`variances` says.
        """
        var = self.variances()
        if var is None:
            return None
        se = math.sqrt(var[0] / len(self.values) + var[1] / PAPER_RUNS)
        return (self.mean - self.paper) / se

    @property
    def paper_band(self) -> tuple[float, float] | None:
        """Where 19 in 20 means of 20 runs spread as ours fall, about our mean."""
        var = self.variances()
        if var is None:
            return None
        half = Z95 * math.sqrt(var[0] / PAPER_RUNS)
        return self.mean - half, self.mean + half

    def paired(self, base: Cell) -> Estimate:
        """Return the per-seed change from ``base`` (the baseline reading), with its interval."""
        diffs = [self.values[s] - base.values[s] for s in self.values if s in base.values]
        if self.kind == "nm":
            return estimate(diffs, "t")
        return estimate((d / 100.0 for d in diffs), "atanh-t").scaled(100.0)


class Study:
    """The stored runs of a study, indexed for scoring: (variant, density) -> seed -> row."""

    def __init__(self, rows: Iterable[Mapping[str, Any]]) -> None:
        self.by: dict[tuple[str, int], dict[int, Mapping[str, Any]]] = {}
        for r in rows:
            self.by.setdefault((r["variant"], int(r["density"])), {})[int(r["seed"])] = r

    def cell(self, variant: str, density: int, kind: str, reading: str,
             law: str) -> Cell | None:
        """Return the cell of ``variant`` at ``density`` under ``reading`` (None if not flown)."""
        runs = self.by.get((variant, density))
        if not runs:
            return None
        values: dict[int, float] = {}
        for seed, row in runs.items():
            v = row[kind][reading]
            if v is not None:
                values[seed] = float(v) * (100.0 if kind == "eff" else 1.0)
        if not values:
            return None
        return Cell(values, PAPER[law][kind].get(density, math.nan), kind)

    def variants(self) -> set[str]:
        """Return the variants the study holds."""
        return {v for v, _ in self.by}


@dataclass(frozen=True)
class Reading:
    """A whole reading of Table I for one law: an engine variant and the counting readings."""

    variant: Variant
    nm: str = BASE_NM
    eff: str = BASE_EFF

    @property
    def label(self) -> str:
        """What differs from today's reading, in words."""
        parts = [f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                 for k, v in self.variant.changes().items()]
        for reading, base, names in ((self.nm, BASE_NM, ("counting", "spawns", "window")),
                                     (self.eff, BASE_EFF, ("efficiency", "ideal", "window"))):
            for name, part, was in zip(names, reading.split("|"), base.split("|"),
                                       strict=True):
                if part != was and f"{name}={part}" not in parts:
                    parts.append(f"{name}={part}")
        return ", ".join(parts) or "today's reading"


@dataclass(frozen=True)
class Scored:
    """A reading's six cells and its score (sum of z^2 over the cells that have a z)."""

    reading: Reading
    nm: dict[int, Cell]
    eff: dict[int, Cell]

    @property
    def score(self) -> float:
        """The sum of squared standardized differences over the cells."""
        return sum(c.z ** 2 for c in (*self.nm.values(), *self.eff.values()) if c.z is not None)

    @property
    def cells(self) -> int:
        """How many cells enter the score."""
        return sum(1 for c in (*self.nm.values(), *self.eff.values()) if c.z is not None)

    @property
    def explained(self) -> bool:
        """Whether sampling noise alone could give the paper's six values (score < chi^2 95 %)."""
        return self.cells > 0 and self.score < CHI2_95[self.cells]


def score(study: Study, reading: Reading, densities: Sequence[int] = DENSITIES) -> Scored | None:
    """Score ``reading`` on the stored runs; None when a cell of it is missing."""
    v = reading.variant
    nm, eff = {}, {}
    for n in densities:
        a = study.cell(v.key, n, "nm", reading.nm, v.law)
        b = study.cell(v.key, n, "eff", reading.eff, v.law)
        if a is None or b is None:
            return None
        nm[n], eff[n] = a, b
    return Scored(reading, nm, eff)


def all_readings(variants: Iterable[Variant]) -> Iterator[Reading]:
    """Every whole reading: each variant with each near-miss and efficiency reading.

    The window is one reading for both metrics.
    """
    for v in variants:
        for nm in NM_READINGS:
            window = nm.rsplit("|", 1)[1]
            for eff in EFF_READINGS:
                if eff.rsplit("|", 1)[1] == window:
                    yield Reading(v, nm, eff)


def single_factors(law: str) -> list[tuple[str, str, Reading]]:
    """Today's reading and each factor alone, as (factor, level, reading), for ``law``."""
    base = baseline(law)
    out = [("today", "-", Reading(base))]
    for name, levels in ENGINE_FACTORS.items():
        if name == "rule" and law != "ripna":
            continue
        for level in levels[1:]:
            shown = f"{level:g} mi" if isinstance(level, float) else str(level)
            if name == "sensing":
                shown = "1 s step (stepped engine, dt = 1 s)"
            out.append((name, shown, Reading(replace(base, **{name: level}))))
    for c in COUNTINGS[1:]:
        out.append(("counting", COUNTING_TEXT[c], Reading(base, nm=f"{c}|all|window")))
    out.append(("spawns", "spawn-born left out",
                Reading(base, nm="intervals|not-spawn-born|window")))
    out.append(("window", "with the ramp-up", Reading(base, nm="intervals|all|with-ramp",
                                                      eff="mean|capture|with-ramp")))
    out.append(("efficiency", "ratio of sums", Reading(base, eff="ratio-of-sums|capture|window")))
    out.append(("efficiency", "airborne included",
                Reading(base, eff="with-airborne|capture|window")))
    out.append(("ideal time", "to the centre", Reading(base, eff="mean|centre|window")))
    return out


# ---------------------------------------------------------------------------------------
# tables
# ---------------------------------------------------------------------------------------


def _z(c: Cell) -> str:
    return "-" if c.z is None else f"{c.z:+.1f}"


def _cell(c: Cell) -> str:
    return interval(c.est, fixed)


def _marked(c: Cell) -> str:
    """Our mean [interval], with ``*`` when the paper's value lies inside the interval."""
    est = c.est
    inside = est.low is not None and est.high is not None and est.low <= c.paper <= est.high
    return _cell(c) + (" *" if inside else "")


def factor_table(study: Study, law: str, densities: Sequence[int] = DENSITIES) -> str:
    """Each factor alone against today's reading: means, intervals, paired changes, score."""
    base = score(study, Reading(baseline(law)), densities)
    header = ["factor", "level"]
    for n in densities:
        header += [f"near misses N={n}", "change"]
    for n in densities:
        header += [f"eff. % N={n}", "change"]
    header += ["score"]
    paper = ["paper", "-"]
    for n in densities:
        paper += [fixed(PAPER[law]["nm"][n]), "-"]
    for n in densities:
        paper += [fixed(PAPER[law]["eff"][n]), "-"]
    rows = [[*paper, "-"]]
    for factor, level, reading in single_factors(law):
        s = score(study, reading, densities)
        if s is None or base is None:
            continue
        row = [factor, level]
        for n in densities:
            row += [_marked(s.nm[n]), "-" if factor == "today" else
                    interval(s.nm[n].paired(base.nm[n]), fixed)]
        for n in densities:
            row += [_marked(s.eff[n]), "-" if factor == "today" else
                    interval(s.eff[n].paired(base.eff[n]), fixed)]
        row.append(f"{s.score:.1f}")
        rows.append(row)
    return (markdown_table(header, rows)
            + "\n\n`*`: the paper's value lies inside our 95 % interval.")


def movers_table(study: Study, law: str, densities: Sequence[int] = DENSITIES) -> str:
    """Each factor alone, ordered by how far it moves the score from today's reading."""
    base = score(study, Reading(baseline(law)), densities)
    if base is None:
        return ""
    moved = []
    for factor, level, reading in single_factors(law)[1:]:
        s = score(study, reading, densities)
        if s is not None:
            moved.append((s.score - base.score, factor, level, s))
    moved.sort(key=lambda m: (m[0], m[1], m[2]))
    rows = [["today", "-", f"{base.score:.1f}", "-"]]
    rows += [[factor, level, f"{s.score:.1f}", f"{delta:+.1f}"]
             for delta, factor, level, s in moved]
    return markdown_table(["factor", "level", "score", "change from today"], rows)


def ranked(study: Study, law: str, variants: Iterable[Variant],
           densities: Sequence[int] = DENSITIES) -> list[Scored]:
    """Every whole reading of ``law`` that the study holds, closest to the paper first."""
    table = [s for r in all_readings(v for v in variants if v.law == law and not is_fig4(v))
             if (s := score(study, r, densities)) is not None]
    table.sort(key=lambda s: (s.score, s.reading.label))
    return table


def closest_table(scored: Sequence[Scored], densities: Sequence[int] = DENSITIES,
                  top: int = 10) -> str:
    """Tabulate the ``top`` closest readings: each cell's mean [interval] and z, the score."""
    header = ["rank", "reading"]
    header += [f"near misses N={n} (z)" for n in densities]
    header += [f"eff. % N={n} (z)" for n in densities]
    header += ["score"]
    rows = []
    for k, s in enumerate(scored[:top], 1):
        row = [str(k), s.reading.label]
        row += [f"{_cell(s.nm[n])} ({_z(s.nm[n])})" for n in densities]
        row += [f"{_cell(s.eff[n])} ({_z(s.eff[n])})" for n in densities]
        row.append(f"{s.score:.1f}")
        rows.append(row)
    return markdown_table(header, rows)


def noise_table(best: Scored, law: str, densities: Sequence[int] = DENSITIES) -> str:
    """For one reading: the paper's value, ours, the band a 20-run mean of ours falls in, z."""
    header = ["metric", "N", "paper", "ours", "paper in our interval", "20-run band", "z",
              "noise explains it"]
    rows = []
    for kind, cells in (("near misses", best.nm), ("efficiency %", best.eff)):
        for n in densities:
            c = cells[n]
            band = c.paper_band
            est = c.est
            inside = ("-" if est.low is None or est.high is None
                      else "yes" if est.low <= c.paper <= est.high else "no")
            rows.append([kind, str(n), fixed(c.paper), _cell(c), inside,
                         "-" if band is None else f"[{band[0]:.2f}, {band[1]:.2f}]", _z(c),
                         "-" if c.z is None else ("yes" if abs(c.z) < Z95 else "no")])
    return markdown_table(header, rows)


def fig4_table(study: Study) -> str:
    """Fig. 4's R_des = 5 row (N = 20, RIPNA paper rule) under each hysteresis."""
    header = ["R_sen (mi)"] + [f"near misses, h = {h:g} mi" for h in FIG4_HYSTERESIS]
    header += [f"pairs, h = {FIG4_HYSTERESIS[0]:g}", "efficiency %"]
    rows = []
    for rs in FIG4_R_SEN:
        row = [f"{rs:g}"]
        cells = [study.cell(Variant(r_des=5.0, r_sen=rs, hysteresis=h, densities=(20,)).key,
                            20, "nm", BASE_NM, "ripna") for h in FIG4_HYSTERESIS]
        if all(c is None for c in cells):
            continue
        row += ["-" if c is None else _cell(c) for c in cells]
        v0 = Variant(r_des=5.0, r_sen=rs, densities=(20,)).key
        pairs = study.cell(v0, 20, "nm", "pairs|all|window", "ripna")
        eff = study.cell(v0, 20, "eff", BASE_EFF, "ripna")
        row += ["-" if pairs is None else _cell(pairs), "-" if eff is None else _cell(eff)]
        rows.append(row)
    return markdown_table(header, rows)


def reach_table(scored: Sequence[Scored], law: str, densities: Sequence[int] = DENSITIES) -> str:
    """Per Table I cell: the least and greatest of our means over every reading, and the paper's.

    A paper value outside that range is one that no reading of the study reaches.
    """
    if not scored:
        return ""
    rows = []
    for kind, name in (("nm", "near misses"), ("eff", "efficiency %")):
        for n in densities:
            means = [(s.nm if kind == "nm" else s.eff)[n].mean for s in scored]
            paper = PAPER[law][kind][n]
            lo, hi = min(means), max(means)
            rows.append([name, str(n), fixed(paper), fixed(lo), fixed(hi),
                         "yes" if lo <= paper <= hi else "no"])
    return markdown_table(["metric", "N", "paper", "least of our means", "greatest of our means",
                           "some reading reaches the paper's value"], rows)


def verdict(scored: Sequence[Scored], law: str) -> str:
    """One sentence: the closest reading's score, and whether noise alone could explain it."""
    if not scored:
        return f"{law}: no reading was scored."
    best = scored[0]
    n = best.cells
    explained = [s for s in scored if s.explained]
    name = "RIPNA" if law == "ripna" else "SGTA"
    if not explained:
        return (f"{name}: no reading reproduces the paper's Table I. The closest "
                f"({best.reading.label}) scores {best.score:.1f} over {n} cells, above "
                f"{CHI2_95[n]:.1f}, the score sampling noise alone stays below 19 times in 20.")
    return (f"{name}: {len(explained)} of {len(scored)} readings score below "
            f"{CHI2_95[n]:.1f} over {n} cells (what sampling noise alone stays below 19 "
            f"times in 20), so noise alone could explain the paper's values under them; the "
            f"closest ({best.reading.label}) scores {best.score:.1f}.")


def report(rows: Sequence[Mapping[str, Any]], variants: Sequence[Variant],
           densities: Sequence[int]) -> dict[str, str]:
    """Every table of the study as markdown, by name."""
    study = Study(rows)
    out: dict[str, str] = {}
    for law in LAWS:
        if (baseline(law).key, densities[0]) not in study.by:
            continue
        scored = ranked(study, law, variants, densities)
        out[f"factors-{law}"] = factor_table(study, law, densities)
        out[f"movers-{law}"] = movers_table(study, law, densities)
        out[f"closest-{law}"] = closest_table(scored, densities)
        out[f"verdict-{law}"] = verdict(scored, law)
        if scored:
            out[f"noise-{law}"] = noise_table(scored[0], law, densities)
            out[f"reach-{law}"] = reach_table(scored, law, densities)
    out["fig4"] = fig4_table(study)
    out["cost"] = cost_table(rows)
    return out


def cost_table(rows: Sequence[Mapping[str, Any]]) -> str:
    """Tabulate the runs' count and CPU time (as each run measured its own) by law and engine."""
    groups: dict[tuple[str, str, int], list[float]] = {}
    for r in rows:
        groups.setdefault((str(r["law"]), str(r["engine"]), int(r["density"])),
                          []).append(float(r["cpu_s"]))
    body = [[law, engine, str(n), str(len(cpu)), f"{sum(cpu) / len(cpu):.2f}",
             f"{sum(cpu):.0f}"] for (law, engine, n), cpu in sorted(groups.items())]
    total = sum(sum(c) for c in groups.values())
    body.append(["all", "-", "-", str(sum(len(c) for c in groups.values())), "-",
                 f"{total:.0f}"])
    return markdown_table(["law", "engine", "N", "runs", "CPU s per run", "CPU s in all"], body)


def write_scores(out: Path, rows: Sequence[Mapping[str, Any]], variants: Sequence[Variant],
                 densities: Sequence[int]) -> None:
    """Write scores.csv (every whole reading, each law) and the tables as markdown."""
    study = Study(rows)
    header = ["law", "reading", "variant", "nm_reading", "eff_reading", "score", "cells"]
    for n in densities:
        header += [f"nm_{n}", f"nm_{n}_z"]
    for n in densities:
        header += [f"eff_{n}", f"eff_{n}_z"]
    table = []
    for law in LAWS:
        for s in ranked(study, law, variants, densities):
            row: list[Any] = [law, s.reading.label, s.reading.variant.key, s.reading.nm,
                              s.reading.eff, round(s.score, 4), s.cells]
            for n in densities:
                z = s.nm[n].z
                row += [round(s.nm[n].mean, 4), None if z is None else round(z, 4)]
            for n in densities:
                z = s.eff[n].z
                row += [round(s.eff[n].mean, 4), None if z is None else round(z, 4)]
            table.append(row)
    write_csv(out / "scores.csv", header, table)
    text = report(rows, variants, densities)
    (out / "tables.md").write_text("\n\n".join(f"## {k}\n\n{v}" for k, v in text.items())
                                   + "\n", encoding="utf-8")


# ---------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------


def main(argv: Sequence[str] | None = None) -> int:
    """Run the study (or what is missing of it) and write its tables; returns an exit code."""
    return guarded("paper_gap", lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = argparse.ArgumentParser(prog=f"python -m {PROG}",
                                 description=__doc__.split("\n\n")[1])
    ap.add_argument("--seeds", type=int, default=None,
                    help="runs per cell (default 20; 2 with --quick)")
    ap.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--densities", default=None,
                    help="Table I densities to fly (default 20,40,60; 20 with --quick)")
    ap.add_argument("--window", type=float, default=Params().window,
                    help=f"measurement window, s (default {Params().window:g}, the paper's)")
    ap.add_argument("--quick", action="store_true",
                    help="a few readings at N = 20, 2 seeds: seconds (default: the whole study)")
    ap.add_argument("--combinations", choices=COMBINATIONS, default="all",
                    help="which combinations of the flown factors to fly after the singles: "
                         "all, RIPNA's only, or none (default all)")
    ap.add_argument("--workers", type=int, default=1,
                    help="worker processes (default 1)")
    ap.add_argument("--out-dir", default="results/paper_gap",
                    help="where outputs go (default results/paper_gap)")
    ap.add_argument("--quiet", action="store_true",
                    help="no progress on stderr (default: progress)")
    add_resume_flags(ap)
    ns = ap.parse_args(argv)
    seeds_n = ns.seeds if ns.seeds is not None else (2 if ns.quick else 20)
    try:
        densities = tuple(ints(ns.densities)) if ns.densities else (
            (20,) if ns.quick else DENSITIES)
    except ValueError as exc:
        print(f"paper_gap: --densities: {exc}", file=sys.stderr)
        return 2
    if seeds_n < 1 or ns.seed < 0 or ns.workers < 1 or not densities or any(
            n < 1 for n in densities):
        print("paper_gap: --seeds, --workers and each density must be at least 1 and "
              "--seed at least 0", file=sys.stderr)
        return 2
    if not 0.0 < ns.window <= 1e6:
        print(f"paper_gap: --window must be in (0, 1e6] s, got {ns.window:g}", file=sys.stderr)
        return 2
    variants = [replace(v, densities=tuple(n for n in v.densities if n in densities)
                        if not is_fig4(v) else v.densities)
                for v in design(ns.quick, ns.combinations)]
    variants = [v for v in variants if v.densities]
    seeds = [ns.seed + k for k in range(seeds_n)]
    settings = {"seeds": seeds, "window": ns.window}
    out = Path(ns.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    t0, c0 = time.perf_counter(), _cpu()
    try:
        rows = run_study(variants, seeds, ns.window, out, ns.workers, ns.resume,
                         ns.overwrite, ns.quiet, settings)
    except (StoreError, ParameterError) as exc:
        print(f"paper_gap: {exc}", file=sys.stderr)
        return 2
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    table_densities = tuple(n for n in DENSITIES if n in densities)
    write_scores(out, rows, variants, table_densities)
    write_json(out / "meta.json", {
        "seeds": seeds, "densities": list(table_densities), "window": ns.window,
        "quick": ns.quick, "combinations": ns.combinations,
        "variants": [asdict(v) | {"key": v.key} for v in variants],
        "nm_readings": list(NM_READINGS), "eff_readings": list(EFF_READINGS),
        "defaults": Params().to_dict(), "workers": ns.workers,
        "this_invocation": {"wall_s": wall, "cpu_s": cpu}})
    write_provenance(out, PROG, argv)
    text = report(rows, variants, table_densities)
    for law in LAWS:
        if f"verdict-{law}" in text:
            print(text[f"verdict-{law}"])
    print(f"done: {len(rows)} runs in {out / 'runs.jsonl'}; this invocation {wall:.0f} s wall, "
          f"{cpu:.0f} s CPU (all processes)")
    return 0


def _cpu() -> float:
    """CPU seconds of this process and its finished children."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def stored_report(folder: Path) -> dict[str, str]:
    """Render the study's tables from a stored folder (runs.jsonl and meta.json)."""
    import json

    from ripna_events.app.store import read_rows

    meta = json.loads((folder / "meta.json").read_text(encoding="utf-8"))
    variants = [variant_of(d) for d in meta["variants"]]
    rows = read_rows(folder / "runs.jsonl").rows
    return report(rows, variants, tuple(meta["densities"]))


if __name__ == "__main__":
    sys.exit(main())
