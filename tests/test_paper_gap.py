"""The factor study of the paper's Table I: its readings, its quick run, its score, its resume."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from analysis import paper_gap
from ripna_events.app.runner import run_one
from ripna_events.model.metrics import Incident
from ripna_events.model.params import Params


@pytest.mark.parametrize("engine", ["event", "stepped"])
def test_todays_readings_are_the_runs_own_metrics(engine: str) -> None:
    """Today's counting and efficiency readings give the run's metrics exactly."""
    res = run_one(Params(density=20, window=600.0, dt=1.0), 1, engine=engine)
    nm = dict(zip(paper_gap.NM_READINGS, paper_gap.near_miss_readings(res), strict=True))
    eff = dict(zip(paper_gap.EFF_READINGS, paper_gap.efficiency_readings(res), strict=True))
    m = res.metrics
    assert nm[paper_gap.BASE_NM] == m.near_misses
    assert nm["intervals|not-spawn-born|window"] == m.near_misses - m.near_misses_spawn_born
    assert nm["pairs|all|window"] == m.distinct_pairs
    assert eff[paper_gap.BASE_EFF] == m.efficiency
    assert nm["intervals|all|with-ramp"] >= m.near_misses
    if engine == "stepped":  # its incidents are already runs of 1 s samples
        assert nm["samples|all|window"] == m.near_misses


def test_sampled_counting_merges_close_incidents_and_misses_short_ones() -> None:
    """A 1 s sampler joins incidents with no sample between them and misses one between samples."""
    incs = [Incident(0, 1, 0.2, 2.5, 4.0, 1.0, False, False),
            Incident(0, 1, 2.7, 4.1, 4.0, 3.0, False, False),
            Incident(0, 1, 6.2, 6.9, 4.9, 6.5, False, False),
            Incident(2, 3, 8.0, 8.5, 4.9, 8.0, True, False)]
    assert paper_gap.sampled_runs(incs, 0.0, 10.0, "all") == 2
    assert paper_gap.sampled_runs(incs, 0.0, 10.0, "not-spawn-born") == 1
    assert paper_gap.sampled_runs(incs, 5.0, 10.0, "all") == 1


def test_a_cell_scores_the_paper_against_both_sampling_noises() -> None:
    """A cell's z is (ours - paper) / sqrt(s^2/n + s^2/20), a count's spread floored at its mean."""
    cell = paper_gap.Cell({s: float(v) for s, v in enumerate([1, 2, 3, 2])}, 1.0, "nm")
    sd = math.sqrt(2.0 / 3.0)
    var_ours, var_paper = max(sd * sd, 2.0), max(sd * sd, 1.0)
    assert cell.z == pytest.approx(1.0 / math.sqrt(var_ours / 4 + var_paper / 20))
    flat = paper_gap.Cell({0: 0.0, 1: 0.0, 2: 0.0}, 1.35, "nm")
    assert flat.z is not None
    assert flat.z < 0


def test_quick_study_is_stored_read_back_scored_and_resumed(tmp_path: Path, capsys) -> None:
    """--quick writes its runs, reads them back into scored tables, and resumes without flying."""
    out = tmp_path / "gap"
    args = ["--quick", "--window", "300", "--out-dir", str(out), "--quiet"]
    assert paper_gap.main(args) == 0
    rows = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    variants = paper_gap.design(quick=True)
    assert len(rows) == 2 * sum(len(v.densities) for v in variants)
    assert {r["variant"] for r in rows} == {v.key for v in variants}
    tables = paper_gap.stored_report(out)
    assert "| today |" in tables["factors-ripna"]
    assert "| spawn_wait | r_sen |" in tables["factors-ripna"]
    assert tables["verdict-ripna"].startswith("RIPNA: ")
    assert tables["verdict-sgta"].startswith("SGTA: ")
    with (out / "scores.csv").open() as fh:
        scores = list(csv.DictReader(fh))
    ripna = [r for r in scores if r["law"] == "ripna"]
    assert len(ripna) == 3 * len(paper_gap.NM_READINGS) * len(paper_gap.EFF_READINGS) // 2
    assert [float(r["score"]) for r in ripna] == sorted(float(r["score"]) for r in ripna)
    assert json.loads((out / "provenance.json").read_text())["command"].startswith(
        "python -m analysis.paper_gap --quick")
    capsys.readouterr()
    assert paper_gap.main(args) == 2  # neither --resume nor --overwrite: refused
    assert "already holds" in capsys.readouterr().err
    assert paper_gap.main([*args[:-1], "--resume"]) == 0
    assert "0 to fly" in capsys.readouterr().err
    assert paper_gap.stored_report(out) == tables


def test_bad_flags_are_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    """A window or seed count out of range is refused with one line on stderr."""
    assert paper_gap.main(["--quick", "--window", "0", "--out-dir", str(tmp_path)]) == 2
    assert paper_gap.main(["--quick", "--seeds", "0", "--out-dir", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2
    assert all(line.startswith("paper_gap: ") for line in err)
