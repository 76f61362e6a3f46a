"""The ``none`` law: Dubins path to the destination and no avoidance at all."""

from __future__ import annotations

from collections.abc import Sequence

from ..geometry.segments import Point
from ..model.params import Params
from .base import Command, LawSpec, Observation, Own
from .navigation import navigate

__all__ = ["SPEC", "decide"]


def decide(own: Own, dest: Point, observations: Sequence[Observation],
           params: Params) -> Command:
    """Fly to ``dest``, ignoring every neighbour."""
    return navigate(own, dest, params)


SPEC = LawSpec("none", decide, "none", False)
