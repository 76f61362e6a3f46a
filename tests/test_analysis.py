"""The analysis scripts resume a killed study from runs.jsonl to the same tables."""

from __future__ import annotations

import csv
import json
import statistics
from pathlib import Path

import pytest

from analysis import compare_engines, compare_laws, reproduce_paper
from ripna_events.app.store import read_rows

PAPER = ["--tables", "1", "--figs", "", "--densities", "4", "--configs", "ripna,none",
         "--seeds", "3", "--workers", "1", "--quiet", "--no-plot"]
COMPARE = ["--seeds", "3", "--densities", "3", "--window", "100", "--taus", "0.5,1",
           "--dts", "0.5", "--workers", "1", "--no-plot"]
TIMING = ("wall_s", "cpu_s", "replay_s")


def _tear(path: Path, keep: int) -> None:
    """Keep the first ``keep`` lines of a sweep file and half of the next one."""
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    path.write_text("".join(lines[:keep]) + lines[keep][: len(lines[keep]) // 2],
                    encoding="utf-8")


def test_resumed_paper_reproduction_writes_identical_tables(tmp_path, capsys):
    """A reproduction cut mid-line and resumed gives the uninterrupted Table I, byte for byte."""
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert reproduce_paper.main([*PAPER, "--out-dir", str(whole)]) == 0
    assert reproduce_paper.main([*PAPER, "--out-dir", str(cut)]) == 0
    _tear(cut / "runs.jsonl", 2)
    capsys.readouterr()
    assert reproduce_paper.main([*PAPER, "--out-dir", str(cut), "--resume"]) == 0
    assert "torn" in capsys.readouterr().err
    for name in ("table1.md", "table1.csv"):
        assert (cut / name).read_bytes() == (whole / name).read_bytes()
    rows = read_rows(cut / "runs.jsonl").rows
    assert sorted((r["config"], r["seed"]) for r in rows) == sorted(
        (c, s) for c in ("ripna", "none") for s in range(3))


def test_paper_resume_refuses_runs_made_with_other_parameters(tmp_path, capsys):
    """A stored cell whose parameters differ is exit 2 naming the field, not reused."""
    out = tmp_path / "paper"
    assert reproduce_paper.main([*PAPER, "--out-dir", str(out)]) == 0
    path = out / "runs.jsonl"
    rows = [json.loads(line) for line in path.read_text(encoding="utf-8").splitlines()]
    rows[0]["params"]["ripna"]["lam"] = 0.75
    path.write_text("".join(json.dumps(r) + "\n" for r in rows), encoding="utf-8")
    capsys.readouterr()
    assert reproduce_paper.main([*PAPER, "--out-dir", str(out), "--resume"]) == 2
    assert "ripna.lam (stored 0.75, now 0.5)" in capsys.readouterr().err


def _untimed(summary: list[dict]) -> list[dict]:
    return [{k: v for k, v in s.items() if k not in TIMING} for s in summary]


def test_resumed_engine_comparison_gives_the_same_summary(tmp_path, capsys):
    """compare_engines cut mid-line and resumed gives the uninterrupted runs and summary."""
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert compare_engines.main([*COMPARE, "--out-dir", str(whole)]) == 0
    assert compare_engines.main([*COMPARE, "--out-dir", str(cut)]) == 0
    _tear(cut / "runs.jsonl", 3)  # three of four event runs kept; the rest run again
    assert compare_engines.main([*COMPARE, "--out-dir", str(cut), "--resume"]) == 0
    capsys.readouterr()
    a = json.loads((whole / "compare_engines.json").read_text(encoding="utf-8"))
    b = json.loads((cut / "compare_engines.json").read_text(encoding="utf-8"))
    assert _untimed(a["summary"]) == _untimed(b["summary"])
    strip = [{k: v for k, v in r.items() if k not in TIMING} for r in a["runs"]]
    assert strip == [{k: v for k, v in r.items() if k not in TIMING} for r in b["runs"]]
    for tau in a["match"]:
        for kind in ("interval", "paired"):
            assert a["match"][tau][kind]["match"] == b["match"][tau][kind]["match"]
    assert len(read_rows(cut / "runs.jsonl").rows) == len(a["runs"])


LAWS_QUICK = ["--seeds", "2", "--densities", "4", "--window", "150", "--workers", "1",
              "--quiet"]


def test_law_comparison_runs_every_law_and_resumes_to_the_same_table(tmp_path, capsys):
    """The quick comparison runs every law on the same seeds, and resumes exactly.

    Cut mid-line and resumed, it writes the same table, and its per-run CSV records seed
    and parameters.
    """
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    assert compare_laws.main([*LAWS_QUICK, "--out-dir", str(whole)]) == 0
    assert (whole / "compare_laws.png").exists()
    assert compare_laws.main([*LAWS_QUICK, "--no-plot", "--out-dir", str(cut)]) == 0
    _tear(cut / "runs.jsonl", 5)
    capsys.readouterr()
    assert compare_laws.main([*LAWS_QUICK, "--no-plot", "--out-dir", str(cut), "--resume"]) == 0
    assert "torn" in capsys.readouterr().err

    def untimed(path):  # the CPU-time column aside
        rows = path.read_text(encoding="utf-8").splitlines()
        return [row.rsplit("|", 4)[0] for row in rows]

    assert untimed(cut / "compare_laws.md") == untimed(whole / "compare_laws.md")
    rows = read_rows(cut / "runs.jsonl").rows
    assert sorted((r["config"], r["seed"]) for r in rows) == sorted(
        (c, s) for c in compare_laws.CONFIGS for s in range(2))
    assert {r["params"]["law"] for r in rows} == {"none", "ripna", "sgta", "mvp", "vo"}
    lines = (cut / "runs.csv").read_text(encoding="utf-8").splitlines()
    assert len(lines) == 1 + 2 * len(compare_laws.CONFIGS)
    assert lines[0].startswith("config,law,density,seed,")
    assert "gradient" in (cut / "runs.csv").read_text(encoding="utf-8")


def test_law_comparison_pairs_each_law_against_ripna(tmp_path):
    """compare_laws_paired: RIPNA (paper rule) - SGTA per seed; mean = difference of means."""
    out = tmp_path / "paired"
    argv = ["--seeds", "4", "--densities", "8", "--window", "800", "--workers", "1",
            "--quiet", "--no-plot", "--configs", "ripna,sgta", "--out-dir", str(out)]
    assert compare_laws.main(argv) == 0
    with (out / "runs.csv").open(encoding="utf-8") as f:
        runs = list(csv.DictReader(f))
    with (out / "compare_laws_paired.csv").open(encoding="utf-8") as f:
        (row,) = list(csv.DictReader(f))
    assert row["difference"] == "RIPNA (paper rule) - SGTA"
    assert all(r["near_misses"] != "" and r["efficiency"] != "" for r in runs)
    for key, column, scale in (("near_misses", "near misses", 1.0),
                               ("efficiency", "efficiency %", 100.0)):
        mean = {c: statistics.fmean(float(r[key]) for r in runs if r["config"] == c)
                for c in ("ripna", "sgta")}
        shown = float(row[column].split(" [")[0])
        assert shown == pytest.approx(scale * (mean["ripna"] - mean["sgta"]), abs=0.005 + 1e-9)


def test_law_comparison_refuses_unknown_laws(capsys):
    """An unknown law column is exit 2 with one line."""
    assert compare_laws.main(["--configs", "ripna,telepathy", "--no-plot"]) == 2
    assert "telepathy" in capsys.readouterr().err
