"""Built-in scenarios: the field's standard encounters, by name (``--scenario builtin:NAME``).

Units: miles, seconds, radians; headings counter-clockwise from +x. Every flight spawns
at t = 0 heading straight at its destination and flies the run's speed (500 mph by
default) unless its encounter says otherwise, so the pairs below meet near t = 360 s
(50 mi at 500 mph). The tests fly the same geometries (tests/common.py).

>>> sorted(BUILTIN)[:3]
['behind-the-beam', 'circle-16', 'circle-8']
>>> [(f.x, f.dest_x) for f in builtin("head-on")]
[(-50.0, 50.0), (50.0, -50.0)]
"""

from __future__ import annotations

import math
from collections.abc import Callable

from .params import MPH
from .scenario import Flight, ScenarioError, ring_encounter, toward

__all__ = [
    "BUILTIN", "HALF", "PREFIX", "behind_the_beam", "builtin", "circle_8", "circle_16",
    "crossing_45", "crossing_90", "describe", "head_on", "head_on_offset", "overtaking",
    "ring_3", "ring_5", "shallow_crossing",
]

PREFIX = "builtin:"  # how a scenario argument names a built-in scenario
HALF = 50.0  # mi, each aircraft's distance to the meeting point


def head_on() -> list[Flight]:
    """Head-on: A flies east along y = 0 from (-50, 0), B west from (50, 0); meet at t = 360 s."""
    return [toward(-HALF, 0.0, HALF, 0.0), toward(HALF, 0.0, -HALF, 0.0)]


def head_on_offset() -> list[Flight]:
    """Head-on offset by 2 mi: A east along y = 0, B west along y = 2; ZEM = 2 mi at t = 360 s."""
    return [toward(-HALF, 0.0, HALF, 0.0), toward(HALF, 2.0, -HALF, 2.0)]


def _crossing(angle_deg: float) -> list[Flight]:
    th = math.radians(angle_deg)
    c, s = math.cos(th), math.sin(th)
    return [toward(-HALF, 0.0, HALF, 0.0), toward(-HALF * c, -HALF * s, HALF * c, HALF * s)]


def crossing_90() -> list[Flight]:
    """Crossing at 90 deg: A east from (-50, 0), B north from (0, -50); meet at the origin."""
    return _crossing(90.0)


def crossing_45() -> list[Flight]:
    """Crossing at 45 deg: A east from (-50, 0), B at heading 45 deg, 50 mi from the origin."""
    return _crossing(45.0)


def shallow_crossing() -> list[Flight]:
    """Crossing at 20 deg: A east from (-50, 0), B at heading 20 deg; a slow closure."""
    return _crossing(20.0)


def overtaking() -> list[Flight]:
    """Overtaking: A (500 mph) from (-10, 0) catches B (400 mph) from (0, 0), both east.

    A closes at 100 mph and reaches B at t = 360 s.
    """
    return [toward(-10.0, 0.0, 200.0, 0.0), toward(0.0, 0.0, 200.0, 0.0, speed=400.0 * MPH)]


def behind_the_beam() -> list[Flight]:
    """B abeam of A and 1 mi behind: A east from (0, 0), B from (-1, -8) at heading 10 deg.

    A conflict with B behind A's beam (ZEM about 1.7 mi), where RIPNA's ``paper`` and
    ``gradient`` turn rules choose opposite turns.
    """
    psi = math.radians(10.0)
    return [toward(0.0, 0.0, 150.0, 0.0),
            toward(-1.0, -8.0, -1.0 + 150.0 * math.cos(psi), -8.0 + 150.0 * math.sin(psi))]


def _circle(n: int, radius: float = HALF) -> list[Flight]:
    out = []
    for k in range(n):
        th = 2.0 * math.pi * k / n
        c, s = math.cos(th), math.sin(th)
        out.append(toward(radius * c, radius * s, -radius * c, -radius * s))
    return out


def circle_8() -> list[Flight]:
    """Circle of 8: evenly spaced on a 50 mi circle, each to its antipode; meet at the centre."""
    return _circle(8)


def circle_16() -> list[Flight]:
    """Circle of 16: as circle-8 with 16 aircraft, about 20 mi apart on the 50 mi circle."""
    return _circle(16)


def ring_5() -> list[Flight]:
    """Ring of 5 (seed 2): jittered starts on a 40 mi circle toward the far side.

    :func:`ripna_events.model.scenario.ring_encounter` with n = 5, seed 2: start angles
    jittered by up to half a slot, radii by up to 2 mi, destinations turned by up to
    0.15 rad.
    """
    return ring_encounter(5, 2)


def ring_3() -> list[Flight]:
    """Ring of 3 (seed 48): jittered starts on a 20 mi circle toward the far side.

    :func:`ripna_events.model.scenario.ring_encounter` with n = 3, seed 48, radius 20 mi.
    """
    return ring_encounter(3, 48, radius=20.0)


BUILTIN: dict[str, Callable[[], list[Flight]]] = {
    "head-on": head_on,
    "head-on-offset": head_on_offset,
    "crossing-90": crossing_90,
    "crossing-45": crossing_45,
    "shallow-crossing": shallow_crossing,
    "overtaking": overtaking,
    "behind-the-beam": behind_the_beam,
    "circle-8": circle_8,
    "circle-16": circle_16,
    "ring-5": ring_5,
    "ring-3": ring_3,
}
"""Every built-in scenario by name, as ``--list-scenarios`` prints them."""


def builtin(name: str) -> list[Flight]:
    """Return the flights of built-in scenario ``name`` (without the ``builtin:`` prefix).

    ScenarioError naming the known scenarios for an unknown name.
    """
    try:
        return BUILTIN[name]()
    except KeyError:
        raise ScenarioError(f"unknown built-in scenario {name!r}; known: "
                            f"{', '.join(BUILTIN)} (--list-scenarios)") from None


def describe(name: str) -> str:
    """Return the first line of built-in scenario ``name``'s docstring: its geometry."""
    return (BUILTIN[name].__doc__ or "").strip().splitlines()[0]
