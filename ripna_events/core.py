"""Which modules make up the compiled core, and whether this installation compiled them.

The modules in :data:`COMPILED` are plain Python with Cython type annotations. ``pip
install`` compiles them where a C compiler is at hand (``setup.py`` reads the list from
here); elsewhere they run as the plain Python they are, with the same results bit for
bit, only slower (docs/design.md, "The compiled core").

In a source checkout (an editable install) a module edited after it was compiled would
be shadowed by its stale compiled copy. :func:`use_fresh_sources`, called when this
module is imported (the package imports it first), runs every such module from its
source instead, and warns once.

>>> sorted(compiled()) == sorted(COMPILED)
True
"""

from __future__ import annotations

import importlib
import importlib.machinery
import importlib.util
import sys
import warnings
from collections.abc import Sequence
from importlib.machinery import EXTENSION_SUFFIXES
from pathlib import Path
from types import ModuleType

__all__ = ["COMPILED", "UNTYPED", "compiled", "source_of", "stale_modules", "use_fresh_sources"]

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
    "ripna_events.sensing",
    "ripna_events.engines.queue",
    "ripna_events.engines.common",
    "ripna_events.engines.event",
)
"""The modules compiled when the package is built with a C compiler."""

UNTYPED = frozenset({"ripna_events.laws.navigation", "ripna_events.laws.ripna",
                     "ripna_events.sensing", "ripna_events.engines.common"})
"""Compiled modules whose annotations are for type checkers only: Cython would read
``float`` there as a C double and ``tuple[...]`` as a C tuple. The other modules'
annotations are C types by design."""


def compiled() -> dict[str, bool]:
    """For each module of :data:`COMPILED`, whether it was loaded as compiled code."""
    return {name: str(importlib.import_module(name).__file__).endswith(
        tuple(EXTENSION_SUFFIXES)) for name in COMPILED}


class _Sources:
    """Find the modules named in ``sources`` at their .py files, ahead of any compiled copy.

    A meta path finder (``find_spec`` is all the import system asks of one; not
    derived from importlib.abc.MetaPathFinder, whose import pulls in importlib.resources
    and tempfile, about 1 MB, for nothing).
    """

    def __init__(self, sources: dict[str, Path]) -> None:
        self.sources = sources

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        source = self.sources.get(fullname)
        return importlib.util.spec_from_file_location(fullname, source) if source else None


def source_of(root: Path, name: str) -> Path:
    """Return the .py source of module ``name`` of the package whose folder is ``root``."""
    return root.joinpath(*name.split(".")[1:]).with_suffix(".py")


def stale_modules(root: Path) -> dict[str, Path]:
    """Return the compiled modules under ``root`` whose source is newer than their build.

    ``root`` is the package folder; each module's name maps to the path of its source,
    which is newer than its compiled file.
    """
    stale = {}
    for name in COMPILED:
        source = source_of(root, name)
        built = [source.with_suffix(suffix) for suffix in EXTENSION_SUFFIXES]
        built = [b for b in built if b.exists()]
        if built and source.exists() and source.stat().st_mtime > max(
                b.stat().st_mtime for b in built):
            stale[name] = source
    return stale


def use_fresh_sources(root: Path) -> None:
    """Run the whole core from source if a compiled module under ``root`` changed.

    That is, when any compiled module under ``root`` was edited since it was compiled.

    All or none: the compiled modules call each other at C level, which their sources
    cannot. Only for a package outside site-packages (a checkout, or an editable
    install), where sources are edited; an installed copy is never second-guessed.
    """
    if any(part in ("site-packages", "dist-packages") for part in root.parts):
        return
    stale = stale_modules(root)
    if not stale:
        return
    sources = {name: source_of(root, name) for name in COMPILED}
    sys.meta_path.insert(0, _Sources(sources))
    names = ", ".join(sorted(str(p.relative_to(root)) for p in stale.values()))
    warnings.warn(f"ripna_events: {names} changed since the core was compiled; running "
                  "the core as plain Python (same results, slower). Rebuild it with "
                  "`python setup.py build_ext --inplace`.", stacklevel=2)


use_fresh_sources(Path(__file__).parent)  # on import: before any compiled module loads
