"""The soak of the certified crossings, 2,000 pairs (benchmarks/soak_crossings.py)."""

from __future__ import annotations

import pytest

from benchmarks import soak_crossings


@pytest.mark.slow
def test_no_crossing_missed_or_false_in_two_thousand_hard_pairs(capsys) -> None:
    """2,000 hard pairs are solved with no missed and no false crossing.

    Grazes, osculating arcs, near-parallel lines, wide arcs and random pairs, checked
    against sampling and shapely.
    """
    tallies = soak_crossings.soak(2000, 7, 20001)
    assert sum(t.pairs for t in tallies.values()) == 2000
    assert all(t.pairs > 0 for t in tallies.values())  # every family is drawn
    assert sum(t.with_crossings for t in tallies.values()) > 400
    failures = [f for t in tallies.values() for f in t.failures]
    assert sum(t.missed for t in tallies.values()) == 0, failures
    assert sum(t.false for t in tallies.values()) == 0, failures


def test_soak_oracles_catch_a_dropped_and_a_shifted_crossing(monkeypatch) -> None:
    """The soak's oracles flag a solver that drops or moves crossings."""
    real = soak_crossings.crossings

    def dropping(sa, sb, radius, lo, hi, tol=1e-9):  # type: ignore[no-untyped-def]
        cs = real(sa, sb, radius, lo, hi, tol)
        flips = [c for c in cs if c.kind != soak_crossings.TOUCH]
        return [c for c in cs if not flips or c is not flips[0]]

    def shifting(sa, sb, radius, lo, hi, tol=1e-9):  # type: ignore[no-untyped-def]
        return [c._replace(t=c.t + 1e-3) for c in real(sa, sb, radius, lo, hi, tol)]

    for fake, kind in ((dropping, "missed"), (shifting, "false")):
        monkeypatch.setattr(soak_crossings, "crossings", fake)
        tallies = soak_crossings.soak(150, 3, 2001)
        assert sum(getattr(t, kind) for t in tallies.values()) > 10, kind
