"""ripna_events: exact event-driven simulation of reactive collision avoidance (RIPNA).

Units throughout: miles, seconds, radians; headings counter-clockwise from +x.

>>> import ripna_events as rp
>>> r = rp.simulate(rp.Params(), flights=[rp.toward(0.0, 0.0, 30.0, 0.0)])
>>> r.metrics.flights_counted
1
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

if "numpy" not in sys.modules:  # before numpy first loads (the line below imports it)
    # OpenBLAS, numpy's BLAS, starts a thread per core when it loads, and each spins for
    # about 0.1 s before it sleeps: 0.11 CPU s per process here (benchmarks/bench_import.py
    # on two cores), more with more cores.
    # The package calls no BLAS. A short spin keeps multithreaded BLAS for the caller's
    # own code; a value already set wins (docs/design.md, "Whole-process cost").
    os.environ.setdefault("OPENBLAS_THREAD_TIMEOUT", "4")

from .core import compiled  # first: it swaps in the sources of stale compiled modules

# isort: split
from .app.runner import run_many, run_one, summarize_runs
from .engines.common import RunResult, SimulationError
from .engines.event import EventEngine, simulate
from .laws import LAWS, Command, LawSpec, Observation, Own, get_law
from .model.metrics import Estimate, FlightRecord, Incident, Metrics, estimate, method_of
from .model.params import ParameterError, Params
from .model.scenario import Flight, ScenarioError, load_flights, toward

__version__ = "0.1.0"


def write_replay(result: RunResult, path: str | Path, title: str | None = None) -> Path:
    """Write a recorded run (``record=True``) as one self-contained HTML replay page.

    The page holds the exact segment chains and evaluates positions in closed form;
    see :func:`ripna_events.app.viewer.write_replay` and docs/replay.md. The viewer module is
    imported only here, when a replay is asked for.
    """
    from .app.viewer import write_replay as write

    return write(result, path, title)


__all__ = [
    "LAWS", "Command", "Estimate", "EventEngine", "Flight", "FlightRecord", "Incident",
    "LawSpec", "Metrics", "Observation", "Own", "ParameterError", "Params", "RunResult",
    "ScenarioError", "SimulationError", "compiled", "estimate", "get_law", "load_flights",
    "method_of",
    "run_many", "run_one", "simulate", "summarize_runs", "toward", "write_replay",
]
