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

from ..geometry.segments import Point, wrap_angle
from ..params import Params
from .base import Command, Own

if cython.compiled:  # the same function, called at C level
    from cython.cimports.ripna_events.geometry.dubins import plan as dubins_plan
else:
    from ..geometry.dubins import plan as dubins_plan

__all__ = ["MIN_HOLD", "navigate", "steer"]

MIN_HOLD = 1e-9  # s: a Dubins phase shorter than this is taken as already finished


def navigate(own: Own, dest: Point, params: Params) -> Command:
    """Return the command that flies ``own`` to ``dest`` by the shortest free-heading path.

    >>> from ripna_events.params import Params
    >>> c = navigate(Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.0), Point(10.0, 0.0), Params())
    >>> c.u, c.mode
    (0.0, 'straight')
    """
    err = wrap_angle(math.atan2(dest.y - own.y, dest.x - own.x) - own.psi)
    if abs(err) <= params.straight_tol:
        return _command(0.0, math.inf, "straight")
    omega = own.omega_max
    if abs(err) < params.epsilon:
        return _tail(err, omega, params)
    plan = dubins_plan(own.x, own.y, own.psi, own.v, own.r_min, dest.x, dest.y,
                       params.epsilon, params.straight_tol)
    if plan.kind == "CC" and plan.first_arc > MIN_HOLD:
        return _command(plan.sense * omega, plan.first_arc, "dubins")
    if plan.kind == "CC":  # D already on C+: the second arc, re-asked after half a turn
        return _command(-plan.sense * omega, math.pi / omega, "dubins")
    if params.epsilon > 0.0:
        if plan.handover <= MIN_HOLD:
            return _tail(err, omega, params)
        return _command(plan.sense * omega, plan.handover, "dubins")
    if plan.first_arc <= MIN_HOLD:
        return _command(0.0, math.inf, "straight")
    return _command(plan.sense * omega, plan.first_arc, "dubins")


@cython.cfunc  # compiled: a C function of this module (and plain Python otherwise)
def _command(u: float, hold: float, mode: str) -> Command:
    """Return Command(u, hold, mode), skipping its Python-level constructor.

    The tuple is the one ``Command(u, hold, mode)`` builds, with the defaults of the
    other fields; the law's constructor is a Python function, called at every decision.
    """
    return tuple.__new__(Command, (u, hold, mode, False, False, -1))


@cython.ccall  # compiled: called at C level within this module
def _tail(err: float, omega: float, params: Params) -> Command:
    u = max(-omega, min(omega, params.k_gain * err))
    return _command(u, params.tau, "tail")


def steer(own: Own, heading: float, params: Params) -> float:
    """Return the turn rate (rad/s) that turns ``own`` toward ``heading`` (rad).

    The heading error times ``params.k_gain``, saturated at the maximum turn rate (the
    tail's controller).

    >>> from ripna_events.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.0)
    >>> round(steer(own, 0.05, Params()), 9), steer(own, -2.0, Params())
    (0.05, -0.1)
    """
    omega = own.omega_max
    return max(-omega, min(omega, params.k_gain * wrap_angle(heading - own.psi)))
