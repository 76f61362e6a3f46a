"""Guidance laws, registered by name. Adding a law: one module and one line in LAWS."""

from __future__ import annotations

from . import mvp, none, ripna, sgta, vo
from .base import Command, Decide, LawSpec, Observation, Own, Trigger
from .navigation import navigate

LAWS: dict[str, LawSpec] = {
    ripna.SPEC.name: ripna.SPEC,
    none.SPEC.name: none.SPEC,
    sgta.SPEC.name: sgta.SPEC,
    mvp.SPEC.name: mvp.SPEC,
    vo.SPEC.name: vo.SPEC,
}


def get_law(name: str) -> LawSpec:
    """Return the registered law called ``name``; ValueError naming the known ones otherwise."""
    try:
        return LAWS[name]
    except KeyError:
        known = ", ".join(sorted(LAWS))
        raise ValueError(f"unknown law {name!r}; known laws: {known}") from None


__all__ = ["LAWS", "Command", "Decide", "LawSpec", "Observation", "Own", "Trigger",
           "get_law", "navigate"]
