"""Wall time of the README's first command on fresh clones, against a git revision.

The first command a new user runs (make a venv, install, run the main job) is the
README's first ``sh`` block. For each repeat, alternately for REV and for the revision
measured, the script clones this checkout into a new temporary folder, checks the
revision out and runs that revision's own first command with bash, from the clone's
folder and with no virtual environment active. It prints each wall time, the means and
their ratio, and each run's ``events processed`` line, so that a run which did not get
as far as the table shows at once.

Only committed work is measured: a clone holds no uncommitted change. Each try installs
from nothing, so pip's cache and the network count, as they do for a new user; the
alternation is what makes the two revisions' times comparable on a shared machine.

Usage::

    python benchmarks/bench_first_command.py --against 8fe1459 --repeats 2
    python benchmarks/bench_first_command.py --against HEAD~1 --rev HEAD --repeats 3

This is a script, not a test: timings depend on the machine and the network.
"""

from __future__ import annotations

import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
_SH_BLOCK = re.compile(r"^```sh\n(.*?)^```", re.DOTALL | re.MULTILINE)


def first_command(readme: str) -> str:
    """Return the README's first command: the text of its first ``sh`` block."""
    block = _SH_BLOCK.search(readme)
    if block is None:
        raise ValueError("the README has no ```sh block")
    return block.group(1).strip()


def _git(*args: str, cwd: Path = ROOT) -> str:
    """Run git in ``cwd`` and return its output; raise ValueError with git's message."""
    done = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True,
                          check=False)
    if done.returncode != 0:
        raise ValueError(f"git {' '.join(args)}: {done.stderr.strip()}")
    return done.stdout.strip()


def commit_of(rev: str) -> str:
    """Return the short commit id that ``rev`` names in this checkout."""
    return _git("rev-parse", "--short", "--verify", f"{rev}^{{commit}}")


def new_user_env() -> dict[str, str]:
    """Return this process's environment without its virtual environment.

    A new user's shell has none active: ``python3`` must be the system's, and nothing
    installed here may leak into the clone's venv.
    """
    env = {k: v for k, v in os.environ.items()
           if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME", "PIP_REQUIRE_VIRTUALENV")}
    if sys.prefix != sys.base_prefix:
        venv_bin = str(Path(sys.prefix) / "bin")
        env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                      if p != venv_bin)
    return env


def time_first_command(commit: str, workdir: Path) -> tuple[float, str]:
    """Clone ``commit`` into a new folder of ``workdir`` and time its README command.

    Returns the wall seconds of the command and its ``events processed`` line. Raises
    RuntimeError, with the end of the output, if the command fails.
    """
    clone = Path(tempfile.mkdtemp(prefix=f"{commit}-", dir=workdir))
    _git("clone", "--quiet", str(ROOT), str(clone))
    _git("checkout", "--quiet", commit, cwd=clone)
    command = first_command((clone / "README.md").read_text(encoding="utf-8"))
    t0 = time.perf_counter()
    done = subprocess.run(["bash", "-c", command], cwd=clone, env=new_user_env(),
                          capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    output = done.stdout + done.stderr
    if done.returncode != 0:
        tail = "\n".join(output.splitlines()[-15:])
        raise RuntimeError(f"{commit}: the first command exited {done.returncode}:\n{tail}")
    events = next((" ".join(line.split()) for line in done.stdout.splitlines()
                   if line.startswith("events processed")), "no 'events processed' line")
    return wall, events


def compare(rev: str, against: str, repeats: int, workdir: Path) -> str:
    """Alternate the two revisions' first commands ``repeats`` times; return the report."""
    commits = [commit_of(against), commit_of(rev)]
    walls: dict[str, list[float]] = {c: [] for c in commits}
    lines = []
    for repeat in range(1, repeats + 1):
        for commit in commits:
            wall, events = time_first_command(commit, workdir)
            walls[commit].append(wall)
            print(f"repeat {repeat}, {commit}: {wall:.1f} s ({events})", file=sys.stderr,
                  flush=True)
            lines.append(f"{repeat:>6}  {commit:>12}  {wall:>8.1f}  {events}")
    base, measured = (statistics.fmean(walls[c]) for c in commits)
    head = f"{'repeat':>6}  {'revision':>12}  {'wall s':>8}  the run's table"
    return "\n".join([
        "the README's first command on a fresh clone (wall seconds, install included)",
        head, *lines,
        f"mean: {commits[1]} {measured:.1f} s, {commits[0]} {base:.1f} s, "
        f"ratio {commits[1]} / {commits[0]} = {measured / base:.3f}",
    ])


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the arguments, time the first commands, print the report."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--against", required=True, metavar="REV",
                    help="the git revision to compare with (e.g. 8fe1459)")
    ap.add_argument("--rev", default="HEAD", metavar="REV",
                    help="the revision measured (default HEAD; committed work only)")
    ap.add_argument("--repeats", type=int, default=2,
                    help="alternations (default 2; each try takes about a minute)")
    ap.add_argument("--workdir", type=Path, default=None,
                    help="where the clones go (default: a new temporary folder, removed "
                         "at the end)")
    ns = ap.parse_args(argv)
    if ns.repeats < 1:
        print("--repeats must be >= 1", file=sys.stderr)
        return 2
    try:
        if ns.workdir is not None:
            ns.workdir.mkdir(parents=True, exist_ok=True)
            print(compare(ns.rev, ns.against, ns.repeats, ns.workdir))
        else:
            with tempfile.TemporaryDirectory(prefix="first-command-") as tmp:
                print(compare(ns.rev, ns.against, ns.repeats, Path(tmp)))
    except (ValueError, RuntimeError, OSError) as exc:
        print(f"bench_first_command: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
