# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""Flying to the destination: Dubins path (Algorithm 1), epsilon handover, proportional tail.

Every law uses this when it has nothing to avoid. The handover follows the paper: once
the heading error |psi_d - psi| is below ``params.epsilon`` the aircraft flies
psi_dot = k (psi_d - psi), saturated at its maximum turn rate. The tail is not a circle,
so it is re-evaluated every ``params.tau`` seconds, each piece an exact arc; when the error
is below ``params.straight_tol`` the aircraft flies straight.
"""

from __future__ import annotations

import math

import cython

from ..geometry.segments import Point
from ..model.params import Params

if cython.compiled:  # the same functions and records, at C level
    from cython.cimports.libc.math import atan2  # what math.atan2 calls, for finite numbers
    from cython.cimports.ripna_events.geometry.dubins import plan as dubins_plan
    from cython.cimports.ripna_events.geometry.segments import wrap_angle
    from cython.cimports.ripna_events.laws.base import Command, Own
else:
    from math import atan2

    from ..geometry.dubins import plan as dubins_plan
    from ..geometry.segments import wrap_angle
    from .base import Command, Own

__all__ = ["MIN_HOLD", "navigate", "steer"]

MIN_HOLD = 1e-9  # s: a Dubins phase shorter than this is taken as already finished


@cython.ccall  # compiled: called at C level by the laws compiled with it
def navigate(own: Own, dest: Point, params: Params) -> Command:
    """Return the command that flies ``own`` to ``dest`` by the shortest free-heading path.

    >>> from ripna_events.laws.base import Own
    >>> from ripna_events.model.params import Params
    >>> c = navigate(Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.0), Point(10.0, 0.0), Params())
    >>> c.u, c.mode
    (0.0, 'straight')
    """
    epsilon, straight_tol = params.epsilon, params.straight_tol
    dest_x, dest_y = dest.x, dest.y
    err = wrap_angle(atan2(dest_y - own.y, dest_x - own.x) - own.psi)
    if abs(err) <= straight_tol:
        return Command(0.0, math.inf, "straight")
    omega = own.v / own.r_min  # own.omega_max
    if abs(err) < epsilon:
        return _tail(err, omega, params)
    plan = dubins_plan(own.x, own.y, own.psi, own.v, own.r_min, dest_x, dest_y, epsilon,
                       straight_tol)
    if plan.kind == "CC" and plan.first_arc > MIN_HOLD:
        return Command(plan.sense * omega, plan.first_arc, "dubins")
    if plan.kind == "CC":  # D already on C+: the second arc, re-asked after half a turn
        return Command(-plan.sense * omega, math.pi / omega, "dubins")
    if epsilon > 0.0:
        if plan.handover <= MIN_HOLD:
            return _tail(err, omega, params)
        return Command(plan.sense * omega, plan.handover, "dubins")
    if plan.first_arc <= MIN_HOLD:
        return Command(0.0, math.inf, "straight")
    return Command(plan.sense * omega, plan.first_arc, "dubins")


@cython.ccall  # compiled: called at C level within this module
def _tail(err: float, omega: float, params: Params) -> Command:
    """Return the tail's command: psi_dot = k err, saturated at the turn rate omega (rad/s)."""
    return Command(max(-omega, min(omega, params.k_gain * err)), params.tau, "tail")


def steer(own: Own, heading: float, params: Params) -> float:
    """Return the turn rate (rad/s) that turns ``own`` toward ``heading`` (rad).

    The heading error times ``params.k_gain``, saturated at the maximum turn rate (the
    tail's controller).

    >>> from ripna_events.laws.base import Own
    >>> from ripna_events.model.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.0)
    >>> round(steer(own, 0.05, Params()), 9), steer(own, -2.0, Params())
    (0.05, -0.1)
    """
    omega = own.omega_max
    return max(-omega, min(omega, params.k_gain * wrap_angle(heading - own.psi)))
