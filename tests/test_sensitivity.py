"""The sensitivity tool (analysis/sensitivity.py): ladder, edges and classes of an encounter.

The default tier checks the tool's logic on stand-in answers, its command line, and small
encounters of the family flown by the event engine against the stepped answers stored
in docs/data/sensitivity (``before``: the SPEC's exact ties, ``ripna.tie_band`` = 0;
``after``: the band of 1e-9; ``wide/``: both under the first design of the edges). The
tests under the ``validation`` marker classify the whole family with the band anew on the
event engine against those stored stepped answers (minutes, on two processes), and read
the SPEC's ties from their stored cases (``RIPNA_VALIDATION_BOTH=1`` flies those too);
``RIPNA_VALIDATION_REFRESH=1`` flies the stepped engine anew too, and ``python -m
analysis.sensitivity --family --set ripna.tie_band=0 --out-dir
docs/data/sensitivity/before`` (without ``--set`` for ``after``) stores them. Units:
miles, seconds.
"""

from __future__ import annotations

import json
import os
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import pytest

from analysis import sensitivity
from analysis._report import read_json_lines
from ripna_events.model.params import Params

STORED = Path(__file__).resolve().parent.parent / "docs" / "data" / "sensitivity"
REFRESH = os.environ.get("RIPNA_VALIDATION_REFRESH") == "1"
EXACT = {"ripna.tie_band": 0.0}  # the SPEC's ties, whatever the default
BAND = {"ripna.tie_band": 1e-9}


def _stored(which: str) -> dict[tuple[str, str], dict[str, Any]]:
    """The stored cases of one classification, by (encounter, rule)."""
    rows = read_json_lines(STORED / which / "cases.jsonl")
    return {(r["encounter"], r["rule"]): r for r in rows}


def _study(case: tuple[str, str], changes: dict[str, Any], which: str,
           design: str = "decade") -> dict[str, Any]:
    """Classify a case of the family anew, the stepped answers taken from ``which``."""
    name, rule = case
    params = Params(capture=sensitivity.CAPTURE).updated({**changes, "ripna.rule": rule})
    lent = None if REFRESH else _stored(which)[case]
    return sensitivity.study(sensitivity.family()[name](), params, stored=lent, design=design)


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
                             "3", "--set", "ripna.tie_band=1e-8", "--json", "--out", str(out)])
    assert code == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc == json.loads(out.read_text(encoding="utf-8"))
    assert (doc["class"], doc["seed"], doc["rule"]) == ("regular", 3, "gradient")
    assert doc["settings"]["ripna.tie_band"] == 1e-8
    assert doc["method"]["sep_tol"] == 0.02
    assert doc["params"]["ripna"]["tie_band"] == 1e-8
    assert {r["value"] for r in doc["edges"] if r["edge"] == "ripna.tie_band"} == {1e-9, 1e-7}
    assert {r["edge"] for r in doc["probes"]} == {"r_des", "speed"}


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
    assert _study(("pair-45", "paper"), EXACT, "before")["class"] == "regular"
    assert _study(("pair-45", "paper"), BAND, "after")["class"] == "regular"


def test_a_shallow_mirrored_pair_is_chaotic_with_exact_ties_and_regular_with_the_band():
    """Crossing at 20 deg: round-off decides a tie at band 0, so the ladder moves; not with it."""
    assert _study(("pair-20", "gradient"), EXACT, "before")["class"] == "chaotic"
    assert _study(("pair-20", "gradient"), BAND, "after")["class"] == "regular"


def test_two_streams_at_90_degrees_are_fragile_under_the_wide_design_only():
    """Two streams of two at 90 deg (gradient rule), exact ties: zem_margin 1e-4 moves them.

    Under the first (wide) design the case is fragile; moved a decade, no edge moves it.
    """
    wide = _study(("streams-2x2-90", "gradient"), EXACT, "wide/before", "wide")
    assert wide["class"] == "fragile"
    assert (wide["worst"]["edge"], wide["worst"]["value"]) == ("zem_margin", 1e-4)
    assert _study(("streams-2x2-90", "gradient"), EXACT, "before")["class"] == "regular"


# ---------------------------------------------------------------------------------------
# the validation tier: the whole family
# ---------------------------------------------------------------------------------------


# the SPEC's ties are flown anew too only on request; by default their stored cases stand in
BOTH = REFRESH or os.environ.get("RIPNA_VALIDATION_BOTH") == "1"


@pytest.fixture(scope="module")
def studies() -> dict[str, dict[tuple[str, str], dict[str, Any]]]:
    """Every case of the family with the band studied anew; with the SPEC's ties, stored.

    The cases are flown in parallel, one process per core (at most two). With
    RIPNA_VALIDATION_BOTH=1 (or a refresh) the SPEC's ties are flown anew as well.
    """
    kinds = (("before", EXACT), ("after", BAND)) if BOTH else (("after", BAND),)
    jobs = [(which, changes, case) for which, changes in kinds
            for case in sensitivity.family_cases()]
    with ProcessPoolExecutor(max_workers=min(2, os.cpu_count() or 1)) as pool:
        done = list(pool.map(_study, [j[2] for j in jobs], [j[1] for j in jobs],
                             [j[0] for j in jobs]))
    out: dict[str, dict[tuple[str, str], dict[str, Any]]] = {"after": {}}
    out["before"] = {} if BOTH else _stored("before")
    for (which, _, case), result in zip(jobs, done, strict=True):
        out[which][case] = result
    return out


@pytest.mark.validation
def test_the_stored_classes_are_reproduced(studies):
    """The event engine, flown anew, gives every case the class that is stored for it."""
    for which, got in studies.items():
        if which == "before" and not BOTH:
            continue  # the stored cases themselves
        stored = {case: r["class"] for case, r in _stored(which).items()}
        assert {case: r["class"] for case, r in got.items()} == stored, which


@pytest.mark.validation
def test_the_tie_band_does_not_lower_the_regular_count(studies):
    """With the tie band at least as many cases are regular as with the SPEC's exact ties."""
    count = {w: sum(1 for r in got.values() if r["class"] == "regular")
             for w, got in studies.items()}
    assert count["after"] >= count["before"], count


# the case still fragile with the band (docs/validation.md): the probes move it too
KNOWN_FRAGILE = {("streams-4x4-90", "gradient")}


@pytest.mark.validation
@pytest.mark.xfail(strict=True, reason="the streams of four at 90 degrees (gradient rule) "
                   "stay fragile with the band: straight_tol at ten times moves them 15.4 "
                   "tolerances, and R_des moved by 1e-4 moves them 4.9 too, so no "
                   "numerical rule makes them robust (docs/validation.md)")
def test_no_case_is_fragile_with_the_tie_band(studies):
    """With the tie band no case whose ladder converges is moved by a numerical edge."""
    fragile = {case for case, r in studies["after"].items() if r["class"] == "fragile"}
    assert fragile == KNOWN_FRAGILE  # what is known, so that a new one is told apart
    assert not fragile


@pytest.mark.validation
def test_every_fragile_case_with_the_band_is_moved_by_a_probe_too(studies):
    """A case an edge moves with the band is one the model's own parameters move as well."""
    for case, r in studies["after"].items():
        if r["class"] == "fragile":
            assert r["worst_probe"]["gap"] > 1.0, case


@pytest.mark.validation
def test_the_band_leaves_fewer_regular_cases_that_a_probe_moves(studies):
    """Fewer regular cases move beyond the tolerance under a 1e-4 change of R_des or speed.

    At band 0 such a change moves the round-off that decides the SPEC's exact ties.
    """
    def moved(which: str) -> int:
        return sum(1 for r in studies[which].values()
                   if r["worst_probe"] is not None and r["worst_probe"]["gap"] > 1.0)
    assert moved("after") < moved("before"), (moved("before"), moved("after"))
