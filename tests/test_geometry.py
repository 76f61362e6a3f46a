"""Tests of the exact trajectory segments (lines and arcs parametrised by absolute time)."""

from __future__ import annotations

import doctest
import functools
import math
from types import ModuleType

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ripna_events.geometry import (
    Arc,
    Line,
    Point,
    fixed_point,
    segment_from_state,
    wrap_angle,
)
from ripna_events.geometry import segments as segments_module
from ripna_events.geometry.relative import far_apart, motion
from tests.common import (
    MPH,
    OMEGA_MAX,
    R_MIN,
    V,
    canonical,
    circle,
    plain_module,
    segments,
    straight_segment,
)

H = 1e-3  # s, finite-difference step

times = st.floats(-200.0, 200.0)
coords = st.floats(-100.0, 100.0)
headings = st.floats(-4 * math.pi, 4 * math.pi)
speeds = st.floats(300.0, 700.0).map(lambda s: s * MPH)
turn_rates = st.one_of(
    st.just(0.0),
    st.floats(0.05, 1.0).map(lambda s: s * OMEGA_MAX),
    st.floats(-1.0, -0.05).map(lambda s: s * OMEGA_MAX),
)

# lines and arcs turning at up to 5 deg/s, anywhere in the times and coordinates above
any_segment = segments(("line", "arc", "arc"), span=200.0, extent=100.0, turns=4.0)


def _diff(f, t: float) -> tuple[float, float]:
    """Central difference of a vector-valued f at t."""
    a, b = f(t + H), f(t - H)
    return (a[0] - b[0]) / (2 * H), (a[1] - b[1]) / (2 * H)


@settings(max_examples=300)
@given(st.floats(-1e4, 1e4))
@example(math.pi)
@example(-math.pi)
@example(3 * math.pi / 2)
def test_wrap_angle_lands_in_the_half_open_circle(a):
    """wrap_angle returns a value in (-pi, pi] congruent to its argument mod 2 pi."""
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    k = (a - w) / (2 * math.pi)
    assert k == pytest.approx(round(k), abs=1e-9)


@settings(max_examples=200)
@given(any_segment, times)
def test_arc_position_stays_on_its_circle(seg, t):
    """An arc's position is always at distance r from its centre."""
    if isinstance(seg, Arc):
        p = seg.position(t)
        assert math.hypot(p.x - seg.cx, p.y - seg.cy) == pytest.approx(seg.r, rel=1e-12)


@settings(max_examples=200)
@given(any_segment, times)
def test_segments_move_at_their_speed(seg, t):
    """The finite-difference speed of the position equals v."""
    vx, vy = _diff(seg.position, t)
    assert math.hypot(vx, vy) == pytest.approx(seg.v, rel=1e-6)


@settings(max_examples=200)
@given(any_segment, times)
def test_heading_is_tangent_to_motion(seg, t):
    """The finite-difference direction of motion is the heading."""
    vx, vy = _diff(seg.position, t)
    assert wrap_angle(math.atan2(vy, vx) - seg.heading(t)) == pytest.approx(0.0, abs=1e-6)


@settings(max_examples=200)
@given(any_segment, times)
def test_pose_is_position_and_heading(seg, t):
    """pose(t), the engines' one-call state, equals position(t) and heading(t) exactly."""
    pos = seg.position(t)
    assert seg.pose(t) == (pos.x, pos.y, seg.heading(t))


@given(any_segment, times)
def test_velocity_is_the_derivative_of_position(seg, t):
    """velocity(t) matches the finite difference of position(t)."""
    vx, vy = _diff(seg.position, t)
    v = seg.velocity(t)
    assert (v.x, v.y) == pytest.approx((vx, vy), abs=1e-8)


@settings(max_examples=200)
@given(any_segment, times)
def test_turn_rate_is_the_heading_rate(seg, t):
    """The finite-difference heading rate is turn_rate, CCW positive."""
    dpsi = wrap_angle(seg.heading(t + H) - seg.heading(t - H)) / (2 * H)
    assert dpsi == pytest.approx(seg.turn_rate, abs=1e-9)


@settings(max_examples=200)
@given(any_segment, times)
def test_kinematics_are_successive_derivatives(seg, t):
    """kinematics() gives position and velocity as the methods do, then their derivatives."""
    k = seg.kinematics(t)
    p, v = seg.position(t), seg.velocity(t)
    assert (k.x, k.y) == pytest.approx((p.x, p.y), abs=1e-9)
    assert (k.vx, k.vy) == pytest.approx((v.x, v.y), abs=1e-12)
    kin = seg.kinematics
    ax, ay = _diff(lambda s: (kin(s).vx, kin(s).vy), t)
    jx, jy = _diff(lambda s: (kin(s).ax, kin(s).ay), t)
    assert (k.ax, k.ay) == pytest.approx((ax, ay), abs=1e-9)
    assert (k.jx, k.jy) == pytest.approx((jx, jy), abs=1e-10)


@settings(max_examples=200)
@given(any_segment, times)
def test_derivative_bounds_are_the_magnitudes(seg, t):
    """The accel and jerk are the magnitudes of the kinematic acceleration and jerk."""
    k = seg.kinematics(t)
    assert math.hypot(k.ax, k.ay) == pytest.approx(seg.accel, rel=1e-12, abs=1e-300)
    assert math.hypot(k.jx, k.jy) == pytest.approx(seg.jerk, rel=1e-12, abs=1e-300)
    if isinstance(seg, Arc):
        assert seg.accel == pytest.approx(seg.v * abs(seg.turn_rate), rel=1e-12)


@settings(max_examples=300)
@given(times, coords, coords, headings, speeds, turn_rates)
def test_segment_from_state_starts_at_the_state(t, x, y, psi, v, u):
    """The segment built from a state passes through it with its heading and turn rate."""
    seg = segment_from_state(t, x, y, psi, v, u)
    p = seg.position(t)
    assert (p.x, p.y) == pytest.approx((x, y), abs=1e-12 * (1 + abs(x) + abs(y)) + 1e-9)
    assert wrap_angle(seg.heading(t) - psi) == pytest.approx(0.0, abs=1e-12)
    assert seg.turn_rate == pytest.approx(u, rel=1e-12)
    assert isinstance(seg, Line) == (u == 0.0)
    if isinstance(seg, Arc):
        assert seg.r == pytest.approx(v / abs(u), rel=1e-12)
        assert seg.sense == (1 if u > 0 else -1)


def test_left_turn_is_counter_clockwise():
    """A positive turn rate from heading +x curves toward +y (a left turn)."""
    seg = segment_from_state(0.0, 0.0, 0.0, 0.0, V, OMEGA_MAX)
    assert isinstance(seg, Arc)
    assert (seg.cx, seg.cy) == pytest.approx((0.0, R_MIN))
    quarter = seg.position(0.5 * math.pi / OMEGA_MAX)
    assert (quarter.x, quarter.y) == pytest.approx((R_MIN, R_MIN))
    assert seg.heading(0.5 * math.pi / OMEGA_MAX) == pytest.approx(math.pi / 2)


def test_full_turn_returns_to_the_start():
    """A 5 deg/s turn closes its circle after 72 s."""
    seg = segment_from_state(10.0, 3.0, -4.0, 1.0, V, -OMEGA_MAX)
    p = seg.position(10.0 + 72.0)
    assert (p.x, p.y) == pytest.approx((3.0, -4.0), abs=1e-12)
    assert seg.heading(82.0) == pytest.approx(1.0, abs=1e-12)


def test_fixed_point_does_not_move():
    """A fixed point has zero velocity and the same position at every time."""
    fp = fixed_point(3.0, 4.0)
    for t in (-100.0, 0.0, 1e6):
        assert fp.position(t) == Point(3.0, 4.0)
        assert fp.velocity(t) == (0.0, 0.0)
    assert segment_from_state(0.0, 3.0, 4.0, 1.0, 0.0, 0.1) == Line(0.0, 3.0, 4.0, 1.0, 0.0)


def test_canonical_flights_reach_their_destinations_straight():
    """Each canonical flight's straight line passes its destination at distance / speed."""
    for enc in canonical():
        for f in enc.flights:
            seg = straight_segment(f)
            dist = math.hypot(f.dest_x - f.x, f.dest_y - f.y)
            p = seg.position(dist / f.speed)
            assert (p.x, p.y) == pytest.approx((f.dest_x, f.dest_y), abs=1e-9)


def test_circle_encounter_meets_at_the_centre():
    """All aircraft of the circle encounter are at the centre at the designed time."""
    enc = circle(12, 40.0)
    for f in enc.flights:
        p = straight_segment(f).position(enc.closest)
        assert math.hypot(p.x, p.y) == pytest.approx(0.0, abs=1e-9)


def test_docstring_examples_run():
    """The module's doctests pass."""
    assert doctest.testmod(segments_module, raise_on_error=False).failed == 0


@given(any_segment)
def test_a_track_holds_its_segments_fields(seg):
    """A Track holds the segment's fields as C doubles.

    x, y, angle are x0, y0, psi of a line and cx, cy, phase0 of an arc; r and sense are
    0 on a line.
    """
    track = segments_module.Track(seg)
    held = (track.arc, track.t0, track.x, track.y, track.angle, track.r, track.sense, track.v)
    if isinstance(seg, Arc):
        assert held == (True, seg.t0, seg.cx, seg.cy, seg.phase0, seg.r, float(seg.sense),
                        seg.v)
    else:
        assert held == (False, seg.t0, seg.x0, seg.y0, seg.psi, 0.0, 0.0, seg.v)


@given(any_segment, times)
def test_a_track_poses_and_turns_bit_for_bit_as_its_segment(seg, t):
    """From those fields a Track gives the segment's own pose and turn rate, bit for bit.

    The engine reads poses from tracks. Compiled, pose() is a C method, so this checks
    the plain module; test_core checks that compiled and plain runs agree.
    """
    plain = _plain_segments()
    seg = (plain.Arc if isinstance(seg, Arc) else plain.Line)(*seg)  # its own classes
    track = plain.Track(seg)
    assert track.pose(t) == seg.pose(t)
    assert track.turn_rate() == seg.turn_rate


@functools.cache
def _plain_segments() -> ModuleType:
    return plain_module("ripna_events.geometry.segments")


def test_a_track_of_anything_but_a_segment_is_a_type_error():
    """Track() takes a Line or an Arc; anything else is named in a TypeError."""
    with pytest.raises(TypeError, match="not a segment"):
        segments_module.Track((0.0, 1.0, 2.0, 0.5, 0.1))


@settings(max_examples=400)
@given(any_segment, any_segment, times, st.floats(0.0, 300.0))
def test_far_apart_pairs_are_farther_apart_than_the_radius(sa, sb, t, radius):
    """far_apart(a, b, t, R) only when the segments' own positions at t are more than R apart."""
    if far_apart(motion(sa), motion(sb), t, radius):
        pa, pb = sa.position(t), sb.position(t)
        assert math.hypot(pb.x - pa.x, pb.y - pa.y) > radius


def test_far_apart_tells_a_far_pair_and_no_near_one():
    """Two lines 100 mi apart are far apart for 99.99 mi, not for 100; two arcs by their centres."""
    a, b = Line(0.0, 0.0, 0.0, 0.0, V), Line(0.0, 0.0, 100.0, 0.0, V)
    assert far_apart(motion(a), motion(b), 5.0, 99.99)
    assert not far_apart(motion(a), motion(b), 5.0, 100.0)
    ca = segment_from_state(0.0, 0.0, 0.0, 0.0, V, OMEGA_MAX)
    cb = segment_from_state(0.0, 50.0, 0.0, 0.0, V, OMEGA_MAX)
    assert far_apart(motion(ca), motion(cb), 7.0, 40.0)  # 50 mi less two radii
    assert not far_apart(motion(ca), motion(cb), 7.0, 50.0 - R_MIN)

