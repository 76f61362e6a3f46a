"""The VO law.

The closed-form forbidden intervals against dense sampling, the decision, its
symmetries, and encounters through both engines.

Units: miles, seconds, radians; headings counter-clockwise from +x, u > 0 a left turn.
"""

from __future__ import annotations

import contextlib
import io
import math
import re

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import ripna_events as rp
from ripna_events.app.cli import main
from ripna_events.geometry import Point, wrap_angle
from ripna_events.laws import LAWS, navigate, vo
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
DEST = Point(100.0, 0.0)


def own_at(x: float = 0.0, y: float = 0.0, psi: float = 0.0, ident: int = 0) -> Own:
    """Return aircraft ``ident`` at (x, y) (mi) heading psi (rad), common speed and radius."""
    return Own(ident, 0.0, x, y, psi, V, R_MIN)


def decide(scene: Scene, params: Params = P) -> rp.Command:
    """Return VO's command for ``scene``."""
    return vo.decide(scene.own, scene.dest, scene.observations, params)


# ---------------------------------------------------------------------------------------
# the forbidden intervals against a dense-sampling oracle
# ---------------------------------------------------------------------------------------

def _inside(theta: np.ndarray, intervals: list[tuple[float, float]]) -> np.ndarray:
    out = np.zeros(theta.shape, dtype=bool)
    for a, b in intervals:
        out |= np.mod(theta - a, 2.0 * math.pi) < (b - a)
    return out


def _distance_to_ends(theta: np.ndarray, intervals: list[tuple[float, float]]) -> np.ndarray:
    d = np.full(theta.shape, np.inf)
    for iv in intervals:
        for end in iv:
            d = np.minimum(d, np.abs(np.angle(np.exp(1j * (theta - end)))))
    return d


def _oracle(rx: float, ry: float, cx: float, cy: float, rho: float, radius: float,
            horizon: float, theta: np.ndarray) -> np.ndarray:
    """Forbidden by brute force: the relative track sampled densely in time."""
    ux, uy = cx + rho * np.cos(theta), cy + rho * np.sin(theta)
    ts = np.linspace(0.0, horizon, 2001)
    px = rx - ux[:, None] * ts[None, :]
    py = ry - uy[:, None] * ts[None, :]
    d = np.hypot(px, py)
    closing = (rx * ux + ry * uy) > 0.0
    inside = math.hypot(rx, ry) <= radius
    if inside:
        return closing
    return d.min(axis=1) < radius


@settings(max_examples=60, deadline=None)
@given(st.floats(0.5, 12.0), angles, st.floats(0.0, 0.3), angles, st.floats(0.05, 0.3),
       st.floats(1.0, 8.0), st.floats(5.0, 300.0))
def test_forbidden_intervals_agree_with_dense_sampling(dist: float, bearing: float,
                                                       c: float, c_dir: float, rho: float,
                                                       radius: float, horizon: float) -> None:
    """The closed-form intervals agree with sampled tracks at 720 headings.

    Closed-form intervals = the headings whose sampled relative track comes within the
    radius before the horizon, away from the interval ends (where the sampled track's
    resolution decides) and from grazing tracks.
    """
    rx, ry = dist * math.cos(bearing), dist * math.sin(bearing)
    cx, cy = c * math.cos(c_dir), c * math.sin(c_dir)
    ivs = vo.forbidden_intervals(rx, ry, cx, cy, rho, radius, horizon)
    for a, b in ivs:
        assert -math.pi <= a <= math.pi
        assert a < b <= a + 2.0 * math.pi
    theta = np.linspace(-math.pi, math.pi, 720, endpoint=False) + 1e-3
    got = _inside(theta, ivs)
    want = _oracle(rx, ry, cx, cy, rho, radius, horizon, theta)
    # a heading whose track grazes the disc or reaches it right at the horizon is
    # undecidable by sampling: leave out those within a small margin of either
    ux, uy = cx + rho * np.cos(theta), cy + rho * np.sin(theta)
    t_loss = np.array([vo.time_to_loss(rx, ry, x, y, radius) for x, y in zip(ux, uy,
                                                                            strict=True)])
    t_loss_lo = np.array([vo.time_to_loss(rx, ry, x, y, radius * (1 - 1e-3))
                          for x, y in zip(ux, uy, strict=True)])
    t_loss_hi = np.array([vo.time_to_loss(rx, ry, x, y, radius * (1 + 1e-3))
                          for x, y in zip(ux, uy, strict=True)])
    clear = ((np.isfinite(t_loss_lo) == np.isfinite(t_loss_hi))
             & (np.abs(np.where(np.isfinite(t_loss), t_loss, 1e9) - horizon) > 1e-2 * horizon)
             & ((t_loss_lo < horizon) == (t_loss_hi < horizon))
             & (_distance_to_ends(theta, ivs) > 1e-6))
    assert np.array_equal(got[clear], want[clear])
    # and, away from the ends, exactly the law's own closed-form test
    away = _distance_to_ends(theta, ivs) > 1e-9
    assert np.array_equal(got[away], (t_loss < horizon)[away])


def test_a_still_neighbour_ahead_forbids_the_cone() -> None:
    """A neighbour standing still 10 mi east forbids the headings within asin(R/d)."""
    ivs = vo.forbidden_intervals(10.0, 0.0, 0.0, 0.0, 1.0, 6.0, 1e6)
    half = math.asin(0.6)
    assert ivs == [pytest.approx((-half, half), abs=1e-12)]


def test_the_lookahead_truncates_the_cone() -> None:
    """A slow closure beyond the look-ahead forbids nothing; a longer one forbids."""
    assert vo.forbidden_intervals(10.0, 0.0, 0.0, 0.0, 0.01, 6.0, 100.0) == []
    assert vo.forbidden_intervals(10.0, 0.0, 0.0, 0.0, 0.01, 6.0, 1000.0) != []


def test_within_the_radius_the_closing_headings_are_forbidden() -> None:
    """Already within R_des: the headings that close the range, and only those."""
    ivs = vo.forbidden_intervals(3.0, 0.0, 0.0, 0.0, 1.0, 6.0, 100.0)
    assert ivs == [pytest.approx((-math.pi / 2, math.pi / 2), abs=1e-12)]


# ---------------------------------------------------------------------------------------
# the decision
# ---------------------------------------------------------------------------------------

def test_vo_is_registered_as_a_sensor_law() -> None:
    """Re-asked when its neighbour set changes; it uses neighbours."""
    spec = LAWS["vo"]
    assert spec.decide is vo.decide
    assert (spec.trigger, spec.uses_neighbours) == ("sensor", True)


@given(st.floats(-50.0, 50.0), st.floats(-50.0, 50.0), angles)
def test_no_neighbours_is_exactly_navigation(x: float, y: float, psi: float) -> None:
    """Alone, the command is the navigation command itself (hold and all)."""
    own = own_at(x, y, psi)
    assert vo.decide(own, DEST, [], P) == navigate(own, DEST, P)


def test_a_free_way_navigates_and_looks_again_every_tau() -> None:
    """A neighbour that blocks no heading near the destination's: navigation, held <= tau."""
    own = own_at(psi=0.5)
    c = vo.decide(own, DEST, [Observation(1, -8.0, 0.0, math.pi, V, 0.0)], P)
    nav = navigate(own, DEST, P)
    assert (c.u, c.mode, c.avoiding) == (nav.u, nav.mode, False)
    assert c.hold == min(nav.hold, P.tau)


def test_the_choice_is_the_nearest_allowed_heading() -> None:
    """The chosen heading is allowed, ends a forbidden interval, and is the nearest one.

    No allowed heading is nearer the preferred one (with keep-right off).
    """
    params = P.updated({"vo.keep_right": 0.0})
    own = own_at()
    obs = [Observation(1, 9.0, 1.0, math.pi, V, 0.0), Observation(2, 7.0, -5.0, 2.0, V, 0.0)]
    ch = vo.evaluate(own, DEST, obs, params)
    assert ch.avoiding
    assert not ch.blocked
    found = vo.obstacles(own, obs, params)
    theta = np.linspace(-math.pi, math.pi, 20000, endpoint=False)
    allowed = ~np.any([_inside(theta, ivs) for _, ivs in found], axis=0)
    nearest = np.min(np.abs(np.angle(np.exp(1j * (theta[allowed] - ch.preferred)))))
    assert abs(wrap_angle(ch.heading - ch.preferred)) <= nearest + 1e-3


def test_a_head_on_neighbour_makes_the_aircraft_turn_right() -> None:
    """Straight ahead, coming at us: a right turn, held for tau."""
    c = vo.decide(own_at(), DEST, [Observation(1, 9.0, 0.0, math.pi, V, 0.0)], P)
    assert c.u < 0.0
    assert c.mode == "avoid"
    assert c.avoiding
    assert c.hold == P.tau
    assert c.threat == 1


def test_reciprocal_takes_half_the_avoidance() -> None:
    """Head-on, each aircraft assuming the other does half turns away by less."""
    obs = [Observation(1, 9.0, 0.0, math.pi, V, 0.0)]
    full = vo.evaluate(own_at(), DEST, obs, P)
    half = vo.evaluate(own_at(), DEST, obs, P.updated({"vo.reciprocal": True}))
    assert 0.0 < -half.heading < -full.heading


def test_when_every_heading_is_forbidden_the_latest_loss_is_taken() -> None:
    """Boxed in, the heading chosen puts the first loss of separation latest of those tried.

    Boxed in: neighbours all round, closing. No other heading tried loses separation
    later.
    """
    own = own_at()
    obs = [Observation(k, 6.5 * math.cos(a), 6.5 * math.sin(a), a + math.pi, V, 0.0)
           for k, a in enumerate(np.linspace(0.0, 2 * math.pi, 7, endpoint=False), start=1)]
    ch = vo.evaluate(own, DEST, obs, P)
    assert ch.blocked
    assert ch.avoiding
    best = vo._loss_time(own, ch.heading, obs, P)
    theta = np.linspace(-math.pi, math.pi, 3600, endpoint=False)
    others = max(vo._loss_time(own, float(t), obs, P) for t in theta)
    assert best >= others * 0.99


@given(scenes())
def test_commands_stay_within_the_turn_rate(scene: Scene) -> None:
    """Every command turns no faster than v / R_min and holds for a positive time."""
    c = decide(scene)
    assert abs(c.u) <= scene.own.omega_max * (1.0 + 1e-12)
    assert c.hold > 0.0


@settings(max_examples=300)
@given(scenes(), angles, st.floats(-100.0, 100.0), st.floats(-100.0, 100.0),
       st.booleans())
def test_command_is_invariant_under_a_rigid_motion(scene: Scene, angle: float, dx: float,
                                                   dy: float, reciprocal: bool) -> None:
    """Rotating and moving the whole scene leaves the command unchanged, off its boundaries.

    The command jumps where a decision is met exactly (an interval's end, a cone's
    tangency, R_des, the navigation's straight-line tolerance); there a rotated frame's
    rounding may fall on the other side. So two commands that differ must come from a
    scene on such a boundary: one of the two frames' commands changes when one aircraft
    or the destination moves by 1e-9 mi (:func:`_on_a_boundary`). Any other difference
    fails.
    """
    params = P.updated({"vo.reciprocal": reciprocal})
    moved = rigid(scene, angle, dx, dy)
    a, b = decide(scene, params), decide(moved, params)
    if not _same(a, b):
        assert _on_a_boundary(scene, params) or _on_a_boundary(moved, params), (a, b)


def _same(a: rp.Command, b: rp.Command) -> bool:
    """Whether two commands are equal up to round-off (mode, threat, turn rate, hold)."""
    return ((a.mode, a.avoiding, a.threat) == (b.mode, b.avoiding, b.threat)
            and abs(b.u - a.u) <= 1e-9 and abs(b.hold - a.hold) <= 1e-9 * max(1.0, a.hold))


NUDGES = ((1e-9, 0.0), (-1e-9, 0.0), (0.0, 1e-9), (0.0, -1e-9))  # mi


def _on_a_boundary(scene: Scene, params: Params) -> bool:
    """Whether moving one aircraft or the destination by 1e-9 mi changes the command."""
    command = decide(scene, params)
    for ex, ey in NUDGES:
        nearby = [scene._replace(own=scene.own._replace(x=scene.own.x + ex,
                                                        y=scene.own.y + ey)),
                  scene._replace(dest=Point(scene.dest.x + ex, scene.dest.y + ey))]
        for k, o in enumerate(scene.observations):
            others = list(scene.observations)
            others[k] = o._replace(x=o.x + ex, y=o.y + ey)
            nearby.append(scene._replace(observations=tuple(others)))
        if any(not _same(command, decide(s, params)) for s in nearby):
            return True
    return False


def test_the_rotated_commands_that_differ_are_on_a_boundary() -> None:
    """The rigid-motion property's counterexamples are boundary scenes; a plain one is not.

    They are a fallback heading on a cone's edge (every heading blocked) and a
    destination at the navigation's straight-line tolerance.
    """
    own = Own(0, 0.0, 0.0, 0.0, 0.0, 500 / 3600, 1.5915494309189535)
    edge = Scene(own, Point(20.0, 0.0),
                 (Observation(1, 1.0, 0.0, 2.0, 0.09375, 0.0),
                  Observation(2, -6.999036415571807, -0.11614324560543535, 0.0, 0.125, 0.0)))
    straight = Scene(own, Point(53.15221284632917, -0.0005315221284810091),
                     (Observation(1, 0.5403023058681398, 0.8414709848078965, 1.0, 0.125,
                                  0.0),))
    for scene, angle, dx in ((edge, 1.0, 0.0), (straight, 1.375, 6.0)):
        moved = rigid(scene, angle, dx, 0.0)
        assert not _same(decide(scene), decide(moved))
        assert _on_a_boundary(scene, P) or _on_a_boundary(moved, P)
    # off-centre, not head-on (an exact head-on pair is the left-right tie itself)
    plain = Scene(own, Point(20.0, 1.0), (Observation(1, 9.0, 2.0, math.pi, 500 / 3600, 0.0),))
    assert decide(plain).avoiding
    assert not _on_a_boundary(plain, P)


def test_a_blocked_scene_with_a_neighbour_at_the_radius_is_invariant_under_rotation() -> None:
    """A neighbour at R_des up to round-off is at it, in every frame (loss time 0).

    The rigid-motion property's shrunk counterexample: every heading blocked, one
    neighbour 1 mi ahead and one at 6 mi to round-off. Rotated by 2 rad, rounding left
    that one 1e-14 s from its loss of separation, which ranked the fallback headings by
    their round-off: the scene chose heading 0, the rotated one 0.866 rad off its
    preferred heading (u -0.0873 against 0 rad/s).
    """
    scene = Scene(Own(0, 0.0, 0.0, 0.0, 0.0, 500 / 3600, 1.5915494309189535),
                  Point(20.0, 0.0),
                  (Observation(1, 1.0, 0.0, 1.0, 0.125, 0.0),
                   Observation(2, -5.939954979602673, 0.8467200483592032, 0.0, 0.125, 0.0)))
    a, b = decide(scene, P), decide(rigid(scene, 2.0, 0.0, 0.0), P)
    assert b.u == pytest.approx(a.u, abs=1e-9)


@settings(max_examples=300)
@given(scenes(), st.booleans())
def test_mirror_image_gives_the_mirror_command(scene: Scene, reciprocal: bool) -> None:
    """With keep-right off, the mirror-image scene gives u -> -u, away from exact ties.

    Keep-right is the one convention that picks a side.
    """
    params = P.updated({"vo.keep_right": 0.0, "vo.reciprocal": reciprocal})
    ch = vo.evaluate(scene.own, scene.dest, scene.observations, params)
    assume(not dead_astern(scene) and not _tied(scene, ch, params))
    a, b = decide(scene, params), decide(mirror(scene), params)
    assert (a.mode, a.avoiding, a.hold) == (b.mode, b.avoiding, b.hold)
    assert b.u == pytest.approx(-a.u, abs=1e-9)


def _tied(scene: Scene, ch: vo.Choice, params: Params) -> bool:
    """Where both ways out are alike, a slight preference for a side changes the choice.

    The two ways out of the forbidden piece are (nearly) equally far, or all is blocked:
    a slight preference for the right or for the left then changes the choice.
    """
    if not ch.avoiding:
        return False
    if ch.blocked:
        return True
    right = vo.evaluate(*scene, params.updated({"vo.keep_right": 1e-6}))
    left = vo.evaluate(*scene, params.updated({"vo.keep_right": -1e-6}))
    return abs(wrap_angle(right.heading - left.heading)) > 1e-12


# ---------------------------------------------------------------------------------------
# through the engines
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("reciprocal", [False, True])
@pytest.mark.parametrize("name", sorted(ENCOUNTERS))
def test_encounters_keep_the_near_miss_separation(name: str, reciprocal: bool) -> None:
    """Head-on, 90-degree crossing, overtaking: both arrive, never within 5 mi."""
    r = fly("vo", ENCOUNTERS[name], P.updated({"vo.reciprocal": reciprocal}))
    assert r.metrics.min_separation is not None
    assert r.metrics.min_separation > P.near_miss
    assert r.metrics.near_misses == 0
    assert all(f.arrival is not None for f in r.flights)


def test_a_lone_aircraft_flies_the_none_trajectory() -> None:
    """Alone, VO flies exactly the no-avoidance law's chain of segments."""
    a = fly("vo", lone_flights(), record=True)
    b = fly("none", lone_flights(), record=True)
    assert a.chains == b.chains
    assert a.flights == b.flights


def test_event_and_stepped_engines_agree_as_the_step_shrinks() -> None:
    """An asymmetric crossing: event and stepped separation and efficiencies converge.

    Event (tau = h) and stepped (dt = h) minimum separation and efficiencies. Observed
    gaps (mi; efficiency): 2e-4, 4e-7, 7e-8 at h = 0.5, 0.1, 0.02 s; 8e-7, 2e-7, 9e-9.
    """
    flights = [rp.toward(-50.0, 0.0, 50.0, 0.0), rp.toward(-10.0, -40.0, 10.0, 60.0)]
    gaps = []
    for h in (0.5, 0.1, 0.02):
        ev = fly("vo", flights, Params(tau=h, straight_tol=1e-9))
        st_ = fly("vo", flights, Params(dt=h, straight_tol=1e-9), engine="stepped")
        assert ev.metrics.min_separation is not None
        assert st_.metrics.min_separation is not None
        sep = abs(ev.metrics.min_separation - st_.metrics.min_separation)
        eff = max(abs((a.efficiency or 0.0) - (b.efficiency or 0.0))
                  for a, b in zip(ev.flights, st_.flights, strict=True))
        gaps.append((sep, eff))
    assert gaps[-1][0] < 1e-4
    assert gaps[-1][1] < 1e-4
    assert gaps[-1][0] <= gaps[0][0]
    assert gaps[-1][1] <= gaps[0][1]


# ---------------------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize(("name", "value"), [("vo.lookahead", 0.0), ("vo.lookahead", math.nan),
                                           ("vo.keep_right", -0.1), ("vo.keep_right", 4.0),
                                           ("vo.reciprocal", "maybe")])
def test_bad_parameters_are_refused_by_name(name: str, value: object) -> None:
    """Out of range, not finite or not a switch: a ParameterError naming the field.

    On the command line it is exit 2.
    """
    with pytest.raises(ParameterError, match=re.escape(name)):
        P.updated({name: value}).validate()
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert main(["--law", "vo", "--density", "2", "--window", "30",
                     "--set", f"{name}={value}"]) == 2
    assert name in err.getvalue()
    assert len(err.getvalue().strip().splitlines()) == 1
