"""The two simulation engines and what they share.

- ``event``: the exact event-driven engine (:class:`EventEngine`, :func:`simulate`);
- ``stepped``: the time-stepped reference engine (``SteppedEngine``, imported on demand);
- ``queue``: the event queue and the event kinds (:class:`~.queue.Kind`);
- ``common``: what both engines do alike (asking a law, flight records, near-miss
  incidents, the run result);
- ``broadphase``: the pairs of aircraft close enough to look at, for both engines;
- ``recorder``: the replay recorder, an observer of what both engines' aircraft fly
  (imported by recorded runs only).
"""

from __future__ import annotations

from .common import Progress, RunResult, SimulationError
from .event import EventEngine, simulate

__all__ = ["EventEngine", "Progress", "RunResult", "SimulationError", "simulate"]
