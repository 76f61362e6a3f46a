"""Output faults: a full disk, a closed pipe and unwritable paths are one line, or quiet."""

from __future__ import annotations

import resource
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from analysis import reproduce_paper
from ripna_events.app.faults import CLOSED_PIPE
from ripna_events.app.store import read_rows

from .test_analysis import PAPER

TINY = ["--density", "2", "--window", "50", "--quiet"]
ROOT = Path(__file__).resolve().parent.parent


def _run(args: list[str], stdout: object = subprocess.DEVNULL, limit: int | None = None,
         module: str = "ripna_events.run") -> subprocess.CompletedProcess[str]:
    """Run ``python -m module args`` from the project root; ``limit``: the largest file, bytes."""

    def cap() -> None:
        if limit is not None:  # writes past the cap fail with EFBIG, as on a full disk
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return subprocess.run([sys.executable, "-m", module, *args], stdout=stdout,
                          stderr=subprocess.PIPE, text=True, cwd=ROOT, timeout=120,
                          preexec_fn=cap, check=False)


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("extra", [[], ["--json"]], ids=["table", "json"])
def test_a_full_stdout_is_one_line_and_exit_1(extra: list[str]) -> None:
    """The table or the JSON document on a full device: one line on stderr, exit 1."""
    with open("/dev/full", "w") as full:
        done = _run([*TINY, *extra], stdout=full)
    assert done.returncode == 1
    assert _one_line(done.stderr) == ("ripna_events: output failed: cannot write stdout: "
                                      "No space left on device")


def test_out_on_a_full_device_is_one_line_and_exit_1() -> None:
    """--out /dev/full: one line naming the file, exit 1 (the close does not raise again)."""
    done = _run([*TINY, "--out", "/dev/full"])
    assert done.returncode == 1
    assert "cannot write /dev/full: No space left on device" in _one_line(done.stderr)


def test_replay_on_a_full_device_is_one_line_and_exit_1() -> None:
    """--replay /dev/full: one line naming the replay, exit 1."""
    done = _run([*TINY, "--replay", "/dev/full"])
    assert done.returncode == 1
    assert "--replay: cannot write /dev/full" in _one_line(done.stderr)


@pytest.mark.parametrize("extra", [[], ["--json"], ["--runs", "2"]])
def test_a_closed_stdout_pipe_ends_quietly(extra: list[str]) -> None:
    """A reader that went away before the output: no line at all, exit 128 + SIGPIPE."""
    proc = subprocess.Popen([sys.executable, "-m", "ripna_events.run", *TINY, *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    assert proc.stdout is not None
    assert proc.stderr is not None
    proc.stdout.close()  # the reader is gone before a byte is written
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == CLOSED_PIPE
    assert err == ""


@pytest.mark.parametrize("flag", ["--out", "--replay"])
def test_a_path_under_a_regular_file_is_refused_before_any_run(tmp_path: Path,
                                                               flag: str) -> None:
    """A path below a regular file (unwritable even for root): exit 2, one line."""
    plain = tmp_path / "plain.txt"
    plain.write_text("x", encoding="utf-8")
    done = _run([*TINY, flag, str(plain / "x.out")])
    assert done.returncode == 2
    assert _one_line(done.stderr).startswith("ripna_events: error:")


def test_a_disk_that_fills_up_keeps_the_runs_written_and_resume_completes(
        tmp_path: Path) -> None:
    """Writes failing mid-sweep: exit 1, one line; the finished runs stay and resume on."""
    out = tmp_path / "runs.jsonl"
    args = [*TINY, "--runs", "6", "--workers", "1", "--out", str(out)]
    done = _run(args, limit=5000)  # room for about two lines of about 2 kB
    assert done.returncode == 1
    assert "cannot write" in _one_line(done.stderr)
    kept = read_rows(out)
    assert 1 <= len(kept.rows) < 6
    assert [r["seed"] for r in kept.rows] == list(range(len(kept.rows)))
    again = _run([*args, "--resume"])
    assert again.returncode == 0, again.stderr
    assert sorted(r["seed"] for r in read_rows(out).rows) == list(range(6))


def test_an_analysis_script_on_a_full_stdout_is_one_line_and_exit_1(tmp_path: Path) -> None:
    """The paper reproduction's tables on a full device: one line, exit 1."""
    with open("/dev/full", "w") as full:
        done = _run([*PAPER, "--out-dir", str(tmp_path)], stdout=full,
                    module="analysis.reproduce_paper")
    assert done.returncode == 1
    line = _one_line(done.stderr)
    assert line.startswith("reproduce_paper: output failed:")
    assert line.endswith("No space left on device")


def test_an_analysis_output_that_cannot_be_written_is_one_line(tmp_path: Path,
                                                               capsys: pytest.CaptureFixture[str],
                                                               ) -> None:
    """An output file of the paper reproduction that is a folder: one line, exit 1."""
    (tmp_path / "meta.json").mkdir()
    assert reproduce_paper.main([*PAPER, "--out-dir", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert _one_line(err) == (f"reproduce_paper: output failed: cannot write "
                              f"{tmp_path / 'meta.json'}: Is a directory")
