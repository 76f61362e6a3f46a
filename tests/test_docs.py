"""Every ```python snippet in README.md and docs/*.md runs (docs must match the code)."""

from __future__ import annotations

import re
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
    """The snippet executes without error."""
    exec(compile(code, where, "exec"), {"__name__": "__doc_snippet__"})


def test_docs_have_snippets() -> None:
    """The README carries at least one runnable Python example."""
    assert any(w.startswith("README.md") for w, _ in _snippets())


def test_cli_reference_lists_every_parameter_range() -> None:
    """docs/cli.md's range table matches ripna_events.params.RANGES, row for row."""
    import math

    from ripna_events.params import RANGES, Params

    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    rows = dict(re.findall(r"^\| `(\w+)` \| [^|]+ \| [^|]+ \| ([^|]+) \|$", text, re.M))
    default = Params()
    for name, (low, high, closed) in RANGES.items():
        top = "pi/2" if math.isclose(high, math.pi / 2) else f"{high:g}"
        want = f"{'[' if closed else '('}{low:g}, {top}{')' if name == 'epsilon' else ']'}"
        assert rows.get(name, "").strip() == want, name
        assert f"| `{name}` |" in text
        assert f"| {getattr(default, name):g} |" in text
