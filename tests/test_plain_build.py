"""A plain-Python installation says so: at run time, and in compiled().reason."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import ripna_events
from ripna_events.core import compiled

PACKAGE = Path(ripna_events.__file__).parent
PROBE = "import json, ripna_events as rp; print(json.dumps(rp.compiled().reason))"


def _plain_copy(tmp_path: Path) -> Path:
    """Return a folder holding the package's sources alone, with no compiled module."""
    shutil.copytree(PACKAGE, tmp_path / "ripna_events",
                    ignore=shutil.ignore_patterns("*.so", "*.pyd", "*.c", "__pycache__"))
    return tmp_path


def _run(where: Path, *args: str) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, *args], cwd=where, env=env, capture_output=True,
                          text=True, timeout=300, check=False)


def test_a_compiled_core_gives_no_reason_and_no_note(tmp_path: Path) -> None:
    """Where the core is compiled, compiled().reason is None and a run says nothing of it."""
    if not all(compiled().values()):
        pytest.skip("compiled core not built here")
    assert compiled().reason is None
    done = _run(tmp_path, "-m", "ripna_events.run", "--density", "2", "--window", "50",
                "--quiet")
    assert done.returncode == 0
    assert done.stderr == ""


def test_a_plain_python_core_says_why_in_one_line(tmp_path: Path) -> None:
    """Sources without a compiled core: compiled().reason says why, a run one line on stderr."""
    where = _plain_copy(tmp_path)
    reason = json.loads(_run(where, "-c", PROBE).stdout)
    assert reason.startswith("this installation has no compiled core")
    done = _run(where, "-m", "ripna_events.run", "--density", "2", "--window", "50",
                "--quiet")
    assert done.returncode == 0
    assert done.stderr.splitlines() == [f"ripna_events: note: {reason}"]
