"""What the MVP and VO tests share.

Random scenes, rigid motions and mirror images of them, and the canonical encounters
flown through the engines. Units: miles, seconds, radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from hypothesis import strategies as st

import ripna_events as rp
from ripna_events.geometry import Point
from ripna_events.laws.base import Observation, Own
from ripna_events.model.params import MPH, Params
from tests.common import R_MIN, V


class Scene(NamedTuple):
    """What a law is asked about: its own state, its destination, its observations."""

    own: Own
    dest: Point
    observations: tuple[Observation, ...]


def _neighbour(ident: int, dist: float, bearing: float, psi: float, speed: float) -> Observation:
    return Observation(ident, dist * math.cos(bearing), dist * math.sin(bearing), psi, speed,
                       0.0)


angles = st.floats(-math.pi, math.pi, allow_nan=False)
neighbours = st.builds(_neighbour, st.integers(1, 9), st.floats(0.5, 10.0), angles, angles,
                       st.floats(300 * MPH, 600 * MPH))


@st.composite
def scenes(draw: st.DrawFn) -> Scene:
    """An aircraft at the origin with a destination 20-150 mi away and 1-3 neighbours."""
    psi = draw(angles)
    dist = draw(st.floats(20.0, 150.0))
    bearing = draw(angles)
    obs = draw(st.lists(neighbours, min_size=1, max_size=3, unique_by=lambda o: o.ident))
    own = Own(0, 0.0, 0.0, 0.0, psi, V, R_MIN)
    return Scene(own, Point(dist * math.cos(bearing), dist * math.sin(bearing)), tuple(obs))


def rigid(scene: Scene, angle: float, dx: float, dy: float) -> Scene:
    """The scene rotated by ``angle`` about the origin, then moved by (dx, dy)."""
    c, s = math.cos(angle), math.sin(angle)

    def move(x: float, y: float) -> tuple[float, float]:
        return c * x - s * y + dx, s * x + c * y + dy

    own = scene.own._replace(psi=scene.own.psi + angle)
    own = own._replace(**dict(zip(("x", "y"), move(own.x, own.y), strict=True)))
    obs = tuple(o._replace(x=move(o.x, o.y)[0], y=move(o.x, o.y)[1], psi=o.psi + angle)
                for o in scene.observations)
    return Scene(own, Point(*move(scene.dest.x, scene.dest.y)), obs)


def mirror(scene: Scene) -> Scene:
    """The mirror image of the scene in the x axis (y -> -y, headings -> -headings)."""
    own = scene.own._replace(y=-scene.own.y, psi=-scene.own.psi)
    obs = tuple(o._replace(y=-o.y, psi=-o.psi, u=-o.u) for o in scene.observations)
    return Scene(own, Point(scene.dest.x, -scene.dest.y), obs)


# ---------------------------------------------------------------------------------------
# encounters through the engines
# ---------------------------------------------------------------------------------------

ENCOUNTERS: dict[str, list[rp.Flight]] = {
    "head-on": [rp.toward(0.0, 0.0, 100.0, 0.0), rp.toward(100.0, 0.0, 0.0, 0.0)],
    "crossing 90 deg": [rp.toward(-50.0, 0.0, 50.0, 0.0), rp.toward(0.0, -50.0, 0.0, 50.0)],
    "overtaking": [rp.toward(-10.0, 0.0, 200.0, 0.0),
                   rp.toward(0.0, 0.0, 200.0, 0.0, speed=400.0 * MPH)],
}


def fly(law: str, flights: Sequence[rp.Flight], params: Params | None = None,
        engine: str = "event", record: bool = False) -> rp.RunResult:
    """One run of explicit flights (no random traffic)."""
    return rp.run_one(params or Params(), 0, law, engine, list(flights), record=record)


def lone_flights() -> list[rp.Flight]:
    """A flight that must turn hard (its destination behind it) to reach its destination."""
    return [rp.Flight(0.0, 0.0, math.pi / 2, 30.0, -5.0)]


def dead_astern(scene: Scene) -> bool:
    """Tell whether the destination is (nearly) straight behind: navigation's own tie.

    No mirror image can keep that tie (the heading error is pi either way).
    """
    own, dest = scene.own, scene.dest
    err = math.atan2(dest.y - own.y, dest.x - own.x) - own.psi
    return abs(abs(math.remainder(err, 2.0 * math.pi)) - math.pi) < 1e-6
