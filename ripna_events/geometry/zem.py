# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""Collision prediction under straight-line extrapolation: time-to-go, ZEM and LOS rate.

Eqs. (2)-(4) of George & Ghose. With r = p_j - p_i (mi) and w = v_j - v_i (mi/s):

    t_go = -(r.w) / (w.w)              (s)       eq. (3)
    ZEM  = |r + w t_go|                (mi)      eq. (2) at t_go
    LOS rate = (r x w) / |r|^2         (rad/s)   eq. (4), r x w = r_x w_y - r_y w_x

Degenerate cases: w = 0 (equal velocities) gives t_go = 0, ZEM = |r| and is never a
conflict; r = 0 (coincident aircraft) gives a LOS rate of 0.

The conflict predicate (ZEM < r_des with t_go > 0, :func:`in_conflict`) and the relative
state a law computes from two poses (:func:`relative_state`) live here too, in closed
form. The laws import this module, so it must never import root isolation (``roots``,
``approach``, ``conflict``), not even transitively.

This module is compiled (Cython in pure-Python mode) when the package is built with a C
compiler, and runs as plain Python otherwise: the ``cython`` annotations are C types for
the compiler and no-ops for the interpreter, and both give the same results bit for bit
(docs/design.md, "The compiled core"). Its C declarations are in ``zem.pxd``.
"""

from __future__ import annotations

from typing import Any

import cython
from cython.cimports.libc.math import cos, sin, sqrt

if cython.compiled:
    from cython.cimports.ripna_events.geometry.segments import Record
else:
    from .segments import Record

__all__ = [
    "FLAT_W", "FLAT_ZEM", "W_FLOOR", "ZEM_MARGIN", "Prediction", "in_conflict", "predict",
    "relative_state",
]


class Prediction(Record):
    """Predicted closest approach: t_go (s), ZEM (mi) and LOS rate (rad/s, CCW positive).

    A record with read-only C fields (``zem.pxd``; :class:`segments.Record`).
    """

    _fields = ("t_go", "zem", "los_rate")

    t_go: float
    zem: float
    los_rate: float

    def __init__(self, t_go: float, zem: float, los_rate: float) -> None:
        self.t_go, self.zem, self.los_rate = t_go, zem, los_rate

    def _set(self, values: tuple[Any, ...]) -> None:
        self.t_go, self.zem, self.los_rate = values


@cython.ccall
def predict(rx: float, ry: float, wx: float, wy: float) -> Prediction:
    """Time-to-go, ZEM and LOS rate of a pair from relative position r and velocity w.

    >>> predict(10.0, 3.0, -1.0, 0.0)
    Prediction(t_go=10.0, zem=3.0, los_rate=0.027522935779816515)
    """
    ww = wx * wx + wy * wy
    rr = rx * rx + ry * ry
    cross = rx * wy - ry * wx
    los = cross / rr if rr > 0.0 else 0.0
    if ww == 0.0:
        return _prediction(0.0, sqrt(rr), los)
    t_go = -(rx * wx + ry * wy) / ww
    # |r + w t_go| = |r x w| / |w|: exact and free of cancellation
    return _prediction(t_go, abs(cross) / sqrt(ww), los)


@cython.cfunc
def _prediction(t_go: float, zem: float, los_rate: float) -> Prediction:
    """Return Prediction(t_go, zem, los_rate), filled at C level when compiled."""
    made: Prediction = Prediction.__new__(Prediction)
    made.t_go, made.zem, made.los_rate = t_go, zem, los_rate
    return made


W_FLOOR = 1e-6  # mi/s: default floor of the relative speed of a conflict (Params.w_floor)
ZEM_MARGIN = 1e-6  # relative: a ZEM this close to r_des counts as r_des (no conflict)
FLAT_ZEM = 2e-7  # relative width of ZEM^2 around the threshold treated as the boundary
FLAT_W = 1e-6  # relative width of |w| around w_floor treated as the boundary


@cython.ccall
def in_conflict(rx: cython.double, ry: cython.double, wx: cython.double, wy: cython.double,
                r_des: cython.double, w_floor: cython.double = W_FLOOR,
                zem_margin: cython.double = ZEM_MARGIN) -> cython.bint:
    """Tell whether straight-line extrapolation predicts ZEM < r_des with t_go > 0.

    With c = r x w this is ``c^2 < r_des^2 |w|^2 and r.w < 0``. A relative speed below
    ``w_floor`` (mi/s; Params.w_floor, by default W_FLOOR = 1e-6; w = 0 always) is never a
    conflict: such a pair moves less than 0.003 mi relative to each other in a 3000 s
    run, and for two aircraft flying the same turn side by side t_go and ZEM turn with
    the last digits of the headings (docs/model.md). A ZEM within ``zem_margin``
    (relative; Params.zem_margin, by default ZEM_MARGIN = 1e-6) of r_des counts as equal
    to it: mirror-image encounters can hold ZEM at exactly r_des for a long time, where
    the sign of the test would be rounding noise.

    >>> in_conflict(10.0, 3.0, -1.0, 0.0, 6.0), in_conflict(10.0, 7.0, -1.0, 0.0, 6.0)
    (True, False)
    """
    dot: cython.double = rx * wx + ry * wy
    if dot >= 0.0:
        return False
    ww: cython.double = wx * wx + wy * wy
    if ww < w_floor * w_floor:
        return False
    c: cython.double = rx * wy - ry * wx
    rd: cython.double = r_des * (1.0 - zem_margin)
    return c * c < rd * rd * ww


@cython.ccall
def relative_state(xa: cython.double, ya: cython.double, psi_a: cython.double,
                   va: cython.double, xb: cython.double, yb: cython.double,
                   psi_b: cython.double, vb: cython.double
                   ) -> tuple[cython.double, cython.double, cython.double, cython.double]:
    """(rx, ry, wx, wy): b's position and velocity relative to a's, from their states.

    Positions in mi, headings in rad, speeds in mi/s. This is the arithmetic by which a
    law sees a neighbour and by which the engine checks that the law will see a
    conflict, so the two agree to the last bit (and a's view of b is exactly the
    negative of b's view of a).

    >>> import math
    >>> relative_state(0.0, 0.0, 0.0, 1.0, 3.0, 4.0, math.pi, 1.0)
    (3.0, 4.0, -2.0, 1.2246467991473532e-16)
    """
    return (xb - xa, yb - ya, vb * cos(psi_b) - va * cos(psi_a),
            vb * sin(psi_b) - va * sin(psi_a))
