"""Generated command lines and scenario files: exit 0 with finite JSON, or exit 2.

Exit 2 comes with one line on stderr and no traceback; never anything else.

Valid values are drawn from cheap ranges (two or three aircraft, windows of at most
30 s) so that a run takes a fraction of a second; invalid ones are out of range, not
finite, not numbers or unknown names. The default tier runs a few hundred cases; the
``slow`` tier ten times more.

Fuzzed calls (:func:`fuzzed_calls`) add the world outside the arguments: a full or
closed stdout, an ``--out`` on a full device or below a regular file, a ``--replay``
below a regular file; and values at the accepted ends of the ranges (tau and dt of a
millisecond, R_sen of 1000 mi, ...), on windows of 3 s. Each must end in exit 0, 1
(a run or an output failed) or 2 with one line, or 141 and no line for a closed
stdout, within :data:`CALL_BOUND_S`. ``benchmarks/soak_cli.py`` runs 10,000 of them.
"""

from __future__ import annotations

import contextlib
import errno
import io
import json
import math
import re
import tempfile
import time
from pathlib import Path
from typing import Any

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ripna_events.app.cli import main
from ripna_events.app.faults import CLOSED_PIPE
from ripna_events.app.runner import ENGINES
from ripna_events.laws import LAWS
from ripna_events.laws.ripna import RULES
from ripna_events.model.params import default_value, parameter_names

BASE = ["--density", "2", "--window", "30", "--json"]
GARBAGE = ["nan", "NaN", "inf", "-inf", "+inf", "1e999", "-1e999", "1e308", "-1e308", "abc",
           "", " ", "0x1p3", "5,0", "1_0_", "None", "[]", "{}", "--", "\u00e9"]


def _flag_values(good: st.SearchStrategy[str], bad: list[str],
                 ) -> tuple[st.SearchStrategy[str], st.SearchStrategy[str]]:
    return good, st.sampled_from(bad + GARBAGE)


def _floats(lo: float, hi: float) -> st.SearchStrategy[str]:
    return st.floats(lo, hi).map(repr)


# flag -> (cheap valid values, certainly invalid values)
FLAGS: dict[str, tuple[st.SearchStrategy[str], st.SearchStrategy[str]]] = {
    "--density": _flag_values(st.integers(1, 3).map(str), ["0", "-3", "2.5", "100001"]),
    "--runs": _flag_values(st.integers(1, 2).map(str), ["0", "-1", "1.0", "1000001"]),
    "--seed": _flag_values(st.integers(0, 10**6).map(str),
                           ["-1", "9223372036854775808", "0.5"]),
    "--workers": _flag_values(st.just("1"), ["0", "-2", "1025", "two"]),
    "--window": _flag_values(_floats(5.0, 30.0), ["0", "-30", "0.0", "1e7"]),
    "--tau": _flag_values(_floats(0.2, 1.0), ["0", "-0.5", "61", "2.5"]),
    "--dt": _flag_values(_floats(0.1, 1.0), ["0", "-0.1", "2", "61"]),
    "--capture": _flag_values(_floats(0.5, 3.0), ["0", "-1", "100", "1e6"]),
    "--r-sen": _flag_values(_floats(5.0, 15.0), ["0", "-10", "1001", "4"]),
    "--r-des": _flag_values(_floats(2.0, 8.0), ["0", "-6", "12", "1001"]),
    "--lam": _flag_values(_floats(0.0, 3.0), ["-0.5", "10.5", "1e300"]),
    "--pos-noise": _flag_values(_floats(0.0, 0.5), ["-0.1", "101"]),
    "--heading-noise": _flag_values(_floats(0.0, 15.0), ["-1", "181"]),
    "--speed": _flag_values(_floats(300.0, 700.0), ["0", "-500", "3601"]),
    "--law": _flag_values(st.sampled_from(sorted(LAWS)), ["telepathy", "RIPNA"]),
    "--rule": _flag_values(st.sampled_from(RULES), ["sideways"]),
    "--engine": _flag_values(st.sampled_from(ENGINES), ["warp", "Event"]),
}

# --set: cheap valid values per parameter (the default, or a safe alternative); law
# options by their dotted names, and a few by their old flat aliases
SAFE_SET: dict[str, list[str]] = {name: [str(default_value(name))]
                                  for name in parameter_names()}
SAFE_SET.update({
    "density": ["2", "3"], "ripna.lam": ["0", "1.5"], "rule": list(RULES), "sgta.social": [
        "true", "off"], "ideal_time": ["capture", "centre"], "epsilon": ["0", "0.1"],
    "capture": ["0.5", "2"], "tau": ["0.25"], "near_miss": ["4"], "sgta_q": ["0", "2"],
    "sgta.q": ["0.5"], "ripna.rule": list(RULES)})
SET_BAD = ["-1", "0", "1e308", "nan", "inf", "maybe", "1.5", "", "x=y"]


@st.composite
def set_items(draw: st.DrawFn, clean: bool) -> list[str]:
    """Draw one ``--set NAME=VALUE`` pair: a known or unknown name, a good or bad value.

    ``clean``: a known name and a good value.
    """
    name = draw(st.sampled_from(sorted(SAFE_SET)) if clean else st.one_of(
        st.sampled_from(sorted(SAFE_SET)),
        st.sampled_from(["warp", "", "Density", "r_min", "seeds"])))
    good = st.sampled_from(SAFE_SET.get(name, ["1"]))
    value = draw(good if clean else st.one_of(good, st.sampled_from(SET_BAD)))
    form = "pair" if clean else draw(st.sampled_from(["pair", "bare"]))
    return ["--set", f"{name}={value}" if form == "pair" else name]


@st.composite
def command_lines(draw: st.DrawFn) -> list[str]:
    """Draw a command line of the tiny base run plus up to five generated flags.

    A third of them use only valid values (which may still combine into an invalid
    set).
    """
    argv = list(BASE)
    clean = draw(st.integers(0, 2)) == 0
    for flag in draw(st.lists(st.sampled_from(sorted(FLAGS)), max_size=5, unique=True)):
        good, bad = FLAGS[flag]
        value = draw(good if clean else st.one_of(good, bad))
        if draw(st.booleans()):
            argv.append(f"{flag}={value}")  # the only way argparse takes "-inf"
        else:
            argv += [flag, value]
    for _ in range(draw(st.integers(0, 2))):
        argv += draw(set_items(clean))
    if draw(st.booleans()):
        argv.append("--quiet")
    return argv


def _finite(doc: Any) -> bool:
    if isinstance(doc, float):
        return math.isfinite(doc)
    if isinstance(doc, dict):
        return all(_finite(v) for v in doc.values())
    if isinstance(doc, list):
        return all(_finite(v) for v in doc)
    return True


def _refuse_constant(name: str) -> None:
    raise AssertionError(f"non-finite {name} in the JSON output")


class _FullStdout(io.StringIO):
    """A stdout on a full disk: every write fails with ENOSPC."""

    def write(self, s: str) -> int:
        raise OSError(errno.ENOSPC, "No space left on device")


class _ClosedStdout(io.StringIO):
    """A stdout whose reader went away: every write fails with EPIPE."""

    def write(self, s: str) -> int:
        raise BrokenPipeError(errno.EPIPE, "Broken pipe")


STDOUTS = {"full stdout": _FullStdout, "closed stdout": _ClosedStdout}
CALL_BOUND_S = 10.0  # s: the longest any fuzzed call may take
PROGRESS = re.compile(r"^(run \d+/\d+ done \(seed \d+, |seed \d+: |replay written to )")


def check_exit(argv: list[str], fault: str = "none") -> int:
    """Run main and return its exit code, checking what it printed.

    Exit 0 must print one finite JSON document, exit 2 exactly one
    ``ripna_events: error:`` line on stderr and nothing on stdout. With a ``fault``
    (:data:`STDOUTS`, or a fault of a path already in ``argv``) exit 0 is wrong: a
    failed output is exit 1 with one ``output failed`` line, a closed stdout exit 141
    with none. Exit 1 without a fault is allowed only for values at the ends of their
    ranges (a line ending in :data:`CHEAP_END`): a run refused while it ran (a Zeno guard
    at ``max_events_per_instant=1``), with one line.
    """
    out = STDOUTS.get(fault, io.StringIO)()
    err = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    assert "Traceback" not in err.getvalue(), err.getvalue()
    # progress lines (without --quiet) aside, the note of a plain-Python core, and the
    # warning that names flags the run does not read
    said = err.getvalue().splitlines()
    lines = [line for line in said if not PROGRESS.match(line)
             and not line.startswith(("ripna_events: note: ", "ripna_events: warning: "))]
    if fault != "none":
        assert code != 0, (fault, argv)
    if code == CLOSED_PIPE:
        assert fault == "closed stdout", (code, lines)
        assert lines == []
        return code
    if code == 1:
        assert len(lines) == 1, lines
        assert lines[0].startswith(("ripna_events: output failed: ",
                                    "ripna_events: simulation failed: ")), lines
        # a failed run only where values sit at the ends of their ranges (a Zeno guard
        # of one event per instant); a failed output only under a fault
        failed_run = "simulation failed" in lines[0]
        assert (failed_run and argv[-len(CHEAP_END):] == CHEAP_END) or (
            not failed_run and fault != "none"), (argv, fault, lines)
        return code
    if code == 0:
        doc = json.loads(out.getvalue(), parse_constant=_refuse_constant)
        assert _finite(doc)
        assert set(doc) == {"params", "runs", "summary"}
    else:
        assert code == 2, (code, err.getvalue())
        assert out.getvalue() == ""
        assert len(lines) == 1, lines
        assert lines[0].startswith("ripna_events: error: "), lines
    return code


# the accepted ends of the ranges that decide how much work a run does; a call with
# them flies 3 s of window after a ramp of density x 1 s, so that it stays cheap
EXTREME_VALUES: dict[str, list[str]] = {
    "--tau": ["0.001", "60"], "--dt": ["0.001", "60"], "--r-sen": ["1000", "0.001"],
    "--r-des": ["1000", "0.001"], "--capture": ["0.001"], "--lam": ["10", "0"],
    "--pos-noise": ["100"], "--heading-noise": ["180"], "--speed": ["3600", "0.001"],
    "--seed": ["9223372036854775807"], "--engine": list(ENGINES),
    "--law": sorted(LAWS),
}
EXTREME_SETS = ["root_tol=1e-12", "root_tol=0.001", "max_events_per_instant=1",
                "max_events_per_instant=1000000", "omega_max=1.5707963", "omega_max=1e-6",
                "broadphase_period=0.001", "k_gain=100", "k_gain=1e-9", "epsilon=1.5707",
                "straight_tol=0.1", "w_floor=1", "zem_margin=0.01", "near_miss=1000",
                "outer_radius=100000", "inner_radius=1e-3", "sgta.horizon=1e-3"]
CHEAP_END = ["--window", "3", "--set", "spawn_interval=1"]


@st.composite
def extreme_lines(draw: st.DrawFn) -> list[str]:
    """Draw a tiny run with up to four values at the accepted ends of their ranges."""
    argv = ["--density", str(draw(st.integers(1, 3))), "--json"]
    for flag in draw(st.lists(st.sampled_from(sorted(EXTREME_VALUES)), max_size=4,
                              unique=True)):
        argv += [flag, draw(st.sampled_from(EXTREME_VALUES[flag]))]
    for item in draw(st.lists(st.sampled_from(EXTREME_SETS), max_size=2, unique=True)):
        argv += ["--set", item]
    if draw(st.booleans()):
        argv.append("--quiet")
    return [*argv, *CHEAP_END]


PATH_FAULTS = ("out on a full device", "out below a file", "replay below a file")


@st.composite
def fuzzed_calls(draw: st.DrawFn) -> tuple[list[str], str]:
    """Draw a command line (generated or extreme) and a fault of the world around it."""
    argv = draw(st.one_of(command_lines(), extreme_lines()))
    fault = draw(st.sampled_from(["none", "none", *STDOUTS, *PATH_FAULTS]))
    return argv, fault


def check_call(argv: list[str], fault: str) -> tuple[int, float]:
    """Run one fuzzed call (:func:`check_exit`); return its exit code and wall time (s).

    Path faults get their paths here: /dev/full, or a name below a regular file in a
    fresh temporary folder (unwritable even for root).
    """
    with tempfile.TemporaryDirectory() as tmp:
        plain = Path(tmp) / "plain.txt"
        plain.write_text("x", encoding="utf-8")
        extra = {"out on a full device": ["--out", "/dev/full"],
                 "out below a file": ["--out", str(plain / "runs.jsonl")],
                 "replay below a file": ["--replay", str(plain / "run.html")]}.get(fault, [])
        t0 = time.perf_counter()
        code = check_exit([*extra, *argv], fault)  # argv's own end stays last
        return code, time.perf_counter() - t0


@settings(max_examples=200)
@given(command_lines())
@example([*BASE, "--lam", "1e308"])
@example([*BASE, "--engine", "stepped", "--dt", "2"])
@example([*BASE, "--r-des", "10", "--r-sen", "10"])
@example([*BASE, "--capture", "100"])
@example([*BASE, "--window", "0"])
@example([*BASE, "--set", "lam=1e308"])
@example([*BASE, "--seed=--"])  # argparse stores [] for a value of "--"
@example([*BASE, "--set=--"])
def test_every_command_line_exits_0_with_finite_json_or_2_with_one_line(argv):
    """Any command line ends in exit 0 with finite JSON or exit 2 with one stderr line."""
    check_exit(argv)


@pytest.mark.slow
@settings(max_examples=2000)
@given(command_lines())
def test_every_command_line_exits_cleanly_at_length(argv):
    """The command-line law over ten times more generated cases."""
    check_exit(argv)


@settings(max_examples=150, deadline=None)
@given(fuzzed_calls())
@example(([*BASE, "--tau", "1e-300"], "none"))  # used to hang both builds
@example((BASE, "full stdout"))  # used to end in a traceback
@example((BASE, "closed stdout"))
@example((BASE, "out on a full device"))
@example(([*BASE, "--engine", "stepped", "--dt", "0.001", *CHEAP_END], "none"))
def test_every_fuzzed_call_ends_cleanly_within_its_bound(call: tuple[list[str], str]) -> None:
    """Fuzzed calls with I/O faults and extreme values: one line or none, in bounded time."""
    _, seconds = check_call(*call)
    assert seconds < CALL_BOUND_S


@pytest.mark.slow
@settings(max_examples=1000, deadline=None)
@given(fuzzed_calls())
def test_a_thousand_fuzzed_calls_end_cleanly_within_their_bound(
        call: tuple[list[str], str]) -> None:
    """The fuzzed-call law over 1,000 calls (benchmarks/soak_cli.py runs 10,000)."""
    _, seconds = check_call(*call)
    assert seconds < CALL_BOUND_S


@pytest.mark.parametrize(("argv", "words"), [
    (["--lam", "1e308"], "lam"),
    (["--engine", "stepped", "--dt", "2"], "k_gain * dt"),
    (["--r-des", "0"], "r_des"),
    (["--capture", "100"], "capture"),
    (["--window", "0"], "window"),
    (["--set", "r_sen=inf"], "r_sen"),
    (["--speed", "1e308"], "--speed"),
    (["--seed", "9223372036854775808"], "--seed"),
], ids=lambda v: " ".join(v) if isinstance(v, list) else None)
def test_found_bad_inputs_are_refused_naming_the_value(argv, words):
    """The inputs that used to end in a traceback now get one line naming the value."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert main([*BASE, *argv]) == 2
    assert words in err.getvalue()


# ---------------------------------------------------------------------------------------
# scenario files
# ---------------------------------------------------------------------------------------

GOOD_COORD = st.floats(-60.0, 60.0)
BAD_NUMBER = st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e6, 10**400])
WRONG_TYPE = st.sampled_from(["west", True, False, [1, 2], {"x": 1}, "1e3"])


@st.composite
def flight_records(draw: st.DrawFn, clean: bool) -> dict[str, Any]:
    """Draw one flight record with each field good, out of range, of a wrong type or absent.

    ``clean``: every field present is good.
    """

    def value(good: st.SearchStrategy[Any]) -> Any:
        if clean or draw(st.integers(0, 5)):
            return draw(good)
        return draw(st.one_of(BAD_NUMBER, WRONG_TYPE, st.none()))

    rec: dict[str, Any] = {}
    for key in ("x", "y", "dest_x", "dest_y"):
        if clean or draw(st.integers(0, 15)):  # now and then a required field is missing
            rec[key] = value(GOOD_COORD)
    speeds = st.floats(300.0, 700.0)
    radii = st.floats(1.0, 5.0)
    optional = {"spawn_time": st.floats(0.0, 20.0), "heading": st.floats(-360.0, 360.0),
                "speed": speeds if clean else st.one_of(speeds, st.sampled_from([0.0, -500.0])),
                "r_min": radii if clean else st.one_of(radii, st.sampled_from([0.0, 1e-6]))}
    for key, good in optional.items():
        if draw(st.booleans()):
            rec[key] = value(good)
    if not clean and draw(st.integers(0, 20)) == 0:
        rec["altitude"] = 3
    return rec


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v).replace(",", ";").replace("\n", " ")


@st.composite
def scenario_files(draw: st.DrawFn) -> tuple[str, bytes]:
    """(file name, bytes) of a JSON or CSV scenario, valid or broken in many ways."""
    clean = draw(st.booleans())
    flights = draw(st.lists(flight_records(clean), min_size=0 if not clean else 1,
                            max_size=4))
    if not clean and flights and draw(st.integers(0, 5)) == 0:
        flights.append(dict(flights[0]))  # a duplicate flight
    kind = draw(st.sampled_from(["json", "json-list", "csv"] if clean else
                                ["json", "json-list", "csv", "broken-json", "bytes"]))
    if kind == "bytes":
        return "s.json", draw(st.binary(max_size=40))
    if kind.startswith("json") or kind == "broken-json":
        doc: Any = flights if kind == "json-list" else {"flights": flights}
        text = json.dumps(doc)  # writes nan/inf as NaN/Infinity, as some tools do
        if kind == "broken-json":
            text = text[: draw(st.integers(0, max(0, len(text) - 1)))]
        return "s.json", text.encode()
    columns = sorted({k for f in flights for k in f}) or ["x", "y", "dest_x", "dest_y"]
    lines = [",".join(columns)]
    lines += [",".join(_csv_cell(f.get(c)) for c in columns) for f in flights]
    if not clean and flights and draw(st.integers(0, 10)) == 0:
        lines.append(lines[-1] + ",5")  # a ragged row
    return "s.csv", ("\n".join(lines) + "\n").encode()


@settings(max_examples=200)
@given(scenario_files(), st.sampled_from(["ripna", "none"]))
@example(("s.csv", b"x,y,dest_x,dest_y,speed\n0,0,10,0,0\n"), "ripna")
@example(("s.json", b'{"flights": [{"x": 0, "y": 0, "dest_x": 50, "dest_y": 0}, '
                    b'{"x": 0, "y": 0, "dest_x": 50, "dest_y": 0}]}'), "ripna")
@example(("s.json", b'[{"x": true, "y": 0, "dest_x": 50, "dest_y": 0}]'), "none")
@example(("s.json", b'[{"x": 1' + b"0" * 400 + b', "y": 0, "dest_x": 5, "dest_y": 0}]'),
         "none")
@example(("s.json", b"[" * 100_000), "none")
def test_every_scenario_file_exits_0_with_finite_json_or_2_with_one_line(case, law):
    """Any scenario file ends in exit 0 with finite JSON or exit 2 with one stderr line."""
    check_scenario_file(case, law)


def check_scenario_file(case: tuple[str, bytes], law: str) -> None:
    """Write the generated file and check that flying it exits cleanly."""
    name, data = case
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / name
        path.write_bytes(data)
        check_exit(["--scenario", str(path), "--law", law, "--window", "30", "--json",
                    "--quiet"])


@pytest.mark.slow
@settings(max_examples=2000)
@given(scenario_files(), st.sampled_from(sorted(LAWS)))
def test_every_scenario_file_exits_cleanly_at_length(case, law):
    """The scenario-file law over ten times more generated cases."""
    check_scenario_file(case, law)


@pytest.mark.parametrize(("text", "words"), [
    ('[{"x": true, "y": 0, "dest_x": 50, "dest_y": 0}]', "x must be a number"),
    ('[{"x": "0", "y": 0, "dest_x": 50, "dest_y": 0}]', "x must be a number"),
    ('[{"x": 1e999, "y": 0, "dest_x": 50, "dest_y": 0}]', "finite"),
    ('[{"x": 0, "y": 0, "dest_x": 50, "dest_y": 0}, {"x": 0, "y": 0, "dest_x": 50, '
     '"dest_y": 0}]', "duplicates flight 0"),
    ('[{"x": 0, "y": 0, "dest_x": 50, "dest_y": 0, "speed": 0}]', "speed"),
    ('[{"x": 0, "y": 0, "dest_x": 50, "dest_y": 0, "speed": 5000}]', "speed"),
    ('[{"x": 0, "y": 0, "dest_x": 50, "dest_y": 0, "r_min": 1e-6}]', "r_min"),
    ('[{"x": 2e5, "y": 0, "dest_x": 50, "dest_y": 0}]', "within"),
    ("[" * 100_000, "JSON"),
], ids=["bool", "string", "infinite", "duplicate", "zero speed", "fast", "tight turn",
        "far away", "deep"])
def test_bad_scenario_values_are_refused_naming_them(tmp_path, text, words):
    """Wrong types, duplicates and out-of-range values in a scenario get one clear line."""
    path = tmp_path / "s.json"
    path.write_text(text, encoding="utf-8")
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert main(["--scenario", str(path), "--json"]) == 2
    assert words in err.getvalue()
