"""Many runs: seeds, engines, a local process pool or a Dask cluster, and summaries.

Run k of a batch started at seed S uses seed S + k, whatever the number of workers, so a
batch gives the same results on one core, on many, or on a cluster. Results come back
in seed order.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

from ..engines.common import Progress, RunResult
from ..engines.event import EventEngine
from ..laws.base import LawSpec
from ..model.metrics import Metrics, estimate, method_of
from ..model.params import ParameterError, Params, legacy_flat, legacy_values, recorded_params
from ..model.scenario import Flight, validate_flights

ENGINES = ("event", "stepped")

# the shared parameters that only one engine reads (the others read them all or none)
ENGINE_ONLY = {"dt": "stepped", "reaction": "event", "broadphase_period": "event",
               "max_events_per_instant": "event"}

# metrics summarised over runs, in the order tables print them
SUMMARY_FIELDS = ("near_misses", "near_misses_spawn_born", "distinct_pairs", "pair_seconds",
                  "min_separation", "efficiency", "efficiency_median", "flights_counted",
                  "airborne_at_end", "overdue_at_end", "events", "stale_events", "wall_s",
                  "cpu_s")


def validate_run(params: Params, law: str | LawSpec, engine: str) -> Params:
    """Check everything a run needs before any starts.

    The parameters, the law and the engine, and what the engine itself would refuse
    later (the stepped engine's k_gain * dt < 2). Returns ``params``; raises
    :class:`ParameterError`.
    """
    from ..laws import LAWS

    params.validate()
    if isinstance(law, str) and law not in LAWS:  # a LawSpec is a law of its own
        raise ParameterError(f"unknown law {law!r}; known laws: {', '.join(sorted(LAWS))}")
    if engine not in ENGINES:
        raise ParameterError(f"unknown engine {engine!r}; known engines: {', '.join(ENGINES)}")
    if engine == "stepped":
        from ..engines.stepped import check_step

        check_step(params)
    return params


def _check(params: Params, law: str | LawSpec, engine: str,
           flights: Sequence[Flight] | None) -> None:
    """Validate a run's inputs once, at the boundary (the engines then trust them)."""
    validate_run(params, law, engine)
    if flights is not None:
        validate_flights(flights, params)


def run_one(params: Params, seed: int, law: str | LawSpec = "ripna", engine: str = "event",
            flights: Sequence[Flight] | None = None, record: bool = False,
            progress: Progress | None = None, *, checked: bool = False) -> RunResult:
    """Make one run of ``engine`` ("event" or "stepped", the latter with ``params.dt``).

    ``progress`` as in :data:`ripna_events.engines.common.Progress`. The inputs are
    validated first (:func:`validate_run`, and the flights), unless ``checked`` says
    that the caller has done so.

    >>> from ripna_events.model.scenario import toward
    >>> head_on = [toward(0.0, 0.0, 50.0, 0.0), toward(50.0, 1.0, 0.0, 1.0)]
    >>> [run_one(Params(), 0, flights=head_on, engine=e).metrics.near_misses
    ...  for e in ENGINES]
    [0, 0]
    """
    if not checked:
        _check(params, law, engine, flights)
    if engine == "event":
        return EventEngine(params, seed, flights, law, record, progress, checked=True).run()
    if engine == "stepped":
        from ..engines.stepped import SteppedEngine

        return SteppedEngine(params, seed, flights, law, record, progress, checked=True).run()
    raise ValueError(f"unknown engine {engine!r}; known engines: {', '.join(ENGINES)}")


def _job(args: tuple[Params, int, str, str, Sequence[Flight] | None, bool]) -> RunResult:
    params, seed, law, engine, flights, record = args
    return run_one(params, seed, law, engine, flights, record, checked=True)


def default_workers() -> int:
    """Return the number of cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not on Linux
        return max(1, os.cpu_count() or 1)


def run_many(params: Params, seeds: Sequence[int], law: str = "ripna",
             engine: str = "event", flights: Sequence[Flight] | None = None,
             workers: int | None = None, scheduler: str | None = None,
             progress: Callable[[int, int, RunResult], None] | None = None,
             record: bool = False, *, checked: bool = False) -> list[RunResult]:
    """Run every seed and return the results in seed order.

    ``workers`` processes on this machine (default: its cores; 1 runs in this process),
    or, with ``scheduler`` (a Dask scheduler address such as "tcp://host:8786"), on a
    Dask cluster. ``progress(done, total, result)`` is called as runs finish. ``record``
    keeps every run's segment chains and mode log (for replays); it changes no result.
    The inputs are validated once, before any run (unless ``checked``, as in
    :func:`run_one`).
    """
    if not checked:
        _check(params, law, engine, flights)
    if any(int(s) < 0 for s in seeds):
        raise ParameterError("seeds must be whole numbers >= 0")
    jobs = [(params, int(s), law, engine, flights, record) for s in seeds]
    total = len(jobs)
    results: dict[int, RunResult] = {}

    def finished(k: int, res: RunResult) -> None:
        results[k] = res
        if progress is not None:
            progress(len(results), total, res)

    if scheduler is not None:
        from .cluster import map_on_dask

        for k, res in map_on_dask(scheduler, _job, jobs):
            finished(k, res)
    else:
        n = min(workers or default_workers(), total) if total else 1
        if n <= 1:
            for k, job in enumerate(jobs):
                finished(k, _job(job))
        else:
            # imported here: the process pool's modules (multiprocessing, tempfile,
            # logging, ...) cost about 3 MB that a single-process run need not pay
            from concurrent.futures import ProcessPoolExecutor, as_completed

            with ProcessPoolExecutor(max_workers=n) as pool:
                futures = {pool.submit(_job, job): k for k, job in enumerate(jobs)}
                for fut in as_completed(futures):
                    finished(futures[fut], fut.result())
    return [results[k] for k in range(total)]


def summarize_runs(results: Sequence[RunResult]) -> dict[str, dict[str, Any]]:
    """Mean and 95 % interval of each per-run metric over ``results`` (see summarize_rows)."""
    return summarize_rows(r.to_dict() for r in results)


def summarize_rows(rows: Iterable[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Return the mean and 95 % interval of each per-run metric over rows.

    Rows such as ``RunResult.to_dict()`` gives or a sweep file holds (None values are
    skipped). Each metric's interval is made by its own method
    (:func:`ripna_events.model.metrics.method_of`), inside the metric's range.
    """
    rows = list(rows)
    return {name: estimate((row[name] for row in rows), method_of(name)).to_dict()
            for name in SUMMARY_FIELDS}


def summarize_paired(rows: Iterable[Mapping[str, Any]], others: Iterable[Mapping[str, Any]],
                     fields: Sequence[str] = SUMMARY_FIELDS) -> dict[str, dict[str, Any]]:
    """Return the mean and 95 % interval of each metric's per-seed difference rows - others.

    The rows of two configurations flown on the same seeds (common random numbers), as
    :func:`summarize_rows` takes them; a seed in only one of the two, or a None value on
    either side, is left out. With every value present the mean is the difference of the
    two means. Each interval is the metric's paired method (``t``, ``atanh-t`` for
    efficiencies: :func:`ripna_events.model.metrics.method_of` with ``paired=True``), for
    each name of ``fields``.
    """
    by_seed = {row["seed"]: row for row in others}
    pairs = [(row, by_seed[row["seed"]]) for row in rows if row["seed"] in by_seed]
    out = {}
    for name in fields:
        diffs = [a[name] - b[name] for a, b in pairs
                 if a[name] is not None and b[name] is not None]
        out[name] = estimate(diffs, method_of(name, paired=True)).to_dict()
    return out


def result_from_row(row: Mapping[str, Any]) -> RunResult:
    """Rebuild a :class:`RunResult` from a stored row.

    The row is ``RunResult.to_dict()`` as a sweep file holds it: seed, metrics, window,
    event counts and timings. Incidents and flights are left empty (a row may not carry
    them) and chains are None. The params are those of the row in the layout of
    ``Params.to_dict()``, whichever names the row used (``sgta_q`` or ``sgta.q`` or a
    nested ``sgta``).
    """
    metrics = Metrics(**{f.name: row[f.name] for f in dataclasses.fields(Metrics)})
    params = recorded_params(dict(row.get("params") or {}))
    return RunResult(int(row["seed"]), str(row["engine"]), str(row["law"]), params, metrics,
                     float(row["window_start"]), float(row["window_end"]), (), (),
                     dict(row["event_counts"]), float(row["wall_s"]), float(row["cpu_s"]))


__all__ = [
    "ENGINES", "ENGINE_ONLY", "SUMMARY_FIELDS", "default_workers", "result_digest",
    "result_from_row", "run_many", "run_one", "summarize_paired", "summarize_rows",
    "summarize_runs", "validate_run",
]


def _canon(x: Any) -> str:
    """Return a canonical text of x with floats by repr (exact) and dict keys sorted."""
    if isinstance(x, float):
        return repr(x)
    if isinstance(x, dict):
        return "{" + ",".join(f"{_canon(k)}:{_canon(v)}" for k, v in sorted(x.items())) + "}"
    if isinstance(x, list | tuple):
        return "[" + ",".join(_canon(v) for v in x) + "]"
    return repr(x)


def result_digest(result: RunResult) -> str:
    """Return the SHA-256 of everything in a run's result but its timings.

    Equal digests mean bit-identical results (``benchmarks/fingerprint.py`` compares
    revisions by it).

    The parameters enter under their flat names (``sgta_q``, ``rule``: see
    :func:`ripna_events.model.params.legacy_flat`), so that digests from before the laws had
    their own options blocks still compare; a parameter added since, at its value of
    :func:`~ripna_events.model.params.legacy_values` (the behaviour from before it), is
    left out for the same reason.
    """
    d = result.to_dict(detail=True)
    d.pop("wall_s")
    d.pop("cpu_s")
    d.pop("params", None)
    since = legacy_flat(legacy_values())
    flat = {k: v for k, v in legacy_flat(result.params).items()
            if k not in since or since[k] != v}
    parts = [_canon(d), _canon(flat)]
    if result.chains is not None:
        parts.append(_canon({k: [(type(s).__name__, tuple(s), a, b) for s, a, b in v]
                             for k, v in result.chains.items()}))
    if result.modes is not None:
        parts.append(_canon(result.modes))
    import hashlib  # here, not at the top: its OpenSSL costs ~3.6 MB that a run need not pay

    return hashlib.sha256("\n".join(parts).encode()).hexdigest()
