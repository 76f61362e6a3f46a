"""Tests of the straight-line collision prediction: t_go, ZEM and LOS rate (eqs. 2-4)."""

from __future__ import annotations

import doctest
import math

import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from ripna_events.geometry import Line, in_conflict, min_separation, predict, zem
from tests.common import (
    MPH,
    R_DES,
    behind_the_beam,
    crossing_90,
    head_on,
    head_on_offset,
    overtaking,
    shallow_crossing,
    straight_segments,
)

coords = st.floats(-30.0, 30.0)
headings = st.floats(-math.pi, math.pi)
speeds = st.floats(300.0, 700.0).map(lambda s: s * MPH)


@st.composite
def line_pairs(draw):
    """Two straight flights near the origin with different velocities."""
    a = Line(0.0, draw(coords), draw(coords), draw(headings), draw(speeds))
    b = Line(0.0, draw(coords), draw(coords), draw(headings), draw(speeds))
    return a, b


def _relative(a: Line, b: Line, t: float) -> tuple[float, float, float, float]:
    pa, pb, va, vb = a.position(t), b.position(t), a.velocity(t), b.velocity(t)
    return pb.x - pa.x, pb.y - pa.y, vb.x - va.x, vb.y - va.y


@settings(max_examples=300)
@given(line_pairs(), st.floats(-100.0, 100.0))
def test_zem_is_invariant_along_straight_motion(pair, dt):
    """While both fly straight the ZEM is constant and t_go counts down in real time."""
    a, b = pair
    _, _, wx, wy = _relative(a, b, 0.0)
    assume(math.hypot(wx, wy) > 1e-3)
    p0 = predict(*_relative(a, b, 0.0))
    p1 = predict(*_relative(a, b, dt))
    assert p1.zem == pytest.approx(p0.zem, rel=1e-9, abs=1e-9)
    assert p1.t_go == pytest.approx(p0.t_go - dt, rel=1e-9, abs=1e-6)


@settings(max_examples=300)
@given(line_pairs())
def test_zem_is_the_closest_approach_at_t_go(pair):
    """ZEM = |r + w t_go| and equals the straight-line closest approach when t_go > 0."""
    a, b = pair
    rx, ry, wx, wy = _relative(a, b, 0.0)
    assume(math.hypot(wx, wy) > 1e-3)
    p = predict(rx, ry, wx, wy)
    assert p.zem == pytest.approx(math.hypot(rx + wx * p.t_go, ry + wy * p.t_go),
                                  rel=1e-9, abs=1e-9)
    # t_go is where d|r|^2/dt = 2 (r + w t) . w vanishes
    assert (rx + wx * p.t_go) * wx + (ry + wy * p.t_go) * wy == pytest.approx(0.0, abs=1e-12)
    if p.t_go > 0.0:
        app = min_separation(a, b, 0.0, p.t_go + 1e4)
        assert app.t == pytest.approx(p.t_go, rel=1e-9, abs=1e-9)
        assert app.distance == pytest.approx(p.zem, rel=1e-9, abs=1e-9)


@settings(max_examples=300)
@given(line_pairs(), st.floats(-50.0, 50.0))
def test_los_rate_is_the_rate_of_the_bearing(pair, t):
    """The LOS rate is the time derivative of the bearing of r, counter-clockwise positive."""
    a, b = pair
    rx, ry, wx, wy = _relative(a, b, t)
    assume(math.hypot(rx, ry) > 0.5)
    h = 1e-4
    r1, r0 = _relative(a, b, t + h), _relative(a, b, t - h)
    dth = math.atan2(r1[1], r1[0]) - math.atan2(r0[1], r0[0])
    dth = math.remainder(dth, 2 * math.pi)
    assert predict(rx, ry, wx, wy).los_rate == pytest.approx(dth / (2 * h), rel=1e-5,
                                                             abs=1e-9)


@settings(max_examples=200)
@given(coords, coords, st.floats(-0.3, 0.3), st.floats(-0.3, 0.3), headings,
       st.floats(-50.0, 50.0), st.floats(-50.0, 50.0))
def test_prediction_is_invariant_under_rigid_motion(rx, ry, wx, wy, rot, tx, ty):
    """Rotating r and w together keeps t_go, ZEM and the LOS rate (translation is in r)."""
    assume(math.hypot(wx, wy) > 1e-3 and math.hypot(rx, ry) > 1e-3)
    c, s = math.cos(rot), math.sin(rot)
    p0 = predict(rx, ry, wx, wy)
    p1 = predict(c * rx - s * ry, s * rx + c * ry, c * wx - s * wy, s * wx + c * wy)
    assert p1.t_go == pytest.approx(p0.t_go, rel=1e-9, abs=1e-9)
    assert p1.zem == pytest.approx(p0.zem, rel=1e-9, abs=1e-9)
    assert p1.los_rate == pytest.approx(p0.los_rate, rel=1e-9, abs=1e-12)


@given(coords, coords)
@example(0.0, 0.0)
def test_zem_degenerate_cases(rx, ry):
    """A w of 0 gives t_go = 0, ZEM = |r|, LOS rate 0 and no conflict; r = 0 gives LOS rate 0."""
    p = predict(rx, ry, 0.0, 0.0)
    assert (p.t_go, p.los_rate) == (0.0, 0.0)
    assert p.zem == pytest.approx(math.hypot(rx, ry), rel=1e-15)
    assert not in_conflict(rx, ry, 0.0, 0.0, R_DES)
    q = predict(0.0, 0.0, rx, ry)  # coincident aircraft, any relative velocity
    assert q.los_rate == 0.0
    assert q.zem == 0.0
    assert q.t_go == 0.0


def test_canonical_predictions():
    """t_go and ZEM of the canonical encounters at t = 0 are their designed values."""
    for enc, zem_want in ((head_on(), 0.0), (head_on_offset(2.0), 2.0), (crossing_90(), 0.0),
                          (shallow_crossing(), 0.0), (overtaking(lateral=2.0), 2.0)):
        a, b = straight_segments(enc)
        p = predict(*_relative(a, b, 0.0))
        assert p.t_go == pytest.approx(enc.closest, rel=1e-9)
        assert p.zem == pytest.approx(zem_want, abs=1e-9)


def test_head_on_offset_threat_passes_to_the_left():
    """B offset to A's left and approaching head-on: the LOS turns counter-clockwise."""
    a, b = straight_segments(head_on_offset(2.0))
    assert predict(*_relative(a, b, 0.0)).los_rate > 0.0


def test_behind_the_beam_threat_is_a_conflict_behind_the_beam():
    """The behind-the-beam encounter is a conflict with r . d_A < 0 (the rules disagree)."""
    a, b = straight_segments(behind_the_beam())
    rx, ry, wx, wy = _relative(a, b, 0.0)
    p = predict(rx, ry, wx, wy)
    assert p.t_go > 0.0
    assert p.zem < R_DES
    assert in_conflict(rx, ry, wx, wy, R_DES)
    assert rx * math.cos(a.psi) + ry * math.sin(a.psi) < 0.0
    # paper rule: u = -sign(LOS rate); gradient rule multiplies by sign(r . d_A) = -1
    assert p.los_rate != 0.0


def test_docstring_examples_run():
    """The module's doctests pass."""
    assert doctest.testmod(zem, raise_on_error=False).failed == 0
