"""Soak test of the certified crossings: many random segment pairs against two oracles.

Each pair (two segments, a radius, an interval) is solved by
``ripna_events.geometry.approach.crossings`` and checked against

* dense time-synchronous sampling of the separation (the oracle of
  tests/test_crossings.py, reused from there): every sign change of separation - radius
  between samples must have a crossing of the right kind in its cell, and ENTRY/EXIT
  must alternate from the side the pair starts on; every ENTRY/EXIT must lie on the
  threshold (within 1e-8 mi) and a TOUCH next to it (1e-6 mi), judged in extended
  precision because the very wide arcs below are beyond what doubles resolve;
* shapely: the relative path r(t) = p_b - p_a as a polyline, cut at the reported
  crossings. A piece the crossings say lies outside the radius must keep its shapely
  distance to the origin at least radius - tol, a piece inside must keep its Hausdorff
  distance to the origin at most radius + tol (tol: the chords' sagitta, rounding and
  the 1e-6 mi a TOUCH may be off). This catches dips shorter than a sample cell.

A pair fails as *missed* when an oracle finds a crossing the solver did not report, and
as *false* when a reported crossing is off the threshold or out of order. A crossing off
the threshold by more than 1e-8 mi but less than the rounding of a double position
(1e-15 of the coordinates' size: 1e-7 mi on a 1e8-mile arc) is not false, since no
solver in doubles can do better; such pairs are counted in the "rounding" column. The pairs mix
the simulator's segments (the test strategy's lines, arcs and wide arcs) with hard
cases: exact tangential grazes, grazes missed or hit by 1e-12..1e-4 mi, osculating arcs
(one point, one velocity), near-parallel lines one radius apart and very wide arcs
(turn rates 1e-9..1e-5 rad/s, radii up to 1e8 mi).

Usage (the test extra provides the oracles)::

    python benchmarks/soak_crossings.py                 # 100,000 pairs
    python benchmarks/soak_crossings.py --pairs 2000 --seed 7

It prints the count per family, misses, false crossings, the worst threshold error and
the CPU time of the solver. Exit code 1 when anything was missed or false.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import shapely

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:  # the oracles live with the tests
    sys.path.insert(0, str(ROOT))

from ripna_events.geometry import (  # noqa: E402
    TOUCH,
    Arc,
    Crossing,
    Line,
    Segment,
    crossings,
    segment_from_state,
)
from tests.common import MPH, OMEGA_MAX, sample_positions, sample_separation  # noqa: E402
from tests.test_crossings import (  # noqa: E402
    GENUINE,
    RADII,
    _curvature,
    _random_encounter,
    _rounding,
    check_kinds_alternate,
    check_no_crossing_missed,
    tangent_pair,
)

Pair = tuple[Segment, Segment, float, float, float]  # a, b, radius, t_lo, t_hi
TOUCH_GAP = 1e-6  # mi: how far from the radius a TOUCH may be (as check_genuine allows)


# ---------------------------------------------------------------------------------------
# the pair families
# ---------------------------------------------------------------------------------------

def _state_segment(rng: np.random.Generator, t0: float, u: float) -> Segment:
    x, y = (float(c) for c in rng.uniform(-15.0, 15.0, 2))
    psi = float(rng.uniform(-math.pi, math.pi))
    v = float(rng.uniform(300.0, 700.0)) * MPH
    return segment_from_state(t0, x, y, psi, v, u)


def _turn(rng: np.random.Generator) -> float:
    return float(rng.choice([1.0, -1.0]) * rng.uniform(0.05, 1.0) * OMEGA_MAX)


def _around(rng: np.random.Generator, tc: float) -> tuple[float, float]:
    return tc - float(rng.uniform(0.0, 30.0)), tc + float(rng.uniform(0.01, 30.0))


def random_pair(rng: np.random.Generator) -> Pair:
    """Draw the slow test's random line/arc/wide-arc encounter."""
    pair: Pair = _random_encounter(rng)  # the tests are not type-checked
    return pair


def _tangency(rng: np.random.Generator) -> tuple[Segment, Segment, float, float]:
    """Draw (a, b, radius, tc) with an exact double root of the separation at tc."""
    while True:
        kind = rng.choice(["line", "arc"])
        a = _state_segment(rng, float(rng.uniform(-30.0, 30.0)),
                           0.0 if kind == "line" else _turn(rng))
        tc = float(rng.uniform(5.0, 55.0))
        psi_b = float(rng.uniform(-math.pi, math.pi))
        v_b = float(rng.uniform(300.0, 700.0)) * MPH
        u_b = float(rng.choice([0.0, _turn(rng)]))
        ka = a.kinematics(tc)
        if math.hypot(v_b * math.cos(psi_b) - ka.vx, v_b * math.sin(psi_b) - ka.vy) <= 0.02:
            continue
        radius = float(rng.choice(RADII))
        a, b, radius, tc, _ = tangent_pair(a, radius, tc, psi_b, v_b, u_b,
                                           float(rng.choice([1.0, -1.0])))
        if abs(_curvature(a, b, tc)) > 1e-3:
            return a, b, radius, tc


def graze(rng: np.random.Generator) -> Pair:
    """Draw an exact tangential graze of the radius."""
    a, b, radius, tc = _tangency(rng)
    return (a, b, radius, *_around(rng, tc))


def near_graze(rng: np.random.Generator) -> Pair:
    """Draw a graze whose radius is off by 1e-12..1e-4 mi: a shallow crossing or a near miss."""
    a, b, radius, tc = _tangency(rng)
    shift = float(rng.choice([1.0, -1.0]) * 10.0 ** rng.uniform(-12.0, -4.0))
    return (a, b, radius + shift, *_around(rng, tc))


def osculating(rng: np.random.Generator) -> Pair:
    """Draw a contact of higher order, or a crossing just either side of one.

    Two arcs (or an arc and a line) through one point with one velocity at tc, or one
    radius (or a hair more or less) apart along the normal with one velocity.
    """
    tc = float(rng.uniform(5.0, 55.0))
    x, y = (float(c) for c in rng.uniform(-15.0, 15.0, 2))
    psi = float(rng.uniform(-math.pi, math.pi))
    v = float(rng.uniform(300.0, 700.0)) * MPH
    u_a = _turn(rng)
    u_b = float(rng.choice([0.0, u_a * rng.uniform(0.2, 0.9), -u_a * rng.uniform(0.2, 1.0)]))
    radius = float(rng.choice(RADII))
    near = radius * (1.0 + float(rng.choice([1.0, -1.0]) * 10.0 ** rng.uniform(-9.0, -3.0)))
    offset = float(rng.choice([0.0, radius, near]))
    nx, ny = -math.sin(psi), math.cos(psi)
    a = segment_from_state(tc, x, y, psi, v, u_a)
    b = segment_from_state(tc, x + offset * nx, y + offset * ny, psi, v, u_b)
    return (a, b, radius, *_around(rng, tc))


def near_parallel(rng: np.random.Generator) -> Pair:
    """Two lines a hair from parallel, about one radius apart, at nearly one speed."""
    t0 = float(rng.uniform(-30.0, 30.0))
    x, y = (float(c) for c in rng.uniform(-15.0, 15.0, 2))
    psi = float(rng.uniform(-math.pi, math.pi))
    v = float(rng.uniform(300.0, 700.0)) * MPH
    radius = float(rng.choice(RADII))
    gap = radius * (1.0 + float(rng.choice([0.0, 1.0, -1.0]) * 10.0 ** rng.uniform(-9, -3)))
    tilt = float(rng.choice([1.0, -1.0]) * 10.0 ** rng.uniform(-10.0, -3.0))
    dv = 1.0 + float(rng.choice([0.0, 1.0, -1.0]) * 10.0 ** rng.uniform(-9.0, -2.0))
    if gap < radius and rng.uniform() < 0.5:  # start near where the along-track gap crosses
        along = float(rng.uniform(-2.0, 2.0)) * math.sqrt(radius * radius - gap * gap)
    else:
        along = float(rng.choice([1.0, -1.0]) * 10.0 ** rng.uniform(-9.0, 0.0))
    a = Line(t0, x, y, psi, v)
    b = Line(t0, x - gap * math.sin(psi) + along * math.cos(psi),
             y + gap * math.cos(psi) + along * math.sin(psi), psi + tilt, v * dv)
    lo = float(rng.uniform(-10.0, 10.0))
    return a, b, radius, lo, lo + float(rng.uniform(0.01, 60.0))


def wide_arcs(rng: np.random.Generator) -> Pair:
    """Very wide arcs (1e-9..1e-5 rad/s) against lines, arcs and each other."""
    def seg() -> Segment:
        kind = rng.choice(["wide", "wide", "line", "arc"])
        u = {"wide": float(rng.choice([1.0, -1.0]) * 10.0 ** rng.uniform(-9.0, -5.0)),
             "line": 0.0, "arc": _turn(rng)}[str(kind)]
        return _state_segment(rng, float(rng.uniform(-30.0, 30.0)), u)

    lo = float(rng.uniform(-10.0, 10.0))
    return seg(), seg(), float(rng.choice(RADII)), lo, lo + float(rng.uniform(0.01, 60.0))


FAMILIES: dict[str, tuple[float, Callable[[np.random.Generator], Pair]]] = {
    "random": (0.40, random_pair),
    "graze": (0.15, graze),
    "near graze": (0.15, near_graze),
    "osculating": (0.10, osculating),
    "near-parallel": (0.10, near_parallel),
    "wide arcs": (0.10, wide_arcs),
}


# ---------------------------------------------------------------------------------------
# the oracles
# ---------------------------------------------------------------------------------------

def _accel(s: Segment) -> float:
    return s.accel if isinstance(s, Arc) else 0.0


def _position_ld(seg: Segment, t: float) -> tuple[np.longdouble, np.longdouble]:
    ld = np.longdouble
    if isinstance(seg, Arc):
        th = ld(seg.phase0) + ld(seg.sense) * ld(seg.v) / ld(seg.r) * (ld(t) - ld(seg.t0))
        return ld(seg.cx) + ld(seg.r) * np.cos(th), ld(seg.cy) + ld(seg.r) * np.sin(th)
    d = ld(seg.v) * (ld(t) - ld(seg.t0))
    return ld(seg.x0) + d * np.cos(ld(seg.psi)), ld(seg.y0) + d * np.sin(ld(seg.psi))


def threshold_gap(sa: Segment, sb: Segment, radius: float, t: float) -> float:
    """|separation - radius| (mi) at t, in extended precision.

    A double-precision position on an arc of radius 1e8 mi is only good to about 1e-8
    mi (centre plus radius times a cosine), as large as the threshold tolerance itself;
    long double (64-bit mantissa on x86) keeps it near 1e-11 mi, so a reported crossing
    is judged on the segments' exact meaning, not on the oracle's rounding.
    """
    ax, ay = _position_ld(sa, t)
    bx, by = _position_ld(sb, t)
    return float(abs(np.hypot(bx - ax, by - ay) - np.longdouble(radius)))


def shapely_misses(sa: Segment, sb: Segment, radius: float, lo: float, hi: float,
                   cs: Sequence[Crossing], n: int) -> int:
    """Pieces of the relative path on the wrong side of the radius, by shapely."""
    flips = [c.t for c in cs if c.kind != TOUCH]
    d_lo = float(sample_separation(sa, sb, np.array([lo]))[0])
    inside = d_lo <= radius
    edges = [lo, *flips, hi]
    step = (hi - lo) / (n - 1)
    sag = (_accel(sa) + _accel(sb)) * step * step / 8.0  # a chord's distance from the arc
    tol = sag + TOUCH_GAP + _rounding(sa, sb)
    origin = shapely.Point(0.0, 0.0)
    bad = 0
    for k in range(len(edges) - 1):
        t0, t1 = edges[k], edges[k + 1]
        pad = 1e-6 if k > 0 else 0.0  # keep clear of the crossing itself
        pad1 = 1e-6 if k < len(edges) - 2 else 0.0
        t0, t1 = t0 + pad, t1 - pad1
        if t1 - t0 > 1e-9:
            m = max(2, math.ceil((t1 - t0) / step) + 1)
            ts = np.linspace(t0, t1, m)
            ax, ay = sample_positions(sa, ts)
            bx, by = sample_positions(sb, ts)
            path = shapely.LineString(np.column_stack((bx - ax, by - ay)))
            if inside and shapely.hausdorff_distance(origin, path) > radius + tol:
                bad += 1
            if not inside and shapely.distance(origin, path) < radius - tol:
                bad += 1
        inside = not inside
    return bad


@dataclass
class Tally:
    """Counts and worst cases of one family."""

    pairs: int = 0
    with_crossings: int = 0
    missed: int = 0
    false: int = 0
    imprecise: int = 0  # an ENTRY/EXIT off by more than 1e-8 mi, within double rounding
    worst_gap: float = 0.0  # mi, |separation - radius| at a reported ENTRY/EXIT
    worst_touch: float = 0.0  # mi, the same at a reported TOUCH
    cpu_s: float = 0.0  # solver CPU time
    failures: list[str] = field(default_factory=list)


def soak_one(pair: Pair, tally: Tally, samples: int) -> None:
    """Solve one pair, check it against both oracles and add it to ``tally``."""
    sa, sb, radius, lo, hi = pair
    t0 = time.process_time()
    cs = crossings(sa, sb, radius, lo, hi)
    tally.cpu_s += time.process_time() - t0
    tally.pairs += 1
    tally.with_crossings += bool(cs)
    missed = false = imprecise = False
    # a solver working in doubles cannot place a crossing better than the rounding of a
    # double position (about 1e-15 of |centre| + radius: 1e-7 mi on a 1e8-mile arc)
    allowed = GENUINE + _rounding(sa, sb)
    for c in cs:  # every ENTRY/EXIT on the threshold, every TOUCH next to it
        g = threshold_gap(sa, sb, radius, c.t)
        if c.kind == TOUCH:
            tally.worst_touch = max(tally.worst_touch, g)
            false |= g > TOUCH_GAP
        else:
            tally.worst_gap = max(tally.worst_gap, g)
            imprecise |= GENUINE < g <= allowed
            false |= g > allowed
    try:
        check_no_crossing_missed(sa, sb, radius, lo, hi, cs, samples)
    except AssertionError:
        missed = True
    if shapely_misses(sa, sb, radius, lo, hi, cs, max(1001, samples // 5)):
        missed = True
    try:
        check_kinds_alternate(sa, sb, radius, lo, hi, cs)
    except AssertionError:
        false = True
    tally.missed += missed
    tally.false += false
    tally.imprecise += imprecise and not false
    if (missed or false) and len(tally.failures) < 5:
        tally.failures.append(f"{'missed' if missed else 'false'}: {pair!r} -> {cs!r}")


def soak(pairs: int, seed: int, samples: int,
         report: Callable[[str], None] | None = None,
         families: Sequence[str] | None = None) -> dict[str, Tally]:
    """Run ``pairs`` pairs drawn from FAMILIES and return the tally per family.

    The draws are seeded; only ``families`` are drawn from if given.
    """
    rng = np.random.default_rng(seed)
    names = list(families or FAMILIES)
    weights = np.array([FAMILIES[n][0] for n in names])
    picks = rng.choice(len(names), size=pairs, p=weights / weights.sum())
    tallies = {n: Tally() for n in names}
    for k, pick in enumerate(picks):
        name = names[int(pick)]
        soak_one(FAMILIES[name][1](rng), tallies[name], samples)
        if report is not None and (k + 1) % 10_000 == 0:
            report(f"{k + 1}/{pairs} pairs")
    return tallies


def main(argv: Sequence[str] | None = None) -> int:
    """Run the soak that the command line asks for and print its tallies."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=100_000, help="segment pairs (default 100000)")
    ap.add_argument("--seed", type=int, default=20261216, help="seed of the pairs")
    ap.add_argument("--samples", type=int, default=20001,
                    help="dense samples per pair (default 20001, as the tests)")
    ap.add_argument("--family", action="append", choices=list(FAMILIES),
                    help="only this family (may be repeated; default: all, mixed)")
    ns = ap.parse_args(argv)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    tallies = soak(ns.pairs, ns.seed, ns.samples,
                   lambda msg: print(msg, file=sys.stderr, flush=True), ns.family)
    total = Tally()
    print(f"soak of ripna_events.geometry.approach: {ns.pairs} pairs, seed {ns.seed}, "
          f"{ns.samples} samples per pair, radii {', '.join(f'{r:g}' for r in RADII)} mi")
    print(f"{'family':14s} {'pairs':>7s} {'crossing':>9s} {'missed':>7s} {'false':>6s} "
          f"{'rounding':>9s} {'worst gap mi':>13s} {'worst touch':>12s} {'solver CPU s':>13s}")
    for name, t in tallies.items():
        print(f"{name:14s} {t.pairs:7d} {t.with_crossings:9d} {t.missed:7d} {t.false:6d} "
              f"{t.imprecise:9d} {t.worst_gap:13.2e} {t.worst_touch:12.2e} {t.cpu_s:13.2f}")
        total.pairs += t.pairs
        total.with_crossings += t.with_crossings
        total.missed += t.missed
        total.false += t.false
        total.imprecise += t.imprecise
        total.worst_gap = max(total.worst_gap, t.worst_gap)
        total.worst_touch = max(total.worst_touch, t.worst_touch)
        total.cpu_s += t.cpu_s
        total.failures += t.failures
    print(f"{'all':14s} {total.pairs:7d} {total.with_crossings:9d} {total.missed:7d} "
          f"{total.false:6d} {total.imprecise:9d} {total.worst_gap:13.2e} "
          f"{total.worst_touch:12.2e} {total.cpu_s:13.2f}")
    print(f"missed {total.missed}, false {total.false}; worst |separation - radius| at an "
          f"ENTRY/EXIT {total.worst_gap:.2e} mi (allowed {GENUINE:g} plus the rounding of "
          f"a double position; {total.imprecise} pairs needed that rounding), at a TOUCH "
          f"{total.worst_touch:.2e} mi (allowed {TOUCH_GAP:g}); solver CPU "
          f"{total.cpu_s:.2f} s ({total.cpu_s / max(1, total.pairs) * 1e6:.0f} us per pair); "
          f"script CPU {time.process_time() - cpu0:.1f} s, wall "
          f"{time.perf_counter() - wall0:.1f} s")
    for line in total.failures[:10]:
        print(line)
    return 0 if total.missed == 0 and total.false == 0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
