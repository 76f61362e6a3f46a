# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""Shortest path to a point with free terminal heading (Algorithm 1), in closed form.

Units: miles, seconds, radians. The aircraft is at p with heading psi, speed v and
minimum turn radius r. C+ is the radius-r circle tangent to the velocity on the side of
the destination D, C- the other one.

- heading points at D: straight (kind "S");
- D strictly inside C+: turn along C- until D lies on C+, then along C+ to D (kind "CC");
- otherwise: along C+ to the tangent point, then straight (kind "CS").

Switch times come from circle geometry: on C+ (centre c, D at distance rho, polar angle
beta) the heading error to D equals eps at the phase phi with
sin(beta - phi - s (pi/2 + eps)) = -s r cos(eps) / rho (eps = 0: the tangent point), and
on C- (centre c-) D lies on the moving C+ when cos(phi - beta-) = (rho-^2 + 3 r^2) /
(4 r rho-). See docs/model.md.
"""

from __future__ import annotations

import math
from typing import Any

import cython
from cython.cimports.libc.math import acos, asin, atan2, cos, fmod, sin, sqrt

from .segments import TWO_PI

if cython.compiled:
    from cython.cimports.ripna_events.geometry.relative import hypot
    from cython.cimports.ripna_events.geometry.segments import Record, wrap_angle
else:
    from .relative import hypot
    from .segments import Record, wrap_angle

__all__ = ["INSIDE_TOL", "DubinsPlan", "path_length", "plan"]

_HALF_PI = cython.declare(cython.double, math.pi / 2)
_TWO_PI = cython.declare(cython.double, TWO_PI)

INSIDE_TOL = 1e-9  # relative: D counts as strictly inside C+ when rho < r (1 - INSIDE_TOL)


class DubinsPlan(Record):
    """Plan from the current state.

    kind: "S", "CS" or "CC"; sense: +1 left / -1 right for the first arc (0 for "S");
    first_arc: time (s) along the first arc until its switch (CS: tangent point, CC: D on
    C+); handover: time (s) until the heading error first falls to ``eps`` (0 if already
    below it, ``inf`` if never on this path); length: path length to D (mi).

    A record with read-only C fields (``dubins.pxd``; :class:`segments.Record`).
    """

    _fields = ("kind", "sense", "first_arc", "handover", "length")

    kind: str
    sense: int
    first_arc: float
    handover: float
    length: float

    def __init__(self, kind: str, sense: int, first_arc: float, handover: float,
                 length: float) -> None:
        self.kind, self.sense, self.first_arc = kind, sense, first_arc
        self.handover, self.length = handover, length

    def _set(self, values: tuple[Any, ...]) -> None:
        self.kind, self.sense, self.first_arc, self.handover, self.length = values


@cython.cfunc
def _plan(kind: str, sense: cython.long, first_arc: float, handover: float,
          length: float) -> DubinsPlan:
    """Return DubinsPlan(kind, sense, ...), filled at C level when compiled."""
    made: DubinsPlan = DubinsPlan.__new__(DubinsPlan)
    made.kind, made.sense, made.first_arc = kind, sense, first_arc
    made.handover, made.length = handover, length
    return made


@cython.cfunc
def _advance(sense: cython.int, start: float, target: float) -> float:
    """Phase advance in [0, 2 pi) from ``start`` to ``target`` turning with ``sense``."""
    d = fmod(sense * (target - start), _TWO_PI)
    if d < 0.0:
        d += _TWO_PI
    if d > _TWO_PI - 1e-12:
        d = 0.0
    return d


@cython.cfunc
def _phase_for_error(sense: cython.int, cx: float, cy: float, r: float, dx: float, dy: float,
                     eps: float) -> float:
    """Phase on circle (cx, cy, r) turning with ``sense`` where the heading error is eps."""
    rho = hypot(dx - cx, dy - cy)
    beta = atan2(dy - cy, dx - cx)
    ratio = min(1.0, r * cos(eps) / rho) if rho > 0.0 else 1.0
    gamma = -sense * asin(ratio)
    return beta - gamma - sense * (_HALF_PI + eps)


@cython.ccall
def plan(x: float, y: float, psi: float, v: float, r: float, dx: float, dy: float,
         eps: float = 0.0, straight_tol: float = 1e-9) -> DubinsPlan:
    """Dubins path with free terminal heading from (x, y, psi) to (dx, dy).

    ``eps`` is the heading error (rad) of the handover to the proportional tail.

    >>> p = plan(0.0, 0.0, math.pi / 2, 1.0, 1.0, 10.0, 0.0)
    >>> p.kind, p.sense, round(p.length, 6)
    ('CS', -1, 10.626409)
    """
    ex, ey = dx - x, dy - y
    dist = hypot(ex, ey)
    err = wrap_angle(atan2(ey, ex) - psi)
    if abs(err) <= straight_tol or dist == 0.0:
        return _plan("S", 0, 0.0, 0.0, dist)
    s: cython.int = 1 if err > 0.0 else -1
    nx, ny = -s * sin(psi), s * cos(psi)  # unit normal toward the D side
    cpx, cpy = x + r * nx, y + r * ny
    rho_p = hypot(dx - cpx, dy - cpy)
    phase0_p = atan2(y - cpy, x - cpx)
    speed_scale = r / v
    if rho_p >= r * (1.0 - INSIDE_TOL):
        tangent = _advance(s, phase0_p, _phase_for_error(s, cpx, cpy, r, dx, dy, 0.0))
        length = r * tangent + sqrt(max(0.0, rho_p * rho_p - r * r))
        if abs(err) <= eps:
            handover = 0.0
        else:
            hand = _advance(s, phase0_p, _phase_for_error(s, cpx, cpy, r, dx, dy, eps))
            handover = min(hand, tangent) * speed_scale
        return _plan("CS", s, tangent * speed_scale, handover, length)
    # D strictly inside C+: first along C- (sense -s)
    cmx, cmy = x - r * nx, y - r * ny
    rho_m = hypot(dx - cmx, dy - cmy)
    beta_m = atan2(dy - cmy, dx - cmx)
    kappa = min(1.0, (rho_m * rho_m + 3.0 * r * r) / (4.0 * r * rho_m))
    half = acos(kappa)
    phase0_m = atan2(y - cmy, x - cmx)
    first = _advance(-s, phase0_m, beta_m - s * half)
    # the switch point and the second circle (C+ seen from there)
    ph1 = phase0_m - s * first
    p1x, p1y = cmx + r * cos(ph1), cmy + r * sin(ph1)
    c2x, c2y = 2.0 * p1x - cmx, 2.0 * p1y - cmy
    second = _advance(s, atan2(p1y - c2y, p1x - c2x), atan2(dy - c2y, dx - c2x))
    # on C+ through D the heading error is half the arc still to go
    if abs(err) <= eps:
        handover = 0.0
    elif eps > 0.0:
        handover = (first + max(0.0, second - 2.0 * eps)) * speed_scale
    else:
        handover = math.inf
    return _plan("CC", -s, first * speed_scale, handover, r * (first + second))


def path_length(x: float, y: float, psi: float, r: float, dx: float, dy: float) -> float:
    """Length (mi) of the free-terminal-heading Dubins path from (x, y, psi) to (dx, dy).

    >>> round(path_length(0.0, 0.0, 0.0, 1.0, 5.0, 0.0), 12)
    5.0
    """
    return plan(x, y, psi, 1.0, r, dx, dy).length
