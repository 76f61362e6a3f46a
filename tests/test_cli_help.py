"""What the command line tells a user: labels with values, defaults, parameter lists, warnings.

Runs here are tiny (a few aircraft, a window of 100 s) so the module is quick.
"""

from __future__ import annotations

import json
import re

import pytest

from ripna_events.app.cli import law_flags, main
from ripna_events.model.params import default_value, option_ranges, parameter_names, unit_of

QUICK = ["--density", "4", "--window", "100", "--quiet"]


def _table(capsys: pytest.CaptureFixture[str], argv: list[str]) -> tuple[str, str]:
    """Run main (exit code 0 required); return its stdout and stderr."""
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 0, err
    return out, err


def test_labels_carry_the_near_miss_threshold(capsys) -> None:
    """The table's labels show the near-miss threshold in miles, not the parameter's name."""
    out, _ = _table(capsys, QUICK)
    assert "near misses (incidents < 5 mi)" in out
    assert "pair-seconds below 5 mi (s)" in out
    assert "near_miss" not in out
    out, _ = _table(capsys, [*QUICK, "--set", "near_miss=3.5"])
    assert "near misses (incidents < 3.5 mi)" in out


@pytest.mark.parametrize(("law", "shown"), [
    ("ripna", "law ripna (rule paper, lam 0.5, tie_band 1e-09), "),
    ("mvp", "law mvp (rpz 5 mi, margin 1.05, lookahead 300 s), "),
    ("none", "law none, "),
])
def test_the_header_names_the_chosen_law_options_only(capsys, law, shown) -> None:
    """The header shows the chosen law's own options with their units, and no other law's."""
    out, _ = _table(capsys, [*QUICK, "--law", law])
    head = out.splitlines()[0]
    assert shown in head
    assert ("rule" in head) == (law == "ripna")


def test_the_header_of_a_sweep_and_of_one_run(capsys) -> None:
    """A sweep's header gives its seeds; one run's its one seed."""
    out, _ = _table(capsys, [*QUICK, "--runs", "2", "--seed", "3", "--workers", "1"])
    assert "random flights, density 4, 2 runs, seeds 3..4" in out.splitlines()[0]
    out, _ = _table(capsys, QUICK)
    assert out.splitlines()[0].endswith("random flights, density 4, 1 run, seed 0")


def test_a_fixed_scenario_is_named_by_its_file(capsys, tmp_path) -> None:
    """A scenario without noise is named by its file in the header, without seeds.

    With noise the seeds matter, and are shown.
    """
    path = tmp_path / "pair.csv"
    path.write_text("x,y,dest_x,dest_y\n-50,0,50,0\n50,0,-50,0\n", encoding="utf-8")
    out, _ = _table(capsys, ["--quiet", "--scenario", str(path)])
    head = out.splitlines()[0]
    assert head.endswith(f"scenario {path}, 1 run")
    assert "seed" not in head
    out, _ = _table(capsys, ["--quiet", "--scenario", str(path), "--pos-noise", "0.1"])
    assert out.splitlines()[0].endswith(f"scenario {path}, 1 run, seed 0")


@pytest.mark.parametrize(("argv", "named"), [
    (["--law", "sgta", "--rule", "gradient"], ["--rule (law ripna only)"]),
    (["--engine", "event", "--dt", "0.2"], ["--dt (stepped engine only)"]),
    (["--law", "mvp", "--lam", "1", "--set", "sgta.q=2"],
     ["--lam (law ripna only)", "--set sgta.q (law sgta only)"]),
    (["--engine", "stepped", "--set", "reaction=onset"], ["--set reaction (event engine only)"]),
])
def test_options_that_do_not_apply_get_one_warning_line(capsys, argv, named) -> None:
    """A flag the chosen law or engine does not read runs, with one stderr line naming it."""
    _, err = _table(capsys, [*QUICK, *argv])
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("ripna_events: warning: ")
    for flag in named:
        assert flag in lines[0]


def test_options_that_apply_give_no_warning(capsys) -> None:
    """The options of the chosen law and engine run without a warning."""
    for argv in (["--rule", "gradient", "--lam", "1"], ["--engine", "stepped", "--dt", "0.2"],
                 ["--law", "sgta", "--set", "sgta.q=2", "--tau", "1"]):
        _, err = _table(capsys, [*QUICK, *argv])
        assert err == "", argv


def test_random_flight_parameters_warn_with_a_scenario(capsys) -> None:
    """--density with --scenario is not read, and the warning says so."""
    _, err = _table(capsys, ["--quiet", "--scenario", "builtin:head-on", "--density", "30"])
    assert "--density (random flights only)" in err


def test_help_states_the_defaults_and_the_law_flags(capsys) -> None:
    """--help gives each flag's default, the generated law flags and points to --list-params."""
    with pytest.raises(SystemExit) as stop:
        main(["--help"])
    assert stop.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    for words in ("(default ripna)", "(default event)", "(default 20)", "(default 500)",
                  "(default 3000)", "(default 0.1)", "--list-params", "--list-scenarios",
                  "--rule NAME", "ripna.rule: paper or gradient (default paper)",
                  "--lam FLOAT", "ripna.lam: [0, 10] (default 0.5)"):
        assert words in text, words


def test_ripna_flags_come_from_its_options_block() -> None:
    """--rule and --lam are generated from RipnaOptions.FLAGS, and no other law has flags."""
    assert [(f.flag, f.name) for f in law_flags()] == [("--rule", "ripna.rule"),
                                                       ("--lam", "ripna.lam")]


def test_the_command_line_names_no_law() -> None:
    """app/cli.py and app/flags.py import no law's module and write no law's name in code.

    cli.py writes no law's option either; flags.py, which builds the flags, names no law
    outside its strings (its help and doctest give ripna.rule as an example).
    """
    import ast
    from pathlib import Path

    import ripna_events.app.cli as cli
    import ripna_events.app.flags as flags

    code = Path(cli.__file__).with_suffix(".py").read_text(encoding="utf-8")
    assert "laws." not in code.replace("..laws import LAWS", "")
    assert not re.search(r"\bRipna|\bripna\.|\"ripna\"|--rule\"|--lam\"", code)
    code = Path(flags.__file__).with_suffix(".py").read_text(encoding="utf-8")
    assert "laws." not in code.replace("..laws import LAWS", "")
    words = {n.id for n in ast.walk(ast.parse(code)) if isinstance(n, ast.Name)}
    words |= {n.attr for n in ast.walk(ast.parse(code)) if isinstance(n, ast.Attribute)}
    assert not {w.lower() for w in words} & {"ripna", "sgta", "mvp", "vo", "rule", "lam"}


def test_list_params_lists_every_parameter_with_unit_default_and_range(capsys) -> None:
    """--list-params prints one row per parameter --set accepts: unit, default, range."""
    out, _ = _table(capsys, ["--list-params"])
    rows = {line.split()[0]: line.split()[1:] for line in out.splitlines()[1:]}
    assert set(rows) == set(parameter_names())
    ranges = option_ranges()
    for name, (unit, default, *accepted) in rows.items():
        assert unit == unit_of(name), name
        value = default_value(name)
        assert default == (str(value).lower() if isinstance(value, bool)
                           else f"{value:g}" if isinstance(value, float) else str(value)), name
        if name in ranges:
            assert accepted[0].startswith(("[", "(")), name
    assert rows["ripna.rule"][2:] == ["paper", "or", "gradient"]
    assert rows["r_sen"] == ["mi", "10", "(0,", "1000]"]


def test_law_flags_take_their_option_type(capsys) -> None:
    """--lam takes a number and is recorded; a bad value is exit 2 naming the flag."""
    out, _ = _table(capsys, [*QUICK, "--lam", "1.5", "--json"])
    assert json.loads(out)["params"]["ripna"]["lam"] == 1.5
    assert main([*QUICK, "--lam", "x"]) == 2
    assert "--lam" in capsys.readouterr().err
    assert main([*QUICK, "--rule", "sideways"]) == 2
    assert "ripna.rule must be one of paper, gradient" in capsys.readouterr().err


def test_the_readme_defines_every_line_of_the_table(capsys) -> None:
    """Each label the table prints is a row of the README's "What the numbers mean"."""
    from pathlib import Path

    readme = (Path(__file__).resolve().parent.parent / "README.md").read_text(encoding="utf-8")
    section = readme.split("## What the numbers mean")[1].split("\n## ")[0]
    rows = {line.split("|")[1].strip() for line in section.splitlines()
            if line.startswith("| ")}
    out, _ = _table(capsys, QUICK)
    labels = [line[:42].strip() for line in out.splitlines()[2:]]
    assert len(labels) == 14
    for label in labels:
        assert label in rows, label
    for term in ("density", "ramp-up", "measurement window", "R_sen", "R_des", "95 %"):
        assert term in section, term
