"""Which modules make up the compiled core, and whether this installation compiled them.

The modules in :data:`COMPILED` are plain Python with Cython type annotations. ``pip
install .`` compiles them where a C compiler is at hand (``setup.py`` reads the list from
here); elsewhere they run as the plain Python they are, with the same results bit for
bit, only slower (docs/design.md, "The compiled core").

>>> sorted(compiled()) == sorted(COMPILED)
True
"""

from __future__ import annotations

import importlib
from importlib.machinery import EXTENSION_SUFFIXES

COMPILED = (
    "ripna_events.geometry.segments",
    "ripna_events.geometry.relative",
    "ripna_events.geometry.roots",
    "ripna_events.geometry.zem",
    "ripna_events.geometry.approach",
    "ripna_events.geometry.conflict",
    "ripna_events.geometry.dubins",
    "ripna_events.laws.navigation",
    "ripna_events.laws.ripna",
    "ripna_events.engines.queue",
    "ripna_events.engines.event",
)
"""The modules compiled when the package is built with a C compiler."""

UNTYPED = frozenset({
    "ripna_events.geometry.dubins",
    "ripna_events.laws.navigation",
    "ripna_events.laws.ripna",
    "ripna_events.engines.queue",
})
"""Compiled modules whose annotations are for type checkers only: Cython would read
``float`` there as a C double and ``tuple[...]`` as a C tuple. The other modules'
annotations are C types by design."""


def compiled() -> dict[str, bool]:
    """For each module of :data:`COMPILED`, whether it was loaded as compiled code."""
    return {name: str(importlib.import_module(name).__file__).endswith(
        tuple(EXTENSION_SUFFIXES)) for name in COMPILED}
