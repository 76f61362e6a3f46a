"""Canonical encounters and sampling helpers shared by every test module.

Units: miles, seconds, radians; headings counter-clockwise from +x. Each encounter is a
list of the package's :class:`~ripna_events.model.scenario.Flight` values that start at t = 0
heading straight at their destinations, so the same values serve the geometry tests (fly
them straight with :func:`straight_segment`) and the engine tests (pass them to the
engines as they are, and let a law steer).
"""

from __future__ import annotations

import importlib.util
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType
from typing import NamedTuple

import numpy as np
from hypothesis import strategies as st

import ripna_events
from ripna_events.core import source_of
from ripna_events.geometry import Arc, Line, Segment, fixed_point, segment_from_state
from ripna_events.model.scenario import Flight

MPH = 1.0 / 3600.0  # mi/s
V = 500.0 * MPH  # the default speed (Params().speed), mi/s
OMEGA_MAX = math.radians(5.0)  # rad/s
R_MIN = V / OMEGA_MAX  # = 5/pi mi
R_DES = 6.0  # mi
NEAR_MISS = 5.0  # mi
R_SEN = 10.0  # mi


class Encounter(NamedTuple):
    """A named set of flights; ``closest`` is the designed closest-approach time (s) or None."""

    name: str
    flights: tuple[Flight, ...]
    closest: float | None = None


def flight_to(x: float, y: float, dest_x: float, dest_y: float, speed: float = V,
              r_min: float = R_MIN) -> Flight:
    """Return a flight spawning at t = 0 at (x, y), heading straight at (dest_x, dest_y).

    Its speed (mi/s) and R_min (mi) are given, so that geometry tests can read them.
    """
    return Flight(x, y, math.atan2(dest_y - y, dest_x - x), dest_x, dest_y, 0.0, speed,
                  r_min)


def straight_segment(f: Flight, t0: float | None = None) -> Line:
    """Return the line flight ``f`` follows if it never turns, starting at its spawn time.

    A flight without its own speed flies the default V.
    """
    speed = V if f.speed is None else f.speed
    return Line(f.spawn_time if t0 is None else t0, f.x, f.y, f.psi, speed)


def straight_segments(enc: Encounter) -> list[Line]:
    """The straight line of every flight of an encounter."""
    return [straight_segment(f) for f in enc.flights]


# ---------------------------------------------------------------------------------------
# the canonical encounters (all pairs meet near t = 360 s unless said otherwise)
# ---------------------------------------------------------------------------------------

def head_on(offset: float = 0.0, half: float = 50.0) -> Encounter:
    """Two aircraft on reciprocal headings along y = 0 and y = offset; closest at half/V."""
    a = flight_to(-half, 0.0, half, 0.0)
    b = flight_to(half, offset, -half, offset)
    return Encounter("head-on" if offset == 0.0 else f"head-on offset {offset:g}", (a, b),
                     half / V)


def head_on_offset(offset: float = 2.0) -> Encounter:
    """Head-on with a lateral offset (mi): ZEM equals the offset."""
    return head_on(offset)


def crossing(angle_deg: float = 90.0, half: float = 50.0) -> Encounter:
    """Two aircraft that would meet at the origin at t = half/V; B crosses A at the angle."""
    th = math.radians(angle_deg)
    a = flight_to(-half, 0.0, half, 0.0)
    b = flight_to(-half * math.cos(th), -half * math.sin(th),
                  half * math.cos(th), half * math.sin(th))
    return Encounter(f"crossing {angle_deg:g} deg", (a, b), half / V)


def crossing_90() -> Encounter:
    """The 90-degree crossing: A east along y = 0, B north along x = 0."""
    return crossing(90.0)


def shallow_crossing() -> Encounter:
    """A 20-degree crossing: slow closure, long time inside R_des."""
    return crossing(20.0)


def overtaking(lateral: float = 0.0, gap: float = 10.0) -> Encounter:
    """A at 500 mph catches B, 400 mph ahead on the same heading, after gap/(100 mph)."""
    a = flight_to(-gap, 0.0, 200.0, 0.0)
    b = flight_to(0.0, lateral, 200.0, lateral, speed=400.0 * MPH)
    return Encounter("overtaking", (a, b), gap / (100.0 * MPH))


def behind_the_beam() -> Encounter:
    """B abeam of A and slightly behind it, converging at 10 deg: a conflict with r.d_A < 0.

    A flies east from the origin; B starts at (-1, -8) heading 10 deg, same speed. The
    relative position r = p_B - p_A has r.d_A = -1 mi (behind A's beam), t_go > 0 and
    ZEM of about 1.7 mi, so the `paper` and `gradient` turn rules disagree here.
    """
    a = flight_to(0.0, 0.0, 150.0, 0.0)
    psi = math.radians(10.0)
    b = flight_to(-1.0, -8.0, -1.0 + 150.0 * math.cos(psi), -8.0 + 150.0 * math.sin(psi))
    return Encounter("behind the beam", (a, b), None)


def circle(n: int = 8, radius: float = 50.0) -> Encounter:
    """N aircraft evenly spaced on a circle, heading to their antipodes; meet at radius/V."""
    flights = []
    for k in range(n):
        th = 2.0 * math.pi * k / n
        c, s = math.cos(th), math.sin(th)
        flights.append(flight_to(radius * c, radius * s, -radius * c, -radius * s))
    return Encounter(f"circle of {n}", tuple(flights), radius / V)


def canonical() -> list[Encounter]:
    """Every canonical two-aircraft encounter plus a circle of eight."""
    return [head_on(), head_on_offset(), crossing_90(), shallow_crossing(), overtaking(),
            overtaking(lateral=2.0), behind_the_beam(), circle()]


# ---------------------------------------------------------------------------------------
# the hypothesis strategy for segments (every test module draws its segments here)
# ---------------------------------------------------------------------------------------

@st.composite
def segments(draw: st.DrawFn, kinds: tuple[str, ...] = ("line", "arc", "arc", "wide"),
             span: float = 30.0, extent: float = 15.0, turns: float = 1.0) -> Segment:
    """A segment of the kinds the simulator flies, from a random state.

    The kind is drawn from ``kinds`` (repeat one to weight it): "line"; "arc", turning at
    5-100 % of omega_max either way (the Dubins and RIPNA turns); "wide", a very wide arc
    of 1e-6 to 1e-3 rad/s (the proportional tail); "point", a fixed point. The start time
    lies within +-``span`` s, the start within +-``extent`` mi of the origin in x and y,
    the heading within +-``turns`` pi rad, the speed in 300-700 mph.
    """
    kind = draw(st.sampled_from(kinds))
    if kind == "point":
        return fixed_point(draw(st.floats(-extent, extent)), draw(st.floats(-extent, extent)))
    t0 = draw(st.floats(-span, span))
    x, y = draw(st.floats(-extent, extent)), draw(st.floats(-extent, extent))
    psi = draw(st.floats(-turns * math.pi, turns * math.pi))
    v = draw(st.floats(300.0, 700.0)) * MPH
    if kind == "line":
        u = 0.0
    elif kind == "arc":
        u = draw(st.floats(0.05, 1.0)) * OMEGA_MAX * draw(st.sampled_from([1, -1]))
    else:
        u = draw(st.floats(1e-6, 1e-3)) * draw(st.sampled_from([1, -1]))
    return segment_from_state(t0, x, y, psi, v, u)


# ---------------------------------------------------------------------------------------
# dense time-synchronous sampling (the oracle the exact solvers are checked against)
# ---------------------------------------------------------------------------------------

def sample_positions(seg: Segment, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions (mi) of a segment at the times ``ts`` (s), from its closed form."""
    if isinstance(seg, Arc):
        th = seg.phase0 + seg.sense * seg.v / seg.r * (ts - seg.t0)
        return seg.cx + seg.r * np.cos(th), seg.cy + seg.r * np.sin(th)
    d = seg.v * (ts - seg.t0)
    return seg.x0 + d * math.cos(seg.psi), seg.y0 + d * math.sin(seg.psi)


def sample_separation(sa: Segment, sb: Segment, ts: np.ndarray) -> np.ndarray:
    """Separation |p_b - p_a| (mi) at the times ``ts``."""
    ax, ay = sample_positions(sa, ts)
    bx, by = sample_positions(sb, ts)
    return np.hypot(bx - ax, by - ay)


# ---------------------------------------------------------------------------------------
# engine runs: recorded chains sampled densely
# ---------------------------------------------------------------------------------------

def sample_chain(chain: Sequence[tuple[Segment, float, float]],
                 ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the positions (mi) of a recorded chain at the sorted times ``ts`` (s).

    The chain is of (segment, t_start, t_end); NaN outside [first t_start, last t_end].
    A joint time belongs to the later segment.
    """
    xs = np.full(ts.shape, np.nan)
    ys = np.full(ts.shape, np.nan)
    last = len(chain) - 1
    for k, (seg, t0, t1) in enumerate(chain):
        i0 = int(np.searchsorted(ts, t0, "left"))
        i1 = int(np.searchsorted(ts, t1, "right" if k == last else "left"))
        if i1 > i0:
            xs[i0:i1], ys[i0:i1] = sample_positions(seg, ts[i0:i1])
    return xs, ys


def chain_poses(chains: dict[int, Sequence[tuple[Segment, float, float]]],
                t: float) -> dict[int, tuple[float, float, float]]:
    """Return the engine's (x, y, heading) of every aircraft airborne at time t (s).

    From its recorded chain: the segment whose [t_start, t_end] holds t (at a joint, the
    later).
    """
    out = {}
    for ident, chain in chains.items():
        if not chain or not chain[0][1] <= t <= chain[-1][2]:
            continue
        seg = next(s for s, t0, _ in reversed(chain) if t0 <= t)
        out[ident] = seg.pose(t)
    return out


def plain_module(name: str) -> ModuleType:
    """Load a fresh, interpreted copy of module ``name`` of the package from its source.

    It is the plain-Python twin of the module, whatever was compiled, under a name of its
    own, so that the imported module is left as it is.
    """
    path = source_of(Path(ripna_events.__file__).parent, name)
    spec = importlib.util.spec_from_file_location(f"_plain_{name.replace('.', '_')}", path)
    assert spec is not None
    assert spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    module.__package__ = name.rsplit(".", 1)[0]
    sys.modules[spec.name] = module  # while it runs: dataclasses look their module up there
    try:
        spec.loader.exec_module(module)
    finally:
        del sys.modules[spec.name]
    return module
