"""Every ```python snippet in README.md and docs/*.md runs (docs must match the code)."""

from __future__ import annotations

import re
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"```python\n(.*?)```", re.S)


def _snippets() -> list[tuple[str, str]]:
    out = []
    for path in DOCS:
        for k, code in enumerate(FENCE.findall(path.read_text(encoding="utf-8"))):
            out.append((f"{path.name}#{k}", code))
    return out


@pytest.mark.parametrize(("where", "code"), _snippets(), ids=[w for w, _ in _snippets()])
def test_doc_snippet_runs(where: str, code: str) -> None:
    """The snippet executes without error, as a module of its own.

    A snippet that defines a dataclass, such as a law's options block, needs its module
    in sys.modules.
    """
    module = types.ModuleType("__doc_snippet__")
    sys.modules[module.__name__] = module
    try:
        exec(compile(code, where, "exec"), module.__dict__)
    finally:
        del sys.modules[module.__name__]


def test_docs_have_snippets() -> None:
    """The README carries at least one runnable Python example."""
    assert any(w.startswith("README.md") for w, _ in _snippets())


def test_cli_reference_lists_every_parameter_range() -> None:
    """The range tables of docs/cli.md match every parameter's range, default and unit.

    That is the ranges of the shared parameters and of every law's options (by dotted
    name), row for row, with each default.
    """
    import math

    from ripna_events.model.params import default_value, option_ranges, unit_of

    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    found = re.findall(r"^\| `([\w.]+)` \| ([^|]+) \| ([^|]+) \| ([^|]+) \|$", text, re.M)
    rows = {name: (default, bounds) for name, _, default, bounds in found}
    for name, unit, _, _ in found:
        assert unit.strip() == unit_of(name), name
    ranges = option_ranges()
    assert {"ripna.lam", "sgta.q", "mvp.rpz", "vo.lookahead"} <= set(ranges)
    for name, (low, high, closed) in ranges.items():
        top = "pi/2" if math.isclose(high, math.pi / 2) else f"{high:g}"
        want = f"{'[' if closed else '('}{low:g}, {top}{')' if name == 'epsilon' else ']'}"
        default, bounds = rows.get(name, ("", ""))
        assert bounds.strip() == want, name
        assert default.strip() == f"{default_value(name):g}", name
