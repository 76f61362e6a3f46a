"""The default test run collects every docstring example of the package exactly once."""

from __future__ import annotations

import ast
import doctest
import subprocess
import sys
from pathlib import Path

import ripna_events

ROOT = Path(__file__).parents[1]
PACKAGE = ROOT / "ripna_events"


Documented = ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef


def _documented(node: Documented, prefix: str) -> list[tuple[str, str]]:
    """List (qualified name, docstring) for ``node`` and the classes and functions in it.

    The same objects doctest's finder visits: the module, its classes and functions, and
    the methods and nested classes of classes (not functions defined inside functions).
    """
    found = []
    doc = ast.get_docstring(node, clean=False)
    if doc:
        found.append((prefix, doc))
    if isinstance(node, ast.Module | ast.ClassDef):
        for child in node.body:
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                found += _documented(child, f"{prefix}.{child.name}")
    return found


def _source_examples() -> set[str]:
    """Name every docstring with an example in the package's sources."""
    parser = doctest.DocTestParser()
    names = set()
    for path in sorted(PACKAGE.rglob("*.py")):
        if path.name == "__main__.py":  # pytest never imports it: it would run the CLI
            continue
        parts = path.relative_to(ROOT).with_suffix("").parts
        module = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        tree = ast.parse(path.read_text(encoding="utf-8"))
        names |= {name for name, doc in _documented(tree, module) if parser.get_examples(doc)}
    return names


def test_every_docstring_example_is_collected_once():
    """The run collects one doctest per docstring with examples, compiled module or not."""
    assert Path(ripna_events.__file__).parent == PACKAGE  # the checkout under test
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-o", "addopts=",
         "--doctest-modules", "-p", "no:cacheprovider", "ripna_events"],
        cwd=ROOT, capture_output=True, text=True, check=True).stdout
    collected = [line.split("::", 1)[1] for line in out.splitlines() if "::" in line]
    assert len(collected) == len(set(collected))
    assert set(collected) == _source_examples()


def test_the_source_scan_sees_compiled_and_plain_modules():
    """The expected set names examples of compiled modules and of plain ones alike."""
    names = _source_examples()
    assert "ripna_events.geometry.zem.predict" in names  # compiled
    assert "ripna_events.laws.sgta.decide" in names  # plain Python
    assert "ripna_events" in names  # a package docstring
