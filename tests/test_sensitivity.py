"""The sensitivity tool (analysis/sensitivity.py): ladder, edges and classes of an encounter.

The default tier checks the tool's logic on stand-in answers, its command line, and two
small encounters of the family flown by the event engine against the stepped answers
stored in docs/data/sensitivity (``before``: the SPEC's exact ties; ``after``:
``ripna.tie_band`` = 1e-9). The tests under the ``validation`` marker classify the whole
family anew on the event engine against those stored stepped answers (a few minutes);
``RIPNA_VALIDATION_REFRESH=1`` flies the stepped engine anew too (about an hour of
CPU), and ``python -m analysis.sensitivity --family --workers 2 --out-dir
docs/data/sensitivity/before`` (``--set ripna.tie_band=1e-9`` for ``after``) stores
them. Units: miles, seconds.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pytest

from analysis import sensitivity
from analysis._report import read_json_lines
from ripna_events.model.params import Params

STORED = Path(__file__).resolve().parent.parent / "docs" / "data" / "sensitivity"
REFRESH = os.environ.get("RIPNA_VALIDATION_REFRESH") == "1"
BAND = {"ripna.tie_band": 1e-9}


def _stored(which: str) -> dict[tuple[str, str], dict[str, Any]]:
    """The stored cases of one classification, by (encounter, rule)."""
    rows = read_json_lines(STORED / which / "cases.jsonl")
    return {(r["encounter"], r["rule"]): r for r in rows}


def _study(case: tuple[str, str], changes: dict[str, Any], which: str) -> dict[str, Any]:
    """Classify a case of the family anew, the stepped answers taken from ``which``."""
    name, rule = case
    params = Params(capture=sensitivity.CAPTURE).updated({**changes, "ripna.rule": rule})
    lent = None if REFRESH else _stored(which)[case]
    return sensitivity.study(sensitivity.family()[name](), params, stored=lent)


# ---------------------------------------------------------------------------------------
# the logic, on stand-in answers
# ---------------------------------------------------------------------------------------


def _fake(answers: dict[tuple[str, float], float], moved: float = 0.0):
    """A stand-in for sensitivity.fly: min separation by (engine, step); edges add ``moved``."""
    def fly(flights, params, engine, step, seed=0):
        sep = answers.get((engine, step), 5.0)
        if params.zem_margin != Params().zem_margin:
            sep += moved
        return {"min_separation": sep, "efficiencies": [0.9]}
    return fly


@pytest.mark.parametrize(("answers", "moved", "kind"), [
    ({}, 0.0, "regular"),
    ({}, 0.05, "fragile"),
    ({("stepped", 0.005): 5.1}, 0.0, "chaotic"),
    ({("event", 0.0025): 5.1, ("event", 0.005): 5.1, ("event", 0.01): 5.1}, 0.0, "chaotic"),
    ({("stepped", 0.02): 4.0}, 0.01, "regular"),
])
def test_the_classes_follow_the_ladder_and_the_edges(monkeypatch, answers, moved, kind):
    """Regular within 0.02 mi over the last three steps and engines; fragile if an edge moves it."""
    monkeypatch.setattr(sensitivity, "fly", _fake(answers, moved))
    result = sensitivity.study([], Params())
    assert result["class"] == kind
    assert (result["edges"] == []) == (kind == "chaotic")  # no edges for a chaotic one


def test_the_json_output_records_seed_parameters_and_method(monkeypatch, capsys, tmp_path):
    """--json prints the class, seed, parameters set and tolerances; --out writes the same."""
    monkeypatch.setattr(sensitivity, "fly", _fake({}))
    out = tmp_path / "r.json"
    code = sensitivity.main(["--scenario", "builtin:head-on", "--rule", "gradient", "--seed",
                             "3", "--set", "ripna.tie_band=1e-9", "--json", "--out", str(out)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc == json.loads(out.read_text(encoding="utf-8"))
    assert (doc["class"], doc["seed"], doc["rule"]) == ("regular", 3, "gradient")
    assert doc["settings"]["ripna.tie_band"] == 1e-9
    assert doc["method"]["sep_tol"] == 0.02
    assert doc["params"]["ripna"]["tie_band"] == 1e-9


@pytest.mark.parametrize(("argv", "said"), [
    (["--scenario", "nowhere.json"], "cannot read scenario file"),
    (["--scenario", "builtin:nothing"], "unknown built-in scenario"),
    (["--scenario", "builtin:head-on", "--set", "zem_margin"], "--set"),
    (["--scenario", "builtin:head-on", "--set", "ripna.tie_band=1"], "tie_band"),
    (["--scenario", "builtin:head-on", "--workers", "0"], "--workers"),
    (["--family", "--rule", "paper"], "not for --family"),
    (["--random-flights"], "--random-flights compares with --set"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, said):
    """A bad scenario, setting or combination: one line on stderr, exit 2, nothing flown."""
    assert sensitivity.main(argv) == 2
    err = capsys.readouterr().err
    assert said in err
    assert err.count("\n") == 1


# ---------------------------------------------------------------------------------------
# two small encounters of the family, flown by the event engine
# ---------------------------------------------------------------------------------------


def test_a_mirrored_pair_is_regular():
    """Two aircraft crossing at 45 deg as mirror images: regular, with or without the band."""
    assert _study(("pair-45", "paper"), {}, "before")["class"] == "regular"
    assert _study(("pair-45", "paper"), BAND, "after")["class"] == "regular"


def test_a_shallow_mirrored_pair_is_chaotic_with_exact_ties_and_regular_with_the_band():
    """Crossing at 20 deg: round-off decides a tie at band 0, so the ladder moves; not with it."""
    assert _study(("pair-20", "gradient"), {}, "before")["class"] == "chaotic"
    assert _study(("pair-20", "gradient"), BAND, "after")["class"] == "regular"


def test_two_streams_at_90_degrees_are_fragile_to_the_zem_margin():
    """Two streams of two at 90 deg (gradient rule): fragile; zem_margin 1e-4 moves the answer."""
    result = _study(("streams-2x2-90", "gradient"), {}, "before")
    assert result["class"] == "fragile"
    assert result["worst"]["edge"] == "zem_margin"


# ---------------------------------------------------------------------------------------
# the validation tier: the whole family
# ---------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def classes() -> dict[str, dict[tuple[str, str], str]]:
    """Every case of the family classified anew, with the SPEC's ties and with the band."""
    return {which: {case: _study(case, changes, which)["class"]
                    for case in sensitivity.family_cases()}
            for which, changes in (("before", {}), ("after", BAND))}


@pytest.mark.validation
def test_the_stored_classes_are_reproduced(classes):
    """The event engine, flown anew, gives every case the class that is stored for it."""
    for which, got in classes.items():
        stored = {case: r["class"] for case, r in _stored(which).items()}
        assert got == stored, which


@pytest.mark.validation
def test_the_tie_band_does_not_lower_the_regular_count(classes):
    """With the tie band at least as many cases are regular as with the SPEC's exact ties."""
    count = {w: sum(1 for k in got.values() if k == "regular") for w, got in classes.items()}
    assert count["after"] >= count["before"], count


# the cases still fragile with the tie band (docs/validation.md): zem_margin moves them
KNOWN_FRAGILE = {("streams-2x2-90", "gradient"), ("streams-2x2-120", "paper"),
                 ("circle-4", "gradient")}


@pytest.mark.validation
@pytest.mark.xfail(strict=True, reason="three cases are fragile to zem_margin (1e-4 or 0) "
                   "with the tie band too; the margin is not tied to round-off yet "
                   "(docs/validation.md)")
def test_no_case_is_fragile_with_the_tie_band(classes):
    """With the tie band no case whose ladder converges is moved by a numerical edge."""
    fragile = {case for case, k in classes["after"].items() if k == "fragile"}
    assert fragile == KNOWN_FRAGILE  # what is known, so that a new one is told apart
    assert not fragile
