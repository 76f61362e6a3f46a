"""MVP, the Modified Voltage Potential baseline (Hoekstra et al.).

Heading-only, at constant speed. Units: miles, seconds, radians; headings CCW from +x,
u > 0 a left turn.

For each observed neighbour j: r = p_j - p_i and w = v_j - v_i, and by straight-line
extrapolation the time of closest approach t_c = -(r.w)/(w.w) and the neighbour's
position relative to the aircraft there, d = r + w t_c. The zone defended has radius
b = ``rpz`` * ``margin``. The pair is in conflict when 0 < t_c <= ``lookahead``
and |d| < b. Each conflict asks for a velocity change away from the neighbour's position
at the closest approach,

    dv_j = -(s_j / t_c) d / |d|,    s_j = b - |d|                 (inside the zone now)
                                    s_j = b / cos(a_b - a_d) - |d|  (outside it: |r| > b)

with sin a_b = b/|r| and sin a_d = |d|/|r|: the published extra factor 1/cos(a_b - a_d),
without which the new relative track would cut the zone instead of touching it. The
changes of all conflicts are summed, and the aircraft turns toward the heading of
v_i + sum dv_j at the tail's saturated proportional rate (:func:`navigation.steer`),
keeping its speed; the command is held for tau. With no conflict it navigates (the
Dubins path), re-asked every tau while it has neighbours. The options are those of
``params.mvp`` (:class:`MvpOptions`); docs/model.md gives every choice and where this
departs from the original.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, NamedTuple, cast

from ..geometry.segments import Point
from ..geometry.zem import relative_state
from ..model.params import LawOptions, Params, Range
from .base import Command, LawSpec, Observation, Own
from .navigation import navigate, steer

__all__ = [
    "HEAD_ON", "SPEC", "STILL", "MvpOptions", "Resolution", "decide", "resolution",
    "velocity_change", "wanted_heading",
]

HEAD_ON = 1e-3  # relative to b: a closest approach nearer than this counts as head-on
STILL = 1e-9  # relative to V: a wanted velocity shorter than this has no direction


@dataclass(frozen=True, slots=True)
class MvpOptions(LawOptions):
    """MVP's options (``params.mvp``)."""

    rpz: float = 5.0  # mi, protected-zone radius (the near-miss separation)
    margin: float = 1.05  # -, resolution factor: the zone defended is rpz * margin
    lookahead: float = 300.0  # s, a conflict's closest approach must come within this

    RANGES: ClassVar[Mapping[str, Range]] = {
        "rpz": (0.0, 1000.0, False),
        "margin": (1.0, 10.0, True),  # below 1 would defend less than the zone
        "lookahead": (0.0, 1e5, False)}
    UNITS: ClassVar[Mapping[str, str]] = {"rpz": "mi", "lookahead": "s"}
    FLAT_PREFIX = "mvp_"


class Resolution(NamedTuple):
    """The summed velocity change over the conflicts.

    The change (mi/s), how many conflicts there were and the id of the neighbour when
    there was exactly one (-1 otherwise).
    """

    dvx: float
    dvy: float
    conflicts: int
    threat: int


def velocity_change(rx: float, ry: float, wx: float, wy: float,
                    params: Params) -> tuple[float, float] | None:
    """Return MVP's velocity change (mi/s) for one neighbour, or None out of conflict.

    The neighbour is at relative position r (mi) with relative velocity w (mi/s); None
    when the pair is not in conflict.

    >>> from ripna_events.model.params import Params
    >>> dv = velocity_change(20.0, 0.0, -0.2, 0.0, Params())  # head-on, 100 s to go
    >>> dv[0] == 0.0, dv[1] < 0.0  # straight sideways, to the right
    (True, True)
    """
    ww = wx * wx + wy * wy
    if ww <= params.w_floor * params.w_floor:
        return None  # no relative motion: no closest approach ahead
    opts = cast(MvpOptions, params.mvp)
    t_c = -(rx * wx + ry * wy) / ww
    if not 0.0 < t_c <= opts.lookahead:
        return None
    b = opts.rpz * opts.margin
    dx, dy = rx + wx * t_c, ry + wy * t_c
    miss = math.hypot(dx, dy)
    if miss >= b:
        return None
    dist = math.hypot(rx, ry)
    if miss <= HEAD_ON * b:
        # head-on: put the closest point on the left of the line of sight, so that the
        # aircraft turns right (as both aircraft of a head-on pair then do)
        miss = HEAD_ON * b
        dx, dy = -ry / dist * miss, rx / dist * miss
    if dist > b:
        factor = math.cos(math.asin(b / dist) - math.asin(min(1.0, miss / dist)))
        shift = b / factor - miss
    else:
        shift = b - miss
    scale = shift / (t_c * miss)
    return -scale * dx, -scale * dy


def resolution(own: Own, observations: Sequence[Observation], params: Params) -> Resolution:
    """Return the sum of MVP's velocity changes over every neighbour in conflict with ``own``."""
    dvx = dvy = 0.0
    count = 0
    threat = -1
    for o in observations:
        rx, ry, wx, wy = relative_state(own.x, own.y, own.psi, own.v, o.x, o.y, o.psi, o.v)
        dv = velocity_change(rx, ry, wx, wy, params)
        if dv is None:
            continue
        dvx += dv[0]
        dvy += dv[1]
        count += 1
        threat = o.ident
    return Resolution(dvx, dvy, count, threat if count == 1 else -1)


def wanted_heading(own: Own, res: Resolution) -> float:
    """Return the heading (rad) of the velocity v + dv that the resolution asks for."""
    vx = own.v * math.cos(own.psi) + res.dvx
    vy = own.v * math.sin(own.psi) + res.dvy
    if math.hypot(vx, vy) <= STILL * own.v:  # dv cancels v: fly straight away instead
        return math.atan2(res.dvy, res.dvx)
    return math.atan2(vy, vx)


def decide(own: Own, dest: Point, observations: Sequence[Observation],
           params: Params) -> Command:
    """MVP's command for ``own`` given its observations (units: mi, s, rad).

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
    res = resolution(own, observations, params)
    if not res.conflicts:  # neighbours but no conflict: look again every tau
        return Command(nav.u, min(nav.hold, params.tau), nav.mode)
    u = steer(own, wanted_heading(own, res), params)
    return Command(u, params.tau, "avoid", avoiding=True, threat=res.threat)


SPEC = LawSpec("mvp", decide, "sensor", True, options=MvpOptions)
