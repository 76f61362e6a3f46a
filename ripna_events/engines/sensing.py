# Compiled by Cython (core.COMPILED, core.UNTYPED): annotations are type hints only here.
"""What an aircraft observes of its neighbours (docs/model.md, 'Sensing and noise').

Each observation adds independent N(0, pos_noise^2) miles to x and to y and
N(0, heading_noise^2) radians to the heading, a fresh draw per observation, from a
stream seeded by the run seed and the observer's id (so a run is reproducible whatever
the order in which aircraft were created). Draws are taken neighbour by neighbour in
increasing id order: x, y (if pos_noise > 0), then heading (if heading_noise > 0).
"""

from __future__ import annotations

from collections.abc import Iterable
from operator import attrgetter

import cython
import numpy as np

from ..model.params import Params

if cython.compiled:  # the record, with C fields
    from cython.cimports.ripna_events.laws.base import Observation
else:
    from ..laws.base import Observation

__all__ = ["noise_stream", "observe"]

_IDENT = attrgetter("ident")  # the order of observations: by neighbour id


def noise_stream(seed: int, ident: int) -> np.random.Generator:
    """Return the noise generator of aircraft ``ident`` in run ``seed``."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, 1, ident])))


def observe(truth: Iterable[Observation], params: Params,
            rng: np.random.Generator | None) -> tuple[Observation, ...]:
    """Observations of the true neighbour states ``truth`` (sorted by id here), with noise.

    >>> from ripna_events.laws.base import Observation
    >>> o = Observation(3, 1.0, 2.0, 0.5, 0.1, 0.0)
    >>> observe([o], Params(), None) == (o,)
    True
    """
    ordered = list(truth)
    if len(ordered) > 1 and not _in_id_order(ordered):
        ordered.sort(key=_IDENT)
    if rng is None or not params.noisy:
        return tuple(ordered)
    sp = params.pos_noise
    sh = params.heading_noise
    out = []
    for o in ordered:
        x, y, psi = o.x, o.y, o.psi
        if sp > 0.0:
            dx, dy = rng.normal(0.0, sp, size=2)
            x, y = x + float(dx), y + float(dy)
        if sh > 0.0:
            psi = psi + float(rng.normal(0.0, sh))
        out.append(Observation(o.ident, x, y, psi, o.v, o.u))
    return tuple(out)


@cython.cfunc
@cython.locals(o=Observation, prev=cython.long, first=cython.bint)
def _in_id_order(items: list[Observation]) -> bool:
    """Tell whether ``items`` are Observations in strictly increasing id order already.

    Then sorting them by id would leave them as they are (the event engine passes them in
    that order); compiled, the ids are read as C fields.
    """
    first = True
    prev = 0
    for item in items:
        if not isinstance(item, Observation):
            return False
        o = item
        if not first and o.ident <= prev:
            return False
        prev, first = o.ident, False
    return True

