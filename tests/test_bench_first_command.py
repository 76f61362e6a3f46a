"""The first-command benchmark times what the README tells a new user to run."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

from benchmarks import bench_first_command as bench

ROOT = Path(__file__).resolve().parent.parent


def test_the_first_command_is_the_readmes_install_and_main_job() -> None:
    """The command timed makes a venv, installs and runs the main job at density 60."""
    command = bench.first_command((ROOT / "README.md").read_text(encoding="utf-8"))
    assert command.startswith("python3 -m venv")
    assert "pip install" in command
    assert command.endswith("python -m ripna_events.run --density 60")


def test_the_first_sh_block_is_taken_and_a_readme_without_one_is_refused() -> None:
    """Of two sh blocks the first is the command; python blocks are not commands."""
    text = "```python\nx = 1\n```\n\n```sh\nfirst\nline two\n```\n\n```sh\nsecond\n```\n"
    assert bench.first_command(text) == "first\nline two"
    with pytest.raises(ValueError, match="no ```sh block"):
        bench.first_command("```python\nx = 1\n```\n")


def test_the_new_users_environment_has_no_virtual_environment(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    """The active venv's bin leaves PATH, and VIRTUAL_ENV and PYTHONPATH go."""
    venv = tmp_path / "venv"
    monkeypatch.setattr(sys, "prefix", str(venv))
    monkeypatch.setattr(sys, "base_prefix", str(tmp_path / "base"))
    monkeypatch.setenv("VIRTUAL_ENV", str(venv))
    monkeypatch.setenv("PYTHONPATH", "/somewhere")
    monkeypatch.setenv("PATH", os.pathsep.join([str(venv / "bin"), "/usr/bin", "/bin"]))
    env = bench.new_user_env()
    assert "VIRTUAL_ENV" not in env
    assert "PYTHONPATH" not in env
    assert env["PATH"].split(os.pathsep) == ["/usr/bin", "/bin"]


def test_a_revision_that_does_not_exist_is_refused_before_any_clone(
        capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """A bad revision gets exit code 2 and git's message; nothing is cloned."""
    assert bench.main(["--against", "no-such-revision", "--workdir", str(tmp_path)]) == 2
    assert "no-such-revision" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_fewer_than_one_repeat_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    """--repeats 0 gets exit code 2 and says why."""
    assert bench.main(["--against", "HEAD", "--repeats", "0"]) == 2
    assert "--repeats must be >= 1" in capsys.readouterr().err
