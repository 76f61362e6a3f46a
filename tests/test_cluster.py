"""Runs on a Dask cluster give the same results as local runs."""

from __future__ import annotations

import pytest

from ripna_events import Params, run_many

pytest.importorskip("dask.distributed")


def _strip(results):  # type: ignore[no-untyped-def]
    rows = [r.to_dict() for r in results]
    for row in rows:
        row.pop("wall_s")
        row.pop("cpu_s")
    return rows


def test_local_dask_cluster_matches_the_process_pool() -> None:
    """The same seeds on a throw-away LocalCluster give byte-identical metrics."""
    params = Params(density=6, window=200.0, outer_radius=40.0, inner_radius=30.0)
    on_dask = run_many(params, range(3), scheduler="local")
    local = run_many(params, range(3), workers=1)
    assert [r.seed for r in on_dask] == [0, 1, 2]
    assert _strip(on_dask) == _strip(local)


def test_unreachable_scheduler_is_a_clear_error() -> None:
    """A scheduler that does not answer raises ClusterError, not a hang."""
    from ripna_events.app.cluster import ClusterError

    with pytest.raises(ClusterError, match="cannot reach"):
        run_many(Params(density=2, window=50.0), [0], scheduler="tcp://127.0.0.1:9")


def test_dask_sweep_writes_through_the_store_and_resumes(tmp_path, capsys) -> None:
    """--scheduler local with --out stores one line per run; --resume then adds the rest."""
    import json

    from ripna_events.app.cli import main

    out = tmp_path / "runs.jsonl"
    argv = ["--density", "4", "--window", "100", "--quiet", "--out", str(out), "--json"]
    assert main([*argv, "--runs", "2", "--scheduler", "local"]) == 0
    capsys.readouterr()
    assert sorted(json.loads(line)["seed"] for line in out.read_text().splitlines()) == [0, 1]
    assert main([*argv, "--runs", "3", "--workers", "1", "--resume"]) == 0
    resumed = json.loads(capsys.readouterr().out)
    assert main(["--density", "4", "--window", "100", "--quiet", "--json", "--runs", "3",
                 "--workers", "1"]) == 0
    local = json.loads(capsys.readouterr().out)
    assert _strip_rows(resumed["runs"]) == _strip_rows(local["runs"])


def _strip_rows(rows):  # type: ignore[no-untyped-def]
    return [{k: v for k, v in r.items() if k not in ("wall_s", "cpu_s")} for r in rows]
