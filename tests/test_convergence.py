"""The event engine's tau -> 0 limit against the stepped engine's dt -> 0 limit on
encounters of three to six aircraft (analysis/convergence.py). Units: miles, seconds.

This is the acceptance test of the faithful limit. It takes about an hour and a half of
CPU on two cores, too long for CI, so it carries the ``validation`` marker
(``python -m pytest -m validation``). docs/validation.md gives how the engines stood on
the encounters measured so far; not every converged encounter agrees yet.
"""

from __future__ import annotations

import pytest

from analysis.convergence import EFF_TOL, SEP_TOL, encounter_cases, run_cases, summary


@pytest.mark.validation
def test_event_limit_is_the_stepped_limit_on_fifty_encounters():
    """Event engine at tau 0.01 s and stepped at dt 0.005 s agree on 50 encounters x 2 rules
    wherever the stepped answer has converged."""
    rows = run_cases(encounter_cases(50), workers=2)
    converged = [r for r in rows if r["converged"]]
    assert converged, "no encounter whose stepped answer converged"
    bad = [r for r in converged if not (r["d_sep"] <= SEP_TOL and r["d_eff"] <= EFF_TOL)]
    assert not bad, summary(bad)
