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
"""

from __future__ import annotations

import math
from typing import NamedTuple


class Prediction(NamedTuple):
    """Predicted closest approach: t_go (s), ZEM (mi) and LOS rate (rad/s, CCW positive)."""

    t_go: float
    zem: float
    los_rate: float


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
        return Prediction(0.0, math.sqrt(rr), los)
    t_go = -(rx * wx + ry * wy) / ww
    # |r + w t_go| = |r x w| / |w|: exact and free of cancellation
    return Prediction(t_go, abs(cross) / math.sqrt(ww), los)


W_FLOOR = 1e-6  # mi/s: default floor of the relative speed of a conflict (Params.w_floor)
ZEM_MARGIN = 1e-6  # relative: a ZEM this close to r_des counts as r_des (no conflict)
FLAT_ZEM = 2e-7  # relative width of ZEM^2 around the threshold treated as the boundary
FLAT_W = 1e-6  # relative width of |w| around w_floor treated as the boundary


def in_conflict(rx: float, ry: float, wx: float, wy: float, r_des: float,
                w_floor: float = W_FLOOR, zem_margin: float = ZEM_MARGIN) -> bool:
    """True when straight-line extrapolation predicts ZEM < r_des with t_go > 0.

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
    dot = rx * wx + ry * wy
    if dot >= 0.0:
        return False
    ww = wx * wx + wy * wy
    if ww < w_floor * w_floor:
        return False
    c = rx * wy - ry * wx
    rd = r_des * (1.0 - zem_margin)
    return c * c < rd * rd * ww


def relative_state(xa: float, ya: float, psi_a: float, va: float, xb: float, yb: float,
                   psi_b: float, vb: float) -> tuple[float, float, float, float]:
    """(rx, ry, wx, wy): b's position and velocity relative to a's, from their states.

    Positions in mi, headings in rad, speeds in mi/s. This is the arithmetic by which a
    law sees a neighbour and by which the engine checks that the law will see a
    conflict, so the two agree to the last bit (and a's view of b is exactly the
    negative of b's view of a).

    >>> relative_state(0.0, 0.0, 0.0, 1.0, 3.0, 4.0, math.pi, 1.0)
    (3.0, 4.0, -2.0, 1.2246467991473532e-16)
    """
    return (xb - xa, yb - ya, vb * math.cos(psi_b) - va * math.cos(psi_a),
            vb * math.sin(psi_b) - va * math.sin(psi_a))
