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
