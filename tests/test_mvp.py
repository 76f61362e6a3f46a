"""The MVP law: the pure decision, its symmetries, and encounters through both engines.

Units: miles, seconds, radians; headings counter-clockwise from +x, u > 0 a left turn.
"""

from __future__ import annotations

import contextlib
import io
import math
import re

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import ripna_events as rp
from ripna_events.app.cli import main
from ripna_events.geometry import Point
from ripna_events.geometry.zem import relative_state
from ripna_events.laws import LAWS, mvp, navigate, none
from ripna_events.laws.base import Observation, Own
from ripna_events.model.params import ParameterError, Params
from tests.baselines import (
    ENCOUNTERS,
    Scene,
    angles,
    dead_astern,
    fly,
    lone_flights,
    mirror,
    rigid,
    scenes,
)
from tests.common import R_MIN, V

P = Params()
B = P.mvp.rpz * P.mvp.margin  # radius of the zone MVP defends
DEST = Point(100.0, 0.0)


def own_at(x: float = 0.0, y: float = 0.0, psi: float = 0.0) -> Own:
    """Return aircraft 0 at (x, y) (mi) heading psi (rad), at the common speed and radius."""
    return Own(0, 0.0, x, y, psi, V, R_MIN)


def decide(scene: Scene, params: Params = P) -> rp.Command:
    """Return MVP's command for ``scene``."""
    return mvp.decide(scene.own, scene.dest, scene.observations, params)


# ---------------------------------------------------------------------------------------
# the decision
# ---------------------------------------------------------------------------------------

def test_mvp_is_registered_as_a_sensor_law() -> None:
    """Re-asked when its neighbour set changes; it uses neighbours."""
    spec = LAWS["mvp"]
    assert spec.decide is mvp.decide
    assert (spec.trigger, spec.uses_neighbours) == ("sensor", True)


@given(st.floats(-50.0, 50.0), st.floats(-50.0, 50.0), angles)
def test_no_neighbours_is_exactly_navigation(x: float, y: float, psi: float) -> None:
    """Alone, the command is the navigation command itself (hold and all)."""
    own = own_at(x, y, psi)
    assert mvp.decide(own, DEST, [], P) == navigate(own, DEST, P)


def test_a_neighbour_out_of_conflict_navigates_and_looks_again_every_tau() -> None:
    """A receding neighbour is no conflict: navigation's turn, held at most tau."""
    own = own_at(psi=0.5)
    c = mvp.decide(own, DEST, [Observation(1, -4.0, 0.0, math.pi, V, 0.0)], P)
    nav = navigate(own, DEST, P)
    assert (c.u, c.mode, c.avoiding) == (nav.u, nav.mode, False)
    assert c.hold == min(nav.hold, P.tau)


@pytest.mark.parametrize("offset", [-1.0, 1.0])
def test_an_offset_head_on_turns_away_from_the_neighbour(offset: float) -> None:
    """A neighbour ahead and to one side makes the aircraft turn to the other side."""
    c = mvp.decide(own_at(), DEST, [Observation(1, 9.0, offset, math.pi, V, 0.0)], P)
    assert c.mode == "avoid"
    assert c.avoiding
    assert c.hold == P.tau
    assert c.threat == 1
    assert math.copysign(1.0, c.u) == -math.copysign(1.0, offset)


def test_an_exact_head_on_pair_turns_right_both() -> None:
    """With no miss distance to go by, both aircraft of a head-on pair turn right."""
    a, b = own_at(-4.5, 0.0, 0.0), Own(1, 0.0, 4.5, 0.0, math.pi, V, R_MIN)
    ua = mvp.decide(a, Point(100.0, 0.0), [Observation(1, b.x, b.y, b.psi, V, 0.0)], P).u
    ub = mvp.decide(b, Point(-100.0, 0.0), [Observation(0, a.x, a.y, a.psi, V, 0.0)], P).u
    assert ua < 0.0
    assert ub < 0.0


def test_conflicts_need_a_closest_approach_ahead_within_the_lookahead() -> None:
    """A closest approach in the past, beyond the look-ahead or outside the zone is none."""
    assert mvp.velocity_change(10.0, 0.0, 0.1, 0.0, P) is None  # opening
    assert mvp.velocity_change(10.0, 0.0, -0.1, 0.0, P.updated({"mvp.lookahead": 50.0})) is None
    assert mvp.velocity_change(10.0, B + 0.01, -0.1, 0.0, P) is None
    assert mvp.velocity_change(10.0, B - 0.01, -0.1, 0.0, P) is not None


@settings(max_examples=200)
@given(st.floats(B + 0.01, 10.0), angles, st.floats(0.01, 0.98), st.floats(0.02, 0.3),
       st.sampled_from([-1.0, 1.0]))
def test_a_single_change_makes_the_new_track_touch_the_zone(dist: float, bearing: float,
                                                            frac: float, speed: float,
                                                            side: float) -> None:
    """From outside the zone, the published factor makes the new track tangent to the zone.

    The change makes the new relative track (w - dv) exactly tangent to the zone of
    radius b: no more, no less.
    """
    rx, ry = dist * math.cos(bearing), dist * math.sin(bearing)
    miss = frac * B
    # a relative velocity toward the neighbour that misses it by ``miss``
    ang = bearing + math.pi + side * math.asin(miss / dist)
    wx, wy = speed * math.cos(ang), speed * math.sin(ang)
    dv = mvp.velocity_change(rx, ry, wx, wy, P)
    assume(dv is not None)
    assert dv is not None
    nx, ny = wx - dv[0], wy - dv[1]
    new_miss = abs(rx * ny - ry * nx) / math.hypot(nx, ny)
    assert new_miss == pytest.approx(B, rel=1e-9)


def test_changes_of_several_conflicts_are_summed() -> None:
    """The resolution is the sum of the single conflicts' changes."""
    own = own_at()
    obs = [Observation(1, 9.0, 1.0, math.pi, V, 0.0), Observation(2, 6.0, -6.0, 2.0, V, 0.0)]
    res = mvp.resolution(own, obs, P)
    parts = [mvp.velocity_change(*relative_state(0.0, 0.0, 0.0, V, o.x, o.y, o.psi, o.v), P)
             for o in obs]
    assert res.conflicts == 2
    assert res.threat == -1
    assert res.dvx == pytest.approx(sum(p[0] for p in parts if p))
    assert res.dvy == pytest.approx(sum(p[1] for p in parts if p))


@given(scenes())
def test_commands_stay_within_the_turn_rate(scene: Scene) -> None:
    """Every command turns no faster than v / R_min and holds for a positive time."""
    c = decide(scene)
    assert abs(c.u) <= scene.own.omega_max * (1.0 + 1e-12)
    assert c.hold > 0.0


@settings(max_examples=300)
@given(scenes(), angles, st.floats(-100.0, 100.0), st.floats(-100.0, 100.0))
def test_command_is_invariant_under_a_rigid_motion(scene: Scene, angle: float, dx: float,
                                                   dy: float) -> None:
    """Rotating and moving the whole scene leaves the command unchanged."""
    a, b = decide(scene), decide(rigid(scene, angle, dx, dy))
    assert (a.mode, a.avoiding, a.threat) == (b.mode, b.avoiding, b.threat)
    assert b.u == pytest.approx(a.u, abs=1e-9)
    assert b.hold == pytest.approx(a.hold, rel=1e-9, abs=1e-9)


def _near_head_on(scene: Scene) -> bool:
    own = scene.own
    for o in scene.observations:
        rx, ry, wx, wy = relative_state(own.x, own.y, own.psi, own.v, o.x, o.y, o.psi, o.v)
        ww = wx * wx + wy * wy
        if ww > 0.0 and abs(rx * wy - ry * wx) / math.sqrt(ww) < 10.0 * mvp.HEAD_ON * B:
            return True
    return False


@settings(max_examples=300)
@given(scenes())
def test_mirror_image_gives_the_mirror_command(scene: Scene) -> None:
    """The mirror-image scene gives u -> -u (away from the head-on tie, which goes right)."""
    assume(not dead_astern(scene) and not _near_head_on(scene))
    a, b = decide(scene), decide(mirror(scene))
    assert (a.mode, a.avoiding, a.hold) == (b.mode, b.avoiding, b.hold)
    assert b.u == pytest.approx(-a.u, abs=1e-9)


# ---------------------------------------------------------------------------------------
# through the engines
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(ENCOUNTERS))
def test_encounters_keep_the_near_miss_separation(name: str) -> None:
    """Head-on, 90-degree crossing, overtaking: both arrive, never within 5 mi."""
    r = fly("mvp", ENCOUNTERS[name])
    assert r.metrics.min_separation is not None
    assert r.metrics.min_separation > P.near_miss
    assert r.metrics.near_misses == 0
    assert all(f.arrival is not None for f in r.flights)


def test_a_lone_aircraft_flies_the_none_trajectory() -> None:
    """Alone, MVP flies exactly the no-avoidance law's chain of segments."""
    a = fly("mvp", lone_flights(), record=True)
    b = fly("none", lone_flights(), record=True)
    assert a.chains == b.chains
    assert a.flights == b.flights
    assert none.SPEC.trigger == "none"


def test_event_and_stepped_engines_agree_as_the_step_shrinks() -> None:
    """An offset head-on pair: event and stepped separation and efficiencies converge.

    Event (tau = h) and stepped (dt = h) minimum separation and efficiencies. Observed
    gaps (mi; efficiency): 6e-4, 9e-5, 9e-7 at h = 0.5, 0.1, 0.02 s; 7e-4, 1e-4, 1e-5.
    """
    flights = [rp.toward(0.0, 0.0, 100.0, 0.0), rp.toward(100.0, 1.0, 0.0, 1.0)]
    gaps = []
    for h in (0.5, 0.1, 0.02):
        ev = fly("mvp", flights, Params(tau=h, straight_tol=1e-9))
        st_ = fly("mvp", flights, Params(dt=h, straight_tol=1e-9), engine="stepped")
        assert ev.metrics.min_separation is not None
        assert st_.metrics.min_separation is not None
        sep = abs(ev.metrics.min_separation - st_.metrics.min_separation)
        eff = max(abs((a.efficiency or 0.0) - (b.efficiency or 0.0))
                  for a, b in zip(ev.flights, st_.flights, strict=True))
        gaps.append((sep, eff))
    assert gaps[-1][0] < 1e-4
    assert gaps[-1][1] < 1e-4
    assert gaps[-1][0] < gaps[0][0] / 10
    assert gaps[-1][1] < gaps[0][1] / 10


# ---------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize(("name", "value"), [("mvp.rpz", 0.0), ("mvp.rpz", -1.0),
                                           ("mvp.margin", 0.9), ("mvp.margin", math.nan),
                                           ("mvp.lookahead", 0.0), ("mvp.lookahead", math.inf)])
def test_bad_parameters_are_refused_by_name(name: str, value: float) -> None:
    """Out of range or not finite: a ParameterError naming the field.

    On the command line it is exit 2.
    """
    with pytest.raises(ParameterError, match=re.escape(name)):
        P.updated({name: value}).validate()
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert main(["--law", "mvp", "--density", "2", "--window", "30",
                     "--set", f"{name}={value}"]) == 2
    assert name in err.getvalue()
    assert len(err.getvalue().strip().splitlines()) == 1
