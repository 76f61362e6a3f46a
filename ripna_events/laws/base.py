# Compiled by Cython (core.COMPILED, core.UNTYPED): annotations are type hints only here.
"""The types a guidance law works with: what it observes and what it commands.

A law is a pure function ``decide(own, dest, observations, params) -> Command``. It never
knows which engine called it. Units: miles, seconds, radians; headings CCW from +x.

Compiled, ``Own``, ``Observation`` and ``Command`` are classes with read-only C fields
(``base.pxd``: C doubles, C longs, C booleans, and the mode an object), which compiled
laws read and the engines fill at C level; annotations here are hints only (this module
is in ``core.UNTYPED``), and an argument is converted to its field's C type when a
record is built. Plain, they are ordinary classes with the same behaviour.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, Literal, NamedTuple

import cython

from ..geometry.segments import Point

if cython.compiled:  # the base of the records, at C level
    from cython.cimports.ripna_events.geometry.segments import Record
else:
    from ..geometry.segments import Record
from ..model.params import LawOptions, Params

__all__ = ["Command", "Decide", "LawSpec", "Observation", "Own", "Preempt", "Trigger"]


class Own(Record):
    """The deciding aircraft's own exact state at time t (s)."""

    _fields = ("ident", "t", "x", "y", "psi", "v", "r_min")

    ident: int
    t: float
    x: float
    y: float
    psi: float
    v: float  # mi/s
    r_min: float  # mi

    def __init__(self, ident: int, t: float, x: float, y: float, psi: float, v: float,
                 r_min: float) -> None:
        self.ident, self.t, self.x, self.y, self.psi = ident, t, x, y, psi
        self.v, self.r_min = v, r_min

    def _set(self, values: tuple[Any, ...]) -> None:
        self.ident, self.t, self.x, self.y, self.psi, self.v, self.r_min = values

    @property
    def omega_max(self) -> float:
        """Maximum turn rate v / r_min in rad/s."""
        return self.v / self.r_min


class Observation(Record):
    """One sensed neighbour.

    Its position (mi), heading (rad), speed (mi/s) and the turn rate (rad/s) it announces
    it is flying (used by cooperative laws such as SGTA).
    """

    _fields = ("ident", "x", "y", "psi", "v", "u")

    ident: int
    x: float
    y: float
    psi: float
    v: float
    u: float

    def __init__(self, ident: int, x: float, y: float, psi: float, v: float,
                 u: float) -> None:
        self.ident, self.x, self.y, self.psi, self.v, self.u = ident, x, y, psi, v, u

    def _set(self, values: tuple[Any, ...]) -> None:
        self.ident, self.x, self.y, self.psi, self.v, self.u = values


class Command(Record):
    """A turn rate u (rad/s, > 0 left) to hold for at most ``hold`` seconds.

    ``hold`` is the time until the law's own output would change on its own (a Dubins
    switch, the next periodic re-evaluation) and may be ``inf``; ``mode`` names the law's
    state for logs and metrics ("straight", "dubins", "tail", "avoid", ...). ``commit``
    says the law commits to the command for all of ``hold`` (SGTA's decision period):
    neither engine asks the law again before the hold ends, whatever else happens.
    ``avoiding`` declares that the command avoids a neighbour (rather than navigating),
    and ``threat`` names the neighbour it avoids (-1: none, or several at once).
    """

    _fields = ("u", "hold", "mode", "commit", "avoiding", "threat")

    u: float
    hold: float
    mode: str
    commit: bool
    avoiding: bool
    threat: int

    def __init__(self, u: float, hold: float, mode: str, commit: bool = False,
                 avoiding: bool = False, threat: int = -1) -> None:
        self.u, self.hold, self.mode = u, hold, mode
        self.commit, self.avoiding, self.threat = commit, avoiding, threat

    def _set(self, values: tuple[Any, ...]) -> None:
        self.u, self.hold, self.mode, self.commit, self.avoiding, self.threat = values


Decide = Callable[[Own, Point, Sequence[Observation], Params], Command]

Trigger = Literal["none", "conflict", "sensor"]

Preempt = Callable[[Own, Observation, Observation, Params], bool]


class LawSpec(NamedTuple):
    """A registered law and what must make the event engine ask it again early.

    trigger: "none" (only its own hold), "conflict" (a neighbour's predicted ZEM falls
    below ``params.r_des`` with t_go > 0: RIPNA's conflict set) or "sensor" (any change
    of the set of sensed neighbours).

    preempts(own, new, current, params), for a "conflict" law: whether a neighbour
    ``new`` whose conflict with ``own`` begins can change the command of ``own`` while it
    avoids ``current`` (Command.threat). Without it the engine asks the law again at
    every conflict onset of an avoiding aircraft.

    options: the law's options block (a frozen :class:`ripna_events.model.params.LawOptions`
    dataclass), which every Params then carries as ``params.<name>``; None for a law
    without options.
    """

    name: str
    decide: Decide
    trigger: Trigger
    uses_neighbours: bool
    preempts: Preempt | None = None
    options: type[LawOptions] | None = None
