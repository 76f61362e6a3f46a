"""Adding a law: its module (with its options block) and one register line, nothing else.

The toy law is the module shown in docs/laws.md, taken from that page, registered at run
time as the page says, and flown through the public API and the command line.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import re
import sys
from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from types import FunctionType, ModuleType

import pytest

import ripna_events as rp
from ripna_events.app.cli import main
from ripna_events.laws import LAWS, register
from ripna_events.model import params as params_module
from ripna_events.model.params import LawOptions, ParameterError, Params, register_options

ROOT = Path(__file__).resolve().parent.parent
HOWTO = ROOT / "docs" / "laws.md"
HEAD_ON = [rp.toward(0.0, 0.0, 60.0, 0.0), rp.toward(60.0, 0.0, 0.0, 0.0)]


def _law_module(tmp_path: Path) -> ModuleType:
    """The law module of docs/laws.md (its first Python snippet), imported from a file."""
    code = re.findall(r"```python\n(.*?)```", HOWTO.read_text(encoding="utf-8"), re.S)[0]
    path = tmp_path / "veer_from_docs.py"
    path.write_text(code, encoding="utf-8")
    spec = importlib.util.spec_from_file_location("veer_from_docs", path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def veer(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[ModuleType]:
    """The toy law, registered for one test; the registries are as before afterwards."""
    monkeypatch.setattr(params_module, "_OPTION_TYPES", dict(params_module._OPTION_TYPES))
    module = _law_module(tmp_path)
    register(module.SPEC)
    try:
        yield module
    finally:
        LAWS.pop("veer", None)
        sys.modules.pop("veer_from_docs", None)


def test_a_registered_law_flies_and_its_options_are_recorded(veer: ModuleType) -> None:
    """Registered, the toy law flies by name and its options block is recorded.

    The toy law is a law by name, every Params carries its default block, and a run
    records the block with the other parameters.
    """
    p = Params()
    assert "veer" in LAWS
    assert p.veer == veer.VeerOptions()
    close = p.updated({"veer.radius": 20.0})
    res = rp.simulate(close, flights=HEAD_ON, law="veer", record=True)
    assert res.params["veer"] == {"radius": 20.0, "side": "right"}
    assert res.params["sgta"] == p.to_dict()["sgta"]  # every other block is still there
    assert any(mode == "avoid" for _, mode, _ in res.modes[0])
    blind = rp.simulate(close, flights=HEAD_ON, law="none")
    assert res.metrics.min_separation > blind.metrics.min_separation + 1.0


@pytest.mark.parametrize("engine", ["event", "stepped"])
def test_a_plain_python_law_flies_through_both_engines(veer: ModuleType, engine: str) -> None:
    """The toy law, plain Python reading the records' attributes, steers in either engine.

    It avoids, and keeps the head-on pair farther apart than flying without a law does.
    """
    assert isinstance(veer.decide, FunctionType)  # interpreted, not compiled
    close = Params().updated({"veer.radius": 20.0})
    res = rp.run_one(close, 0, "veer", engine, HEAD_ON, True)
    assert res.modes is not None
    assert any(mode == "avoid" for _, mode, _ in res.modes[0])
    blind = rp.run_one(close, 0, "none", engine, HEAD_ON)
    assert res.metrics.min_separation > blind.metrics.min_separation + 1.0


def test_a_registered_law_options_round_trip_and_validate(veer: ModuleType) -> None:
    """The new block goes through to_dict/from_dict and with_options, and is validated.

    The validation messages name the dotted option.
    """
    p = Params().with_options(veer=veer.VeerOptions(radius=3.0, side="left"))
    assert Params.from_dict(p.to_dict()) == p
    assert Params.from_dict({"veer": {"side": "left"}}).veer.radius == 8.0
    with pytest.raises(ParameterError, match=r"^veer\.radius must be in \(0, 1000\]"):
        p.updated({"veer.radius": -1.0}).validate()
    with pytest.raises(ParameterError, match=r"^veer\.side must be one of right, left"):
        p.with_options(veer=replace(p.veer, side="up")).validate()
    with pytest.raises(ParameterError, match="unknown parameter"):
        Params.from_dict({"veer": {"wings": 2}})
    with pytest.raises(ParameterError, match="unknown parameter"):
        Params.from_dict({"veer_radius": 2.0})  # a new law has no flat aliases


def test_the_command_line_sets_a_registered_law_options(veer: ModuleType, capsys) -> None:
    """--law veer --set veer.radius=... (or its flag --veer-radius) runs and records it.

    The header shows the law's options; a bad value is exit 2 with one line naming it.
    """
    argv = ["--law", "veer", "--density", "2", "--window", "30", "--quiet"]
    assert main([*argv, "--set", "veer.radius=5", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["params"]["veer"] == {"radius": 5.0, "side": "right"}
    assert doc["params"]["law"] == "veer"
    assert main([*argv, "--veer-radius", "4", "--set", "veer.side=left"]) == 0
    out, err = capsys.readouterr()
    assert "law veer (radius 4 mi, side left)," in out.splitlines()[0]
    assert err == ""
    for bad, name in (("veer.radius=-1", "veer.radius"), ("veer.side=up", "veer.side"),
                      ("veer.radius=far", "veer.radius"), ("veer.wings=2", "veer.wings")):
        assert main([*argv, "--set", bad]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1, err
        assert name in err[0], err
        assert "Traceback" not in err[0], err


def test_a_law_name_is_registered_once(veer: ModuleType) -> None:
    """Registering a second law under a taken name is refused."""
    with pytest.raises(ValueError, match="already registered"):
        register(veer.SPEC)
    assert rp.get_law("veer") is veer.SPEC


@dataclass(slots=True)
class _Mutable:  # (a mutable subclass of LawOptions cannot even be declared)
    x: float = 1.0


@dataclass(frozen=True, slots=True)
class _NoDefault(LawOptions):
    x: float


@dataclass(frozen=True, slots=True)
class _Fine(LawOptions):
    x: float = 1.0


@pytest.mark.parametrize(("law", "kind", "words"), [
    ("mutable", _Mutable, "frozen LawOptions dataclass"),
    ("nodefault", _NoDefault, "no default"),
    ("density", _Fine, "taken"),  # a shared parameter's name
    ("updated", _Fine, "taken"),  # a method of Params
    ("sgta", _Fine, "taken"),
    ("two words", _Fine, "identifier"),
])
def test_options_blocks_that_would_break_params_are_refused(monkeypatch, law, kind, words):
    """A bad block or a taken name is refused at registration.

    A block that is not a frozen LawOptions dataclass or lacks a default, or a name that
    is taken, is refused before any Params is built with it.
    """
    monkeypatch.setattr(params_module, "_OPTION_TYPES", dict(params_module._OPTION_TYPES))
    with pytest.raises(ValueError, match=words):
        register_options(law, kind)


@pytest.mark.parametrize("module", ["params", "options", "ranges"])
def test_params_module_names_no_law(module: str) -> None:
    """The parameters' modules know no law by name outside their docstrings.

    So a new law needs no edit there (params.py, and the base of the blocks and the
    shared fields' ranges it re-exports).
    """
    path = ROOT / "ripna_events" / "model" / f"{module}.py"
    tree = ast.parse(path.read_text(encoding="utf-8"))
    docstrings = {id(node.body[0].value) for node in ast.walk(tree)
                  if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef)
                  and node.body and isinstance(node.body[0], ast.Expr)}
    words: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            words |= set(re.findall(r"[a-z]+", node.id.lower()))
        elif isinstance(node, ast.Attribute):
            words |= set(re.findall(r"[a-z]+", node.attr.lower()))
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) \
                and id(node) not in docstrings:
            words |= set(re.findall(r"[a-z]+", node.value.lower()))
    assert not words & {name for name in LAWS if name != "none"}
