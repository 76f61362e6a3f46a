"""Sweep files carry their code: resume keeps only complete runs of this code."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

import ripna_events
from analysis import convergence, reproduce_paper
from analysis._report import JsonLines
from ripna_events.app.cli import main
from ripna_events.core import code_digest, code_identity

from .test_analysis import PAPER

SWEEP = ["--density", "2", "--window", "50", "--workers", "1"]
PACKAGE = Path(ripna_events.__file__).parent


def _sweep(tmp_path: Path, runs: int) -> Path:
    out = tmp_path / "runs.jsonl"
    assert main([*SWEEP, "--quiet", "--runs", str(runs), "--out", str(out)]) == 0
    return out


def _lines(path: Path) -> list[dict[str, object]]:
    return [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]


def test_every_line_records_the_version_and_digest_of_its_code(tmp_path: Path) -> None:
    """Each stored run holds ``code``: the package version and the digest of its sources."""
    rows = _lines(_sweep(tmp_path, 2))
    assert [r["code"] for r in rows] == [code_identity()] * 2
    assert code_identity()["version"] == ripna_events.__version__
    assert len(code_identity()["digest"]) == 16


def test_the_digest_follows_the_engine_code_and_nothing_else(tmp_path: Path) -> None:
    """Editing an engine source changes the digest; editing the command line does not."""
    copy = tmp_path / "ripna_events"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("*.so", "*.c", "__pycache__"))
    before = code_digest(copy)
    assert before == code_identity()["digest"]
    with (copy / "app" / "cli.py").open("a", encoding="utf-8") as fh:
        fh.write("\n# a comment\n")
    assert code_digest(copy) == before
    with (copy / "engines" / "event.py").open("a", encoding="utf-8") as fh:
        fh.write("\n# a comment\n")
    assert code_digest(copy) != before


def test_out_on_a_file_with_runs_is_refused_unless_overwrite(tmp_path: Path,
                                                            capsys: pytest.CaptureFixture[str],
                                                            ) -> None:
    """--out on a finished sweep without --resume: exit 2, file kept; --overwrite replaces."""
    out = _sweep(tmp_path, 4)
    before = out.read_bytes()
    capsys.readouterr()
    assert main([*SWEEP, "--quiet", "--runs", "2", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.strip() == (f"ripna_events: error: {out} already holds 4 line(s): --resume "
                           "continues that sweep, --overwrite replaces it")
    assert out.read_bytes() == before
    assert main([*SWEEP, "--quiet", "--runs", "2", "--out", str(out), "--overwrite"]) == 0
    assert [r["seed"] for r in _lines(out)] == [0, 1]


@pytest.mark.parametrize(("tamper", "says"), [
    (lambda r: r.update(code={"version": "0.1.0", "digest": "0" * 16}), "a run of code"),
    (lambda r: r.pop("code"), "no code"),
    (lambda r: r.update(near_misses="3"), "near_misses is '3', not a whole number"),
    (lambda r: r.pop("efficiency"), "no efficiency"),
    (lambda r: r.update(seed="1"), "seed is '1'"),
])
def test_resume_refuses_other_code_or_malformed_rows_before_running(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], tamper: object, says: str) -> None:
    """A row of another code, or missing a field, or of a wrong type: exit 2 naming its line."""
    out = _sweep(tmp_path, 3)
    rows = _lines(out)
    tamper(rows[1])  # type: ignore[operator]
    text = "".join(json.dumps(r, sort_keys=True) + "\n" for r in rows)
    out.write_text(text, encoding="utf-8")
    capsys.readouterr()
    assert main([*SWEEP, "--quiet", "--runs", "5", "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"ripna_events: error: {out}: line 2: ")
    assert says in err
    assert "\n" not in err
    assert out.read_text(encoding="utf-8") == text  # nothing ran, nothing was appended


def test_resume_says_how_many_runs_it_kept(tmp_path: Path,
                                           capsys: pytest.CaptureFixture[str]) -> None:
    """--resume tells stderr how many stored runs it kept and how many it runs."""
    out = _sweep(tmp_path, 2)
    capsys.readouterr()
    assert main([*SWEEP, "--runs", "5", "--out", str(out), "--resume"]) == 0
    assert f"ripna_events: {out}: kept 2 of 5 runs, running 3" in capsys.readouterr().err


def test_an_analysis_script_follows_the_same_rules(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """The paper reproduction refuses to replace or mix runs, as the command line does.

    A second run without --resume is refused, --overwrite replaces, and --resume
    refuses a row of other code, naming its line.
    """
    assert reproduce_paper.main([*PAPER, "--out-dir", str(tmp_path)]) == 0
    runs = tmp_path / "runs.jsonl"
    capsys.readouterr()
    assert reproduce_paper.main([*PAPER, "--out-dir", str(tmp_path)]) == 2
    assert "already holds 6 line(s)" in capsys.readouterr().err
    assert reproduce_paper.main([*PAPER, "--out-dir", str(tmp_path), "--overwrite"]) == 0
    rows = _lines(runs)
    rows[2]["code"] = {"version": "0.0.1", "digest": "f" * 16}
    runs.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    capsys.readouterr()
    assert reproduce_paper.main([*PAPER, "--out-dir", str(tmp_path), "--resume"]) == 2
    assert f"{runs}: line 3: a run of code" in capsys.readouterr().err


def _case(seed: int) -> dict[str, object]:
    """A stored case of the convergence study as compare_case writes it, in brief."""
    answer = {"min_separation": 5.0, "efficiencies": [1.0], "cpu_s": 0.1}
    return {"n": 2, "seed": seed, "rule": "paper", "radius": convergence.RADIUS,
            "reaction": "grid", "event_tau": convergence.EVENT_TAU,
            "check_dt": convergence.CHECK_DT, "coarse": answer, "fine": answer,
            "event": answer, "converged": True, "agrees": True}


def test_the_convergence_study_follows_the_same_rules(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """The convergence study's cases.jsonl follows the sweep files' rules.

    Its lines carry the code; it is refused without --resume or --overwrite; --resume
    keeps the cases of this code and settings, and refuses a case of another launch
    radius or of another code, naming its line.
    """
    cases = tmp_path / "cases.jsonl"
    with JsonLines(cases) as sink:
        for seed in range(3):
            sink.append(_case(seed))
    rows = _lines(cases)
    assert [r["code"] for r in rows] == [code_identity()] * 3
    args = ["--encounters", "0", "--out-dir", str(tmp_path)]  # no case to run
    assert convergence.main(args) == 2
    assert "cases.jsonl already holds 3 line(s)" in capsys.readouterr().err
    assert convergence.main([*args, "--resume"]) == 0
    for change, says in [({"radius": 99.0}, "line 2: radius is 99.0"),
                         ({"code": None}, "line 2: a run of no code")]:
        bad = [rows[0], {**rows[1], **change}, rows[2]]
        cases.write_text("".join(json.dumps(r) + "\n" for r in bad), encoding="utf-8")
        capsys.readouterr()
        assert convergence.main([*args, "--resume"]) == 2
        assert f"{cases}: {says}" in capsys.readouterr().err
    assert convergence.main([*args, "--overwrite"]) == 0
    assert cases.read_text(encoding="utf-8") == ""
