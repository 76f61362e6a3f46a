"""CPU time of importing the package, with and without OpenBLAS's idle spin.

numpy's OpenBLAS starts one thread per core when it loads, and each thread spins for
2**OPENBLAS_THREAD_TIMEOUT cycles (OpenBLAS's default: 28, about 0.1 s) before it sleeps.
``ripna_events`` sets OPENBLAS_THREAD_TIMEOUT to 4 when numpy is not loaded yet and the
variable is not set (docs/design.md, "Whole-process cost"); a value already set wins, so
setting 28 gives back OpenBLAS's default. This script alternates whole processes of
``python -c "import ripna_events.run"`` with the package's setting and with 28, and of
``python -c "import numpy"`` and of an empty interpreter for reference, and prints the
median user + system CPU of each and the ratio::

    python benchmarks/bench_import.py --repeats 9
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
from collections.abc import Sequence

CASES = (
    ("import ripna_events.run (package setting)", "import ripna_events.run", None),
    ("import ripna_events.run (OpenBLAS default 28)", "import ripna_events.run", "28"),
    ("import numpy (OpenBLAS default)", "import numpy", None),
    ("empty interpreter", "pass", None),
)


def cpu_of(code: str, timeout: str | None) -> float:
    """Return the user + system CPU seconds of one ``python -c code`` process."""
    env = dict(os.environ)
    env.pop("OPENBLAS_THREAD_TIMEOUT", None)
    if timeout is not None:
        env["OPENBLAS_THREAD_TIMEOUT"] = timeout
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run([sys.executable, "-c", code], env=env, check=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main(argv: Sequence[str] | None = None) -> int:
    """Command line; see the module docstring."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=9, help="alternations (default 9)")
    ns = ap.parse_args(argv)
    if ns.repeats < 1:
        print("bench_import: --repeats must be >= 1", file=sys.stderr)
        return 2
    cpu: dict[str, list[float]] = {name: [] for name, _, _ in CASES}
    for _ in range(ns.repeats):
        for name, code, timeout in CASES:
            cpu[name].append(cpu_of(code, timeout))
    print(f"median CPU s of whole processes over {ns.repeats} alternations "
          f"({os.cpu_count()} cores)")
    for name, _, _ in CASES:
        print(f"{name:48s} {statistics.median(cpu[name]):6.3f}")
    ours, spin = (statistics.median(cpu[name]) for name, _, _ in CASES[:2])
    print(f"ratio package setting / OpenBLAS default = {ours / spin:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
