"""The docs' generated blocks match the data they are rendered from (analysis/docs.py)."""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest

from analysis import docs
from ripna_events.app import cli

ROOT = Path(__file__).resolve().parent.parent


def _copy_pages(tmp_path: Path) -> Path:
    for page in docs.PAGES:
        (tmp_path / page).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ROOT / page, tmp_path / page)
    return tmp_path


def test_every_generated_block_matches_its_data(capsys):
    """``python -m analysis.docs --check`` passes on the pages as committed."""
    assert docs.main(["--check"]) == 0, capsys.readouterr().err


def test_every_page_marks_its_blocks_and_the_validation_page_at_least_ten():
    """Every block named in a page exists; validation.md holds ten or more, sgta.md four."""
    counts = {}
    for page in docs.PAGES:
        found = docs.spans((ROOT / page).read_text(encoding="utf-8").split("\n"), page)
        assert all(s.name in docs.BLOCKS for s in found), page
        counts[page] = len(found)
    assert counts["docs/validation.md"] >= 10
    assert counts["README.md"] == 2  # the sample table and the results at a glance
    assert counts["docs/sgta.md"] >= 4


def test_an_edited_generated_number_fails_the_check(tmp_path, capsys):
    """Changing one digit inside a generated table makes --check exit 1, naming where."""
    root = _copy_pages(tmp_path)
    page = root / "docs" / "validation.md"
    lines = page.read_text(encoding="utf-8").split("\n")
    span = next(s for s in docs.spans(lines, "docs/validation.md") if s.name == "paper/table1")
    k = next(j for j in range(span.first, span.end) if "| 20 | SGTA |" in lines[j])
    lines[k] = lines[k].replace("2.60 [1.96, 3.45]", "2.61 [1.96, 3.45]", 1)
    assert "2.61 [1.96" in lines[k]
    page.write_text("\n".join(lines), encoding="utf-8")
    assert docs.main(["--check", "--root", str(root)]) == 1
    err = capsys.readouterr().err
    assert f"docs/validation.md: block paper/table1 differs at line {k + 1}" in err
    assert "2.61 [1.96, 3.45]" in err
    assert "2.60 [1.96, 3.45]" in err


def test_the_rewrite_restores_an_edited_block(tmp_path):
    """``python -m analysis.docs`` rewrites an edited block from its data."""
    root = _copy_pages(tmp_path)
    page = root / "README.md"
    text = page.read_text(encoding="utf-8")
    page.write_text(text.replace("distinct pairs in near miss                         6",
                                 "distinct pairs in near miss                         7"),
                    encoding="utf-8")
    assert docs.main(["--root", str(root)]) == 0
    assert page.read_text(encoding="utf-8") == text


@pytest.mark.parametrize(("text", "message"), [
    (f"a\n{docs.PREFIX}paper/table1 -->\n| 1 |\n", "has no '<!-- end generated -->' line"),
    (f"a\n{docs.END}\n", "an end line with no block open"),
    (f"{docs.PREFIX}no/such -->\nx\n{docs.END}\n", "no block named 'no/such'"),
])
def test_a_malformed_page_is_refused(tmp_path, capsys, text, message):
    """A block without its end, a stray end or an unknown name: one line, exit 2."""
    root = _copy_pages(tmp_path)
    (root / "docs" / "sgta.md").write_text(text, encoding="utf-8")
    assert docs.main(["--check", "--root", str(root)]) == 2
    err = capsys.readouterr().err
    assert message in err
    assert "Traceback" not in err


TIMING = re.compile(r"^(wall|CPU) time per run")


def test_the_readme_sample_is_what_the_first_command_prints(capsys):
    """A fresh run of the README's first command prints its sample table, timings aside."""
    readme = (ROOT / "README.md").read_text(encoding="utf-8").split("\n")
    span = next(s for s in docs.spans(readme, "README.md") if s.name == "readme/sample")
    block = readme[span.first:span.end]
    shown = block[block.index("```text") + 1:block.index("```")]
    assert cli.main(["--density", "60", "--quiet"]) == 0
    fresh = capsys.readouterr().out.rstrip("\n").split("\n")
    assert len(fresh) == len(shown)
    assert ([line for line in fresh if not TIMING.match(line)]
            == [line for line in shown if not TIMING.match(line)])
