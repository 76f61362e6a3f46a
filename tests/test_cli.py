"""The command line: exit codes, one-line errors, JSON and JSON-lines output, scenarios.

Runs here are tiny (a few aircraft, a window of 100-200 s) so the whole module is quick.
"""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ripna_events.app.cli import main
from ripna_events.app.runner import SUMMARY_FIELDS
from ripna_events.laws import LAWS

QUICK = ["--density", "4", "--window", "100"]
HEAD_ON_JSON = {"flights": [
    {"x": -50, "y": 0, "dest_x": 50, "dest_y": 0},
    {"x": 50, "y": 0, "dest_x": -50, "dest_y": 0},
]}
HEAD_ON_CSV = "x,y,dest_x,dest_y\n-50,0,50,0\n50,0,-50,0\n"


def usage_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Run main, expect exit code 2 with exactly one stderr line; return that line."""
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, err
    assert out == ""
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("ripna_events: error:")
    return lines[0]


def write(tmp_path: Path, name: str, text: str | bytes) -> str:
    """A scenario file in the test's folder; its path as a string."""
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return str(path)


def run_json(capsys: pytest.CaptureFixture[str], argv: list[str]) -> dict:
    """Run main with --json and return the parsed document (exit code must be 0)."""
    code = main([*argv, "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


# ---------------------------------------------------------------------------------------
# bad input: exit code 2, one line, no traceback
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize(("argv", "words"), [
    (["--density", "-5"], "density"),
    (["--density", "0"], "density"),
    (["--density", "many"], "density"),
    (["--pos-noise", "-0.1"], "pos_noise"),
    (["--heading-noise", "-1"], "heading_noise"),
    (["--law", "telepathy"], "unknown law"),
    (["--engine", "warp"], "unknown engine"),
    (["--rule", "sideways"], "rule"),
    (["--tau", "0"], "tau"),
    (["--window", "nan"], "window"),
    (["--runs", "0"], "--runs"),
    (["--workers", "0"], "--workers"),
    (["--set", "warp_factor=9"], "--set"),
    (["--set", "tau"], "--set"),
    (["--set", "tau=soon"], "tau"),
    (["--set", "density=2.5"], "density"),
    (["--set", "sgta_social=maybe"], "sgta_social"),
    (["--scheduler", "bogus"], "--scheduler"),
    (["--seed=--"], "--seed"),
    (["--vs", "ripna"], "another law"),
    (["--law", "sgta", "--vs", "sgta"], "another law"),
    (["--vs", "telepathy"], "--vs: unknown law"),
    (["--vs", "sgta", "--out", "runs.jsonl"], "--out"),
    (["--vs", "sgta", "--out", "runs.jsonl", "--resume"], "--out"),
    (["--vs", "sgta", "--replay", "run.html"], "--replay"),
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_bad_arguments_exit_2_with_one_line(capsys, argv, words):
    """Each bad argument gives exit code 2 and one stderr line that names it."""
    assert words in usage_error(capsys, [*QUICK, *argv])


SCENARIOS = {
    "bad JSON": ("s.json", '{"flights": [{"x": 0,'),
    "missing field": ("s.json", '{"flights": [{"x": 0, "y": 0, "dest_x": 10}]}'),
    "non-numeric JSON": ("s.json", '{"flights": [{"x": "west", "y": 0, "dest_x": 10, '
                                   '"dest_y": 0}]}'),
    "non-numeric CSV": ("s.csv", "x,y,dest_x,dest_y\n0,0,ten,0\n"),
    "missing CSV column": ("s.csv", "x,y,dest_x\n0,0,10\n"),
    "starts at its destination": ("s.json", '{"flights": [{"x": 3, "y": 4, "dest_x": 3, '
                                            '"dest_y": 4}]}'),
    "starts inside the capture circle": ("s.csv", "x,y,dest_x,dest_y\n0,0,0.5,0\n"),
    "no flights": ("s.json", '{"flights": []}'),
    "header only": ("s.csv", "x,y,dest_x,dest_y\n"),
    "not a list": ("s.json", '{"flights": 3}'),
    "not an object": ("s.json", "[1, 2]"),
    "unknown field": ("s.json", '{"flights": [{"x": 0, "y": 0, "dest_x": 10, "dest_y": 0, '
                                '"altitude": 3}]}'),
    "negative speed": ("s.csv", "x,y,dest_x,dest_y,speed\n0,0,10,0,-500\n"),
    "negative spawn time": ("s.csv", "x,y,dest_x,dest_y,spawn_time\n0,0,10,0,-5\n"),
    "infinite coordinate": ("s.json", '[{"x": 0, "y": 0, "dest_x": 1e400, "dest_y": 0}]'),
}


@pytest.mark.parametrize("case", sorted(SCENARIOS))
def test_malformed_scenarios_exit_2_with_one_line(capsys, tmp_path, case):
    """A scenario file that cannot be flown gives exit code 2 and one stderr line."""
    name, text = SCENARIOS[case]
    usage_error(capsys, ["--scenario", write(tmp_path, name, text)])


def test_missing_scenario_file_exits_2(capsys, tmp_path):
    """A scenario path that does not exist gives exit code 2 and one line."""
    assert "cannot read" in usage_error(capsys, ["--scenario", str(tmp_path / "gone.json")])


def test_out_in_a_missing_folder_exits_2(capsys, tmp_path):
    """--out into a folder that does not exist gives exit code 2 before any run."""
    usage_error(capsys, [*QUICK, "--out", str(tmp_path / "no" / "runs.jsonl")])


@pytest.mark.parametrize("text", ["x,y,dest_x,dest_y\n0,0,10,0,5\n",
                                  "x,y,dest_x,dest_y,foo\n0,0,10,0,5,6\n"])
def test_ragged_csv_row_exits_2(capsys, tmp_path, text):
    """A CSV row longer than its header gives exit code 2 and one line."""
    # regression: the surplus values sat under the key None and naming them raised
    usage_error(capsys, ["--scenario", write(tmp_path, "s.csv", text)])


def test_binary_scenario_file_exits_2(capsys, tmp_path):
    """A scenario file that is not UTF-8 text gives exit code 2 and one line."""
    usage_error(capsys, ["--scenario", write(tmp_path, "s.json", b"\xff\xfe\x00{")])


def test_negative_seed_exits_2(capsys):
    """--seed -1 gives exit code 2 and one line (seeds are non-negative integers)."""
    usage_error(capsys, [*QUICK, "--seed", "-1"])


def test_simulation_failure_exits_1_with_one_line(capsys, tmp_path):
    """A run stopped by the Zeno guard gives exit code 1 and one stderr line."""
    path = write(tmp_path, "s.json", json.dumps(HEAD_ON_JSON))
    code = main(["--scenario", path, "--set", "max_events_per_instant=1", "--json"])
    out, err = capsys.readouterr()
    assert code == 1
    assert out == ""
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert "simulation failed" in err
    assert "Zeno" in err


# ---------------------------------------------------------------------------------------
# output
# ---------------------------------------------------------------------------------------

def test_json_output_is_one_document_with_params_runs_and_summary(capsys):
    """--json prints one JSON document: params, one entry per run, and the summary."""
    doc = run_json(capsys, [*QUICK, "--runs", "2", "--seed", "3", "--quiet"])
    assert set(doc) == {"params", "runs", "summary"}
    assert doc["params"]["density"] == 4
    assert doc["params"]["seeds"] == [3, 4]
    assert doc["params"]["law"] == "ripna"
    assert len(doc["runs"]) == 2
    for run, seed in zip(doc["runs"], (3, 4), strict=True):
        assert run["seed"] == seed
        assert {"near_misses", "efficiency", "wall_s", "cpu_s", "events"} <= set(run)
        assert run["event_counts"]["repairs"] == 0
    assert {"near_misses", "efficiency", "wall_s"} <= set(doc["summary"])
    nm = doc["summary"]["near_misses"]
    assert set(nm) == {"mean", "low", "high", "n", "method", "note"}
    assert (nm["low"], nm["high"], nm["method"]) == (None, None, "log-t")  # 2 runs: too few
    assert nm["note"] == "n < 3: too few runs for an interval"


def test_out_writes_one_json_line_per_run(capsys, tmp_path):
    """--out FILE.jsonl writes one line per run, each with params, incidents and flights.

    The lines come in the order the runs finish.
    """
    out = tmp_path / "runs.jsonl"
    assert main([*QUICK, "--runs", "3", "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    lines = out.read_text(encoding="utf-8").splitlines()
    assert len(lines) == 3
    rows = [json.loads(line) for line in lines]
    assert sorted(r["seed"] for r in rows) == [0, 1, 2]
    for row in rows:
        assert {"params", "incidents", "flights", "near_misses"} <= set(row)
        assert row["params"]["density"] == 4


@pytest.mark.parametrize(("name", "text"), [("head_on.json", json.dumps(HEAD_ON_JSON)),
                                        ("head_on.csv", HEAD_ON_CSV)])
def test_scenario_files_run(capsys, tmp_path, name, text):
    """A JSON and a CSV scenario of the head-on pair fly it: one near miss without RIPNA."""
    path = write(tmp_path, name, text)
    quiet = run_json(capsys, ["--scenario", path, "--law", "none"])
    run = quiet["runs"][0]
    assert quiet["params"]["scenario"] == path
    assert run["near_misses"] == 1
    assert run["spawned"] == 2
    assert run["min_separation"] == pytest.approx(0.0, abs=1e-9)
    assert run["efficiency"] == pytest.approx(1.0, abs=1e-9)
    avoided = run_json(capsys, ["--scenario", path])["runs"][0]
    assert avoided["near_misses"] == 0
    assert avoided["min_separation"] == pytest.approx(6.0, abs=0.01)


def test_scenario_units_are_degrees_and_mph(capsys, tmp_path):
    """A scenario's heading is read in degrees and its speed in mph."""
    text = "x,y,dest_x,dest_y,heading,speed\n0,0,100,0,0,400\n0,0,0,100,,\n"
    path = write(tmp_path, "units.csv", text)
    code = main(["--scenario", path, "--law", "none", "--out", str(tmp_path / "o.jsonl")])
    capsys.readouterr()
    assert code == 0
    row = json.loads((tmp_path / "o.jsonl").read_text(encoding="utf-8"))
    speeds = [f["speed"] * 3600.0 for f in row["flights"]]
    assert speeds == pytest.approx([400.0, 500.0])
    assert all(f["efficiency"] == pytest.approx(1.0, abs=1e-9) for f in row["flights"])


SMALL_RUNS = ["--density", "8", "--window", "400", "--quiet"]
INTERVAL = re.compile(r"\[(-?[\d.e+-]+), (-?[\d.e+-]+)\]")


@pytest.mark.parametrize("runs", [2, 3, 5])
@pytest.mark.parametrize("law", sorted(LAWS))
def test_no_interval_leaves_its_metric_range(capsys, law, runs):
    """Table and --json, every law, 2, 3 and 5 runs: bounds >= 0, efficiency in [0, 1]."""
    doc = run_json(capsys, [*SMALL_RUNS, "--law", law, "--runs", str(runs)])
    for name, est in doc["summary"].items():
        lo_end, hi_end = (0.0, 1.0) if name.startswith("efficiency") else (0.0, math.inf)
        assert est["method"] == ("logit-t" if hi_end == 1.0 else "log-t")
        if est["low"] is None:
            assert est["high"] is None
            assert est["note"]
            continue
        assert runs >= 3
        assert lo_end <= est["low"] <= est["mean"] <= est["high"] <= hi_end, name
    assert main([*SMALL_RUNS, "--law", law, "--runs", str(runs)]) == 0
    lines = capsys.readouterr().out.splitlines()[2:]
    assert len(lines) == len(doc["summary"])
    shown = 0
    for name, line in zip(SUMMARY_FIELDS, lines, strict=True):
        for low, high in INTERVAL.findall(line):
            shown += 1
            assert float(low) >= 0.0, line
            assert not name.startswith("efficiency") or float(high) <= 1.0, line
        if doc["summary"][name]["n"] == 2:
            assert "(n < 3: too few runs for an interval)" in line
    assert shown > 0 or runs == 2


def check_paired(doc: dict, law: str, vs: str) -> None:
    """The paired block's means are the differences of the two laws' means, to 1e-9."""
    assert doc["params"]["law"] == law
    assert doc["vs"]["law"] == vs
    assert [r["seed"] for r in doc["runs"]] == [r["seed"] for r in doc["vs"]["runs"]]
    assert set(doc["paired"]) == set(SUMMARY_FIELDS)
    for name, est in doc["paired"].items():
        a, b = doc["summary"][name], doc["vs"]["summary"][name]
        assert {"mean", "low", "high", "n"} <= set(est)
        assert est["method"] == ("atanh-t" if name.startswith("efficiency") else "t")
        if a["n"] == b["n"] == len(doc["runs"]):
            assert est["n"] == len(doc["runs"])
            assert est["mean"] == pytest.approx(a["mean"] - b["mean"], abs=1e-9), name
        if est["low"] is not None:
            assert est["low"] <= est["mean"] <= est["high"]


def test_vs_flies_both_laws_on_the_same_seeds_and_pairs_them(capsys):
    """--vs: the other law's runs are its own runs of those seeds; paired means are exact."""
    argv = ["--density", "6", "--window", "300", "--runs", "4", "--seed", "2", "--quiet",
            "--workers", "1"]
    doc = run_json(capsys, [*argv, "--law", "ripna", "--vs", "sgta"])
    check_paired(doc, "ripna", "sgta")
    alone = run_json(capsys, [*argv, "--law", "sgta"])

    def untimed(runs: list[dict]) -> list[dict]:
        return [{k: v for k, v in r.items() if k not in ("wall_s", "cpu_s")} for r in runs]

    assert untimed(doc["vs"]["runs"]) == untimed(alone["runs"])
    assert untimed(doc["runs"]) == untimed(run_json(capsys, [*argv, "--law", "ripna"])["runs"])
    assert main([*argv, "--law", "ripna", "--vs", "sgta"]) == 0
    out = capsys.readouterr().out
    assert "ripna - sgta" in out
    assert len(out.splitlines()) == 3 + len(SUMMARY_FIELDS)


@pytest.mark.slow
def test_vs_at_density_20_over_ten_runs_pairs_exactly(capsys):
    """--law ripna --vs sgta --density 20 --runs 10: every paired mean is the difference."""
    doc = run_json(capsys, ["--density", "20", "--runs", "10", "--quiet", "--law", "ripna",
                            "--vs", "sgta"])
    check_paired(doc, "ripna", "sgta")
    assert all(doc["paired"][m]["n"] == 10 for m in ("near_misses", "efficiency"))


def test_human_table_says_its_units(capsys):
    """Without --json the table is printed on stdout and names its units."""
    assert main([*QUICK, "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert "(mi)" in out
    assert "(s)" in out
    assert "density 4" in out
    assert "near misses" in out
    assert "efficiency" in out


def test_help_says_the_units(capsys):
    """--help states the units (miles, seconds, degrees, mph)."""
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    out = capsys.readouterr().out
    assert "miles" in out
    assert "seconds" in out
    assert "degrees" in out
    assert "mph" in out


def test_progress_lines_go_to_stderr_for_several_runs(capsys):
    """--runs 2 prints one progress line per run on stderr; one run or --quiet prints none."""
    assert main([*QUICK, "--runs", "2", "--json", "--workers", "1"]) == 0
    out, err = capsys.readouterr()
    json.loads(out)
    lines = err.strip().splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("run 1/2 done")
    assert lines[1].startswith("run 2/2 done")
    assert main([*QUICK, "--json"]) == 0
    assert capsys.readouterr().err == ""
    assert main([*QUICK, "--runs", "2", "--json", "--quiet", "--workers", "1"]) == 0
    assert capsys.readouterr().err == ""


# ---------------------------------------------------------------------------------------
# crash-safe output and --resume
# ---------------------------------------------------------------------------------------

TIMING = ("wall_s", "cpu_s")


def untimed(doc: dict) -> dict:
    """A --json document without its wall and CPU times (which no two runs share)."""
    runs = [{k: v for k, v in r.items() if k not in TIMING} for r in doc["runs"]]
    summary = {k: v for k, v in doc["summary"].items() if k not in TIMING}
    return {"params": doc["params"], "runs": runs, "summary": summary}


@pytest.mark.parametrize("where", ["folder", "missing parent", "parent is a file"])
def test_unusable_out_exits_2_before_any_run(capsys, tmp_path, where):
    """--out naming a folder, a missing folder or a file's child gives exit 2 at once."""
    (tmp_path / "plain.txt").write_text("x", encoding="utf-8")
    out = {"folder": str(tmp_path) + "/", "missing parent": str(tmp_path / "no" / "r.jsonl"),
           "parent is a file": str(tmp_path / "plain.txt" / "r.jsonl")}[where]
    # a sweep that would take minutes: the error must come before it starts
    usage_error(capsys, ["--density", "200", "--runs", "50", "--out", out])


def test_resume_needs_out(capsys):
    """--resume without --out gives exit 2 and one line."""
    assert "--out" in usage_error(capsys, [*QUICK, "--resume"])


def test_resume_after_a_torn_line_equals_an_uninterrupted_sweep(capsys, tmp_path):
    """A sweep file cut mid-line resumes to the --json document of one uninterrupted run."""
    whole = untimed(run_json(capsys, [*QUICK, "--runs", "4", "--quiet", "--workers", "1"]))
    out = tmp_path / "runs.jsonl"
    assert main([*QUICK, "--runs", "4", "--quiet", "--workers", "2", "--out", str(out)]) == 0
    capsys.readouterr()
    lines = out.read_text(encoding="utf-8").splitlines(keepends=True)
    out.write_text(lines[0] + lines[1][: len(lines[1]) // 2], encoding="utf-8")
    code = main([*QUICK, "--runs", "4", "--workers", "2", "--out", str(out), "--resume",
                 "--json", "--quiet"])
    stdout, err = capsys.readouterr()
    assert code == 0
    assert "torn" in err
    assert "Traceback" not in err
    assert untimed(json.loads(stdout)) == whole
    rows = [json.loads(line) for line in out.read_text(encoding="utf-8").splitlines()]
    assert sorted(r["seed"] for r in rows) == [0, 1, 2, 3]


def test_resume_runs_only_the_missing_seeds(capsys, tmp_path):
    """Resuming a finished sweep with more runs keeps the stored lines and adds the rest."""
    out = tmp_path / "runs.jsonl"
    assert main([*QUICK, "--runs", "2", "--quiet", "--workers", "1", "--out", str(out)]) == 0
    capsys.readouterr()
    before = out.read_text(encoding="utf-8")
    doc = run_json(capsys, [*QUICK, "--runs", "3", "--workers", "1", "--out", str(out),
                            "--resume"])
    after = out.read_text(encoding="utf-8")
    assert after.startswith(before)  # stored lines are not rewritten
    assert len(after.splitlines()) == 3
    assert [r["seed"] for r in doc["runs"]] == [0, 1, 2]
    stored = [json.loads(line) for line in before.splitlines()]
    assert [r["wall_s"] for r in doc["runs"][:2]] == [r["wall_s"] for r in stored]


def test_resume_with_other_parameters_exits_2_naming_them(capsys, tmp_path):
    """Stored runs made with other parameters give exit 2 naming the fields."""
    out = tmp_path / "runs.jsonl"
    assert main([*QUICK, "--quiet", "--out", str(out)]) == 0
    capsys.readouterr()
    before = out.read_text(encoding="utf-8")
    line = usage_error(capsys, [*QUICK, "--lam", "0.7", "--law", "none", "--out", str(out),
                                "--resume"])
    assert "lam" in line
    assert "law" in line
    assert out.read_text(encoding="utf-8") == before  # the file is left alone


def test_a_sweep_killed_with_sigkill_resumes_to_the_uninterrupted_result(capsys, tmp_path):
    """Killing a real sweep process part-way (-9), then --resume, gives the same document."""
    sweep = ["--density", "16", "--window", "1500", "--runs", "4", "--workers", "1"]
    whole = untimed(run_json(capsys, [*sweep, "--quiet"]))
    out = tmp_path / "runs.jsonl"
    proc = subprocess.Popen([sys.executable, "-m", "ripna_events.run", *sweep, "--quiet",
                             "--out", str(out)], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline and proc.poll() is None:
            if out.exists() and out.read_bytes().count(b"\n") >= 1:
                break
            time.sleep(0.005)
        proc.send_signal(signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
        assert proc.stderr is not None
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL  # killed, not finished
    kept = out.read_bytes().count(b"\n")
    assert 1 <= kept < 4
    doc = run_json(capsys, [*sweep, "--quiet", "--out", str(out), "--resume"])
    assert untimed(doc) == whole
    assert out.read_bytes().count(b"\n") == 4
