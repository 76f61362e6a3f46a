"""Exact geometry: segments, relative motion, crossings, closest approach, conflicts.

Units: miles, seconds, radians; headings counter-clockwise from +x. The modules:

- ``segments``: lines and arcs parametrised by absolute time (Point, Line, Arc, ...);
- ``relative``: the relative motion of two segments and bounds on its derivatives;
- ``zem``: time-to-go, ZEM and LOS rate, and the closed-form conflict predicate;
- ``dubins``: the shortest path to a point with free terminal heading;
- ``roots``: generic guaranteed root isolation;
- ``approach``: radius crossings, closest approach and arrival of segments;
- ``views``: a pair's conflict predicate in time, and how the onset search runs;
- ``conflict``: the first conflict onset on a pair of segments.

The names of ``roots``, ``approach`` and ``conflict`` are re-exported lazily (on first
access), so that importing the closed-form modules (as the guidance laws do, through
``zem`` and ``dubins``) never loads root isolation.

>>> from ripna_events.geometry import Line, min_separation
>>> min_separation(Line(0.0, 0.0, 0.0, 0.0, 1.0), Line(0.0, 0.0, 3.0, 0.0, 1.0), 0.0, 1.0)
Approach(t=0.0, distance=3.0)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from .relative import PHASE_SLACK, Motion, Relative, motion, separation
from .segments import (
    TWO_PI,
    Arc,
    Kinematics,
    Line,
    Point,
    Segment,
    fixed_point,
    segment_from_state,
    wrap_angle,
)
from .zem import (
    FLAT_W,
    FLAT_ZEM,
    W_FLOOR,
    ZEM_MARGIN,
    Prediction,
    in_conflict,
    predict,
    relative_state,
)

if TYPE_CHECKING:
    from .approach import FLAT_TOL, Approach, crossings, first_arrival, min_separation
    from .conflict import first_conflict
    from .roots import ENTRY, EXIT, MAX_NODES, TOUCH, Crossing, IsolationError, isolate_roots

_LAZY = {
    "ENTRY": "roots", "EXIT": "roots", "TOUCH": "roots", "MAX_NODES": "roots",
    "Crossing": "roots", "IsolationError": "roots", "isolate_roots": "roots",
    "FLAT_TOL": "approach", "Approach": "approach", "crossings": "approach",
    "first_arrival": "approach", "min_separation": "approach",
    "first_conflict": "conflict",
}


def __getattr__(name: str) -> Any:
    """Return the root-isolation names, imported from their module on first access."""
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))


__all__ = [
    "ENTRY", "EXIT", "FLAT_TOL", "FLAT_W", "FLAT_ZEM", "MAX_NODES", "PHASE_SLACK", "TOUCH",
    "TWO_PI", "W_FLOOR", "ZEM_MARGIN", "Approach", "Arc", "Crossing", "IsolationError",
    "Kinematics", "Line", "Motion", "Point", "Prediction", "Relative", "Segment", "crossings",
    "first_arrival", "first_conflict", "fixed_point", "in_conflict", "isolate_roots",
    "min_separation", "motion", "predict", "relative_state", "segment_from_state", "separation",
    "wrap_angle",
]
