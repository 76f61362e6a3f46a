"""RIPNA (laws/ripna.py): the conflict set, the threat, the turn radius and its direction.

The encounters are built from their answer: a neighbour placed so that straight flight
brings it to a chosen miss distance (ZEM) at a chosen time to go, so that eq. 5 and the
threat order are checked against numbers the law never computed. Default parameters
throughout (R_des 6 mi, lambda 0.5, tau 0.5 s, rule "paper"). Units: mi, s, rad.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ripna_events.geometry.segments import Point
from ripna_events.laws import none, ripna
from ripna_events.laws.base import Observation, Own
from ripna_events.model.params import Params

from .common import OMEGA_MAX, R_MIN, V

P = Params().updated({"ripna.tie_band": 0.0})  # the SPEC's exact ties (the band: below)
LAM = 0.5  # RIPNA's default lambda (eq. 5), as docs/validation.md lists the defaults
R_DES = P.r_des  # mi
DEST = Point(200.0, 30.0)


class Built(NamedTuple):
    """An encounter built from its answer: the two states, the ZEM (mi), t_go (s)."""

    own: Own
    other: Observation
    zem: float
    t_go: float


def build(x: float, y: float, psi: float, turn: float, speed_ratio: float, zem: float,
          t_go: float, side: int, ident: int = 1) -> Built:
    """Return own aircraft at (x, y) heading psi at V, and a neighbour.

    The neighbour heads psi + turn at speed_ratio V, and straight flight brings it to
    ``zem`` mi of own ``t_go`` s from now.
    """
    v_j = speed_ratio * V
    psi_j = psi + turn
    wx = v_j * math.cos(psi_j) - V * math.cos(psi)
    wy = v_j * math.sin(psi_j) - V * math.sin(psi)
    w = math.hypot(wx, wy)
    nx, ny = -wy / w * side, wx / w * side  # unit normal to w
    rx, ry = -wx * t_go + zem * nx, -wy * t_go + zem * ny
    own = Own(0, 0.0, x, y, psi, V, R_MIN)
    return Built(own, Observation(ident, x + rx, y + ry, psi_j, v_j, 0.0), zem, t_go)


@st.composite
def conflicts(draw: st.DrawFn, zem_max: float = 0.95 * R_DES) -> Built:
    """A neighbour in conflict: ZEM up to ``zem_max`` mi, t_go 2-60 s, |w| >= 0.1 V."""
    turn = draw(st.floats(0.3, 2.0 * math.pi - 0.3))
    ratio = draw(st.floats(0.6, 1.4))
    assume(math.hypot(ratio * math.cos(turn) - 1.0, ratio * math.sin(turn)) >= 0.1)
    return build(draw(st.floats(-50.0, 50.0)), draw(st.floats(-50.0, 50.0)),
                 draw(st.floats(-math.pi, math.pi)), turn, ratio,
                 draw(st.floats(0.0, zem_max)), draw(st.floats(2.0, 60.0)),
                 draw(st.sampled_from([1, -1])))


def _cross(ax: float, ay: float, bx: float, by: float) -> float:
    return ax * by - ay * bx


# ---------------------------------------------------------------------------------------
# eq. 5 and the command
# ---------------------------------------------------------------------------------------

@settings(max_examples=300)
@given(conflicts())
def test_turn_radius_grows_exponentially_with_the_zem(enc):
    """In conflict, |u| = V / R with R = R_min exp(lambda ZEM / R_des), held for tau."""
    cmd = ripna.decide(enc.own, DEST, [enc.other], P)
    radius = R_MIN * math.exp(LAM * enc.zem / R_DES)
    assert abs(cmd.u) == pytest.approx(V / radius, rel=1e-9)
    assert abs(cmd.u) <= OMEGA_MAX * (1.0 + 1e-12)
    assert (cmd.mode, cmd.avoiding, cmd.threat, cmd.hold) == ("avoid", True, 1, P.tau)
    assert not cmd.commit


@settings(max_examples=300)
@given(conflicts())
def test_the_turn_raises_the_line_of_sight_rate_of_a_threat_ahead(enc):
    """For a threat ahead of the beam the turn makes |r x w|, so |theta_dot|, grow."""
    own, o = enc.own, enc.other
    rx, ry = o.x - own.x, o.y - own.y
    assume(rx * math.cos(own.psi) + ry * math.sin(own.psi) > 0.0)
    assume(enc.zem > 1e-3)
    cmd = ripna.decide(own, DEST, [o], P)
    vjx, vjy = o.v * math.cos(o.psi), o.v * math.sin(o.psi)

    def los(psi: float) -> float:
        return abs(_cross(rx, ry, vjx - V * math.cos(psi), vjy - V * math.sin(psi)))

    step = math.copysign(1e-6, cmd.u)  # a small piece of the commanded turn
    assert los(own.psi + step) > los(own.psi)


def test_an_exact_head_on_threat_gets_the_tightest_right_turn():
    """Head-on at ZEM 0 the LOS rate is 0 (to rounding): a right turn at omega_max."""
    own = Own(0, 0.0, 0.0, 0.0, 0.0, V, R_MIN)
    other = Observation(1, 9.0, 0.0, math.pi, V, 0.0)
    cmd = ripna.decide(own, DEST, [other], P)
    assert cmd.u < 0.0
    assert cmd.u == pytest.approx(-OMEGA_MAX, rel=1e-12)


@settings(max_examples=200)
@given(conflicts(), st.floats(-math.pi, math.pi), st.floats(-30.0, 30.0),
       st.floats(-30.0, 30.0))
def test_rotating_and_moving_the_encounter_changes_no_command(enc, angle, dx, dy):
    """The command is the same in any frame: rotate and shift both aircraft and D."""
    assume(enc.zem > 1e-3)
    c, s = math.cos(angle), math.sin(angle)

    def move(x: float, y: float) -> tuple[float, float]:
        return c * x - s * y + dx, s * x + c * y + dy

    own, o = enc.own, enc.other
    own2 = own._replace(psi=own.psi + angle, **dict(zip("xy", move(own.x, own.y),
                                                          strict=True)))
    o2 = o._replace(psi=o.psi + angle, **dict(zip("xy", move(o.x, o.y), strict=True)))
    a = ripna.decide(own, DEST, [o], P)
    b = ripna.decide(own2, Point(*move(DEST.x, DEST.y)), [o2], P)
    assert b.u == pytest.approx(a.u, rel=1e-7)
    assert (b.mode, b.threat) == (a.mode, a.threat)


@settings(max_examples=200)
@given(conflicts())
def test_the_mirror_image_encounter_turns_the_other_way(enc):
    """Reflecting the encounter in the x axis reflects the command: u becomes -u."""
    assume(enc.zem > 1e-3)
    own, o = enc.own, enc.other
    mirror_own = own._replace(y=-own.y, psi=-own.psi)
    mirror_o = o._replace(y=-o.y, psi=-o.psi)
    a = ripna.decide(own, DEST, [o], P)
    b = ripna.decide(mirror_own, Point(DEST.x, -DEST.y), [mirror_o], P)
    assert b.u == pytest.approx(-a.u, rel=1e-9)


# ---------------------------------------------------------------------------------------
# the conflict set and the threat
# ---------------------------------------------------------------------------------------

@settings(max_examples=200)
@given(conflicts(), st.floats(1.05, 3.0), st.booleans())
def test_without_a_conflict_ripna_navigates(enc, factor, diverging):
    """A neighbour that is no conflict leaves the command exactly the none law's.

    Such a neighbour passes beyond R_des, or its closest approach is past.
    """
    own, o = enc.own, enc.other
    turn, ratio = o.psi - own.psi, o.v / V
    if diverging:  # the closest approach was t_go ago
        o = build(own.x, own.y, own.psi, turn, ratio, enc.zem, -enc.t_go, 1).other
    else:  # it passes beyond R_des
        o = build(own.x, own.y, own.psi, turn, ratio, factor * R_DES, enc.t_go, 1).other
    assert ripna.conflict(own, o, P) is None
    assert ripna.decide(own, DEST, [o], P) == none.decide(own, DEST, [o], P)
    assert ripna.decide(own, DEST, [], P) == none.decide(own, DEST, [], P)


@settings(max_examples=200)
@given(conflicts(), conflicts(), st.booleans())
def test_the_threat_is_the_conflict_with_least_time_to_go(first, second, swap):
    """Of two conflicts the one that comes first is avoided, as if it were alone."""
    assume(abs(first.t_go - second.t_go) > 1e-6)
    own = first.own
    b = build(own.x, own.y, own.psi, second.other.psi - second.own.psi,
              second.other.v / V, second.zem, second.t_go, 1, ident=2)
    pair = [first.other, b.other]
    if swap:
        pair.reverse()
    found = ripna.threat(own, pair, P)
    assert found is not None
    soonest = first.other if first.t_go < second.t_go else b.other
    assert found[0] == soonest
    assert found[1].t_go == pytest.approx(min(first.t_go, second.t_go), rel=1e-9)
    assert ripna.decide(own, DEST, pair, P) == ripna.decide(own, DEST, [soonest], P)


def test_equal_times_to_go_go_to_the_lowest_id():
    """Two mirror-image conflicts, equal t_go to the last bit: the lower id is the threat."""
    left = build(0.0, 0.0, 0.0, 2.0, 1.0, 1.0, 20.0, 1, ident=7).other
    right = left._replace(ident=3, y=-left.y, psi=-left.psi)
    own = Own(0, 0.0, 0.0, 0.0, 0.0, V, R_MIN)
    found = ripna.threat(own, [left, right], P)
    assert found is not None
    assert found[0].ident == 3
    assert ripna.threat(own, [right, left], P) == found
    assert ripna.decide(own, DEST, [left, right], P).threat == 3


@settings(max_examples=200)
@given(conflicts(), conflicts())
def test_preemption_follows_the_threat_order(first, second):
    """A new conflict preempts the current threat iff it would be chosen over it."""
    own = first.own
    new = build(own.x, own.y, own.psi, second.other.psi - second.own.psi,
                second.other.v / V, second.zem, second.t_go, 1, ident=2).other
    current = first.other
    found = ripna.threat(own, [current, new], P)
    assert found is not None
    assert ripna.preempts(own, new, current, P) == (found[0] == new)
    gone = build(own.x, own.y, own.psi, 1.0, 1.0, 2.0 * R_DES, 10.0, 1, ident=1).other
    assert ripna.preempts(own, new, gone, P)  # the current threat left the conflict set


# ---------------------------------------------------------------------------------------
# the tie rules as bands (ripna.tie_band)
# ---------------------------------------------------------------------------------------

BAND = P.updated({"ripna.tie_band": 1e-9})


@settings(max_examples=200)
@given(st.floats(-math.pi, math.pi), st.floats(2.0, 9.0), st.sampled_from(ripna.RULES))
def test_a_head_on_threat_on_any_line_gets_a_right_turn_with_a_tie_band(angle, gap, rule):
    """Head-on on a line at any angle: round-off decides the turn at band 0, never with a band.

    At band 0 the turn follows the sign of the computed LOS rate (right when it is >= 0);
    with a band the LOS rate of round-off counts as 0: always a right turn.
    """
    c, s = math.cos(angle), math.sin(angle)
    own = Own(0, 0.0, 0.0, 0.0, angle, V, R_MIN)
    other = Observation(1, gap * c, gap * s, angle + math.pi, V, 0.0)
    exact, banded = P.updated({"ripna.rule": rule}), BAND.updated({"ripna.rule": rule})
    found = ripna.threat(own, [other], exact)
    assert found is not None
    legacy = ripna.decide(own, DEST, [other], exact)
    assert (legacy.u < 0.0) == (found[1].los_rate >= 0.0)
    assert ripna.decide(own, DEST, [other], banded).u < 0.0


@settings(max_examples=200)
@given(conflicts(zem_max=0.9 * R_DES))
def test_a_tie_band_changes_no_command_away_from_the_ties(enc):
    """A conflict whose LOS rate and beam offset are far outside the band: the same command."""
    rx, ry = enc.other.x - enc.own.x, enc.other.y - enc.own.y
    wx = enc.other.v * math.cos(enc.other.psi) - V * math.cos(enc.own.psi)
    wy = enc.other.v * math.sin(enc.other.psi) - V * math.sin(enc.own.psi)
    r, w = math.hypot(rx, ry), math.hypot(wx, wy)
    assume(abs(_cross(rx, ry, wx, wy)) > 1e-6 * r * w)
    assume(abs(rx * math.cos(enc.own.psi) + ry * math.sin(enc.own.psi)) > 1e-6 * r)
    for rule in ripna.RULES:
        exact, banded = P.updated({"ripna.rule": rule}), BAND.updated({"ripna.rule": rule})
        assert (ripna.decide(enc.own, DEST, [enc.other], banded)
                == ripna.decide(enc.own, DEST, [enc.other], exact))


def test_times_to_go_within_the_band_go_to_the_rightmost_conflict():
    """Mirror-image conflicts, t_go equal to rounding: the one on the right, whatever its id.

    At band 0 the lower id is the threat (the SPEC); with a band the choice is by
    bearing, so that rotated images of an encounter choose rotated images.
    """
    right = build(0.0, 0.0, 0.0, 2.0, 1.0, 1.0, 20.0, 1, ident=7).other
    assert right.y < 0.0  # below the heading (east): on the right
    own = Own(0, 0.0, 0.0, 0.0, 0.0, V, R_MIN)
    for scale in (1.0 - 1e-14, 1.0, 1.0 + 1e-14):  # left's t_go a little below, equal, above
        left = right._replace(ident=3, y=-right.y * scale, psi=-right.psi)
        exact = ripna.threat(own, [left, right], P)
        banded = ripna.threat(own, [right, left], BAND)
        assert exact is not None
        assert banded is not None
        times = {o.ident: ripna.threat(own, [o], P)[1].t_go for o in (left, right)}
        assert exact[0].ident == min(times, key=lambda i: (times[i], i))  # the SPEC's order
        assert banded[0].ident == 7
    assert ripna.threat(own, [left, right], BAND) == banded
    assert ripna.preempts(own, right, left, BAND)  # a newcomer in the band asks again
    far = build(0.0, 0.0, 0.0, 2.0, 1.0, 1.0, 30.0, -1, ident=1).other
    assert not ripna.preempts(own, far, left, BAND)  # later by far more than the band
