"""Collect the docstring examples of the compiled modules as well as the others.

``--doctest-modules`` (in pyproject.toml) imports each ``.py`` file of the package by its
path and refuses a module whose ``__file__`` is another file. A module of the compiled
core (``ripna_events.core.COMPILED``) is imported from its extension module, built from
that ``.py`` file, so pytest's own collector would fail on all of them. Here those
modules are imported by name instead, which is what a user's import gives, and their
examples run against the compiled functions: Cython keeps every docstring.

Cython also copies the docstring of each compiled function into the module's
``__test__`` dictionary, where doctest would find it a second time; those copies are
left out. ``tests/test_doctests.py`` checks that every example in the sources is
collected exactly once, compiled or not.
"""

from __future__ import annotations

import functools
import importlib
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType
from typing import Any

import pytest
from _pytest.doctest import DoctestModule

PACKAGE = Path(__file__).parent / "ripna_events"


@functools.cache
def _compiled_sources() -> dict[Path, str]:
    """Map the source file of each compiled module to the module's name."""
    from ripna_events import core

    return {core.source_of(PACKAGE, name): name for name in core.COMPILED}


class CompiledDoctestModule(DoctestModule):
    """The docstring examples of one module of the compiled core, imported by name."""

    module_name: str

    def _getobj(self) -> ModuleType:
        """Import the module by name: its extension module when compiled."""
        return importlib.import_module(self.module_name)

    def collect(self) -> Iterable[Any]:
        """Yield the examples, without the copies in Cython's ``__test__``."""
        for item in super().collect():
            if ".__test__." not in item.name:
                yield item


@pytest.hookimpl(wrapper=True)
def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> Any:
    """Replace pytest's doctest collector by ours for the compiled modules' sources."""
    collectors = yield
    name = _compiled_sources().get(file_path) if parent.config.option.doctestmodules else None
    if name is None:
        return collectors
    kept = [c for c in collectors if not isinstance(c, DoctestModule)]
    ours = CompiledDoctestModule.from_parent(parent, path=file_path)
    ours.module_name = name
    return [*kept, ours]
