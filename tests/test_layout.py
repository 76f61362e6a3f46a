"""The package layout.

What the geometry package exports, what the laws and the report formatting may import,
and that the package never imports the analysis scripts.

The import layers themselves are import-linter contracts in pyproject.toml (``lint-imports``);
these tests check what it cannot: the modules loaded at run time, and that every module is
in a layer.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import ripna_events
from ripna_events import geometry
from ripna_events.engines import queue

PKG = Path(ripna_events.__file__).resolve().parent
ROOT_ISOLATION = ("ripna_events.geometry.roots", "ripna_events.geometry.approach",
                  "ripna_events.geometry.conflict")


def _loaded_after(statements: str) -> set[str]:
    """The ripna_events modules loaded by ``statements`` in a fresh interpreter.

    The top-level package is replaced by an empty one (its __init__ is the public facade,
    which imports the engines), so that only the import graph below it counts.
    """
    code = (
        "import sys, types\n"
        "pkg = types.ModuleType('ripna_events')\n"
        f"pkg.__path__ = [{str(PKG)!r}]\n"
        "sys.modules['ripna_events'] = pkg\n"
        f"{statements}\n"
        "print('\\n'.join(m for m in sys.modules if m.startswith('ripna_events.')))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return set(out.stdout.split())


def test_laws_never_import_root_isolation() -> None:
    """The laws, and the closed-form geometry they use, load no root isolation."""
    loaded = _loaded_after("import ripna_events.laws\n"
                           "from ripna_events.geometry import Line, in_conflict, dubins")
    assert "ripna_events.laws.ripna" in loaded
    assert "ripna_events.geometry.zem" in loaded
    assert not loaded & set(ROOT_ISOLATION)
    assert not any(m.startswith("ripna_events.engines") for m in loaded)


def test_geometry_exports_resolve_to_their_modules() -> None:
    """Every name in geometry.__all__ resolves, the lazy ones to their module's object."""
    from ripna_events.geometry import approach, conflict, roots

    for name in geometry.__all__:
        assert getattr(geometry, name) is not None, name
    assert geometry.crossings is approach.crossings
    assert geometry.first_conflict is conflict.first_conflict
    assert geometry.isolate_roots is roots.isolate_roots
    assert set(geometry.__all__) <= set(dir(geometry))


def test_event_kinds_keep_their_priorities() -> None:
    """The kinds' values are their order at equal times, and name the event counts."""
    assert [k.value for k in queue.Kind] == list(range(10))
    assert queue.KIND_NAMES == ("near_out", "near_in", "sensor_out", "sensor_in", "arrival",
                                "spawn", "conflict", "decision", "broadphase", "window_end")
    q = queue.EventQueue()
    q.push(1.0, queue.Kind.DECISION, 0)
    q.push(1.0, queue.Kind.NEAR_OUT, 1, 2)
    assert q.pop().kind is queue.Kind.NEAR_OUT


def test_every_module_is_in_a_layer() -> None:
    """Each module and subpackage of ripna_events is in the layers contract, and only they."""
    config = tomllib.loads((PKG.parent / "pyproject.toml").read_text(encoding="utf-8"))
    contracts = config["tool"]["importlinter"]["contracts"]
    layers = next(c["layers"] for c in contracts
                  if c["type"] == "layers" and "containers" not in c)
    assert _named(layers) - {"analysis"} == _children(PKG, "ripna_events")


def _named(layers: list[str]) -> set[str]:
    """The modules a layers contract names ("a | b" names two)."""
    return {m.strip() for layer in layers for m in layer.split("|")}


def _children(folder: Path, package: str) -> set[str]:
    """The modules and subpackages directly inside ``folder``, the package ``package``."""
    children = {f"{package}.{p.stem}" for p in folder.glob("*.py") if p.name != "__init__.py"}
    return children | {f"{package}.{p.parent.name}" for p in folder.glob("*/__init__.py")}


def test_the_folders_are_layers() -> None:
    """The application and the model folders each have a layers contract naming all of them.

    The top-level package holds only the facade, the command's entry point and the build's
    list of compiled modules; the rest lives in a folder that is one layer.
    """
    config = tomllib.loads((PKG.parent / "pyproject.toml").read_text(encoding="utf-8"))
    contracts = config["tool"]["importlinter"]["contracts"]
    inner = {c["containers"][0]: c["layers"] for c in contracts if "containers" in c}
    assert set(inner) == {"ripna_events.app", "ripna_events.model"}
    for container, layers in inner.items():
        folder = PKG / container.split(".")[1]
        assert {f"{container}.{m}" for m in _named(layers)} == _children(folder, container)
    assert {p.name for p in PKG.glob("*.py")} == {"__init__.py", "__main__.py", "core.py",
                                                 "run.py"}


def test_report_formatting_is_a_leaf() -> None:
    """ripna_events.app.report, which the CLI and the analysis share, loads only the metrics."""
    loaded = _loaded_after("import ripna_events.app.report")
    assert loaded == {"ripna_events.app", "ripna_events.app.report", "ripna_events.model",
                      "ripna_events.model.metrics"}


def test_the_package_never_imports_analysis() -> None:
    """No module of the package imports the analysis scripts (they build on it)."""
    import ast

    for path in sorted(PKG.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n == "analysis" or n.startswith("analysis.") for n in names), path
