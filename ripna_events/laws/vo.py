"""VO, velocity-obstacle heading selection at constant speed (optionally reciprocal).

Units: miles, seconds, radians; headings CCW from +x, u > 0 a left turn.

Every observed neighbour j (position p_j, velocity v_j, assumed straight) and R = r_des
forbid the headings theta whose velocity V e(theta), held straight, brings j within R
before the look-ahead T = ``lookahead``. With r = p_j - p_i and the relative velocity
u = V e(theta) - v_j at which the aircraft approaches j, that is: the relative track
r - u t enters the disc |.| < R at a time t_in(u) < T. The set of such u is the collision
cone of apex 0 and half-angle asin(R/|r|) about r, truncated by the disc of centre r/T
and radius R/T; the reachable u lie on the circle of centre -v_j and radius V. Where that
circle meets the cone's two legs and the truncating circle is closed form (a line and a
circle, two circles); between consecutive meeting points a heading is either forbidden
or not throughout, which one point of each arc decides. Already within R, the forbidden
headings are those that close the range (u.r > 0), bounded by the line u.r = 0.

With ``reciprocal`` the aircraft takes half the avoidance, as in reciprocal velocity
obstacles: theta is forbidden when 2 V e(theta) - v_i - v_j lies in j's obstacle (the
circle of centre -(v_i + v_j) and radius 2V).

The preferred heading is the bearing of the destination, where the Dubins law steers.
When it is allowed the aircraft navigates (re-asked every tau while it has neighbours).
Otherwise it turns toward the allowed heading nearest it (ties: the right one) at the
tail's saturated proportional rate, the way round that does not sweep through the
preferred heading, held for tau. When every heading is forbidden it
turns toward the one that puts the first loss of separation latest (docs/model.md).
The options are those of ``params.vo`` (:class:`VoOptions`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, NamedTuple, cast

from ..geometry.segments import Point, wrap_angle
from ..model.params import LawOptions, Params, Range
from .base import Command, LawSpec, Observation, Own
from .navigation import navigate

__all__ = [
    "FALLBACK_HEADINGS", "RADIUS_TOL", "SPEC", "TIE_TOL", "TWO_PI", "Choice", "Interval",
    "VoOptions", "decide", "evaluate", "forbidden_intervals", "obstacles", "time_to_loss",
    "turn_rate",
]

TWO_PI = 2.0 * math.pi
TIE_TOL = 1e-9  # rad: interval ends this close to equally far from the preferred heading tie
RADIUS_TOL = 1e-12  # |r|^2 within this fraction of radius^2 of it: at the radius
FALLBACK_HEADINGS = 72  # headings 5 deg apart from the preferred one, tried when all are blocked

Interval = tuple[float, float]  # headings (rad), from start CCW to end > start; start in [-pi, pi]


@dataclass(frozen=True, slots=True)
class VoOptions(LawOptions):
    """VO's options (``params.vo``)."""

    lookahead: float = 120.0  # s, truncation of the collision cones
    reciprocal: bool = False  # take half the avoidance (reciprocal velocity obstacles)
    keep_right: float = 0.5  # rad: the right way out wins unless the left is this much nearer

    RANGES: ClassVar[Mapping[str, Range]] = {
        "lookahead": (0.0, 1e5, False), "keep_right": (0.0, math.pi, True)}
    UNITS: ClassVar[Mapping[str, str]] = {"lookahead": "s", "keep_right": "rad"}
    FLAT_PREFIX = "vo_"


class Choice(NamedTuple):
    """One VO deliberation.

    The preferred heading (rad), whether it is forbidden (``avoiding``), the heading
    chosen (rad), the neighbour whose obstacle alone forbids the preferred heading (-1:
    several or none), and whether every heading was forbidden.
    """

    preferred: float
    avoiding: bool
    heading: float
    threat: int
    blocked: bool


def time_to_loss(rx: float, ry: float, ux: float, uy: float, radius: float) -> float:
    """Return the first time t >= 0 (s) with |r - u t| <= radius.

    For a neighbour at relative position r (mi) approached at relative velocity u
    (mi/s): 0 when already within ``radius`` and closing, inf when the straight tracks
    never come that close (or, within, open the range).

    >>> time_to_loss(10.0, 0.0, 0.5, 0.0, 6.0), time_to_loss(10.0, 0.0, 0.5, 7.0, 6.0)
    (8.0, inf)
    """
    ru = rx * ux + ry * uy
    if ru <= 0.0:
        return math.inf
    gap = rx * rx + ry * ry - radius * radius
    # a neighbour at the radius up to round-off is at it: its loss time is 0, not the
    # 1e-14 s that rounding may leave (which would rank headings by their round-off)
    if gap <= RADIUS_TOL * radius * radius:
        return 0.0
    disc = ru * ru - (ux * ux + uy * uy) * gap
    if disc <= 0.0:
        return math.inf
    return gap / (ru + math.sqrt(disc))  # the smaller root, free of cancellation


def _line_hits(cx: float, cy: float, rho: float, dx: float, dy: float,
               out: list[float]) -> None:
    """Angles on the circle c + rho e(theta) of its meeting points with the line s d."""
    cd = cx * dx + cy * dy
    disc = cd * cd - (cx * cx + cy * cy - rho * rho)
    if disc < 0.0:
        return
    root = math.sqrt(disc)
    for s in (cd - root, cd + root):
        out.append(math.atan2(s * dy - cy, s * dx - cx))


def _circle_hits(cx: float, cy: float, rho: float, ox: float, oy: float, rad: float,
                 out: list[float]) -> None:
    """Angles on the circle c + rho e(theta) of its meeting points with the circle |. - o| = rad."""
    ex, ey = ox - cx, oy - cy
    dd = math.hypot(ex, ey)
    if dd == 0.0 or dd > rho + rad or dd < abs(rho - rad):
        return
    cos_a = (rho * rho + dd * dd - rad * rad) / (2.0 * rho * dd)
    half = math.acos(max(-1.0, min(1.0, cos_a)))
    base = math.atan2(ey, ex)
    out.append(base - half)
    out.append(base + half)


def forbidden_intervals(rx: float, ry: float, cx: float, cy: float, rho: float,
                        radius: float, horizon: float) -> list[Interval]:
    """Return the angles theta (rad) that bring a neighbour within ``radius`` too soon.

    Those for which the relative velocity u = c + rho e(theta) brings a neighbour at
    relative position r within ``radius`` before ``horizon`` (s), i.e.
    :func:`time_to_loss` < horizon, as disjoint intervals (start, end) taken CCW.

    >>> [tuple(round(a, 4) for a in iv)  # a neighbour 10 mi east, still; speed 1 mi/s
    ...  for iv in forbidden_intervals(10.0, 0.0, 0.0, 0.0, 1.0, 6.0, 100.0)]
    [(-0.6435, 0.6435)]
    """
    rr = rx * rx + ry * ry
    if rr == 0.0:
        return []  # coincident: no direction closes or opens the range
    dist = math.sqrt(rr)
    phi = math.atan2(ry, rx)
    angles: list[float] = []
    if dist > radius:
        alpha = math.asin(radius / dist)  # half-angle of the collision cone
        for leg in (phi - alpha, phi + alpha):
            _line_hits(cx, cy, rho, math.cos(leg), math.sin(leg), angles)
        _circle_hits(cx, cy, rho, rx / horizon, ry / horizon, radius / horizon, angles)
    else:  # already within: the headings that close the range, bounded by u.r = 0
        _line_hits(cx, cy, rho, -ry / dist, rx / dist, angles)

    def forbidden(theta: float) -> bool:
        ux, uy = cx + rho * math.cos(theta), cy + rho * math.sin(theta)
        return time_to_loss(rx, ry, ux, uy, radius) < horizon

    if not angles:
        return [(-math.pi, math.pi)] if forbidden(0.0) else []
    cuts = sorted({wrap_angle(a) for a in angles})
    cuts.append(cuts[0] + TWO_PI)
    arcs: list[Interval] = []
    for a, b in itertools.pairwise(cuts):
        if forbidden(0.5 * (a + b)):
            if arcs and arcs[-1][1] == a:
                arcs[-1] = (arcs[-1][0], b)
            else:
                arcs.append((a, b))
    if len(arcs) > 1 and arcs[-1][1] == arcs[0][0] + TWO_PI:  # joined across the cut
        arcs[0] = (arcs[-1][0] - TWO_PI, arcs[0][1])
        arcs.pop()
    if len(arcs) == 1 and arcs[0][1] - arcs[0][0] >= TWO_PI:
        return [(-math.pi, math.pi)]
    return [(wrap_angle(a), wrap_angle(a) + (b - a)) for a, b in arcs]


def _circle_of(own: Own, o: Observation, reciprocal: bool) -> tuple[float, float, float]:
    """Centre (mi/s) and radius of the circle of relative velocities ``own`` can reach."""
    ox, oy = o.v * math.cos(o.psi), o.v * math.sin(o.psi)
    if reciprocal:
        return -(ox + own.v * math.cos(own.psi)), -(oy + own.v * math.sin(own.psi)), 2.0 * own.v
    return -ox, -oy, own.v


def obstacles(own: Own, observations: Sequence[Observation],
              params: Params) -> list[tuple[int, list[Interval]]]:
    """Every neighbour's forbidden heading intervals (rad), with its id."""
    opts = cast(VoOptions, params.vo)
    out = []
    for o in observations:
        cx, cy, rho = _circle_of(own, o, opts.reciprocal)
        ivs = forbidden_intervals(o.x - own.x, o.y - own.y, cx, cy, rho, params.r_des,
                                  opts.lookahead)
        if ivs:
            out.append((o.ident, ivs))
    return out


def _offsets(ivs: Sequence[Interval], ref: float) -> list[Interval]:
    """Intervals as offsets from ``ref`` (rad) within [-pi, pi], split where they wrap."""
    out = []
    for a, b in ivs:
        if b - a >= TWO_PI:
            return [(-math.pi, math.pi)]
        lo = wrap_angle(a - ref)
        hi = lo + (b - a)
        if hi > math.pi:
            out.append((lo, math.pi))
            out.append((-math.pi, hi - TWO_PI))
        else:
            out.append((lo, hi))
    return out


def _merge(pieces: list[Interval]) -> list[Interval]:
    merged: list[Interval] = []
    for lo, hi in sorted(pieces):
        if merged and lo <= merged[-1][1]:
            merged[-1] = (merged[-1][0], max(merged[-1][1], hi))
        else:
            merged.append((lo, hi))
    return merged


def _loss_time(own: Own, heading: float, observations: Sequence[Observation],
               params: Params) -> float:
    """Return the earliest time to loss of R_des over all neighbours flying ``heading`` (s)."""
    ex, ey = math.cos(heading), math.sin(heading)
    reciprocal = cast(VoOptions, params.vo).reciprocal
    worst = math.inf
    for o in observations:
        cx, cy, rho = _circle_of(own, o, reciprocal)
        worst = min(worst, time_to_loss(o.x - own.x, o.y - own.y, cx + rho * ex, cy + rho * ey,
                                        params.r_des))
    return worst


def _latest_loss(own: Own, preferred: float, found: Sequence[tuple[int, list[Interval]]],
                 observations: Sequence[Observation], params: Params) -> float:
    """Choose a heading when every heading is forbidden.

    The one (rad) whose first loss of separation comes latest, among the ends of every
    obstacle's intervals and FALLBACK_HEADINGS headings evenly spread from the preferred
    one; ties go to the one nearest it, then to the right.
    """
    offsets = [TWO_PI * k / FALLBACK_HEADINGS for k in range(FALLBACK_HEADINGS)]
    offsets += [wrap_angle(end - preferred) for _, ivs in found for iv in ivs for end in iv]
    best_key: tuple[float, float, float] | None = None
    best = preferred
    for off in offsets:
        off = wrap_angle(off)
        key = (-_loss_time(own, preferred + off, observations, params), abs(off), off)
        if best_key is None or key < best_key:
            best_key, best = key, preferred + off
    return best


def evaluate(own: Own, dest: Point, observations: Sequence[Observation],
             params: Params) -> Choice:
    """VO's deliberation laid open (see :class:`Choice`).

    >>> from ripna_events.model.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 500 / 3600, 5 / math.pi)
    >>> head_on = Observation(1, 9.0, 0.0, math.pi, 500 / 3600, 0.0)
    >>> ch = evaluate(own, Point(100.0, 0.0), [head_on], Params())
    >>> ch.avoiding, round(math.degrees(ch.heading), 2)  # ties go right
    (True, -83.62)
    """
    preferred = math.atan2(dest.y - own.y, dest.x - own.x)
    found = obstacles(own, observations, params)
    pieces: list[Interval] = []
    blockers = []
    for ident, ivs in found:
        mine = _offsets(ivs, preferred)
        if any(lo < 0.0 < hi for lo, hi in mine):
            blockers.append(ident)
        pieces += mine
    if not blockers:
        return Choice(preferred, False, preferred, -1, False)
    threat = blockers[0] if len(blockers) == 1 else -1
    merged = _merge(pieces)
    if len(merged) == 1 and merged[0][0] <= -math.pi and merged[0][1] >= math.pi:
        heading = _latest_loss(own, preferred, found, observations, params)
        return Choice(preferred, True, heading, threat, True)
    k, (low, high) = next((k, m) for k, m in enumerate(merged) if m[0] < 0.0 < m[1])
    if low <= -math.pi and k != len(merged) - 1 and merged[-1][1] >= math.pi:
        low = merged[-1][0] - TWO_PI  # the piece goes on across the back
    if high >= math.pi and k != 0 and merged[0][0] <= -math.pi:
        high = merged[0][1] + TWO_PI
    keep_right = cast(VoOptions, params.vo).keep_right
    offset = low if -low <= high + keep_right + TIE_TOL else high  # keep right
    return Choice(preferred, True, wrap_angle(preferred + offset), threat, False)


def decide(own: Own, dest: Point, observations: Sequence[Observation],
           params: Params) -> Command:
    """VO's command for ``own`` given its observations (units: mi, s, rad).

    >>> from ripna_events.model.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 500 / 3600, 5 / math.pi)
    >>> head_on = Observation(1, 9.0, 0.0, math.pi, 500 / 3600, 0.0)
    >>> c = decide(own, Point(100.0, 0.0), [head_on], Params())
    >>> c.u < 0.0, c.hold, c.mode, c.threat  # a right turn, re-asked every tau
    (True, 0.5, 'avoid', 1)
    """
    nav = navigate(own, dest, params)
    if not observations:
        return nav
    ch = evaluate(own, dest, observations, params)
    if not ch.avoiding:  # neighbours but the way is free: look again every tau
        return Command(nav.u, min(nav.hold, params.tau), nav.mode)
    return Command(turn_rate(own, ch, params), params.tau, "avoid", avoiding=True,
                   threat=ch.threat)


def turn_rate(own: Own, ch: Choice, params: Params) -> float:
    """Return the turn rate (rad/s) toward the chosen heading.

    The heading error times k_gain, saturated at the maximum turn rate, the way round
    that does not sweep through the preferred heading (which would cross the forbidden
    headings around it); when every heading is forbidden, the shorter way.
    """
    err = wrap_angle(ch.heading - own.psi)
    if not ch.blocked:
        pref = wrap_angle(ch.preferred - own.psi)
        if err != 0.0 and pref * err > 0.0 and abs(pref) < abs(err):
            err -= math.copysign(TWO_PI, err)
    omega = own.omega_max
    return max(-omega, min(omega, params.k_gain * err))


SPEC = LawSpec("vo", decide, "sensor", True, options=VoOptions)
