# Compiled by Cython (core.COMPILED): annotations are C types here (float: a C double).
"""RIPNA, the reactive inverse proportional-navigation law (Algorithm 2; docs/model.md, 'RIPNA').

For each observed neighbour j: r = p_j - p_i, w = v_j - v_i, t_go and ZEM by straight-line
extrapolation (eqs. 2-3). The conflict set holds the neighbours with t_go > 0 and
ZEM < R_des. If it is empty the aircraft flies its Dubins path to the destination. Else
the threat is the conflict with least t_go (ties: lowest id) and the aircraft turns with
radius R = R_min exp(lambda ZEM / R_des) (eq. 5), i.e. |u| = V / R, held for tau seconds.

Turn direction, with the LOS rate theta_dot = (r x w) / |r|^2 (eq. 4):
- rule "paper": u = -sign(theta_dot) V / R; a right turn when theta_dot = 0;
- rule "gradient": sign(u) = -sign(theta_dot) sign(r . d_i), d_i the own heading; it
  differs from "paper" only when the threat is behind the beam.

The three ties (equal least t_go, theta_dot = 0, r . d_i = 0) are relative bands of
width ``tie_band`` (by default 1e-9), so that the round-off of a symmetric encounter
cannot decide them: two t_go within b times the least count as equal (the rightmost
first), |r x w| <= b |r| |w| counts as theta_dot = 0 and |r . d_i| <= b |r| as
r . d_i = 0 (docs/model.md, "Ties"). ``tie_band`` 0 makes them the SPEC's exact
comparisons (ties: lowest id).

Its options are ``params.ripna`` (:class:`RipnaOptions`: ``rule``, ``lam`` and
``tie_band``); R_des,
R_sen and the numerical edges of the conflict predicate are shared parameters, because
the event engine's conflict events use them too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import ClassVar, cast

import cython

from ..geometry.segments import Point
from ..model.params import LawOptions, Params, Range
from .base import LawSpec

if cython.compiled:  # the same functions and records, at C level
    from cython.cimports.libc.math import exp  # what math.exp calls
    from cython.cimports.ripna_events.geometry.zem import (
        Prediction,
        in_conflict,
        predict,
        relative_state,
    )
    from cython.cimports.ripna_events.laws.base import Command, Observation, Own
    from cython.cimports.ripna_events.laws.navigation import navigate
else:
    from math import exp

    from ..geometry.zem import Prediction, in_conflict, predict, relative_state
    from .base import Command, Observation, Own
    from .navigation import navigate

__all__ = [
    "RULES", "SPEC", "RipnaOptions", "conflict", "decide", "preempts", "threat", "turn_sense",
]


RULES = ("paper", "gradient")


@dataclass(frozen=True, slots=True)
class RipnaOptions(LawOptions):
    """RIPNA's options (``params.ripna``)."""

    rule: str = "paper"  # turn-direction rule: "paper" or "gradient"
    lam: float = 0.5  # -, lambda of eq. (5)
    # relative width of the tie rules' bands; 0: exact comparisons (the SPEC)
    tie_band: float = 1e-9

    RANGES: ClassVar[Mapping[str, Range]] = {
        "lam": (0.0, 10.0, True),  # keeps the avoidance radius below e^10 R_min
        "tie_band": (0.0, 1e-3, True)}  # a tie of round-off, far below any geometry
    CHOICES: ClassVar[Mapping[str, tuple[str, ...]]] = {"rule": RULES}
    FLAT_PREFIX = ""  # the flat names were "rule" and "lam"
    FLAGS: ClassVar[Mapping[str, str]] = {  # --rule and --lam
        "rule": "RIPNA's turn-direction rule", "lam": "RIPNA's lambda of eq. 5"}
    LEGACY: ClassVar[Mapping[str, float]] = {"tie_band": 0.0}  # added since; 0: the SPEC


@cython.ccall  # compiled: called at C level within this module (and plain Python otherwise)
def conflict(own: Own, obs: Observation, params: Params) -> Prediction | None:
    """Return the straight-line prediction of ``obs`` if in conflict with ``own``, else None.

    Conflict: t_go > 0 and ZEM < R_des (with the numerical edges of
    :func:`ripna_events.geometry.zem.in_conflict`).
    """
    return _conflict(own, obs, params.r_des, params.w_floor, params.zem_margin)


@cython.cfunc
def _conflict(own: Own, obs: Observation, r_des: float, w_floor: float,
              zem_margin: float) -> Prediction | None:
    """Return :func:`conflict` of ``obs`` with ``own``, given the predicate's parameters."""
    rx, ry, wx, wy = relative_state(own.x, own.y, own.psi, own.v, obs.x, obs.y, obs.psi,
                                    obs.v)
    if not in_conflict(rx, ry, wx, wy, r_des, w_floor, zem_margin):
        return None
    return predict(rx, ry, wx, wy)


@cython.ccall
def threat(own: Own, observations: Sequence[Observation],
           params: Params) -> tuple[Observation, Prediction] | None:
    """Return the neighbour in conflict with least t_go (ties: lowest id), and its prediction.

    With ``ripna.tie_band`` b > 0, every conflict whose t_go is within b times the least
    t_go ties with it, and the rightmost of those (least bearing from the own heading;
    then lowest id) is the threat.
    """
    # the predicate's parameters, read once per decision
    r_des: float = params.r_des
    w_floor: float = params.w_floor
    zem_margin: float = params.zem_margin
    band: float = _options(params).tie_band
    found: tuple[Observation, Prediction] | None = None
    best_t, best_id = 0.0, 0  # found's t_go and ident
    o: Observation
    # with a tie band, the conflicts, kept from the second one on (one needs no tie break)
    first: tuple[Observation, Prediction] | None = None
    conflicts: list[tuple[Observation, Prediction]] | None = None
    for o in observations:
        pred = _conflict(own, o, r_des, w_floor, zem_margin)
        if pred is None:
            continue
        entry = (o, pred)
        if band > 0.0:
            if first is None:
                first = entry
            elif conflicts is None:
                conflicts = [first, entry]
            else:
                conflicts.append(entry)
        # the least (t_go, ident), as tuples compare
        if found is None or pred.t_go < best_t or (pred.t_go == best_t and o.ident < best_id):
            best_t, best_id, found = pred.t_go, o.ident, entry
    if conflicts is not None:
        found = _tie_break(own, conflicts, best_t + band * abs(best_t))
    return found


@cython.cfunc
def _tie_break(own: Own, conflicts: list[tuple[Observation, Prediction]],
               reach: float) -> tuple[Observation, Prediction]:
    """Return the threat among ``conflicts`` whose t_go is at most ``reach`` (s).

    The rightmost of them as ``own`` sees it (least bearing from its heading, in
    (-pi, pi]), ties of bearing by lowest id: a choice by geometry alone, so that
    aircraft that are images of each other under a rotation choose images of each other.
    """
    found: tuple[Observation, Prediction] | None = None
    within = 0  # how many are within reach: with one, it is the threat, and no bearing is needed
    for o, pred in conflicts:
        if pred.t_go <= reach:
            within, found = within + 1, (o, pred)
    if within == 1:
        return cast(tuple[Observation, Prediction], found)
    c: float = math.cos(own.psi)
    s: float = math.sin(own.psi)
    found = None
    best_b, best_id = 0.0, 0
    for o, pred in conflicts:
        if pred.t_go > reach:
            continue
        rx: float = o.x - own.x
        ry: float = o.y - own.y
        b: float = math.atan2(c * ry - s * rx, c * rx + s * ry)
        if found is None or b < best_b or (b == best_b and o.ident < best_id):
            best_b, best_id, found = b, o.ident, (o, pred)
    return cast(tuple[Observation, Prediction], found)


def preempts(own: Own, new: Observation, current: Observation, params: Params) -> bool:
    """Tell whether ``new``, joining ``own``'s conflict set, can change RIPNA's command.

    ``own`` avoids ``current`` meanwhile. The command can change when ``current`` is no
    longer in conflict, or ``new`` comes first in the threat order (least t_go, ties:
    lowest id). With ``ripna.tie_band`` b > 0 a newcomer whose t_go is below
    ``current``'s or within b of it (relative) can change it: the ties among several
    conflicts are decided by the least t_go of them all.

    >>> from ripna_events.laws.base import Observation, Own
    >>> from ripna_events.model.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.5)
    >>> near = Observation(1, 4.0, 1.0, math.pi, 0.1, 0.0)
    >>> far = Observation(2, 9.0, -1.0, math.pi, 0.1, 0.0)
    >>> preempts(own, near, far, Params()), preempts(own, far, near, Params())
    (True, False)
    """
    cur = conflict(own, current, params)
    if cur is None:
        return True
    pred = conflict(own, new, params)
    if pred is None:
        return False
    band = _options(params).tie_band
    if band > 0.0:
        return pred.t_go <= cur.t_go + band * abs(cur.t_go)
    return (pred.t_go, new.ident) < (cur.t_go, current.ident)


@cython.ccall
def turn_sense(own: Own, obs: Observation, pred: Prediction, rule: str,
               band: float = 0.0) -> int:
    """+1 (left) or -1 (right): the turn that raises the LOS rate under ``rule``.

    ``pred`` is ``obs``'s prediction. ``band`` is ``ripna.tie_band``: with b > 0,
    |r x w| <= b |r| |w| counts as a LOS rate of 0 (a right turn) and |r . d_i| <= b |r|
    as a threat on the beam (no flip).
    """
    rx: float = obs.x - own.x
    ry: float = obs.y - own.y
    rr: float = rx * rx + ry * ry
    los_rate: float = pred.los_rate
    # ZEM = |r x w| / |w|, so |r x w| <= b |r| |w| is ZEM <= b |r|
    if band > 0.0 and los_rate != 0.0 and pred.zem * pred.zem <= band * band * rr:
        los_rate = 0.0
    sense = 1 if los_rate < 0.0 else -1  # -sign(theta_dot); right turn when it is 0
    if rule == "gradient":
        ahead = rx * math.cos(own.psi) + ry * math.sin(own.psi)
        if ahead < 0.0 and not (band > 0.0 and ahead * ahead <= band * band * rr):
            sense = -sense
    return sense


def decide(own: Own, dest: Point, observations: Sequence[Observation],
           params: Params) -> Command:
    """RIPNA's command for ``own`` given its observations (units: mi, s, rad).

    >>> from ripna_events.laws.base import Observation, Own
    >>> from ripna_events.model.params import Params
    >>> own = Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 1.5)
    >>> head_on = Observation(1, 9.0, 0.0, math.pi, 0.1, 0.0)
    >>> c = decide(own, Point(100.0, 0.0), [head_on], Params())
    >>> round(c.u, 6), c.mode
    (-0.066667, 'avoid')
    """
    found = threat(own, observations, params)
    if found is None:
        return navigate(own, dest, params)
    obs: Observation
    pred: Prediction
    obs, pred = found
    opts = _options(params)
    radius = own.r_min * exp(opts.lam * pred.zem / params.r_des)  # eq. (5)
    sense = turn_sense(own, obs, pred, opts.rule, opts.tie_band)
    # Command(u, hold, mode, commit, avoiding, threat)
    return Command(sense * own.v / radius, params.tau, "avoid", False, True, obs.ident)


@cython.cfunc
def _options(params: Params) -> RipnaOptions:
    """Return ``params.ripna``, looked up at C level.

    The same block as the attribute, whose descriptor (``params._Block``) is a Python
    function that a decision would otherwise call.
    """
    for law, block in params.law_options:
        if law == "ripna" and isinstance(block, RipnaOptions):
            return block
    return cast(RipnaOptions, params.ripna)  # not there: the attribute's own error


SPEC = LawSpec("ripna", decide, "conflict", True, preempts, RipnaOptions)
