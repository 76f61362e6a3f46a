"""Exactness of the event engine's RIPNA triggers against dense sampling of its own output."""

from __future__ import annotations

import math

import pytest

from ripna_events.engines import EventEngine
from ripna_events.geometry import W_FLOOR, in_conflict
from ripna_events.model.params import Params

SMALL = dict(outer_radius=40.0, inner_radius=30.0, window=400.0)


def _state(chain, t):  # type: ignore[no-untyped-def]
    for seg, t0, t1 in chain:
        if t0 <= t <= t1:
            p, v = seg.position(t), seg.velocity(t)
            return p.x, p.y, v.x, v.y
    return None


def _unanswered_conflicts(seed: int, tau: float, step: float = 0.05) -> list[str]:
    params = Params(density=8, tau=tau, reaction="onset", **SMALL)
    res = EventEngine(params, seed, None, "ripna", record=True).run()
    chains = res.chains or {}
    modes = {(i, t0): m for i, log in (res.modes or {}).items() for t0, m, _ in log}
    found = []
    for i, chain in chains.items():
        for _seg, t0, t1 in chain:
            if modes.get((i, t0)) == "avoid":
                continue
            t = t0 + step
            while t < t1 - 1e-6:
                own = _state(chain, t)
                for j, other in chains.items():
                    if j == i or own is None:
                        continue
                    st = _state(other, t)
                    if st is None:
                        continue
                    rx, ry = st[0] - own[0], st[1] - own[1]
                    if math.hypot(rx, ry) >= params.r_sen:
                        continue
                    # a ZEM within 1e-5 of R_des, or |w| within 1e-5 of W_FLOOR, is a
                    # sliding boundary, not a clear conflict
                    wx, wy = st[2] - own[2], st[3] - own[3]
                    if abs(math.hypot(wx, wy) / W_FLOOR - 1.0) < 1e-5:
                        continue
                    if in_conflict(rx, ry, wx, wy, params.r_des * (1.0 - 1e-5)):
                        found.append(f"seed {seed}: aircraft {i} not avoiding {j} at t={t}")
                t += step
    return found


@pytest.mark.parametrize("seed", range(4))
def test_no_conflict_goes_unanswered(seed: int) -> None:
    """Answered at the onset, no sensed neighbour is in conflict with a non-avoiding aircraft."""
    assert _unanswered_conflicts(seed, 0.5) == []


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(4, 24))
def test_no_conflict_goes_unanswered_many_seeds(seed: int) -> None:
    """The same over many more seeds, and over the first eight at tau = 0.1 s too.

    Those are the dearest runs of the slow tier: five times the decisions of tau = 0.5 s.
    """
    assert _unanswered_conflicts(seed, 0.5) == []
    if seed < 12:
        assert _unanswered_conflicts(seed, 0.1) == []
