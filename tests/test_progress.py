"""Progress on stderr: bars on a terminal, plain lines elsewhere, nothing with --quiet."""

from __future__ import annotations

import io
import json
from types import SimpleNamespace

import pytest

from ripna_events.app import progress as progress_module
from ripna_events.app.cli import main
from ripna_events.app.progress import RunProgress, SweepProgress


class Terminal(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self) -> bool:
        """Say that the stream is a terminal."""
        return True


class Clock:
    """A hand-driven clock (s)."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        """Return the time the test set (s)."""
        return self.now


def test_run_progress_writes_a_line_now_and_then_off_a_terminal() -> None:
    """Off a terminal a run writes a line per `every` seconds with ETA and events/s."""
    stream, clock = io.StringIO(), Clock()
    bar = RunProgress(stream, 400.0, "seed 0", every=10.0, clock=clock)
    clock.now = 4.0
    bar(100.0, None, 8000)
    assert stream.getvalue() == ""  # not yet 10 s
    clock.now = 10.0
    bar(200.0, None, 20000)
    clock.now = 12.0
    bar(210.0, 500.0, 21000)  # the window's end is known now; too soon for a line
    bar.close()
    lines = stream.getvalue().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("seed 0: 200/400 sim s (50%)")
    assert "ETA 00:10" in lines[0]
    assert "2,000 events/s" in lines[0]


def test_run_progress_draws_a_bar_on_a_terminal() -> None:
    """On a terminal a run is a bar in simulated seconds with events/s."""
    stream, clock = Terminal(), Clock()
    bar = RunProgress(stream, 1000.0, "seed 3", clock=clock)
    clock.now = 2.0
    bar(250.0, None, 4096)
    text = stream.getvalue()
    assert "seed 3" in text
    assert "25%" in text
    assert "250/1000 sim s" in text
    assert "2,048 events/s" in text
    bar.close()
    assert "100%" in stream.getvalue()


def test_sweep_progress_counts_runs_and_gives_an_eta() -> None:
    """Off a terminal each finished run writes `run k/N done` with an ETA."""
    stream, clock = io.StringIO(), Clock()
    sweep = SweepProgress(stream, 5, already=2, clock=clock)
    clock.now = 30.0
    sweep(1, 3, SimpleNamespace(seed=2, wall_s=29.5))
    lines = stream.getvalue().splitlines()
    assert lines == ["run 3/5 done (seed 2, 29.5 s), ETA 01:00"]


def test_sweep_progress_draws_a_bar_on_a_terminal() -> None:
    """On a terminal a sweep is a bar of runs done out of the total."""
    stream = Terminal()
    sweep = SweepProgress(stream, 4, already=1)
    sweep(1, 3, SimpleNamespace(seed=1, wall_s=1.0))
    sweep.close()
    assert "2/4" in stream.getvalue()


def test_long_single_run_reports_progress_on_stderr_only(capsys, monkeypatch) -> None:
    """A single run writes progress lines on stderr while --json stdout stays one document."""
    monkeypatch.setattr(progress_module, "LINE_EVERY", 0.0)
    assert main(["--density", "20", "--window", "1500", "--json"]) == 0
    out, err = capsys.readouterr()
    json.loads(out)
    lines = err.strip().splitlines()
    assert lines
    assert all(line.startswith("seed 0: ") for line in lines)
    assert any("events/s" in line and "ETA" in line for line in lines)


@pytest.mark.parametrize("runs", ["1", "3"])
def test_quiet_silences_progress(capsys, monkeypatch, runs: str) -> None:
    """--quiet writes nothing on stderr, for a run and for a sweep."""
    monkeypatch.setattr(progress_module, "LINE_EVERY", 0.0)
    assert main(["--density", "20", "--window", "1500", "--runs", runs, "--workers", "1",
                 "--json", "--quiet"]) == 0
    out, err = capsys.readouterr()
    json.loads(out)
    assert err == ""
