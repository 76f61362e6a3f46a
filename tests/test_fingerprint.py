"""The fingerprint's cases cover what its docstring says, and its first set is unchanged."""

from __future__ import annotations

import pytest

from benchmarks import fingerprint
from ripna_events.laws import LAWS
from ripna_events.model.params import REACTIONS, Params


def _cases(quick: bool) -> list[tuple[str, dict]]:
    return [*fingerprint.cases(quick), *fingerprint.more_cases(quick)]


@pytest.mark.parametrize("quick", [True, False])
def test_the_cases_cover_every_law_reaction_noise_and_both_engines(quick: bool) -> None:
    """Each shipped law on both engines and with noise (but none), every reaction."""
    cases = _cases(quick)
    names = [name for name, _ in cases]
    assert len(names) == len(set(names))
    default = Params()
    for law in LAWS:
        for engine in ("event", "stepped"):
            assert any(kw.get("law", "ripna") == law and kw.get("engine", "event") == engine
                       for _, kw in cases), (law, engine)
        if law != "none":
            assert any(kw.get("law", "ripna") == law and kw["params"].pos_noise > 0
                       and kw["params"].heading_noise_deg > 0 for _, kw in cases), law
    assert {kw["params"].reaction for _, kw in cases} == set(REACTIONS)
    assert {kw["params"].ripna.rule for _, kw in cases} == {"paper", "gradient"}
    assert default.reaction == "grid"


def test_the_first_set_is_the_one_older_revisions_had() -> None:
    """The first set's names in order (its digest, the line ``all``, compares with theirs)."""
    names = [name for name, _ in fingerprint.cases(True)]
    assert names == [
        *[f"d{d}-s0-{c}" for d in (10, 20)
          for c in ("ripna", "none", "sgta", "gradient-onset", "noise", "stepped")],
        "d10-s0-recorded", "ring3-s0-paper", "ring3-s0-paper-stepped", "ring3-s0-gradient",
        "ring3-s0-gradient-stepped", "ring4-s1-paper", "ring4-s1-paper-stepped",
        "ring4-s1-gradient", "ring4-s1-gradient-stepped"]
