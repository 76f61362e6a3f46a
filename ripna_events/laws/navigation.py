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
from .base import Command, Own

if cython.compiled:  # the same functions, called at C level
    from cython.cimports.libc.math import atan2  # what math.atan2 calls, for finite numbers
    from cython.cimports.ripna_events.geometry.dubins import plan as dubins_plan
    from cython.cimports.ripna_events.geometry.segments import fields, record, wrap_angle
else:
    from math import atan2

    from ..geometry.dubins import plan as dubins_plan
    from ..geometry.segments import fields, record, wrap_angle

__all__ = ["MIN_HOLD", "navigate", "steer"]

MIN_HOLD = 1e-9  # s: a Dubins phase shorter than this is taken as already finished


@cython.ccall  # compiled: called at C level by the laws compiled with it
@cython.locals(x=cython.double, y=cython.double, psi=cython.double, v=cython.double,
               r_min=cython.double, dest_x=cython.double, dest_y=cython.double,
               epsilon=cython.double, straight_tol=cython.double, err=cython.double,
               omega=cython.double, first_arc=cython.double, handover=cython.double)
def navigate(own: Own, dest: Point, params: Params) -> Command:
    """Return the command that flies ``own`` to ``dest`` by the shortest free-heading path.

    >>> from ripna_events.model.params import Params
    >>> c = navigate(Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.0), Point(10.0, 0.0), Params())
    >>> c.u, c.mode
    (0.0, 'straight')
    """
    _ident, _t, x, y, psi, v, r_min = fields(own)  # compiled: read at C level
    dest_x, dest_y = fields(dest)
    epsilon, straight_tol = params.epsilon, params.straight_tol
    err = wrap_angle(atan2(dest_y - y, dest_x - x) - psi)
    if abs(err) <= straight_tol:
        return _command(0.0, math.inf, "straight")
    omega = v / r_min  # own.omega_max, without calling the property
    if abs(err) < epsilon:
        return _tail(err, omega, params)
    # the DubinsPlan's fields at once (compiled: read straight from the tuple)
    kind, sense, first_arc, handover, _length = cython.cast(tuple, dubins_plan(
        x, y, psi, v, r_min, dest_x, dest_y, epsilon, straight_tol))
    if kind == "CC" and first_arc > MIN_HOLD:
        return _command(sense * omega, first_arc, "dubins")
    if kind == "CC":  # D already on C+: the second arc, re-asked after half a turn
        return _command(-sense * omega, math.pi / omega, "dubins")
    if epsilon > 0.0:
        if handover <= MIN_HOLD:
            return _tail(err, omega, params)
        return _command(sense * omega, handover, "dubins")
    if first_arc <= MIN_HOLD:
        return _command(0.0, math.inf, "straight")
    return _command(sense * omega, first_arc, "dubins")


@cython.cfunc  # compiled: a C function of this module (and plain Python otherwise)
def _command(u: float, hold: float, mode: str) -> Command:
    """Return Command(u, hold, mode), skipping its Python-level constructor.

    The tuple is the one ``Command(u, hold, mode)`` builds, with the defaults of the
    other fields; the law's constructor is a Python function, called at every decision.
    """
    return record(Command, (u, hold, mode, False, False, -1))


@cython.ccall  # compiled: called at C level within this module
def _tail(err: float, omega: float, params: Params) -> Command:
    u = max(-omega, min(omega, params.k_gain * err))
    return _command(u, params.tau, "tail")


def steer(own: Own, heading: float, params: Params) -> float:
    """Return the turn rate (rad/s) that turns ``own`` toward ``heading`` (rad).

    The heading error times ``params.k_gain``, saturated at the maximum turn rate (the
    tail's controller).

    >>> from ripna_events.model.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.0)
    >>> round(steer(own, 0.05, Params()), 9), steer(own, -2.0, Params())
    (0.05, -0.1)
    """
    omega = own.omega_max
    return max(-omega, min(omega, params.k_gain * wrap_angle(heading - own.psi)))
