"""The built-in scenarios: the tests' canonical encounters, flown by name from the command line."""

from __future__ import annotations

import json

import pytest

from ripna_events.app.cli import main
from ripna_events.model.encounters import BUILTIN, builtin
from ripna_events.model.scenario import Flight, ring_encounter
from tests import common

# the built-in name of each encounter of tests/common.py, and the rings the tests fly
SAME_AS = {
    "head-on": common.head_on().flights,
    "head-on-offset": common.head_on_offset().flights,
    "crossing-90": common.crossing_90().flights,
    "crossing-45": common.crossing(45.0).flights,
    "shallow-crossing": common.shallow_crossing().flights,
    "overtaking": common.overtaking().flights,
    "behind-the-beam": common.behind_the_beam().flights,
    "circle-8": common.circle(8).flights,
    "circle-16": common.circle(16).flights,
    "ring-5": tuple(ring_encounter(5, seed=2)),  # tests/test_core.py
    "ring-3": tuple(ring_encounter(3, 48, radius=20.0)),  # tests/test_synchronous.py
}


def _geometry(f: Flight) -> tuple[float, ...]:
    return (f.x, f.y, f.psi, f.dest_x, f.dest_y, f.spawn_time)


def test_every_builtin_scenario_is_an_encounter_the_tests_fly() -> None:
    """Each built-in scenario has the starts, headings and destinations of the tests' one."""
    assert set(BUILTIN) == set(SAME_AS)
    for name, flights in SAME_AS.items():
        got = builtin(name)
        assert len(got) == len(flights), name
        for mine, theirs in zip(got, flights, strict=True):
            assert _geometry(mine) == pytest.approx(_geometry(theirs), abs=1e-12), name
            speed = theirs.speed if theirs.speed != common.V else None  # None: the default
            assert mine.speed == (None if speed is None else pytest.approx(speed)), name


def test_every_builtin_scenario_has_its_geometry_in_a_docstring() -> None:
    """Each built-in scenario's function says where its aircraft start, in miles."""
    for name, make in BUILTIN.items():
        assert make.__doc__ is not None, name
        assert "mi" in make.__doc__ or "(" in make.__doc__, name


@pytest.mark.parametrize("name", sorted(BUILTIN))
def test_every_builtin_scenario_loads_and_flies(capsys, name) -> None:
    """--scenario builtin:NAME runs, every flight arrives in the window; its name is recorded."""
    assert main(["--scenario", f"builtin:{name}", "--quiet", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    run = doc["runs"][0]
    assert doc["params"]["scenario"] == f"builtin:{name}"
    assert len(doc["params"]["scenario_sha256"]) == 64
    assert run["spawned"] == len(builtin(name))
    assert run["flights_counted"] == len(builtin(name))
    assert 0.0 < run["efficiency"] <= 1.0


def test_head_on_builtin_is_resolved_by_ripna(capsys) -> None:
    """RIPNA turns the built-in head-on pair apart, with no near miss; no law does not."""
    argv = ["--scenario", "builtin:head-on", "--quiet", "--json"]
    assert main(argv) == 0
    avoided = json.loads(capsys.readouterr().out)["runs"][0]
    assert main([*argv, "--law", "none"]) == 0
    straight = json.loads(capsys.readouterr().out)["runs"][0]
    assert avoided["near_misses"] == 0
    assert avoided["min_separation"] > 5.0
    assert straight["near_misses"] == 1
    assert straight["min_separation"] == pytest.approx(0.0, abs=1e-6)


def test_an_unknown_builtin_scenario_exits_2_with_the_list(capsys) -> None:
    """An unknown built-in name is exit 2, one line listing the known names."""
    assert main(["--scenario", "builtin:loop-the-loop", "--quiet"]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert "unknown built-in scenario 'loop-the-loop'" in lines[0]
    assert all(name in lines[0] for name in BUILTIN)


def test_list_scenarios_prints_each_name_with_its_geometry(capsys) -> None:
    """--list-scenarios prints one line per built-in scenario: its name and docstring line."""
    assert main(["--list-scenarios"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert [line.split()[0] for line in lines] == [f"builtin:{n}" for n in BUILTIN]
    head = next(line for line in lines if line.startswith("builtin:head-on "))
    assert "(-50, 0)" in head
