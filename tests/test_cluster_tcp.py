"""A sweep on a real Dask cluster over TCP: a scheduler and two worker processes on the loopback.

The scheduler and the workers are started as separate processes with Dask's own command
lines (``dask scheduler``, ``dask worker tcp://HOST:PORT``), as docs/cluster.md tells a
user to start them on several machines.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from ripna_events import Params, run_many
from ripna_events.app.cli import main

distributed = pytest.importorskip("dask.distributed")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _dask(*args: str) -> subprocess.Popen[bytes]:
    """Start one of Dask's command lines in its own process, its output discarded."""
    exe = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
    if exe is None:
        pytest.skip("Dask's command line `dask` is not installed")
    return subprocess.Popen([exe, *args], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


@pytest.fixture(scope="module")
def cluster() -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """A scheduler on 127.0.0.1 and two single-threaded workers; its address and workers."""
    with _cluster(2) as (address, procs):
        yield address, procs[1:]


@contextlib.contextmanager
def _cluster(n: int) -> Iterator[tuple[str, list[subprocess.Popen[bytes]]]]:
    """Start a scheduler on 127.0.0.1 and ``n`` workers; yield its address and processes.

    The scheduler comes first in the list.
    """
    address = f"tcp://127.0.0.1:{_free_port()}"
    port = address.rsplit(":", 1)[1]
    procs = [_dask("scheduler", "--host", "127.0.0.1", "--port", port, "--no-dashboard")]
    try:
        # no nanny: one process per worker, so that killing it kills the worker
        procs += [_dask("worker", address, "--nthreads", "1", "--no-dashboard", "--no-nanny",
                        "--name", f"w{k}") for k in range(n)]
        deadline = time.monotonic() + 60.0
        while True:  # the scheduler accepts connections once it is up
            try:
                with distributed.Client(address, timeout="5s") as client:
                    client.wait_for_workers(n, timeout=60)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        yield address, procs
    finally:
        for proc in procs[1:]:
            proc.kill()  # the workers hold nothing worth a graceful close
        procs[0].terminate()
        for proc in procs:
            if proc.returncode is not None:
                continue
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def _strip(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in ("wall_s", "cpu_s")} for r in rows]


PARAMS = Params(density=6, window=200.0, outer_radius=40.0, inner_radius=30.0)


def test_a_tcp_cluster_sweep_equals_the_local_pool(cluster) -> None:
    """Seeds run by two TCP workers give the local pool's metrics, byte for byte, in seed order."""
    address, _ = cluster
    on_dask = run_many(PARAMS, range(4), scheduler=address)
    local = run_many(PARAMS, range(4), workers=2)
    assert [r.seed for r in on_dask] == [0, 1, 2, 3]
    assert _strip([r.to_dict() for r in on_dask]) == _strip([r.to_dict() for r in local])


def test_the_command_line_sweeps_on_the_tcp_cluster(cluster, capsys, tmp_path) -> None:
    """--scheduler tcp://HOST:PORT --out writes every run; its summary equals a local sweep's."""
    address, _ = cluster
    out = tmp_path / "runs.jsonl"
    argv = ["--density", "4", "--window", "100", "--runs", "3", "--quiet", "--json"]
    assert main([*argv, "--scheduler", address, "--out", str(out)]) == 0
    remote = json.loads(capsys.readouterr().out)
    assert main([*argv, "--workers", "1"]) == 0
    local = json.loads(capsys.readouterr().out)
    assert _strip(remote["runs"]) == _strip(local["runs"])
    assert sorted(json.loads(line)["seed"] for line in out.read_text().splitlines()) == [0, 1, 2]


def test_a_worker_killed_mid_sweep_loses_no_run(cluster) -> None:
    """A worker killed after the first result: its runs are run again by the other worker.

    The sweep still returns every seed, equal to the local pool's. It runs last: the
    module's cluster has one worker afterwards.
    """
    address, workers = cluster
    seen: list[int] = []

    def progress(done: int, total: int, res) -> None:  # type: ignore[no-untyped-def]
        seen.append(res.seed)
        if done == 1:
            workers[1].kill()
            workers[1].wait()

    on_dask = run_many(PARAMS, range(6), scheduler=address, progress=progress)
    local = run_many(PARAMS, range(6), workers=1)
    assert workers[1].returncode is not None
    assert sorted(seen) == list(range(6))
    assert _strip([r.to_dict() for r in on_dask]) == _strip([r.to_dict() for r in local])


def test_a_lost_scheduler_ends_the_sweep_and_resume_completes_it(capsys, tmp_path) -> None:
    """A scheduler killed mid-sweep: exit 1 with a line naming the cluster, runs kept.

    The finished runs stay in --out, and --resume runs only the missing seeds, to the
    summary of an uninterrupted sweep.
    """
    out = tmp_path / "runs.jsonl"
    argv = ["--density", "6", "--window", "200", "--runs", "8", "--quiet", "--json",
            "--out", str(out)]
    with _cluster(1) as (address, procs):
        import ripna_events.app.store as store

        append = store.RunStore.append

        def append_then_kill(self, row):  # type: ignore[no-untyped-def]
            line = append(self, row)
            if procs[0].returncode is None:  # the first stored run kills the scheduler
                procs[0].kill()
                procs[0].wait()
            return line

        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(store.RunStore, "append", append_then_kill)
            assert main([*argv, "--scheduler", address]) == 1
    err = capsys.readouterr().err
    assert "lost the Dask cluster at " + address in err
    kept = [json.loads(line)["seed"] for line in out.read_text().splitlines()]
    assert 1 <= len(kept) < 8
    assert main([*argv, "--workers", "1", "--resume"]) == 0
    resumed = json.loads(capsys.readouterr().out)
    assert main([a for a in argv if a not in ("--out", str(out))] + ["--workers", "1"]) == 0
    whole = json.loads(capsys.readouterr().out)
    assert _strip(resumed["runs"]) == _strip(whole["runs"])
