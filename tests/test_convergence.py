"""The event engine's tau -> 0 limit is the stepped engine's dt -> 0 limit on encounters of
three to six aircraft (analysis/convergence.py). Units: miles, seconds.
"""

from __future__ import annotations

import pytest

from analysis.convergence import EFF_TOL, SEP_TOL, encounter_cases, run_cases, summary


def _check(count: int) -> None:
    rows = run_cases(encounter_cases(count), workers=2)
    converged = [r for r in rows if r["converged"]]
    assert converged, "no encounter whose stepped answer converged"
    for r in converged:
        assert r["d_sep"] <= SEP_TOL and r["d_eff"] <= EFF_TOL, summary([r])


@pytest.mark.slow
def test_event_limit_is_the_stepped_limit_on_four_encounters():
    """Event engine at tau 0.01 s and stepped at dt 0.005 s agree, 4 encounters x 2 rules."""
    _check(4)


@pytest.mark.validation
def test_event_limit_is_the_stepped_limit_on_fifty_encounters():
    """The same over 50 encounters with both rules (about 45 CPU-minutes)."""
    _check(50)
