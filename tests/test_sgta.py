"""The SGTA law as a pure function, and a small closed loop of two aircraft flying it.

Units: miles, seconds, radians; headings counter-clockwise from +x, u > 0 a left turn.
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import replace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ripna_events.geometry import Line, Point, min_separation, segment_from_state
from ripna_events.laws import LAWS, navigate, none, sgta
from ripna_events.laws.base import Command, Decide, Observation, Own
from ripna_events.model.params import ParameterError, Params
from tests.common import R_MIN, Encounter, V, crossing, head_on

P = Params()
DEST = Point(100.0, 0.0)
STEP = 0.5  # s, the closed loop's synchronous step


def own_at(x: float = 0.0, y: float = 0.0, psi: float = 0.0, ident: int = 0) -> Own:
    """The deciding aircraft with the default speed and R_min."""
    return Own(ident, 0.0, x, y, psi, V, R_MIN)


def head_on_threat(distance: float = 9.0, offset: float = 0.0, u: float = 0.0) -> Observation:
    """A neighbour straight ahead (at ``offset`` mi to the left) flying at us."""
    return Observation(1, distance, offset, math.pi, V, u)


# ---------------------------------------------------------------------------------------
# the decision as a pure function
# ---------------------------------------------------------------------------------------

def test_sgta_is_registered() -> None:
    """The law is in the registry, re-asked on sensor changes, and uses neighbours."""
    spec = LAWS["sgta"]
    assert spec.decide is sgta.decide
    assert (spec.trigger, spec.uses_neighbours) == ("sensor", True)


def test_decide_is_deterministic() -> None:
    """The same inputs give the same command, bit for bit."""
    obs = [head_on_threat(8.0, 0.3, 0.02), Observation(2, 5.0, -6.0, 1.2, V, 0.0)]
    first = sgta.decide(own_at(psi=0.1), DEST, obs, P)
    assert all(sgta.decide(own_at(psi=0.1), DEST, list(obs), P) == first for _ in range(5))


@given(st.floats(-50.0, 50.0), st.floats(-50.0, 50.0), st.floats(-math.pi, math.pi))
def test_no_neighbours_flies_navigation(x: float, y: float, psi: float) -> None:
    """With no neighbours the command is exactly the navigation command."""
    own = own_at(x, y, psi)
    assert sgta.decide(own, DEST, [], P) == navigate(own, DEST, P)


def test_zero_caution_flies_navigation_despite_a_threat() -> None:
    """With q = 0 rejectability does not count: the command is exactly navigation."""
    own = own_at()
    params = P.updated({"sgta.q": 0.0})
    assert sgta.decide(own, DEST, [head_on_threat()], params) == navigate(own, DEST, params)


def test_zero_caution_selects_the_navigation_option() -> None:
    """With q = 0 the most satisficing option is the navigation command (option 0)."""
    ev = sgta.evaluate(own_at(), DEST, [head_on_threat()], P.updated({"sgta.q": 0.0}))
    assert ev.choice == 0


def test_neighbour_out_of_conflict_flies_navigation_and_watches() -> None:
    """A diverging neighbour is no threat: navigation's turn, looked at again every tau."""
    own = own_at(psi=0.5)
    receding = Observation(1, -4.0, 0.0, math.pi, V, 0.0)
    c = sgta.decide(own, DEST, [receding], P)
    nav = navigate(own, DEST, P)
    assert (c.u, c.mode) == (nav.u, nav.mode)
    assert c.hold == min(nav.hold, P.tau)


def test_threat_with_nothing_to_choose_flies_navigation_for_a_period() -> None:
    """When every option is equally rejectable the aircraft navigates for one period."""
    own = own_at()
    far_ahead = Observation(1, 9.0, 0.0, math.pi, V, 0.0)
    params = P.updated({"sgta.horizon": P.sgta.period})  # no option can reach it in time
    c = sgta.decide(own, DEST, [far_ahead], params)
    nav = navigate(own, DEST, params)
    assert (c.u, c.mode, c.hold) == (nav.u, nav.mode, min(nav.hold, P.sgta.period))


def test_head_on_threat_turns_right() -> None:
    """A threat straight ahead makes the aircraft avoid with a right turn for a period."""
    c = sgta.decide(own_at(), DEST, [head_on_threat()], P)
    assert c.u < 0.0
    assert c.mode == "avoid"
    assert c.hold == P.sgta.period


@pytest.mark.parametrize("offset", [-1.0, 1.0])
def test_head_on_with_offset_turns_away_from_the_threat(offset: float) -> None:
    """A head-on threat offset to one side makes the aircraft turn to the other side."""
    c = sgta.decide(own_at(), DEST, [head_on_threat(8.0, offset)], P)
    assert c.mode == "avoid"
    assert math.copysign(1.0, c.u) == -math.copysign(1.0, offset)


def test_head_on_pair_turns_the_same_way() -> None:
    """Both aircraft of a symmetric head-on pair turn right, so that they separate."""
    a, b = own_at(-4.5, 0.0, 0.0, 0), own_at(4.5, 0.0, math.pi, 1)
    ua = sgta.decide(a, Point(100.0, 0.0), [Observation(1, b.x, b.y, b.psi, V, 0.0)], P).u
    ub = sgta.decide(b, Point(-100.0, 0.0), [Observation(0, a.x, a.y, a.psi, V, 0.0)], P).u
    assert ua < 0.0
    assert ub < 0.0


def test_option_rates_span_the_turn_rate_limits() -> None:
    """The options are evenly spread from -omega_max to +omega_max and include 0."""
    omega = V / R_MIN
    rates = sgta.option_rates(omega, 7)
    assert rates[0] == -omega
    assert rates[-1] == omega
    assert 0.0 in rates
    steps = [b - a for a, b in itertools.pairwise(rates)]
    assert max(steps) - min(steps) < 1e-15


@given(st.floats(-math.pi, math.pi), st.floats(2.0, 10.0), st.floats(-math.pi, math.pi),
       st.floats(-math.pi, math.pi), st.sampled_from([3, 5, 7]))
def test_commands_stay_within_turn_rate_limits(psi: float, dist: float, bearing: float,
                                               psi_j: float, n: int) -> None:
    """Every command turns no faster than v / R_min and holds for a positive time."""
    params = P.updated({"sgta.options": n})
    obs = [Observation(1, dist * math.cos(bearing), dist * math.sin(bearing), psi_j, V,
                       V / R_MIN)]
    c = sgta.decide(own_at(psi=psi), DEST, obs, params)
    assert abs(c.u) <= V / R_MIN * (1.0 + 1e-12)
    assert c.hold > 0.0
    ev = sgta.evaluate(own_at(psi=psi), DEST, obs, params)
    assert all(abs(u) <= V / R_MIN * (1.0 + 1e-12) for u in ev.rates)


def test_masses_sum_to_one_and_the_choice_is_satisficing() -> None:
    """p_S and p_R are mass functions and the chosen option is in the satisficing set."""
    obs = [head_on_threat(8.0, 0.5), Observation(2, 4.0, -5.0, 1.4, V, 0.0)]
    ev = sgta.evaluate(own_at(psi=0.2), DEST, obs, P)
    assert math.isclose(sum(ev.p_s), 1.0)
    assert math.isclose(sum(ev.p_r), 1.0)
    assert min(ev.p_s) >= 0.0
    assert min(ev.p_r) >= 0.0
    assert ev.satisficing[ev.choice]


def test_navigation_is_the_most_selectable_option() -> None:
    """Flying the shortest path makes the most progress, so option 0 has the top p_S."""
    ev = sgta.evaluate(own_at(psi=0.7), DEST, [head_on_threat(8.0, 0.5)], P)
    assert ev.p_s[0] == max(ev.p_s)


def test_social_round_uses_announced_turns_of_lower_idents_only() -> None:
    """A lower-ident neighbour's announced turn changes the deliberation.

    A higher one's does not unless every announcement counts.
    """
    own = own_at(ident=5)
    turning, straight = head_on_threat(8.0, 0.5, V / R_MIN), head_on_threat(8.0, 0.5)
    low = lambda o: o._replace(ident=1)  # noqa: E731
    high = lambda o: o._replace(ident=9)  # noqa: E731
    assert (sgta.evaluate(own, DEST, [low(turning)], P).p_r
            != sgta.evaluate(own, DEST, [low(straight)], P).p_r)
    assert (sgta.evaluate(own, DEST, [high(turning)], P).p_r
            == sgta.evaluate(own, DEST, [high(straight)], P).p_r)
    every = P.with_options(sgta=replace(P.sgta, order="all"))
    assert (sgta.evaluate(own, DEST, [high(turning)], every).p_r
            != sgta.evaluate(own, DEST, [high(straight)], every).p_r)


@given(st.sampled_from([-1.0, -0.5, -0.25, 0.25, 0.5, 1.0]), st.floats(0.0, 1.0),
       st.floats(2.0, 10.0), st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
def test_predicted_approach_is_within_the_chord_bound(u_frac: float, turn_frac: float,
                                                      dist: float, bearing: float,
                                                      psi_j: float) -> None:
    """The chord prediction of the closest approach is within v omega dt^2 / 8 of exact.

    The exact one is the closest approach of the true arc-then-line path.
    """
    period, m, horizon = P.sgta.period, P.sgta.chords, 120.0
    dt = period / m
    u, turn = u_frac * V / R_MIN, turn_frac * period
    ox, oy = dist * math.cos(bearing), dist * math.sin(bearing)
    mine, end = sgta.predicted_path(0.0, 0.0, 0.0, V, u, turn, dt, m)
    theirs, _ = sgta.predicted_path(ox, oy, psi_j, V, 0.0, 0.0, dt, m)
    got = sgta.closest_approach(mine, theirs, dt, horizon - period).distance
    arc = segment_from_state(0.0, 0.0, 0.0, 0.0, V, u)
    p_end = arc.position(turn)
    line = Line(turn, p_end.x, p_end.y, end, V)
    other = Line(0.0, ox, oy, psi_j, V)
    exact = min(min_separation(arc, other, 0.0, turn).distance if turn > 0.0 else math.inf,
                min_separation(line, other, turn, horizon).distance)
    assert abs(got - exact) <= V * abs(u) * dt * dt / 8.0 + 1e-9


def test_new_parameters_are_validated() -> None:
    """Bad SGTA option values are refused with a message naming them (dotted)."""
    for bad in ({"sgta.chords": 0}, {"sgta.power": 0.0}, {"sgta.floor": -1.0},
                {"sgta.order": "random"}, {"sgta.right_margin": -0.1},
                {"sgta.horizon": 1.0}):
        with pytest.raises(ParameterError, match=re.escape(next(iter(bad)))):
            P.updated(bad).validate()


# ---------------------------------------------------------------------------------------
# closed loop: synchronous 0.5 s steps, each an exact arc
# ---------------------------------------------------------------------------------------

def fly(enc: Encounter, decide: Decide, params: Params, duration: float,
        honour_hold: bool) -> float:
    """Least separation (mi) of a two-aircraft encounter flown with ``decide``.

    Every STEP seconds each aircraft observes the other (within the sensor range, with
    the turn rate it flew last step as its announcement) and flies an exact arc for the
    step. With ``honour_hold`` a command is kept until its hold ends or the sensed set
    changes, as the event engine would; otherwise the law is asked every step.
    """
    states = [(f.x, f.y, f.psi) for f in enc.flights]
    dests = [Point(f.dest_x, f.dest_y) for f in enc.flights]
    cmds: list[Command | None] = [None, None]
    until = [0.0, 0.0]
    sensed = [False, False]
    flown = [0.0, 0.0]
    least = math.inf
    t = 0.0
    while t < duration:
        for i, (x, y, psi) in enumerate(states):
            j = 1 - i
            xj, yj, psij = states[j]
            near = math.hypot(xj - x, yj - y) < params.r_sen
            obs = [Observation(j, xj, yj, psij, V, flown[j])] if near else []
            if not honour_hold or cmds[i] is None or t >= until[i] or near != sensed[i]:
                cmds[i] = decide(Own(i, t, x, y, psi, V, R_MIN), dests[i], obs, params)
                until[i] = t + cmds[i].hold
                sensed[i] = near
        flown = [c.u for c in cmds if c is not None]
        segs = [segment_from_state(t, x, y, psi, V, u) for (x, y, psi), u in zip(states, flown,
                                                                               strict=True)]
        least = min(least, min_separation(segs[0], segs[1], t, t + STEP).distance)
        t += STEP
        states = [(*s.position(t), s.heading(t)) for s in segs]
    return least


ENCOUNTERS = {"head-on": head_on(half=12.0), "crossing 90": crossing(90.0, half=10.0)}


@pytest.mark.parametrize("name", sorted(ENCOUNTERS))
def test_without_avoidance_the_encounters_collide(name: str) -> None:
    """Flying navigation only, both canonical encounters come to (near) zero separation."""
    assert fly(ENCOUNTERS[name], none.decide, P, 200.0, False) < 0.1


@pytest.mark.parametrize("honour_hold", [False, True])
@pytest.mark.parametrize("name", sorted(ENCOUNTERS))
def test_closed_loop_keeps_the_pair_apart(name: str, honour_hold: bool) -> None:
    """Two aircraft flying SGTA pass each other above the 5 mi near-miss distance.

    Measured: head-on 5.96 / 6.00 mi, crossing 5.95 / 6.02 mi, asked every step / on
    hold expiry.
    """
    assert fly(ENCOUNTERS[name], sgta.decide, P, 200.0, honour_hold) > 5.0
