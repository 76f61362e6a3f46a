"""The event engine's tau -> 0 limit against the stepped engine's dt -> 0 limit.

On encounters of three to six aircraft (analysis/convergence.py). Units: miles, seconds.

The first test is the acceptance test of the faithful limit, for the default reaction
("grid": mode switches exact) and for "synchronous" (every decision on the grid). It
takes about two hours of CPU on two cores, too long for CI, so it carries the
``validation`` marker (``python -m pytest -m validation``). docs/validation.md gives how
the engines stood when it was last run: with "grid" one converged encounter of 44 still
differs, by 0.0031 in one efficiency against the 0.003 allowed; against the stepped
engine's finest step (dt 0.0025 s), and at tau 0.005 s, all agree. The other tests check
the study's own logic on stand-in answers, in the default run.
"""

from __future__ import annotations

import pytest

from analysis import convergence
from analysis.convergence import (
    EFF_TOL,
    SEP_TOL,
    agree,
    encounter_cases,
    run_cases,
    summary,
    within,
)


@pytest.fixture(scope="module")
def grid_rows():
    """The 100 cases with the default reaction; their stepped answers serve both tests."""
    return run_cases(encounter_cases(50), workers=2)


def _differing(rows):
    converged = [r for r in rows if r["converged"]]
    assert converged, "no encounter whose stepped answer converged"
    return [r for r in converged if not (r["d_sep"] <= SEP_TOL and r["d_eff"] <= EFF_TOL)]


@pytest.mark.validation
def test_event_limit_is_the_stepped_limit_on_fifty_encounters(grid_rows):
    """Event engine at tau 0.01 s and stepped at dt 0.005 s agree on 50 encounters x 2 rules.

    They agree wherever the stepped answer has converged (over dt 0.01, 0.005 and
    0.0025 s).
    """
    bad = _differing(grid_rows)
    assert not bad, summary(bad)


@pytest.mark.validation
def test_synchronous_event_limit_is_the_stepped_limit_on_fifty_encounters(grid_rows):
    """The same with reaction = "synchronous" (the stepped answers reused)."""
    rows = run_cases(encounter_cases(50), workers=2, stepped=grid_rows,
                     reaction="synchronous")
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
