"""The SGTA pair study's geometry and tables (analysis/sgta_pairs.py)."""

from __future__ import annotations

import math

import pytest

from analysis import sgta_pairs


def test_grid_pairs_cross_at_their_angle_with_the_delay() -> None:
    """Each grid pair's tracks meet at the origin at the named angle, B `delay` mi further out."""
    pairs = sgta_pairs.grid_flights()
    assert len(pairs) == len(sgta_pairs.ANGLES) * len(sgta_pairs.DELAYS)
    for k, (a, b) in enumerate(pairs):
        angle = sgta_pairs.ANGLES[k // len(sgta_pairs.DELAYS)]
        delay = sgta_pairs.DELAYS[k % len(sgta_pairs.DELAYS)]
        assert (a.x, a.y, a.psi) == (-sgta_pairs.START, 0.0, 0.0)
        assert math.hypot(b.x, b.y) == pytest.approx(sgta_pairs.START + delay)
        assert math.hypot(b.dest_x, b.dest_y) == pytest.approx(sgta_pairs.START)
        turn = math.remainder(b.psi - a.psi, 2 * math.pi)
        assert math.degrees(turn) == pytest.approx(angle)
        # B's start, the origin and its destination are on one line
        assert b.x * b.dest_y - b.y * b.dest_x == pytest.approx(0.0, abs=1e-9)


def test_grid_table_counts_pairs_below_the_thresholds() -> None:
    """The grid table counts the pairs below 5 and 3 mi and the flights that did not arrive."""
    doc = {"angles_deg": [15, 30], "delays_mi": [0.0],
           "variants": [{"label": "x", "pairs": [
               {"min_separation": 2.0, "efficiencies": [0.5, None]},
               {"min_separation": 4.0, "efficiencies": [0.9, 1.0]}]}]}
    table = sgta_pairs.grid_table(doc)
    assert table.splitlines()[-1] == "| x | 2 | 2 | 1 | 2.00 | 3.00 | 0.800 | 0.500 | 1 |"
    by_angle = sgta_pairs.angles_table(doc, labels=("x",)).splitlines()
    assert by_angle[2:] == ["| 15° | 2.00 | 0.500 |", "| 30° | 4.00 | 0.900 |"]
