"""Parameter validation.

Every field's and law option's type, finiteness, range and the combinations. Law options
go by their dotted names (``sgta.q``).
"""

from __future__ import annotations

import dataclasses
import math
import re

import pytest

from ripna_events.app.runner import validate_run
from ripna_events.model.params import (
    GLOBAL_FIELDS,
    ParameterError,
    Params,
    default_value,
    option_ranges,
)

DEFAULT = Params()
RANGES = option_ranges()


def test_defaults_are_valid() -> None:
    """The default parameters pass validation, on both engines."""
    assert DEFAULT.validate() is DEFAULT
    for engine in ("event", "stepped"):
        validate_run(DEFAULT, "ripna", engine)


def test_every_numeric_field_has_a_range() -> None:
    """No numeric field, shared or a law's option, is left without a range."""
    numeric = {n for n in GLOBAL_FIELDS if type(getattr(DEFAULT, n)) in (int, float)}
    for law, block in DEFAULT.law_options:
        numeric |= {f"{law}.{f.name}" for f in dataclasses.fields(block)
                    if type(getattr(block, f.name)) in (int, float)}
    assert {"sgta.q", "ripna.lam", "mvp.rpz", "vo.lookahead"} <= numeric
    assert numeric == set(RANGES)


def _outside(name: str) -> list[float]:
    low, high, closed = RANGES[name]
    step = 1 if isinstance(default_value(name), int) else max(abs(high), 1.0) * 1e-6
    below = low - step if closed else low
    values = [below, high + step]
    if not isinstance(default_value(name), int):
        values += [math.nan, math.inf, -math.inf]
    return values


@pytest.mark.parametrize(("name", "value"), [(n, v) for n in sorted(RANGES) for v in _outside(n)])
def test_values_outside_a_range_are_refused_naming_the_field(name: str, value: float) -> None:
    """Just outside its range, not finite: ParameterError naming the field.

    A law's option is named by its dotted name.
    """
    kind = type(default_value(name))
    bad = DEFAULT.updated({name: kind(value) if math.isfinite(value) else value})
    with pytest.raises(ParameterError, match=f"^{re.escape(name)} must"):
        bad.validate()


@pytest.mark.parametrize("name", sorted(RANGES))
def test_range_ends_that_are_allowed_validate(name: str) -> None:
    """A closed lower end and every upper end (epsilon's aside) are themselves valid.

    Unless a combination check forbids them.
    """
    low, high, closed = RANGES[name]
    for value in ([low] if closed else []) + ([] if name == "epsilon" else [high]):
        p = DEFAULT.updated({name: type(default_value(name))(value)})
        try:
            p.validate()
        except ParameterError as exc:  # only a combination may refuse a range end
            refusal = str(exc)
        else:
            refusal = ""
        assert not refusal.startswith(f"{name} must be in"), refusal


def test_a_desired_separation_beyond_the_sensor_range_is_flown() -> None:
    """R_des at or beyond R_sen is a valid, if blind, setting: the paper's Fig. 4 flies it."""
    assert Params(r_sen=6.0, r_des=7.0).validate().r_des == 7.0


@pytest.mark.parametrize(("changes", "words"), [
    ({"capture": 100.0}, "capture"),
    ({"k_gain": 5.0}, r"k_gain \* tau"),
    ({"inner_radius": 130.0}, "inner_radius"),
    ({"sgta.options": 4}, r"sgta\.options must be an odd"),
    ({"sgta.horizon": 1.0}, r"sgta\.horizon must not be shorter than sgta\.period"),
    ({"density": True}, "density"),
    ({"ripna.lam": "0.5"}, r"ripna\.lam must be a number"),
    ({"sgta.social": 1}, r"sgta\.social must be true or false"),
    ({"ripna.rule": "sideways"}, r"ripna\.rule must be one of paper, gradient"),
    ({"sgta.order": "random"}, r"sgta\.order must be one of ident, all"),
    ({"vo.reciprocal": "maybe"}, r"vo\.reciprocal must be true or false"),
    ({"reaction": "late"}, "reaction must be one of"),
], ids=str)
def test_combinations_and_types_are_refused(changes: dict, words: str) -> None:
    """Combinations that cannot be flown and values of the wrong type are refused.

    The message names the field or the law's dotted option.
    """
    with pytest.raises(ParameterError, match=words):
        DEFAULT.updated(changes).validate()


def test_stepped_engine_dt_is_checked_before_any_run() -> None:
    """k_gain * dt >= 2 is refused by validate_run for the stepped engine only."""
    p = dataclasses.replace(DEFAULT, dt=2.0)
    validate_run(p, "ripna", "event")
    with pytest.raises(ParameterError, match="k_gain \\* dt"):
        validate_run(p, "ripna", "stepped")


def test_unknown_law_and_engine_are_refused() -> None:
    """validate_run names an unknown law or engine."""
    with pytest.raises(ParameterError, match="unknown law"):
        validate_run(DEFAULT, "telepathy", "event")
    with pytest.raises(ParameterError, match="unknown engine"):
        validate_run(DEFAULT, "ripna", "warp")


# ---------------------------------------------------------------------------------------
# validation happens once, at the boundary
# ---------------------------------------------------------------------------------------

QUICK_RUN = ["--density", "3", "--window", "20", "--quiet", "--workers", "1"]


def _count_validations(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    calls = [0]
    original = Params.validate

    def counting(self: Params) -> Params:
        calls[0] += 1
        return original(self)

    monkeypatch.setattr(Params, "validate", counting)
    return calls


@pytest.mark.parametrize("runs", ["1", "3"])
def test_a_command_line_run_or_sweep_validates_its_params_once(monkeypatch, capsys, runs):
    """The command line validates Params once, for one run as for a sweep of three."""
    from ripna_events.app.cli import main

    calls = _count_validations(monkeypatch)
    for engine in ("event", "stepped"):
        calls[0] = 0
        assert main([*QUICK_RUN, "--runs", runs, "--engine", engine]) == 0
        assert calls[0] == 1
    capsys.readouterr()


def test_the_api_entry_points_validate_once(monkeypatch):
    """simulate, run_one and run_many each validate their Params once, however many runs."""
    from ripna_events.app.runner import run_many, run_one
    from ripna_events.engines.event import simulate

    p = dataclasses.replace(DEFAULT, density=3, window=20.0)
    calls = _count_validations(monkeypatch)
    for run in (lambda: simulate(p), lambda: run_one(p, 0, engine="stepped"),
                lambda: run_many(p, [0, 1, 2], workers=1)):
        calls[0] = 0
        run()
        assert calls[0] == 1


def test_the_entry_points_refuse_what_the_engines_would_trust():
    """Bad Params, flights or dt are refused by simulate, run_one and run_many alike."""
    from ripna_events.app.runner import run_many, run_one
    from ripna_events.engines.event import simulate
    from ripna_events.model.scenario import ScenarioError

    bad = dataclasses.replace(DEFAULT, tau=-1.0)
    for run in (lambda: simulate(bad), lambda: run_one(bad, 0), lambda: run_many(bad, [0])):
        with pytest.raises(ParameterError, match="tau"):
            run()
    with pytest.raises(ScenarioError, match="no flights"):
        run_one(DEFAULT, 0, flights=[])
    with pytest.raises(ParameterError, match=r"k_gain \* dt"):
        run_many(dataclasses.replace(DEFAULT, dt=2.0), [0], engine="stepped")


def test_a_scenario_run_checks_its_flights_once(monkeypatch, capsys, tmp_path):
    """The command line checks a scenario's flights once; the engines trust them."""
    import json

    from ripna_events.app import cli, runner
    from ripna_events.engines import common
    from ripna_events.model import scenario

    calls = [0]

    def counting(flights, params):  # type: ignore[no-untyped-def]
        calls[0] += 1
        scenario.validate_flights(flights, params)

    for module in (cli, runner, common):
        monkeypatch.setattr(module, "validate_flights", counting)
    path = tmp_path / "two.json"
    path.write_text(json.dumps([{"x": 0, "y": 0, "dest_x": 20, "dest_y": 0},
                                {"x": 20, "y": 1, "dest_x": 0, "dest_y": 1}]))
    assert cli.main(["--scenario", str(path), "--quiet", "--runs", "2", "--workers", "1"]) == 0
    assert calls[0] == 1
    capsys.readouterr()
