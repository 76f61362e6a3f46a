"""What importing the package does to the process: OpenBLAS's idle spin (docs/design.md).

Each case runs in a fresh interpreter, since numpy loads once per process.
"""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

SHOW = "import os; print(os.environ.get('OPENBLAS_THREAD_TIMEOUT'))"


def _env_after(code: str, preset: str | None) -> str:
    env = dict(os.environ)
    env.pop("OPENBLAS_THREAD_TIMEOUT", None)
    if preset is not None:
        env["OPENBLAS_THREAD_TIMEOUT"] = preset
    out = subprocess.run([sys.executable, "-c", f"{code}; {SHOW}"], env=env, check=True,
                         capture_output=True, text=True)
    return out.stdout.strip()


@pytest.mark.parametrize(("code", "preset", "seen"), [
    ("import ripna_events", None, "4"),  # numpy not loaded yet: the short spin
    ("import ripna_events", "28", "28"),  # a value already set wins
    ("import numpy; import ripna_events", None, "None"),  # too late to matter: untouched
])
def test_the_openblas_spin_is_shortened_only_before_numpy_loads(code, preset, seen):
    """The package sets OPENBLAS_THREAD_TIMEOUT=4 only if unset and numpy is not loaded."""
    assert _env_after(code, preset) == seen


SPY = """
import os, sys
class Spy:
    def find_spec(self, name, path=None, target=None):
        if name == "numpy":
            print("numpy loads with", os.environ.get("OPENBLAS_THREAD_TIMEOUT"))
            sys.meta_path.remove(self)
sys.meta_path.insert(0, Spy())
import ripna_events
"""


def test_numpy_loads_after_the_setting():
    """The setting precedes numpy's first load, so OpenBLAS reads it when it starts."""
    env = dict(os.environ)
    env.pop("OPENBLAS_THREAD_TIMEOUT", None)
    out = subprocess.run([sys.executable, "-c", SPY], env=env, check=True,
                         capture_output=True, text=True)
    assert out.stdout.splitlines()[0] == "numpy loads with 4"
