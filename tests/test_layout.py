"""The package layout.

What the geometry package exports, what the laws and the report formatting may import,
that the package never imports the analysis scripts, that modules and classes stay small
enough to read, and that the modules split for that still export what they did.

The import layers themselves are import-linter contracts in pyproject.toml (``lint-imports``);
these tests check what it cannot: the modules loaded at run time, and that every module is
in a layer.
"""

from __future__ import annotations

import ast
import importlib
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
    for path in sorted(PKG.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            assert not any(n == "analysis" or n.startswith("analysis.") for n in names), path


MODULE_LINES = 500
CLASS_LINES = 300
# Over the limit and being reworked elsewhere, each until its split lands; remove it then.
PENDING: dict[str, int] = {}


def test_modules_and_classes_stay_small() -> None:
    """No module of the package is over 500 lines and no class over 300 (the pending aside).

    A pending module may not grow past its recorded length.
    """
    for path in sorted(PKG.rglob("*.py")):
        name = path.relative_to(PKG).as_posix()
        text = path.read_text(encoding="utf-8")
        lines = len(text.splitlines())
        assert lines <= max(MODULE_LINES, PENDING.get(name, 0)), f"{name}: {lines} lines"
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.ClassDef):
                assert node.end_lineno is not None
                size = node.end_lineno - node.lineno + 1
                assert size <= CLASS_LINES, f"{name}: class {node.name} has {size} lines"
    for name in PENDING:
        assert len((PKG / name).read_text(encoding="utf-8").splitlines()) > MODULE_LINES, \
            f"{name} is no longer over the limit: take it off PENDING"


# the modules split into a facade and the modules below it, with the names the facade
# exported (its __all__) before the split
SPLIT = {
    "ripna_events.model.params": (
        "CHOICES", "GLOBAL_FIELDS", "IDEAL_TIMES", "MPH", "RANGES", "REACTIONS", "UNITS",
        "LawOptions", "ParameterError", "Params", "Range", "canonical_name", "choices_of",
        "default_value", "flatten", "legacy_flat", "option_ranges", "parameter_names",
        "recorded_params", "register_options", "unit_of"),
    "ripna_events.model.bluesky": (
        "ALTITUDE_BAND", "DEFAULT_LEVEL", "DEFAULT_REFERENCE", "EARTH_RADIUS", "EXTENT_MAX",
        "FT", "IGNORED", "KT", "MILE", "NM", "SCALE_ERROR_MAX", "FlightLike", "LocalPlane",
        "ScnError", "ScnScenario", "cas_to_tas", "isa", "mach_to_tas", "parse_altitude",
        "read_scn", "scn_text", "tas_to_cas", "write_scn"),
    "ripna_events.app.cli": (
        "DETAIL", "RUNS_MAX", "SCHEDULER", "SEED_MAX", "WORKERS_MAX", "LawFlag", "UsageError",
        "law_flags", "list_params", "list_scenarios", "main", "not_applicable",
        "params_from_args", "replay_paths", "stored_run", "table"),
}
HOMES = {"ripna_events.model.params": ("ranges", "options"),
         "ripna_events.model.bluesky": ("earth",), "ripna_events.app.cli": ("flags",)}


def test_split_modules_export_what_they_did() -> None:
    """params, bluesky and cli still give every name they exported before their split.

    Each name is the facade's own (in its ``__all__``) or re-exported, the very object,
    from the module below it that now defines it (in that module's ``__all__``).
    """
    for facade, names in SPLIT.items():
        module = importlib.import_module(facade)
        package = facade.rsplit(".", 1)[0]
        homes = [importlib.import_module(f"{package}.{home}") for home in HOMES[facade]]
        for name in names:
            home = next((h for h in homes if name in h.__all__), None)
            if home is None:
                assert name in module.__all__, f"{facade}.{name}"
            else:
                assert getattr(module, name) is getattr(home, name), f"{facade}.{name}"
