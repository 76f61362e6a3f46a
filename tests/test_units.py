"""Messages name a value in the unit the user typed it in."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from ripna_events.app.cli import main
from ripna_events.model.params import RANGES, UNITS, ParameterError, Params, option_ranges


def _error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    assert main(argv) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1
    return lines[0]


def test_a_scenario_speed_is_reported_in_mph(tmp_path: Path,
                                             capsys: pytest.CaptureFixture[str]) -> None:
    """A scenario file's speed of -500 mph is reported as -500 mph, not in mi/s."""
    path = tmp_path / "flights.csv"
    path.write_text("x,y,dest_x,dest_y,speed\n0,0,50,0,-500\n", encoding="utf-8")
    assert _error(capsys, ["--scenario", str(path)]) == (
        "ripna_events: error: flight 0: speed must be positive, got -500 mph")


def test_set_speed_names_the_internal_unit_and_the_flag_s(
        capsys: pytest.CaptureFixture[str]) -> None:
    """--set speed=500 names mi/s, the unit --set takes, and that --speed takes mph."""
    assert _error(capsys, ["--set", "speed=500"]) == (
        "ripna_events: error: speed must be in (0, 1] mi/s, got 500.0 mi/s "
        "(--speed takes mph: 1 mi/s is 3600 mph)")


@pytest.mark.parametrize(("argv", "says"), [
    (["--speed", "5000"], "got 5000.0 mph"),
    (["--heading-noise", "200"], "[0, 180] deg, got 200.0 deg"),
    (["--tau", "1e-300"], "[0.001, 60] s, got 1e-300 s"),
    (["--r-sen", "-1"], "(0, 1000] mi, got -1.0 mi"),
])
def test_flags_are_reported_in_their_own_units(capsys: pytest.CaptureFixture[str],
                                               argv: list[str], says: str) -> None:
    """Each flag's out-of-range value is named in the flag's unit."""
    assert says in _error(capsys, argv)


def test_every_shared_range_has_a_unit_and_its_message_names_it() -> None:
    """Every numeric shared field has a unit, and its range message names the unit."""
    assert set(UNITS) == set(RANGES)
    for name, (_, high, _) in RANGES.items():
        value = high * 2 if isinstance(high, float) else high + 1
        with pytest.raises(ParameterError) as err:
            Params().updated({name: value}).validate()
        unit = UNITS[name]
        if unit and name != "epsilon":
            assert f"got {value!r} {unit}" in str(err.value), name


def test_a_law_option_is_reported_in_its_unit(capsys: pytest.CaptureFixture[str]) -> None:
    """A law's option out of range is named with its unit (sgta.period in s)."""
    assert _error(capsys, ["--set", "sgta.period=0"]) == (
        "ripna_events: error: sgta.period must be in (0, 600] s, got 0.0 s")


def test_the_units_of_messages_are_those_of_the_reference_table() -> None:
    """Every unit a message names is the one docs/cli.md's parameter table gives."""
    table = (Path(__file__).resolve().parent.parent / "docs" / "cli.md").read_text(
        encoding="utf-8")
    documented = dict(re.findall(r"^\| `([a-z_.]+)` \| ([^|]+?) \|", table, re.M))
    named = dict(UNITS)
    for law, block in Params().law_options:
        named.update({f"{law}.{k}": v for k, v in type(block).UNITS.items()})
    for name, unit in named.items():
        assert documented[name] == (unit or "-"), name
    for name, unit in documented.items():
        if unit != "-" and name in option_ranges():
            assert named.get(name) == unit, name
