"""Guidance laws, registered by name.

Adding a law: one module (its ``decide``, its options block and its ``SPEC``) and one
``register`` line here; docs/laws.md walks through it.
"""

from __future__ import annotations

from ..model.params import register_options
from . import mvp, none, ripna, sgta, vo
from .base import Command, Decide, LawSpec, Observation, Own, Trigger
from .navigation import navigate

LAWS: dict[str, LawSpec] = {}


def register(spec: LawSpec) -> LawSpec:
    """Make ``spec`` a law known by its name (``--law``, ``law=``).

    Its options block, if it has one, becomes part of every Params built from then on
    (``params.<name>``). ValueError if the name is taken.
    """
    if spec.name in LAWS:
        raise ValueError(f"a law called {spec.name!r} is already registered")
    if spec.options is not None:
        register_options(spec.name, spec.options)
    LAWS[spec.name] = spec
    return spec


register(ripna.SPEC)
register(none.SPEC)
register(sgta.SPEC)
register(mvp.SPEC)
register(vo.SPEC)


def get_law(name: str) -> LawSpec:
    """Return the registered law called ``name``; ValueError naming the known ones otherwise."""
    try:
        return LAWS[name]
    except KeyError:
        known = ", ".join(sorted(LAWS))
        raise ValueError(f"unknown law {name!r}; known laws: {known}") from None


__all__ = [
    "LAWS", "Command", "Decide", "LawSpec", "Observation", "Own", "Trigger", "get_law",
    "navigate", "register",
]
