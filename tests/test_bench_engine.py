"""The engine benchmark against another revision: what its children measure, and bad flags."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from benchmarks import bench_engine as bench
from ripna_events.model.params import Params

ROOT = Path(__file__).resolve().parent.parent


def test_the_scaled_fields_rebuild_the_benchmarks_params() -> None:
    """A child given the scaled fields by name flies the Params that bench_params builds."""
    for n, window in ((60, Params().window), (60, 300.0), (2000, 60.0)):
        fields = bench.scaled_fields(n, window)
        assert replace(Params(), **fields) == bench.bench_params(n, window)
    assert {"outer_radius", "inner_radius", "spawn_interval"} <= set(
        bench.scaled_fields(2000, 60.0))


def test_the_queue_child_times_this_trees_queue() -> None:
    """The queue's child program runs on the package and prints its cost per pop and push."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run([sys.executable, "-c", bench._QUEUE_CHILD, "100", "2000", "0"],
                         cwd=ROOT, env=env, capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["ns"] > 0.0


@pytest.mark.parametrize(("argv", "says"), [
    (["--queue", "1000"], "--queue needs --against REV"),
    (["--against", "HEAD", "--queue", "0"], "--queue SIZE must be >= 1"),
    (["--against", "HEAD", "--only", "60", "--only", "2000"], "at most one --only"),
])
def test_a_bad_comparison_is_refused_before_anything_is_built(
        argv: list[str], says: str, capsys: pytest.CaptureFixture[str]) -> None:
    """Exit code 2 and the reason, without extracting or compiling the other revision."""
    assert bench.main(argv) == 2
    assert says in capsys.readouterr().err
