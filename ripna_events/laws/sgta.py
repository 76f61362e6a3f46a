"""SGTA, the satisficing baseline: a reconstruction of Archibald et al. (2008), simplified.

The paper gives no formulas; this follows Stirling's satisficing decision theory and is
documented as a reconstruction in docs/sgta.md. Units: miles, seconds, radians. The
options named below are those of ``params.sgta`` (:class:`SgtaOptions`).

Threats: the neighbours in conflict by RIPNA's predicate (straight-line ZEM < r_des with
t_go > 0). With none the aircraft flies its navigation command. Otherwise it weighs these
options: n = ``options`` turn rates evenly spread over [-omega_max, omega_max], each
held for the decision period T = ``period`` and then flown straight, and the
navigation command itself (held for its own hold, at most T, then straight).

- selectability: the progress g(u) = L0 - L(u) along the shortest path, L0 the Dubins
  length to the destination now and L(u) after the period (g = V T for the navigation
  command, which flies that path); p_S = g / sum g;
- rejectability: d_j(u) the predicted closest approach to threat j within the horizon
  H = ``horizon`` (the threat straight, or in the social round on its announced
  turn rate for T, then straight); rho(u) = sum_j max(0, 1 - d_j(u)/r_des)^p with
  p = ``power``; e(u) = f + rho(u) - min rho with the floor f = ``floor``;
  p_R = e / sum e;
- the satisficing set S_q = {u : p_S(u) >= q p_R(u)} (q = ``q``, the index of caution)
  and the choice argmax over S_q of p_S - q p_R; ties go to the navigation command, then
  to the option nearest it, then to the right; an avoiding left turn gives way to the
  best right turn whose score is within ``right_margin`` of it.

Holds: an avoiding option for T; navigation for min(its hold, T) after a deliberation and
for min(its hold, tau) while neighbours are sensed but none is a threat, so that a conflict
onset is seen within tau; with no neighbours (or q = 0) exactly ``navigate``.

The approach prediction replaces each turning piece by ``chords`` chords per period,
so d_j(u) is within v omega T^2 / (8 m^2) per turning path of the exact value.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, NamedTuple, cast

from ..geometry import dubins
from ..geometry.segments import Point
from ..geometry.zem import in_conflict, relative_state
from ..model.params import LawOptions, ParameterError, Params, Range
from .base import Command, LawSpec, Observation, Own
from .navigation import navigate

__all__ = [
    "ORDERS", "SAME_RATE", "SPEC", "TIE_TOL", "Evaluation", "Path", "PredictedApproach",
    "SgtaOptions", "closest_approach", "decide", "evaluate", "option_rates", "predicted_path",
    "threats",
]

TIE_TOL = 1e-12  # scores this close count as tied, so mirror-image encounters stay mirrored
SAME_RATE = 1e-12  # relative: a grid rate this close to the navigation rate is no new option

Path = tuple[list[float], list[float], float, float]  # knot xs, ys (mi); end velocity (mi/s)

ORDERS = ("ident", "all")


@dataclass(frozen=True, slots=True)
class SgtaOptions(LawOptions):
    """SGTA's options (``params.sgta``); docs/sgta.md gives each one's meaning."""

    q: float = 1.0  # index of caution
    options: int = 5  # heading-rate options, evenly spread over [-omega_max, omega_max]
    period: float = 5.0  # s, decision period
    horizon: float = 600.0  # s, look-ahead of the closest-approach prediction
    social: bool = True  # second round with neighbours' announced choices
    power: float = 1.0  # -, exponent of the separation shortfall in rejectability
    chords: int = 2  # chords per decision period in the closest-approach prediction
    floor: float = 0.001  # -, background rejectability added to every option
    order: str = "ident"  # whose announced choices count: "ident" (lower ids) or "all"
    right_margin: float = 0.05  # -, a right turn this close to the best score wins
    conflict_gate: bool = True  # deliberate only about neighbours in RIPNA's conflict

    RANGES: ClassVar[Mapping[str, Range]] = {
        "q": (0.0, 1000.0, True), "options": (3, 101, True),
        "period": (0.0, 600.0, False), "horizon": (0.0, 1e5, False),
        "power": (0.0, 10.0, False), "chords": (1, 100, True),
        "floor": (0.0, 1.0, True), "right_margin": (0.0, 1.0, True)}
    CHOICES: ClassVar[Mapping[str, tuple[str, ...]]] = {"order": ORDERS}
    UNITS: ClassVar[Mapping[str, str]] = {"period": "s", "horizon": "s"}
    FLAT_PREFIX = "sgta_"

    def check(self, law: str) -> None:
        """Require an odd option count and a horizon of at least one period.

        The option count is odd so that flying straight is an option.
        """
        if self.options % 2 == 0:
            raise ParameterError(
                f"{law}.options must be an odd whole number >= 3, got {self.options!r}")
        if self.horizon < self.period:
            raise ParameterError(f"{law}.horizon must not be shorter than {law}.period")


class PredictedApproach(NamedTuple):
    """Predicted closest approach: distance (mi) and its time (s) after the decision.

    Not :class:`ripna_events.geometry.Approach`, the exact closest approach of two
    segments, whose fields come in the order (t, distance).
    """

    distance: float
    t: float


class Evaluation(NamedTuple):
    """One SGTA deliberation laid open.

    Per option (option 0 is the navigation command): turn rate (rad/s), how long the
    turn is held (s), selectability, rejectability and whether it is satisficing; then
    the chosen index, whether any option was rejectable, and the navigation command.
    """

    rates: tuple[float, ...]
    turn_times: tuple[float, ...]
    p_s: tuple[float, ...]
    p_r: tuple[float, ...]
    satisficing: tuple[bool, ...]
    choice: int
    rejectable: bool
    navigation: Command


def option_rates(omega_max: float, n: int) -> tuple[float, ...]:
    """``n`` turn rates (rad/s) evenly spread over [-omega_max, omega_max], rightmost first.

    >>> option_rates(1.0, 5)
    (-1.0, -0.5, 0.0, 0.5, 1.0)
    """
    half = (n - 1) // 2
    return tuple(omega_max * (k - half) / half for k in range(n))


def threats(own: Own, observations: Sequence[Observation],
            params: Params) -> list[Observation]:
    """Return the observed neighbours SGTA deliberates about.

    These are those in conflict by RIPNA's predicate (ZEM < r_des, t_go > 0), or all of
    them when ``conflict_gate`` is off.
    """
    if not cast(SgtaOptions, params.sgta).conflict_gate:
        return list(observations)
    return [o for o in observations
            if in_conflict(*relative_state(own.x, own.y, own.psi, own.v, o.x, o.y, o.psi, o.v),
                           params.r_des, params.w_floor, params.zem_margin)]


def predicted_path(x: float, y: float, psi: float, v: float, u: float, turn: float,
                   dt: float, m: int) -> tuple[Path, float]:
    """Return the knots at t = k dt (k = 0..m) of a turn held for ``turn`` s, then straight.

    The turn is at rate u (rad/s); returns the path (with the velocity after m dt) and
    the heading there.
    """
    xs = [x]
    ys = [y]
    if u == 0.0 or turn <= 0.0:
        cx, cy = v * math.cos(psi), v * math.sin(psi)
        for k in range(1, m + 1):
            xs.append(x + cx * k * dt)
            ys.append(y + cy * k * dt)
        return (xs, ys, cx, cy), psi
    rad = v / u  # signed turn radius
    s0, c0 = math.sin(psi), math.cos(psi)
    end = psi + u * turn
    se, ce = math.sin(end), math.cos(end)
    xe, ye = x + rad * (se - s0), y - rad * (ce - c0)
    for k in range(1, m + 1):
        t = k * dt
        if t <= turn:
            a = psi + u * t
            xs.append(x + rad * (math.sin(a) - s0))
            ys.append(y - rad * (math.cos(a) - c0))
        else:
            xs.append(xe + v * ce * (t - turn))
            ys.append(ye + v * se * (t - turn))
    return (xs, ys, v * ce, v * se), end


def _closest2(rx: float, ry: float, wx: float, wy: float, span: float) -> tuple[float, float]:
    """Least |r + w s|^2 over s in [0, span], and the s where it occurs."""
    ww = wx * wx + wy * wy
    s = 0.0
    if ww > 0.0:
        s = -(rx * wx + ry * wy) / ww
        if s > 0.0:
            if s > span:
                s = span
            rx += wx * s
            ry += wy * s
        else:
            s = 0.0
    return rx * rx + ry * ry, s


def closest_approach(a: Path, b: Path, dt: float, tail: float) -> PredictedApproach:
    """Return the closest approach of two predicted paths with knots ``dt`` s apart.

    The paths are chords between the knots, then straight on the end velocities for
    ``tail`` s.

    >>> a = predicted_path(0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 2)[0]
    >>> b = predicted_path(10.0, 3.0, math.pi, 1.0, 0.0, 0.0, 1.0, 2)[0]
    >>> tuple(round(v, 9) for v in closest_approach(a, b, 1.0, 18.0))
    (3.0, 5.0)
    """
    axs, ays, avx, avy = a
    bxs, bys, bvx, bvy = b
    rx, ry = bxs[0] - axs[0], bys[0] - ays[0]
    best, when = rx * rx + ry * ry, 0.0
    t0 = 0.0
    for k in range(1, len(axs)):
        nx, ny = bxs[k] - axs[k], bys[k] - ays[k]
        d2, s = _closest2(rx, ry, (nx - rx) / dt, (ny - ry) / dt, dt)
        if d2 < best:
            best, when = d2, t0 + s
        rx, ry = nx, ny
        t0 += dt
    d2, s = _closest2(rx, ry, bvx - avx, bvy - avy, tail)
    if d2 < best:
        best, when = d2, t0 + s
    return PredictedApproach(math.sqrt(best), when)


def evaluate(own: Own, dest: Point, observations: Sequence[Observation],
             params: Params) -> Evaluation:
    """Compute selectability, rejectability and the satisficing choice over SGTA's options.

    >>> from ripna_events.model.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 500 / 3600, 5 / math.pi)
    >>> head_on = Observation(1, 9.0, 0.0, math.pi, 500 / 3600, 0.0)
    >>> ev = evaluate(own, Point(100.0, 0.0), [head_on], Params())
    >>> ev.rejectable, ev.rates[ev.choice] < 0.0  # a right turn
    (True, True)
    """
    return _deliberate(own, dest, threats(own, observations, params), params,
                       navigate(own, dest, params))


def _deliberate(own: Own, dest: Point, found: Sequence[Observation], params: Params,
                nav: Command) -> Evaluation:
    opts = cast(SgtaOptions, params.sgta)
    period = opts.period
    m = opts.chords
    dt = period / m
    tail = opts.horizon - period
    omega = own.omega_max
    rates = [nav.u]
    turns = [min(nav.hold, period)]
    for u in option_rates(omega, opts.options):
        if abs(u - nav.u) <= SAME_RATE * omega and nav.hold >= period:
            continue  # the navigation command already is this option
        rates.append(u)
        turns.append(period)
    n = len(rates)

    # selectability: progress along the shortest path to the destination
    base = dubins.path_length(own.x, own.y, own.psi, own.r_min, dest.x, dest.y)
    flown = own.v * period
    paths = []
    progress = [flown]
    for i in range(n):
        path, end = predicted_path(own.x, own.y, own.psi, own.v, rates[i], turns[i], dt, m)
        paths.append(path)
        if i:
            left = dubins.path_length(path[0][m], path[1][m], end, own.r_min, dest.x, dest.y)
            progress.append(max(0.0, min(flown, base - left)))
    total = sum(progress)
    p_s = tuple(g / total for g in progress) if total > 0.0 else (1.0 / n,) * n

    # rejectability: separation shortfall below r_des, the option-independent part removed
    r_des = params.r_des
    power = opts.power
    rho = [0.0] * n
    for o in found:
        social = opts.social and (opts.order == "all" or o.ident < own.ident)
        theirs = predicted_path(o.x, o.y, o.psi, o.v, o.u if social else 0.0, period, dt,
                                m)[0]
        for i in range(n):
            d = closest_approach(paths[i], theirs, dt, tail).distance
            if d < r_des:
                rho[i] += (1.0 - d / r_des) ** power
    low = min(rho)
    rejectable = max(rho) > low
    excess = [opts.floor + r - low for r in rho]
    total = sum(excess)
    p_r = tuple(e / total for e in excess) if total > 0.0 else (1.0 / n,) * n

    # the satisficing set and the most satisficing option in it
    q = opts.q
    score = [p_s[i] - q * p_r[i] for i in range(n)]
    satisficing = tuple(p_s[i] >= q * p_r[i] for i in range(n))
    pool = [i for i in range(n) if satisficing[i]] or list(range(n))

    def preferred(candidates: list[int]) -> int:
        best = max(score[i] for i in candidates)
        return min((i for i in candidates if score[i] >= best - TIE_TOL),
                   key=lambda i: (i != 0, abs(rates[i] - nav.u), rates[i]))

    choice = preferred(pool)
    if choice != 0 and rates[choice] > 0.0:
        # keep right: without a convention two aircraft in a mirror-image encounter both
        # turn away from each other and end up flying side by side
        floor = score[choice] - opts.right_margin - TIE_TOL
        right = [i for i in pool if rates[i] < 0.0 and score[i] >= floor]
        if right:
            choice = preferred(right)
    return Evaluation(tuple(rates), tuple(turns), p_s, p_r, satisficing, choice, rejectable,
                      nav)


def decide(own: Own, dest: Point, observations: Sequence[Observation],
           params: Params) -> Command:
    """SGTA's command for ``own`` given its observations (units: mi, s, rad).

    >>> from ripna_events.model.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 500 / 3600, 5 / math.pi)
    >>> head_on = Observation(1, 9.0, 0.0, math.pi, 500 / 3600, 0.0)
    >>> c = decide(own, Point(100.0, 0.0), [head_on], Params())
    >>> c.u < 0.0, c.hold, c.mode
    (True, 5.0, 'avoid')
    """
    nav = navigate(own, dest, params)
    opts = cast(SgtaOptions, params.sgta)
    if not observations or opts.q == 0.0:
        return nav
    found = threats(own, observations, params)
    if not found:  # neighbours but no threat: watch for a conflict onset every tau
        return Command(nav.u, min(nav.hold, params.tau), nav.mode)
    ev = _deliberate(own, dest, found, params, nav)
    if ev.rejectable and ev.choice != 0:
        return Command(ev.rates[ev.choice], opts.period, "avoid", commit=True,
                       avoiding=True)
    return Command(nav.u, min(nav.hold, opts.period), nav.mode)


SPEC = LawSpec("sgta", decide, "sensor", True, options=SgtaOptions)
