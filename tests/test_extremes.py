"""Extreme but accepted values: no hang, no overflow, and both builds agree."""

from __future__ import annotations

import ast
import faulthandler
import json
import math
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import ripna_events
from ripna_events.app.runner import result_digest, run_one
from ripna_events.core import compiled, source_of
from ripna_events.engines.common import SimulationError
from ripna_events.geometry import conflict
from ripna_events.model.params import RANGES, ParameterError, Params
from ripna_events.model.scenario import ScenarioError, toward

PACKAGE = Path(ripna_events.__file__).parent


def _plain_tick_index() -> Any:
    """Return tick_index interpreted from its source, whatever was compiled.

    Only the function is taken (its module cimports compiled siblings), run with what
    its source names: Cython's pure-Python shadow, libc's ceil as that shadow gives it,
    and the module's constant.
    """
    import cython
    from cython.cimports.libc.math import ceil

    path = source_of(PACKAGE, "ripna_events.geometry.conflict")
    tree = ast.parse(path.read_text(encoding="utf-8"))
    node = next(n for n in tree.body
                if isinstance(n, ast.FunctionDef) and n.name == "tick_index")
    space: dict[str, Any] = {"cython": cython, "ceil": ceil,
                             "_TICKS_MAX": conflict.TICKS_MAX}
    exec(compile(ast.Module([node], []), str(path), "exec"), space)
    return space["tick_index"]


PLAIN_TICK_INDEX = _plain_tick_index()
HEAD_ON = [toward(0.0, 0.0, 40.0, 0.0), toward(20.0, 0.3, -20.0, 0.3)]
BOUND_S = 10.0  # s of wall time that one extreme run may take


@contextmanager
def time_bound(seconds: float) -> Iterator[None]:
    """Kill the test process (with every thread's stack) if the block outlives ``seconds``.

    A watchdog thread of the interpreter does it, so that a loop inside compiled code,
    which never returns to Python to see a signal, is caught too.
    """
    faulthandler.dump_traceback_later(seconds, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


def _outcome(fn: Any, *args: float) -> tuple[str, object]:
    try:
        return "value", fn(*args)
    except ValueError as exc:
        return "error", str(exc)


EXTREME = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e-17, 5e-324, 1e300, 2.0**50, 2.0**63, -2.0**63]))


@given(EXTREME, EXTREME, EXTREME)
@example(0.0, 1e-17, 1000.0)  # the compiled cast of ceil(1e20) used to overflow and hang
@example(0.0, 1e-300, 144.0)
@example(1e15, 1e-6, 1e15 + 1.0)
@example(0.0, 0.01, 83.71)
@settings(max_examples=400)
def test_tick_index_agrees_in_both_builds_on_any_doubles(t0: float, tau: float,
                                                         t: float) -> None:
    """tick_index of the build in use and of its plain-Python twin: same tick or same error."""
    with time_bound(BOUND_S):
        built = _outcome(conflict.tick_index, t0, tau, t)
        plain = _outcome(PLAIN_TICK_INDEX, t0, tau, t)
    assert built == plain
    if built[0] == "value":
        k = built[1]
        assert isinstance(k, int)
        assert t0 + k * tau >= t > t0 + (k - 1) * tau


def _ends(name: str) -> list[float]:
    low, high, _ = RANGES[name]
    return [low, high] if low > 0 else [high]


# every floor and ceiling that decides how much work a run does, on a head-on pair
EXTREMES: dict[str, list[float]] = {
    "tau": _ends("tau"), "root_tol": _ends("root_tol"), "speed": [1.0, 1e-4],
    "omega_max": [math.pi / 2, 1e-4], "r_sen": [1000.0, 1e-3], "r_des": [1000.0, 1e-3],
    "pos_noise": [100.0], "heading_noise_deg": [180.0], "k_gain": [1e-3, 1.9],
    "broadphase_period": [1e-3, 3600.0], "capture": [1e-3, 10.0], "near_miss": [1e-3, 1000.0],
    "epsilon": [0.0, 1.5], "straight_tol": [0.0, 0.1], "zem_margin": [0.01], "w_floor": [1.0],
}


@st.composite
def extreme_params(draw: st.DrawFn) -> tuple[Params, str]:
    """Draw parameters with a few fields at their accepted ends, and an engine."""
    names = draw(st.lists(st.sampled_from(sorted(EXTREMES)), min_size=1, max_size=4,
                          unique=True))
    values: dict[str, Any] = {n: draw(st.sampled_from(EXTREMES[n])) for n in names}
    engine = draw(st.sampled_from(["event", "stepped"]))
    if engine == "stepped":
        values["dt"] = draw(st.sampled_from([RANGES["dt"][0], 0.1]))
    values["window"] = 20.0
    return Params().updated(values), engine


@given(extreme_params(), st.sampled_from(["ripna", "sgta", "mvp", "vo", "none"]))
@settings(max_examples=20, deadline=None)
def test_extreme_accepted_parameters_end_in_bounded_time(case: tuple[Params, str],
                                                          law: str) -> None:
    """A head-on pair with fields at their accepted ends: a result or one clean error."""
    params, engine = case
    try:
        params.validate()
    except ParameterError:
        return  # a refused combination (k_gain * tau >= 2, ...): refused, not run
    t = time.perf_counter()
    with time_bound(60.0):
        try:
            run_one(params, 0, law, engine, HEAD_ON)
        except (SimulationError, ParameterError, ScenarioError):
            pass  # a Zeno guard or a refusal: one line on the command line
    assert time.perf_counter() - t < BOUND_S


@pytest.mark.parametrize("value", [0.0, 5e-4, 1e-300])
@pytest.mark.parametrize("name", ["tau", "dt"])
def test_periods_below_their_floor_are_refused(name: str, value: float) -> None:
    """A tau or dt below a millisecond is refused, naming the parameter."""
    with pytest.raises(ParameterError, match=name):
        Params().updated({name: value}).validate()


def test_root_tol_below_its_floor_is_refused() -> None:
    """root_tol below 1e-12 s (finer than the floats of a long run) is refused."""
    with pytest.raises(ParameterError, match="root_tol"):
        Params().updated({"root_tol": 1e-300}).validate()


# the runs at the ends that both builds must give bit for bit
CROSS = """
import json, sys
from ripna_events import Params
from ripna_events.core import compiled, source_of
from ripna_events.app.runner import result_digest, run_one
from ripna_events.model.scenario import ScenarioError, toward

head_on = [toward(0.0, 0.0, 40.0, 0.0), toward(20.0, 0.3, -20.0, 0.3)]
out = {"compiled": any(compiled().values())}
for name, (values, engine) in json.loads(sys.argv[1]).items():
    out[name] = result_digest(run_one(Params().updated(values), 0, "ripna", engine, head_on))
json.dump(out, sys.stdout)
"""
CROSS_CASES = {
    "tau-floor": ({"tau": RANGES["tau"][0], "window": 20.0}, "event"),
    "root_tol-floor": ({"root_tol": RANGES["root_tol"][0], "window": 20.0}, "event"),
    "dt-floor": ({"dt": RANGES["dt"][0], "window": 20.0}, "stepped"),
    "fast-tight": ({"speed": 1.0, "omega_max": math.pi / 2, "tau": 60.0, "k_gain": 0.01,
                    "window": 20.0}, "event"),
}


def test_compiled_and_plain_builds_agree_at_the_floors(tmp_path: Path) -> None:
    """The runs at the floors of tau, dt and root_tol: equal digests from both builds."""
    if not any(compiled().values()):
        pytest.skip("compiled core not built here: nothing to compare the source with")
    source = tmp_path / "source"
    shutil.copytree(PACKAGE, source / "ripna_events",
                    ignore=shutil.ignore_patterns("*.so", "*.pyd", "*.c", "__pycache__"))
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([sys.executable, "-c", CROSS, json.dumps(CROSS_CASES)], env=env,
                          cwd=source, capture_output=True, text=True, timeout=300, check=True)
    plain = json.loads(done.stdout)
    assert plain.pop("compiled") is False
    built = {name: result_digest(run_one(Params().updated(values), 0, "ripna", engine,
                                         HEAD_ON))
             for name, (values, engine) in CROSS_CASES.items()}
    assert plain == built
