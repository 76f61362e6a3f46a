"""The declared public API: every public module's ``__all__``, and the package's in docs/api.md."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import pytest

import ripna_events

PKG = Path(ripna_events.__file__).resolve().parent
API_DOC = PKG.parent / "docs" / "api.md"


def _public_modules() -> list[str]:
    """Return the dotted names of the modules whose path has no part starting with ``_``.

    ``__init__`` is the exception: a package's own module is public when the package is.
    """
    names = []
    for path in sorted(PKG.rglob("*.py")):
        parts = path.relative_to(PKG.parent).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if not any(p.startswith("_") for p in parts):
            names.append(".".join(parts))
    return names


def _defined_public_names(module: str) -> set[str]:
    """Return the public names a module defines at its top level.

    These are its classes, functions and assigned names. Left out: type variables, and
    ``@cython.cfunc`` functions, which exist at C level only when the module is compiled
    (other compiled modules cimport them).
    """
    path = PKG.parent.joinpath(*module.split(".")).with_suffix(".py")
    names = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.FunctionDef):
            if not any(ast.unparse(d) == "cython.cfunc" for d in node.decorator_list):
                names.add(node.name)
        elif isinstance(node, ast.Assign):
            if not (isinstance(node.value, ast.Call)
                    and ast.unparse(node.value.func) == "TypeVar"):
                names |= {n.id for t in node.targets for n in ast.walk(t)
                          if isinstance(n, ast.Name)}
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return {n for n in names if not n.startswith("_")}


def _documented_api() -> list[str]:
    """The names of docs/api.md's bullets, one ``- `name` — description`` line each."""
    text = API_DOC.read_text(encoding="utf-8")
    return re.findall(r"^- `(\w+)` — \S", text, re.M)


def test_public_modules_are_found() -> None:
    """The walk finds the package, its subpackages and its leaf modules, and no private one."""
    modules = _public_modules()
    assert {"ripna_events", "ripna_events.geometry", "ripna_events.engines.event",
            "ripna_events.laws.ripna", "ripna_events.run"} <= set(modules)
    assert "ripna_events.__main__" not in modules


@pytest.mark.parametrize("name", _public_modules())
def test_every_public_module_declares_all(name: str) -> None:
    """Each public module has an ``__all__`` of distinct strings, every one of which resolves."""
    module = importlib.import_module(name)
    exported = module.__dict__.get("__all__")
    assert isinstance(exported, list), f"{name} has no __all__ list"
    assert all(isinstance(n, str) for n in exported)
    assert len(set(exported)) == len(exported), f"{name}.__all__ repeats a name"
    missing = [n for n in exported if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ names what it does not have: {missing}"


@pytest.mark.parametrize("name", [m for m in _public_modules()
                                  if not (PKG.parent / m.replace(".", "/")).is_dir()])
def test_a_modules_all_is_exactly_what_it_defines(name: str) -> None:
    """A module's ``__all__`` lists every public name it defines and nothing it imports."""
    exported = set(importlib.import_module(name).__all__)
    defined = _defined_public_names(name)
    assert not defined - exported, f"{name}.__all__ lacks {sorted(defined - exported)}"
    assert not exported - defined, f"{name}.__all__ lists {sorted(exported - defined)}, " \
                                   "which it does not define"


def test_package_api_is_the_documented_one() -> None:
    """``ripna_events.__all__`` is exactly the list of names in docs/api.md, once each."""
    documented = _documented_api()
    assert len(set(documented)) == len(documented), "docs/api.md lists a name twice"
    assert sorted(documented) == sorted(ripna_events.__all__)


def test_the_api_doc_is_linked_from_the_readme() -> None:
    """The README points to docs/api.md."""
    readme = (PKG.parent / "README.md").read_text(encoding="utf-8")
    assert "(docs/api.md)" in readme
