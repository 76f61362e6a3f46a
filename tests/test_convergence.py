"""The event engine's tau -> 0 limit against the stepped engine's dt -> 0 limit.

On encounters of three to six aircraft (analysis/convergence.py). Units: miles, seconds.

The tests under the ``validation`` marker (``python -m pytest -m validation``, which CI
runs) are the acceptance tests of the faithful limit. They fly the event engine anew and
compare it with the stepped engine's answers stored in docs/data/convergence (their
``cases.jsonl``), which took about two hours of CPU to compute; together they take a few
minutes on two cores. ``RIPNA_VALIDATION_REFRESH=1`` flies the stepped answers anew
instead (hours); ``python -m analysis.convergence --encounters 50 --workers 2 --out-dir
docs/data/convergence`` recomputes and stores them (``--first 50`` for the held-out
encounters, under docs/data/convergence/heldout). The one case the default reaction is
known to miss is an expected failure, with its figure (docs/validation.md). The other
tests check the study's own logic on stand-in answers, in the default run.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from analysis import convergence
from analysis._report import read_json_lines
from analysis.convergence import (
    EFF_TOL,
    SEP_TOL,
    agree,
    encounter_cases,
    run_cases,
    summary,
    within,
)

STORED = Path(__file__).resolve().parent.parent / "docs" / "data" / "convergence"
REFRESH = os.environ.get("RIPNA_VALIDATION_REFRESH") == "1"
# the converged case that the default reaction misses at tau 0.01 s against dt 0.005 s
KNOWN = (6, 23, "paper")
KNOWN_REASON = ("encounter 6/23 (paper rule): an exact epsilon-handover 6.5 ms after a tick "
                "inside a chattering slide; one efficiency differs by 0.0031 against the "
                "0.003 allowed (docs/validation.md)")


def _stepped(folder: Path) -> list[dict]:
    """The stored cases whose stepped answers the event engine is compared with."""
    return [] if REFRESH else list(read_json_lines(folder / "cases.jsonl"))


def _held_out() -> list[tuple[int, int, str]]:
    """The held-out cases (encounters from 50 on) whose stepped answers are stored."""
    return [(r["n"], r["seed"], r["rule"]) for r in _stepped(STORED / "heldout")]


@pytest.fixture(scope="module")
def grid_rows():
    """The 100 cases with the default reaction; their stepped answers serve every test."""
    return run_cases(encounter_cases(50), workers=2, stepped=_stepped(STORED))


def _differing(rows):
    converged = [r for r in rows if r["converged"]]
    assert converged, "no encounter whose stepped answer converged"
    return [r for r in converged if not (r["d_sep"] <= SEP_TOL and r["d_eff"] <= EFF_TOL)]


def _key(row):
    return row["n"], row["seed"], row["rule"]


@pytest.mark.validation
def test_event_limit_is_the_stepped_limit_on_fifty_encounters(grid_rows):
    """Event engine at tau 0.01 s and stepped at dt 0.005 s agree on 50 encounters x 2 rules.

    They agree wherever the stepped answer has converged (over dt 0.01, 0.005 and
    0.0025 s), the known case aside (the next test).
    """
    bad = [r for r in _differing(grid_rows) if _key(r) != KNOWN]
    assert not bad, summary(bad)


@pytest.mark.validation
@pytest.mark.xfail(strict=True, reason=KNOWN_REASON)
def test_the_known_case_agrees_at_tau_equal_to_twice_the_step(grid_rows):
    """The one converged case the default reaction misses (expected to fail, strictly)."""
    row = next(r for r in grid_rows if _key(r) == KNOWN)
    assert row["converged"]
    assert within(row["d_sep"], row["d_eff"]), f"{row['d_sep']:.4f} mi, {row['d_eff']:.4f}"


@pytest.mark.validation
def test_synchronous_event_limit_is_the_stepped_limit_on_fifty_encounters(grid_rows):
    """The same with reaction = "synchronous" (the same stepped answers)."""
    rows = run_cases(encounter_cases(50), workers=2, stepped=grid_rows, reaction="synchronous")
    bad = _differing(rows)
    assert not bad, summary(bad)


@pytest.mark.validation
def test_event_limit_is_the_finest_stepped_answer_on_fifty_encounters(grid_rows):
    """Event engine at tau 0.01 s against the stepped engine's finest step, dt 0.0025 s.

    A converged case is one whose stepped answer survives two halvings, so the answer at
    the finest step is the closest to the stepped engine's limit; the first test compares
    with the step before it, as the issue that asked for it does.
    """
    converged = [r for r in grid_rows if r["converged"]]
    assert converged, "no encounter whose stepped answer converged"
    bad = [r for r in converged if not within(*agree(r["event"], r["check"]))]
    assert not bad, summary(bad)


@pytest.mark.validation
def test_default_event_limit_at_half_the_period_on_fifty_encounters(grid_rows):
    """The default reaction at tau 0.005 s against the stepped engine at dt 0.005 s.

    With tau halved the gaps shrink (docs/validation.md): the event engine approaches
    the stepped engine's limit, as the first test asks at tau 0.01 s.
    """
    rows = run_cases(encounter_cases(50), workers=2, stepped=grid_rows, event_tau=0.005)
    assert all(r["event_tau"] == 0.005 for r in rows)
    bad = _differing(rows)
    assert not bad, summary(bad)


@pytest.mark.validation
def test_event_limit_on_held_out_encounters():
    """The first test on encounters from 50 on, which no fix of the engine was traced on."""
    cases = _held_out() if not REFRESH else encounter_cases(50, 50)
    assert cases, "no stored held-out case"
    rows = run_cases(cases, workers=2, stepped=_stepped(STORED / "heldout"))
    bad = _differing(rows)
    assert not bad, summary(bad)


def _fake_fly(answers):
    """A stand-in for convergence.fly: the given answer per (engine, step), counting calls."""
    calls = []

    def fly(n, seed, rule, engine, step, radius=20.0, reaction="grid"):
        calls.append((engine, step))
        sep, eff = answers[(engine, step)]
        return {"min_separation": sep, "efficiencies": [eff], "cpu_s": 0.0}

    return fly, calls


@pytest.mark.parametrize(("check", "converged"), [((4.0, 0.9001), True),
                                                   ((4.0, 0.8950), False),
                                                   ((4.5, 0.9001), False)])
def test_a_converged_answer_must_survive_the_second_halving(monkeypatch, check, converged):
    """Coarse and fine agree; the check step decides whether the case counts."""
    fly, calls = _fake_fly({("stepped", convergence.COARSE_DT): (4.0, 0.9),
                            ("stepped", convergence.FINE_DT): (4.001, 0.9002),
                            ("stepped", convergence.CHECK_DT): check,
                            ("event", convergence.EVENT_TAU): (4.0, 0.9)})
    monkeypatch.setattr(convergence, "fly", fly)
    row = convergence.compare_case((3, 0, "paper"))
    assert row["converged"] is converged
    assert row["agrees"]
    assert ("stepped", convergence.CHECK_DT) in calls
    moved = 0 if converged else 1
    assert (f"({moved} of them agreed over the first halving and moved over the second)"
            in convergence.summary([row]))


def test_the_check_step_is_flown_only_where_the_first_halving_agreed(monkeypatch):
    """A case whose coarse and fine steps disagree is not flown at the check step."""
    fly, calls = _fake_fly({("stepped", convergence.COARSE_DT): (4.0, 0.9),
                            ("stepped", convergence.FINE_DT): (4.5, 0.9),
                            ("event", convergence.EVENT_TAU): (4.5, 0.9)})
    monkeypatch.setattr(convergence, "fly", fly)
    row = convergence.compare_case((3, 0, "paper"))
    assert not row["converged"]
    assert row["check"] is None
    assert ("stepped", convergence.CHECK_DT) not in calls


def test_a_reused_check_answer_is_not_flown_again(monkeypatch):
    """Stored stepped answers, the check step's included, are reused: only the event run flies."""
    fly, calls = _fake_fly({("event", convergence.EVENT_TAU): (4.0, 0.9)})
    monkeypatch.setattr(convergence, "fly", fly)
    old = {"coarse": {"min_separation": 4.0, "efficiencies": [0.9]},
           "fine": {"min_separation": 4.0, "efficiencies": [0.9]},
           "check": {"min_separation": 4.0, "efficiencies": [0.9]},
           "check_dt": convergence.CHECK_DT}
    row = convergence.compare_case((3, 0, "paper"), stepped=old)
    assert row["converged"]
    assert calls == [("event", convergence.EVENT_TAU)]


@pytest.mark.parametrize("value", ["0.005", "-1", "nan"])
def test_a_check_step_not_below_the_fine_step_is_refused(tmp_path, capsys, value):
    """A --check-dt that is not a number below the fine step exits 2, naming the flag."""
    code = convergence.main(["--encounters", "0", "--check-dt", value,
                             "--out-dir", str(tmp_path)])
    assert code == 2
    assert "--check-dt" in capsys.readouterr().err


def test_the_event_period_is_a_parameter_and_recorded(monkeypatch):
    """--event-tau flies the event engine at that period; the row and the report say so."""
    fly, calls = _fake_fly({("event", 0.005): (4.0, 0.9)})
    monkeypatch.setattr(convergence, "fly", fly)
    old = {"coarse": {"min_separation": 4.0, "efficiencies": [0.9]},
           "fine": {"min_separation": 4.0, "efficiencies": [0.9]},
           "check": {"min_separation": 4.0, "efficiencies": [0.9015]},
           "check_dt": convergence.CHECK_DT}
    row = convergence.compare_case((3, 0, "paper"), stepped=old, event_tau=0.005)
    assert calls == [("event", 0.005)]
    assert row["event_tau"] == 0.005
    report = convergence.summary([row])
    assert "Event engine at tau 0.005 s" in report
    assert "(dt 0.0025 s), converged cases: 1 agree, 0 differ" in report
    assert "0.0015." in report


@pytest.mark.parametrize("value", ["0", "-0.01", "nan", "2"])
def test_an_event_period_out_of_range_is_refused(tmp_path, capsys, value):
    """An --event-tau that is not in (0, 1] s exits 2, naming the flag."""
    code = convergence.main(["--encounters", "0", "--event-tau", value,
                             "--out-dir", str(tmp_path)])
    assert code == 2
    assert "--event-tau" in capsys.readouterr().err
