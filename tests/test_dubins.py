"""Tests of the free-terminal-heading Dubins path (Algorithm 1) and its epsilon handover."""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from ripna_events.geometry import Line, Point, Segment, dubins, segment_from_state, wrap_angle
from ripna_events.geometry.dubins import DubinsPlan, path_length, plan
from ripna_events.laws.base import Command, Own
from ripna_events.laws.navigation import navigate
from ripna_events.model.params import Params
from tests.common import R_MIN, V, canonical, sample_positions

EPS = 0.05  # rad, the default handover error (Params().epsilon)


# ---------------------------------------------------------------------------------------
# oracles
# ---------------------------------------------------------------------------------------

def _refine(g, lo: float, hi: float, glo: float) -> float:
    """Bisection of a sign change of g on [lo, hi] down to machine precision."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        gm = g(mid)
        if (gm > 0.0) == (glo > 0.0):
            lo, glo = mid, gm
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _scan_roots(g, n: int = 4000, jump: float | None = None) -> list[float]:
    """Sign changes of g on [0, 2 pi], scanned on n cells and refined by bisection.

    With ``jump`` set, a sign change across which |g| exceeds it is a wrap-around of an
    angle (a jump through pi), not a root.
    """
    th = np.linspace(0.0, 2.0 * math.pi, n + 1)
    vals = [g(float(t)) for t in th]
    roots = []
    for k in range(n):
        ga, gb = vals[k], vals[k + 1]
        if (ga > 0.0) == (gb > 0.0):
            continue
        if jump is not None and (abs(ga) > jump or abs(gb) > jump):
            continue
        roots.append(_refine(g, float(th[k]), float(th[k + 1]), ga))
    return roots


def brute_force_length(x: float, y: float, psi: float, r: float, dx: float, dy: float,
                       ) -> float:
    """Shortest CS or CC path to (dx, dy), by scanning the first-arc angle of both senses.

    For each first-arc sense and angle theta, a CS candidate exists where the heading
    points at D (then fly straight) and a CC candidate where D lies on the circle of the
    opposite sense through the current point (then turn along it to D). Straight-only is
    the CS candidate with theta = 0.
    """
    best = math.inf
    if abs(wrap_angle(math.atan2(dy - y, dx - x) - psi)) < 1e-12:
        return math.hypot(dx - x, dy - y)
    for sigma in (1, -1):
        cx, cy = x - sigma * r * math.sin(psi), y + sigma * r * math.cos(psi)
        ph0 = psi - sigma * math.pi / 2

        def point(theta: float, cx=cx, cy=cy, ph0=ph0, sigma=sigma) -> tuple[float, float]:
            ph = ph0 + sigma * theta
            return cx + r * math.cos(ph), cy + r * math.sin(ph)

        def err(theta: float, point=point, sigma=sigma) -> float:
            qx, qy = point(theta)
            return wrap_angle(math.atan2(dy - qy, dx - qx) - (psi + sigma * theta))

        for theta in _scan_roots(err, jump=1.0):
            qx, qy = point(theta)
            best = min(best, r * theta + math.hypot(dx - qx, dy - qy))

        def on_second(theta: float, point=point, cx=cx, cy=cy) -> float:
            qx, qy = point(theta)
            return math.hypot(dx - (2 * qx - cx), dy - (2 * qy - cy)) - r

        for theta in _scan_roots(on_second):
            qx, qy = point(theta)
            c2x, c2y = 2 * qx - cx, 2 * qy - cy
            start = math.atan2(qy - c2y, qx - c2x)
            end = math.atan2(dy - c2y, dx - c2x)
            alpha = math.fmod(-sigma * (end - start), 2 * math.pi) % (2 * math.pi)
            best = min(best, r * (theta + alpha))
    return best


def plan_segments(x: float, y: float, psi: float, v: float, r: float, p: DubinsPlan,
                  ) -> list[tuple[Segment, float, float]]:
    """The plan as flown: (segment, start time, end time) pieces, ending at D."""
    total = p.length / v
    if p.kind == "S":
        return [(Line(0.0, x, y, psi, v), 0.0, total)]
    first = segment_from_state(0.0, x, y, psi, v, p.sense * v / r)
    t1 = p.first_arc
    k = first.kinematics(t1)
    h1 = first.heading(t1)
    if p.kind == "CS":
        second: Segment = Line(t1, k.x, k.y, h1, v)
    else:
        second = segment_from_state(t1, k.x, k.y, h1, v, -p.sense * v / r)
    return [(first, 0.0, t1), (second, t1, total)]


def heading_error_along(x: float, y: float, psi: float, v: float, r: float, p: DubinsPlan,
                        dx: float, dy: float, ts: np.ndarray) -> np.ndarray:
    """|bearing to D - heading| (rad) along the flown plan at the times ts."""
    out = np.empty_like(ts)
    for seg, t_a, t_b in plan_segments(x, y, psi, v, r, p):
        sel = (ts >= t_a) & (ts <= t_b)
        px, py = sample_positions(seg, ts[sel])
        hd = np.array([seg.heading(float(t)) for t in ts[sel]])
        e = np.arctan2(dy - py, dx - px) - hd
        out[sel] = np.abs((e + math.pi) % (2 * math.pi) - math.pi)
    return out


# ---------------------------------------------------------------------------------------
# strategies
# ---------------------------------------------------------------------------------------

coords = st.floats(-8.0, 8.0)
headings = st.floats(-math.pi, math.pi)
radii = st.one_of(st.just(R_MIN), st.floats(0.5, 3.0))


@st.composite
def problems(draw, inside_share: bool = True) -> tuple[float, float, float, float, float, float]:
    """(x, y, psi, r, dx, dy): a start state and a destination, often inside C+ or C-."""
    x, y, psi, r = draw(coords), draw(coords), draw(headings), draw(radii)
    where = draw(st.sampled_from(["anywhere", "near", "inside"]))
    if where == "anywhere":
        dx, dy = draw(st.floats(-40.0, 40.0)), draw(st.floats(-40.0, 40.0))
    else:
        # polar about one of the two turning circles: inside (CC) or near its rim
        side = draw(st.sampled_from([1, -1]))
        cx, cy = x - side * r * math.sin(psi), y + side * r * math.cos(psi)
        rho = draw(st.floats(0.02, 0.98) if where == "inside" else st.floats(0.9, 2.5)) * r
        ang = draw(headings)
        dx, dy = cx + rho * math.cos(ang), cy + rho * math.sin(ang)
    if math.hypot(dx - x, dy - y) < 1e-3:
        dx += 0.5
    return x, y, psi, r, dx, dy


# ---------------------------------------------------------------------------------------
# laws
# ---------------------------------------------------------------------------------------

@settings(max_examples=150)
@given(problems())
@example((0.0, 0.0, 0.0, 1.0, -3.0, 0.1))  # D just left of dead astern
@example((0.0, 0.0, 0.0, 1.0, 0.5, 0.3))  # D deep inside C+: CC
@example((0.0, 0.0, math.pi / 2, 1.0, 10.0, 0.0))  # the docstring example
def test_dubins_length_matches_brute_force(prob):
    """The plan is as short as the best CS/CC path of either sense found by scanning."""
    x, y, psi, r, dx, dy = prob
    p = plan(x, y, psi, V, r, dx, dy, EPS)
    best = brute_force_length(x, y, psi, r, dx, dy)
    assert p.length <= best + 1e-6
    assert p.length == pytest.approx(best, abs=1e-6)


@settings(max_examples=150)
@given(problems(), st.floats(0.5, 2.0))
@example((0.0, 0.0, 0.0, 1.0, 0.5, 0.3), 1.0)
def test_dubins_path_ends_at_destination(prob, vscale):
    """Flying the first arc for first_arc seconds and then the second piece reaches D."""
    x, y, psi, r, dx, dy = prob
    v = V * vscale
    p = plan(x, y, psi, v, r, dx, dy, EPS)
    pieces = plan_segments(x, y, psi, v, r, p)
    seg, _, t_end = pieces[-1]
    end = seg.position(t_end)
    assert math.hypot(end.x - dx, end.y - dy) <= 1e-9 * max(1.0, p.length)
    if p.kind == "CS":  # the straight leg leaves the arc pointing at D
        first, _, t1 = pieces[0]
        q = first.position(t1)
        err = wrap_angle(math.atan2(dy - q.y, dx - q.x) - first.heading(t1))
        if math.hypot(dx - q.x, dy - q.y) > 1e-6:
            assert abs(err) <= 1e-7
    # the pieces are continuous in position and heading at the switch
    if len(pieces) == 2:
        (a, _, t1), (b, _, _) = pieces
        pa, pb = a.position(t1), b.position(t1)
        assert math.hypot(pa.x - pb.x, pa.y - pb.y) <= 1e-12 * max(1.0, p.length)
        assert abs(wrap_angle(a.heading(t1) - b.heading(t1))) <= 1e-12


@settings(max_examples=150)
@given(problems(), st.sampled_from([EPS, 0.01, 0.2]))
@example((0.0, 0.0, 0.0, 1.0, 0.5, 0.3), EPS)
@example((0.0, 0.0, 0.0, 1.0, 0.05 * math.cos(0.03), 0.05 * math.sin(0.03)), EPS)
def test_handover_time_has_heading_error_epsilon(prob, eps):
    """The handover is the first time the heading error along the plan falls to eps."""
    x, y, psi, r, dx, dy = prob
    p = plan(x, y, psi, V, r, dx, dy, eps)
    total = p.length / V
    ts = np.linspace(0.0, total, 20001)
    errs = heading_error_along(x, y, psi, V, r, p, dx, dy, ts)
    below = np.nonzero(errs <= eps)[0]
    if p.kind == "S" or errs[0] <= eps:
        assert p.handover == 0.0
        return
    assert below.size > 0  # on every CS and CC plan the error ends below eps
    t_first = ts[below[0]]
    step = ts[1] - ts[0]
    assert p.handover <= t_first + 1e-9
    assert p.handover >= t_first - step - 1e-9
    at = heading_error_along(x, y, psi, V, r, p, dx, dy, np.array([p.handover]))[0]
    assert at == pytest.approx(eps, abs=1e-7)


@settings(max_examples=200)
@given(problems())
def test_kind_follows_the_turning_circle_test(prob):
    """CC exactly when D is strictly inside C+ (the circle on D's side), else CS or S."""
    x, y, psi, r, dx, dy = prob
    p = plan(x, y, psi, V, r, dx, dy)
    err = wrap_angle(math.atan2(dy - y, dx - x) - psi)
    if abs(err) <= 1e-9:
        assert p.kind == "S"
        return
    s = 1 if err > 0 else -1
    cx, cy = x - s * r * math.sin(psi), y + s * r * math.cos(psi)
    rho = math.hypot(dx - cx, dy - cy)
    if rho < r * (1 - 1e-6):
        assert (p.kind, p.sense) == ("CC", -s)
    elif rho > r * (1 + 1e-6):
        assert (p.kind, p.sense) == ("CS", s)


@settings(max_examples=150)
@given(problems(), st.floats(-50.0, 50.0), st.floats(-50.0, 50.0), headings)
def test_plan_is_invariant_under_rigid_motion(prob, tx, ty, rot):
    """Rotating and translating the start and the destination together changes nothing."""
    x, y, psi, r, dx, dy = prob
    c, s = math.cos(rot), math.sin(rot)
    p0 = plan(x, y, psi, V, r, dx, dy, EPS)
    p1 = plan(c * x - s * y + tx, s * x + c * y + ty, psi + rot, V, r,
              c * dx - s * dy + tx, s * dx + c * dy + ty, EPS)
    assert (p1.kind, p1.sense) == (p0.kind, p0.sense)
    assert p1.length == pytest.approx(p0.length, rel=1e-9, abs=1e-9)
    assert p1.first_arc == pytest.approx(p0.first_arc, rel=1e-7, abs=1e-7)
    assert p1.handover == pytest.approx(p0.handover, rel=1e-7, abs=1e-7)


@settings(max_examples=150)
@given(problems())
def test_mirror_image_turns_the_other_way(prob):
    """Reflecting the problem in the x axis flips the sense and keeps lengths and times."""
    x, y, psi, r, dx, dy = prob
    err = wrap_angle(math.atan2(dy - y, dx - x) - psi)
    assume(abs(abs(err) - math.pi) > 1e-9)  # dead astern is a tie, broken to the left
    p0 = plan(x, y, psi, V, r, dx, dy, EPS)
    p1 = plan(x, -y, -psi, V, r, dx, -dy, EPS)
    assert (p1.kind, p1.sense) == (p0.kind, -p0.sense)
    assert p1.length == pytest.approx(p0.length, rel=1e-9, abs=1e-9)
    assert p1.first_arc == pytest.approx(p0.first_arc, rel=1e-7, abs=1e-7)
    assert p1.handover == pytest.approx(p0.handover, rel=1e-7, abs=1e-7)


@settings(max_examples=100)
@given(problems(), st.floats(0.2, 5.0))
def test_path_length_is_independent_of_speed(prob, vscale):
    """The length does not depend on v; the switch times scale as 1/v."""
    x, y, psi, r, dx, dy = prob
    p0 = plan(x, y, psi, V, r, dx, dy, EPS)
    p1 = plan(x, y, psi, V * vscale, r, dx, dy, EPS)
    assert p1.length == pytest.approx(p0.length, rel=1e-12)
    assert p1.first_arc * vscale == pytest.approx(p0.first_arc, rel=1e-9, abs=1e-12)
    assert path_length(x, y, psi, r, dx, dy) == pytest.approx(p0.length, rel=1e-12)


def test_heading_at_destination_is_straight():
    """Pointing at D gives the straight plan with the distance as its length."""
    p = plan(1.0, 2.0, math.atan2(4.0, 3.0), V, R_MIN, 4.0, 6.0, EPS)
    assert p == DubinsPlan("S", 0, 0.0, 0.0, 5.0)


def test_destination_behind_turns_toward_its_side():
    """D behind and slightly left: a left turn of a little more than half a circle."""
    p = plan(0.0, 0.0, 0.0, V, R_MIN, -20.0, 0.5)
    assert (p.kind, p.sense) == ("CS", 1)
    assert math.pi * R_MIN < p.length < 20.0 + math.pi * R_MIN + 2 * R_MIN


def test_canonical_flights_start_straight_at_their_destinations():
    """Every canonical flight starts heading at its destination, so its plan is straight."""
    for enc in canonical():
        for f in enc.flights:
            p = plan(f.x, f.y, f.psi, f.speed, f.r_min, f.dest_x, f.dest_y, EPS)
            assert p.kind == "S"
            assert p.length == pytest.approx(math.hypot(f.dest_x - f.x, f.dest_y - f.y))


def test_docstring_examples_run():
    """The module's doctests pass."""
    assert doctest.testmod(dubins, raise_on_error=False).failed == 0


@settings(max_examples=60, deadline=None)
@given(x=st.floats(-50.0, 50.0), y=st.floats(-50.0, 50.0), psi=st.floats(-math.pi, math.pi),
       dx=st.floats(-50.0, 50.0), dy=st.floats(-50.0, 50.0),
       epsilon=st.sampled_from([0.0, 0.05]))
def test_navigation_commands_carry_the_default_fields(x, y, psi, dx, dy, epsilon):
    """The navigation builds its Commands without their constructor; they equal the usual.

    Only u, hold and mode are the navigation's; commit, avoiding and threat keep the
    defaults of ``Command(u, hold, mode)``.
    """
    assume(math.hypot(dx - x, dy - y) > 1.0)
    c = navigate(Own(0, 0.0, x, y, psi, V, R_MIN), Point(dx, dy), Params(epsilon=epsilon))
    assert type(c) is Command
    assert tuple(c) == tuple(Command(c.u, c.hold, c.mode))
