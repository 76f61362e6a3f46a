"""Tests of separation crossings, closest approach and conflict entry between segments.

The oracle throughout is dense time-synchronous sampling of the separation |p_b - p_a|,
computed from the segments' closed forms with numpy.
"""

from __future__ import annotations

import doctest
import itertools
import math

import numpy as np
import pytest
import shapely
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from ripna_events import geometry
from ripna_events.geometry import (
    ENTRY,
    EXIT,
    TOUCH,
    W_FLOOR,
    ZEM_MARGIN,
    Arc,
    Crossing,
    Line,
    Relative,
    Segment,
    approach,
    conflict,
    crossings,
    first_conflict,
    fixed_point,
    in_conflict,
    isolate_roots,
    min_separation,
    predict,
    relative,
    roots,
    segment_from_state,
)
from tests.common import (
    MPH,
    NEAR_MISS,
    OMEGA_MAX,
    R_DES,
    R_SEN,
    V,
    crossing_90,
    head_on,
    head_on_offset,
    overtaking,
    sample_positions,
    sample_separation,
    segments,
    shallow_crossing,
    straight_segments,
)

RADII = (NEAR_MISS, R_SEN)
GENUINE = 1e-8  # mi: |separation - radius| at a reported ENTRY/EXIT
SLACK = 1e-7  # s: how far outside its sample cell a crossing may be reported


# ---------------------------------------------------------------------------------------
# strategies: pairs of the segments the simulator flies (tests.common.segments), near the
# origin and with t0 anywhere around the test interval
# ---------------------------------------------------------------------------------------

@st.composite
def encounters(draw, kinds=("line", "arc", "arc", "wide", "point")):
    """(a, b, radius, t_lo, t_hi) with at least one moving segment."""
    a = draw(segments(kinds))
    b = draw(segments(tuple(k for k in kinds if k != "point")))
    radius = draw(st.sampled_from(RADII))
    t_lo = draw(st.floats(-10.0, 10.0))
    span = draw(st.floats(0.01, 60.0))
    return a, b, radius, t_lo, t_lo + span


def _random_encounter(rng: np.random.Generator):
    """The numpy-seeded counterpart of :func:`encounters` for the slow run."""
    def seg() -> Segment:
        kind = rng.choice(["line", "arc", "arc", "wide"])
        t0, x, y = rng.uniform(-30, 30), rng.uniform(-15, 15), rng.uniform(-15, 15)
        psi, v = rng.uniform(-math.pi, math.pi), rng.uniform(300, 700) * MPH
        sign = rng.choice([1.0, -1.0])
        u = {"line": 0.0, "arc": sign * rng.uniform(0.05, 1.0) * OMEGA_MAX,
             "wide": sign * rng.uniform(1e-6, 1e-3)}[str(kind)]
        return segment_from_state(float(t0), float(x), float(y), float(psi), float(v), u)

    t_lo = float(rng.uniform(-10, 10))
    return seg(), seg(), float(rng.choice(RADII)), t_lo, t_lo + float(rng.uniform(0.01, 60.0))


# ---------------------------------------------------------------------------------------
# the checks every random encounter must pass
# ---------------------------------------------------------------------------------------

def _rounding(sa: Segment, sb: Segment) -> float:
    """A bound (mi) on the rounding error of a computed separation.

    An arc's position is its centre plus r (cos, sin), so it carries an absolute error
    of a few ulps of |centre| + r: about 1e-11 mi for the 1e5-mile arcs of a gentle tail.
    """
    def scale(s: Segment) -> float:
        if isinstance(s, Arc):
            return abs(s.cx) + abs(s.cy) + s.r
        return abs(s.x0) + abs(s.y0) + 100.0 * s.v
    return 1e-15 * (scale(sa) + scale(sb)) + 1e-12


def _distance(sa: Segment, sb: Segment, t: float) -> float:
    return float(sample_separation(sa, sb, np.array([t]))[0])


def check_kinds_alternate(sa, sb, radius, lo, hi, cs: list[Crossing]) -> None:
    """Non-touch crossings alternate ENTRY/EXIT, starting and ending on the sampled side."""
    assert all(lo <= c.t <= hi for c in cs)
    assert [c.t for c in cs] == sorted(c.t for c in cs)
    kinds = [c.kind for c in cs if c.kind != TOUCH]
    assert all(k1 != k2 for k1, k2 in itertools.pairwise(kinds)), cs
    d_lo = _distance(sa, sb, lo)
    if abs(d_lo - radius) > _rounding(sa, sb) and kinds:  # the side at lo is not noise
        assert kinds[0] == (EXIT if d_lo <= radius else ENTRY), cs
    d_hi = _distance(sa, sb, hi)
    if abs(d_hi - radius) > GENUINE and abs(d_lo - radius) > GENUINE:
        inside_lo, inside_hi = d_lo <= radius, d_hi <= radius
        assert len(kinds) % 2 == (inside_lo != inside_hi), cs


def check_genuine(sa, sb, radius, cs: list[Crossing]) -> None:
    """Every reported ENTRY/EXIT lies on the threshold; every TOUCH next to it."""
    for c in cs:
        gap = abs(_distance(sa, sb, c.t) - radius)
        assert gap <= (GENUINE if c.kind != TOUCH else 1e-6), (c, gap)


def check_no_crossing_missed(sa, sb, radius, lo, hi, cs: list[Crossing], n: int) -> None:
    """Each sign change of separation - radius between samples has a crossing in its cell."""
    ts = np.linspace(lo, hi, n)
    d = sample_separation(sa, sb, ts)
    inside = d <= radius
    clear = np.abs(d - radius) > _rounding(sa, sb)  # a sign that is not rounding noise
    cells = np.nonzero((inside[1:] != inside[:-1]) & clear[1:] & clear[:-1])[0]
    times = np.array([c.t for c in cs if c.kind != TOUCH])
    kinds = np.array([c.kind for c in cs if c.kind != TOUCH])
    for k in cells:
        want = ENTRY if inside[k + 1] else EXIT
        sel = (times >= ts[k] - SLACK) & (times <= ts[k + 1] + SLACK) & (kinds == want)
        assert sel.any(), (f"missed {'ENTRY' if want == ENTRY else 'EXIT'} in "
                           f"[{ts[k]!r}, {ts[k + 1]!r}]", cs)


def check_bracket(sa, sb, radius, lo, hi, cs: list[Crossing], n: int) -> None:
    """Between consecutive crossings every sample lies on the side the crossings imply."""
    ts = np.linspace(lo, hi, n)
    d = sample_separation(sa, sb, ts)
    flips = np.array([c.t for c in cs if c.kind != TOUCH])
    parity = np.searchsorted(flips, ts, side="left") % 2 == 1
    near = np.zeros(ts.shape, dtype=bool)
    for c in cs:
        near |= np.abs(ts - c.t) <= 1e-6
    clear = np.nonzero(~near & (np.abs(d - radius) > GENUINE))[0]
    if clear.size == 0:
        return
    k0 = clear[0]  # the side is known here; every crossing after it flips it
    implied = (d[k0] <= radius) ^ (parity != parity[k0])
    bad = clear[implied[clear] != (d[clear] <= radius)]
    assert bad.size == 0, (ts[bad[:3]], d[bad[:3]], cs)


def check_all(sa, sb, radius, lo, hi, n: int = 20001) -> list[Crossing]:
    """Return the crossings of a pair, checked: kinds alternate, each genuine, none missed."""
    cs = crossings(sa, sb, radius, lo, hi)
    check_kinds_alternate(sa, sb, radius, lo, hi, cs)
    check_genuine(sa, sb, radius, cs)
    check_no_crossing_missed(sa, sb, radius, lo, hi, cs, n)
    return cs


# ---------------------------------------------------------------------------------------
# crossing laws
# ---------------------------------------------------------------------------------------

# a rounding-level near-tangency of a line and a 1032-mile tail arc, found by a
# constructed-tangency search: it used to give a lone ENTRY with no EXIT
NOISY_TANGENCY = (
    Line(t0=0.0, x0=1.182313450466415, y0=-1.3334550912237129, psi=0.41711474024090256,
         v=0.1262713174478458),
    Arc(t0=24.674279464810322, cx=441.004482551521, cy=932.0759097559404,
        r=1031.9947359485202, sense=1, phase0=-2.01335584602811, v=0.13813416626638722),
    5.0, 0.0, 60.0)


@settings(max_examples=300)
@given(encounters())
@example(NOISY_TANGENCY)
def test_no_crossing_missed_against_dense_sampling(enc):
    """Every sign change of the sampled separation is reported, with the right kind."""
    check_all(*enc)


@settings(max_examples=150)
@given(encounters())
@example(NOISY_TANGENCY)
def test_crossing_times_bracket_the_separation(enc):
    """The separation stays on the side the crossing list implies between its times."""
    sa, sb, radius, lo, hi = enc
    cs = crossings(sa, sb, radius, lo, hi)
    check_bracket(sa, sb, radius, lo, hi, cs, 20001)


@settings(max_examples=300)
@given(encounters())
@example(NOISY_TANGENCY)
def test_crossing_kinds_alternate(enc):
    """ENTRY and EXIT alternate, beginning and ending on the side the pair is on."""
    sa, sb, radius, lo, hi = enc
    cs = crossings(sa, sb, radius, lo, hi)
    check_kinds_alternate(sa, sb, radius, lo, hi, cs)
    check_genuine(sa, sb, radius, cs)


@pytest.mark.slow
def test_no_crossing_missed_in_ten_thousand_encounters():
    """The crossing laws over 10,000 seeded random arc/line encounters."""
    rng = np.random.default_rng(20240611)
    for k in range(10_000):
        enc = _random_encounter(rng)
        try:
            cs = check_all(*enc, n=20001)
            check_bracket(*enc, cs, 20001)
        except AssertionError as err:
            raise AssertionError(f"encounter {k}: {enc!r}") from err


def tangent_pair(a: Segment, radius: float, tc: float, psi_b: float, v_b: float,
                 u_b: float, side: float) -> tuple[Segment, Segment, float, float, bool]:
    """(a, b, radius, t_c, is_minimum): b's separation from a has a double root at t_c.

    b is placed at t_c at distance exactly ``radius`` from a, perpendicular to the
    relative velocity (on the left of it for side = 1), with heading psi_b, speed v_b and
    turn rate u_b. The contact is a minimum of the separation when the second
    derivative of |r|^2 there is positive, else a maximum.
    """
    ka = a.kinematics(tc)
    wx, wy = v_b * math.cos(psi_b) - ka.vx, v_b * math.sin(psi_b) - ka.vy
    wn = math.hypot(wx, wy)
    rx, ry = -wy / wn * radius * side, wx / wn * radius * side
    b = segment_from_state(tc, ka.x + rx, ka.y + ry, psi_b, v_b, u_b)
    return a, b, radius, tc, _curvature(a, b, tc) > 0.0


def _curvature(a: Segment, b: Segment, t: float) -> float:
    """Half the second derivative of |p_b - p_a|^2 at t."""
    ka, kb = a.kinematics(t), b.kinematics(t)
    rx, ry, wx, wy = kb.x - ka.x, kb.y - ka.y, kb.vx - ka.vx, kb.vy - ka.vy
    return wx * wx + wy * wy + rx * (kb.ax - ka.ax) + ry * (kb.ay - ka.ay)


@st.composite
def tangencies(draw):
    """Exact tangencies (see :func:`tangent_pair`) with a clean double root."""
    a = draw(segments(("line", "arc", "point")))
    tc = draw(st.floats(5.0, 55.0))
    psi_b = draw(st.floats(-math.pi, math.pi))
    v_b = draw(st.floats(300.0, 700.0)) * MPH
    u_b = draw(st.one_of(st.just(0.0),
                         st.floats(0.05, 1.0).map(lambda s: s * OMEGA_MAX),
                         st.floats(-1.0, -0.05).map(lambda s: s * OMEGA_MAX)))
    ka = a.kinematics(tc)
    assume(math.hypot(v_b * math.cos(psi_b) - ka.vx, v_b * math.sin(psi_b) - ka.vy) > 0.02)
    pair = tangent_pair(a, draw(st.sampled_from(RADII)), tc, psi_b, v_b, u_b,
                        draw(st.sampled_from([1.0, -1.0])))
    assume(abs(_curvature(pair[0], pair[1], tc)) > 1e-3)
    return pair


@settings(max_examples=300)
@given(tangencies())
# exact tangencies that used to be lost (arc-line) or split into an ENTRY/EXIT pair
@example(tangent_pair(segment_from_state(0.0, 0.0, 0.0, 0.0, V, OMEGA_MAX), NEAR_MISS,
                      17.0, 2.0, V, 0.0, 1.0))
@example(tangent_pair(segment_from_state(0.0, 1.0, -2.0, 0.5, V, -OMEGA_MAX), R_SEN,
                      23.5, -1.0, V, 0.5 * OMEGA_MAX, -1.0))
@example(tangent_pair(Line(0.0, 0.0, 0.0, 1.0, V), NEAR_MISS, 17.0, -2.0, V, 0.0, 1.0))
def test_touch_reported_for_grazing_contact(tan):
    """An exact tangency is reported as a TOUCH at the contact, never silently lost.

    The contact is exact in real arithmetic; in floating point the computed separation
    may dip below the radius by a rounding error, which counts as touching.
    """
    a, b, radius, tc, _ = tan
    lo, hi = tc - 1.0, tc + 1.0
    cs = crossings(a, b, radius, lo, hi)
    check_kinds_alternate(a, b, radius, lo, hi, cs)
    near = [c for c in cs if abs(c.t - tc) <= 1e-3]
    assert [c.kind for c in near] == [TOUCH], cs
    assert abs(near[0].t - tc) <= 1e-4


def test_straight_crossings_of_canonical_encounters():
    """Closed-form entry and exit times of the head-on, 90-degree and overtaking pairs."""
    a, b = straight_segments(head_on())  # closing speed 2V from 100 mi apart
    cs = crossings(a, b, NEAR_MISS, 0.0, 1000.0)
    assert [c.kind for c in cs] == [ENTRY, EXIT]
    assert cs[0].t == pytest.approx(95.0 / (2 * V), rel=1e-12)
    assert cs[1].t == pytest.approx(105.0 / (2 * V), rel=1e-12)
    a, b = straight_segments(crossing_90())  # separation sqrt(2) |50 - V t|
    cs = crossings(a, b, NEAR_MISS, 0.0, 1000.0)
    assert [c.t for c in cs] == pytest.approx(
        [(50 - NEAR_MISS / math.sqrt(2)) / V, (50 + NEAR_MISS / math.sqrt(2)) / V], rel=1e-12)
    a, b = straight_segments(overtaking(lateral=3.0))  # along-track gap 10 - 100 mph * t
    cs = crossings(a, b, NEAR_MISS, 0.0, 1000.0)
    assert [c.t for c in cs] == pytest.approx([6.0 / (100 * MPH), 14.0 / (100 * MPH)],
                                              rel=1e-12)
    # the same interval split in two gives the same crossings
    a, b = straight_segments(shallow_crossing())
    whole = crossings(a, b, R_DES, 0.0, 1000.0)
    parts = crossings(a, b, R_DES, 0.0, 360.0) + crossings(a, b, R_DES, 360.0, 1000.0)
    assert [c.t for c in parts] == pytest.approx([c.t for c in whole], rel=1e-12)


def test_head_on_at_exactly_the_radius_is_a_touch():
    """Reciprocal tracks exactly one radius apart touch at the closest approach."""
    for offset in (NEAR_MISS, R_SEN):
        a, b = straight_segments(head_on_offset(offset))
        cs = crossings(a, b, offset, 0.0, 1000.0)
        assert [c.kind for c in cs] == [TOUCH]
        assert cs[0].t == pytest.approx(50.0 / V, rel=1e-9)


def test_arc_about_a_point_touches_at_its_nearest_and_farthest_phase():
    """A point at distance rho +- R from an arc's centre is touched once per turn."""
    arc = Arc(0.0, 0.0, 0.0, 3.0, 1, 0.0, V)  # period 2 pi 3 / V
    period = 2 * math.pi * 3.0 / V
    beta = 1.0
    # nearest phase beta (distance dist - 3), farthest phase beta + pi (dist + 3)
    for dist, radius, phase in ((3.0 + NEAR_MISS, NEAR_MISS, beta),
                                (R_SEN - 3.0, R_SEN, beta + math.pi)):
        pt = fixed_point(dist * math.cos(beta), dist * math.sin(beta))
        cs = crossings(arc, pt, radius, 0.0, period)
        assert [c.kind for c in cs] == [TOUCH], cs
        assert cs[0].t == pytest.approx(phase * 3.0 / V, abs=1e-4)


def test_formation_flight_never_crosses():
    """Parallel lines and rigidly co-rotating arcs keep their separation: no crossing."""
    a = Line(0.0, 0.0, 0.0, 0.3, V)
    for gap in (4.0, 7.0):
        b = Line(0.0, -gap * math.sin(0.3), gap * math.cos(0.3), 0.3, V)
        assert crossings(a, b, NEAR_MISS, 0.0, 60.0) == []
    # two aircraft on one circle, a fixed phase apart: chord 2 rho sin(dphi / 2)
    a = Arc(0.0, 1.0, 2.0, 4.0, -1, 0.0, V)
    b = Arc(0.0, 1.0, 2.0, 4.0, -1, 1.0, V)
    assert crossings(a, b, NEAR_MISS, 0.0, 600.0) == []
    assert crossings(a, b, 1.0, 0.0, 600.0) == []


def _co_rotating_pairs() -> list[tuple[str, Segment, Segment]]:
    """Two aircraft turning about (nearly) one centre at (nearly) one rate."""
    r = 1.6
    a = Arc(0.0, 0.0, 0.0, r, 1, 0.0, V)
    out: list[tuple[str, Segment, Segment]] = [
        ("one circle, 1 rad apart", a, Arc(0.0, 0.0, 0.0, r, 1, 1.0, V)),
        ("concentric, one rate", a, Arc(0.0, 0.0, 0.0, 2 * r, 1, 1.0, 2 * V))]
    for off in (1e-12, 1e-9, 1e-6):
        out.append((f"centres {off:g} mi apart", a, Arc(0.0, off, 0.0, r, 1, 1.0, V)))
    for rel in (1e-15, 1e-9, -1e-9, 1e-6):
        out.append((f"speeds {rel:g} apart, leader ahead", a,
                    Arc(0.0, 0.0, 0.0, r, 1, 1.0, V * (1 + rel))))
        out.append((f"speeds {rel:g} apart, leader behind", a,
                    Arc(0.0, 0.0, 0.0, r, 1, -1.0, V * (1 + rel))))
    return out


@pytest.mark.parametrize(("name", "a", "b"), _co_rotating_pairs(),
                         ids=[c[0] for c in _co_rotating_pairs()])
def test_co_rotating_arcs_are_solved_within_the_work_budget(name, a, b):
    """Turning in formation about one centre is solved, and matches dense sampling.

    |r| is then (nearly) constant while |w|, |a| and |j| are not, so derivative bounds
    built from them alone cannot certify a flat separation; this used to exhaust the
    isolation budget (IsolationError) in min_separation, crossings and first_conflict.
    """
    chord = 2 * 1.6 * math.sin(0.5)
    for radius in (NEAR_MISS, chord):
        check_all(a, b, radius, 0.0, 60.0)
    app = min_separation(a, b, 0.0, 60.0)
    d = sample_separation(a, b, np.linspace(0.0, 60.0, 6001))
    assert app.distance <= d.min() + 1e-9
    t = first_conflict(a, b, R_DES, 0.0, 60.0)
    conf, clear = _conflict_samples(a, b, R_DES, np.linspace(0.0, 60.0, 601))
    if t is None:
        assert not (conf & clear).any()
    else:
        assert not (conf & clear)[np.linspace(0.0, 60.0, 601) < t - 1e-7].any()


@settings(max_examples=200)
@given(segments(("arc", "wide")), segments(("arc", "wide")), st.floats(-10.0, 50.0))
def test_wave_bound_bounds_the_derivatives_of_the_squared_separation(sa, sb, t):
    """For two arcs, wave_bound(k) bounds the k-th derivative of |r|^2 (k = 1, 2, 3)."""
    rel = Relative(sa, sb)
    rx, ry, wx, wy, ax, ay, jx, jy = rel.at(t)
    derivs = (2 * (rx * wx + ry * wy),
              2 * (wx * wx + wy * wy + rx * ax + ry * ay),
              2 * (3 * (wx * ax + wy * ay) + rx * jx + ry * jy))
    noise = 1e-15 * (1.0 + math.hypot(rx, ry)) * (1.0 + sa.v + sb.v) * 10
    for k, dk in enumerate(derivs, start=1):
        assert abs(dk) <= rel.wave_bound(k) * (1 + 1e-9) + noise


@st.composite
def in_step_arcs(draw):
    """Two arcs turning at one rate: the same turn flown side by side, or nearly so."""
    t0 = draw(st.floats(-30.0, 30.0))
    v = draw(st.floats(300.0, 700.0)) * MPH
    u = draw(st.floats(0.05, 1.0)) * OMEGA_MAX * draw(st.sampled_from([1, -1]))
    psi = draw(st.floats(-math.pi, math.pi))
    dpsi = draw(st.sampled_from([0.0, 1e-9, 1e-6, 1e-3, 0.5, 3.0]))
    a = segment_from_state(t0, 0.0, 0.0, psi, v, u)
    b = segment_from_state(t0 + draw(st.floats(-5.0, 5.0)), draw(st.floats(-10.0, 10.0)),
                           draw(st.floats(-10.0, 10.0)), psi + dpsi, v, u)
    return a, b


@settings(max_examples=200)
@given(in_step_arcs(), st.floats(-10.0, 60.0))
def test_in_step_arcs_bound_the_relative_derivatives(pair, t):
    """For two arcs turning at one rate, the tightened bounds still bound |r'| to |r''''|.

    The oracle is each arc's own kinematics (geometry.Arc.kinematics) and, for the fourth
    derivative, omega^4 times the offset of the two aircraft from their centres.
    """
    sa, sb = pair
    rel = Relative(sa, sb)
    ka, kb = sa.kinematics(t), sb.kinematics(t)
    om = sa.turn_rate
    assert om == sb.turn_rate
    w = math.hypot(kb.vx - ka.vx, kb.vy - ka.vy)
    a = math.hypot(kb.ax - ka.ax, kb.ay - ka.ay)
    j = math.hypot(kb.jx - ka.jx, kb.jy - ka.jy)
    s = om ** 4 * math.hypot(kb.x - sb.cx - ka.x + sa.cx, kb.y - sb.cy - ka.y + sa.cy)
    noise = 1e-14 * (1.0 + abs(sb.cx) + abs(sb.cy) + sa.r + sb.r)
    for value, bound, order in ((w, rel.lipschitz, 1), (a, rel.accel, 2), (j, rel.jerk, 3),
                                (s, rel.snap, 4)):
        assert value <= bound + noise * abs(om) ** order
    assert w >= rel.speed_floor - noise * abs(om)


def test_formation_at_the_speed_floor_is_solved_within_the_work_budget():
    """Two aircraft flying one turn side by side with |w| at W_FLOOR: no conflict, quickly.

    RIPNA turns such a pair until |w| drops below the floor, so formations settle there;
    the search once halved the whole interval down to 1e-9 s (IsolationError).
    """
    a = Arc(t0=650.1921350939506, cx=89.9651173261455, cy=-56.26903623833719,
            r=1.5915494309189535, sense=-1, phase0=-0.3785376946911496, v=0.1388888888888889)
    b = Arc(t0=650.1921351039506, cx=92.1634979857265, cy=-63.73960379945906,
            r=1.5915494309189535, sense=-1, phase0=-0.3785448955629316, v=0.1388888888888889)
    rel = Relative(a, b)
    assert abs(rel.lipschitz / W_FLOOR - 1.0) < 1e-6
    assert first_conflict(a, b, R_DES, 650.1921351039506, 659.8791980793062) is None


@settings(max_examples=300)
@given(encounters(("line", "arc", "arc", "wide")), st.floats(0.0, 1.0),
       st.sampled_from([R_DES, 3.0]))
def test_conflict_taylor_bounds_contain_the_sampled_functions(enc, where, r_des):
    """The Taylor ranges of first_conflict hold f1 = (r x w)^2 - rd^2 |w|^2 and f2 = r.w.

    On an interval of the encounter, f1 and f2 are sampled densely from the segments'
    own kinematics; every sample lies within f(m) +- spread, and where a function is
    reported falling its samples decrease.
    """
    sa, sb, _, lo, hi = enc
    hw = 0.5 * (hi - lo) * max(where, 1e-6)
    m = lo + hw
    rel = Relative(sa, sb)
    rd2 = (r_des * (1.0 - ZEM_MARGIN)) ** 2
    k = rel.at(m)
    rmax, wmax, amax, jmax = rel.local(k, hw)
    f1, s1, falling1 = conflict._range_f1(k, rmax, wmax, amax, jmax, rel.snap, rd2, hw)
    f2, s2, falling2 = conflict._range_f2(k, rmax, wmax, amax, jmax, rel.snap,
                                                  0.5 * rel.wave_bound(3),
                                                  0.5 * rel.wave_bound(4), hw)
    g1, g2 = [], []
    for t in np.linspace(m - hw, m + hw, 401):
        ka, kb = sa.kinematics(float(t)), sb.kinematics(float(t))
        rx, ry, wx, wy = kb.x - ka.x, kb.y - ka.y, kb.vx - ka.vx, kb.vy - ka.vy
        g1.append((rx * wy - ry * wx) ** 2 - rd2 * (wx * wx + wy * wy))
        g2.append(rx * wx + ry * wy)
    noise = _rounding(sa, sb) * 1e3 * (1.0 + math.hypot(k[0], k[1]))
    assert np.all(np.abs(np.array(g1) - f1) <= s1 + noise)
    assert np.all(np.abs(np.array(g2) - f2) <= s2 + noise)
    if falling1:
        assert np.all(np.diff(g1) <= noise)
    if falling2:
        assert np.all(np.diff(g2) <= noise)


def test_empty_interval_has_no_crossings():
    """An interval with t_hi <= t_lo has no crossings."""
    a, b = straight_segments(head_on())
    assert crossings(a, b, NEAR_MISS, 10.0, 10.0) == []
    arc = segment_from_state(0.0, 0.0, 0.0, 0.0, V, OMEGA_MAX)
    assert crossings(arc, b, NEAR_MISS, 10.0, 5.0) == []


# ---------------------------------------------------------------------------------------
# the generic isolator
# ---------------------------------------------------------------------------------------

def test_isolate_roots_finds_polynomial_roots():
    """The simple roots of a cubic, in order, with the direction of each sign change."""
    roots = (0.3, 1.7, 2.9)

    def fn(t):
        p = (t - roots[0]) * (t - roots[1]) * (t - roots[2])
        dp = ((t - roots[1]) * (t - roots[2]) + (t - roots[0]) * (t - roots[2])
              + (t - roots[0]) * (t - roots[1]))
        return p, dp

    def bound2(m, w):  # |p''| = |6 t - 2 sum|
        return 6.0 * (abs(m) + w) + 2.0 * sum(roots)

    cs = isolate_roots(fn, bound2, 0.0, 4.0, 1e-12, 0.0)
    assert [c.kind for c in cs] == [EXIT, ENTRY, EXIT]
    assert [c.t for c in cs] == pytest.approx(roots, abs=1e-11)


def test_isolate_roots_reports_a_double_root_as_touch():
    """A double root that is never sampled exactly is one TOUCH, not lost or split."""
    t_star = 1.2345678

    def fn(t):
        return (t - t_star) ** 2, 2.0 * (t - t_star)

    cs = isolate_roots(fn, lambda m, w: 2.0, 0.0, 4.0, 1e-9, 1e-13)
    assert [c.kind for c in cs] == [TOUCH]
    assert cs[0].t == pytest.approx(t_star, abs=1e-5)


# ---------------------------------------------------------------------------------------
# closest approach
# ---------------------------------------------------------------------------------------

def _zoom_min(sa: Segment, sb: Segment, lo: float, hi: float) -> float:
    """Return the least separation on [lo, hi] by repeated sampling.

    41 points, then the two steps around the least of them, until the bracket is below
    1e-12 s (a different method from the solver's).
    """
    a, b = lo, hi
    best = math.inf
    for _ in range(60):
        ts = np.linspace(a, b, 41)
        d = sample_separation(sa, sb, ts)
        k = int(np.argmin(d))
        best = min(best, float(d[k]))
        if b - a < 1e-12:
            break
        step = ts[1] - ts[0]
        a, b = max(lo, ts[k] - step), min(hi, ts[k] + step)
    return best


# two arcs tangent internally, at one point with one velocity at t0: a quartic minimum
# of the squared separation, where the solver sees a flat derivative around t0
OSCULATING_ARCS = (
    Arc(t0=5.3206056302614115, cx=0.0, cy=-2.8016642161713383, r=2.9266642161713383,
        sense=-1, phase0=1.5707963267948966, v=0.17006236655672705),
    Arc(t0=5.3206056302614115, cx=0.0, cy=-38.85042343082887, r=38.97542343082887,
        sense=-1, phase0=1.5707963267948966, v=0.17006236655672705),
    5.0, 3.0644952419764078, 51.4826947739609)
# two arcs tangent at t0 inside the window: |r|^2 ~ (t - t0)^4, whose derivative is flat at
# zero over tens of ms (the middle of that run missed the minimum by 2e-10 mi)
TANGENT_ARCS = (
    Arc(t0=15.0, cx=0.0, cy=1.909859317102744, r=1.909859317102744, sense=1,
        phase0=-1.5707963267948966, v=0.08333333333333333),
    Arc(t0=15.0, cx=0.0, cy=3.3953054526271003, r=3.3953054526271003, sense=1,
        phase0=-1.5707963267948966, v=0.08333333333333333),
    5.0, 0.0, 23.5)


@settings(max_examples=200)
@given(encounters())
@example(OSCULATING_ARCS)
@example(TANGENT_ARCS)
def test_min_separation_matches_dense_sampling_and_shapely(enc):
    """The closest approach is the global minimum of the time-synchronous separation.

    Dense time-synchronous sampling, refined by repeated finer sampling around the
    deepest sampled local minima, is the oracle; the distance may exceed it by the motion
    over the solver's time tolerance (|w| tol) plus rounding. Shapely's distance between the
    two sampled paths ignores timing (points of the two paths at different times), so
    it is only a lower bound on the synchronous minimum and is checked as such.
    """
    check_min_separation(*enc)


def check_min_separation(sa, sb, radius, lo, hi, n: int = 20001) -> None:
    """min_separation against dense sampling, its refinement and shapely."""
    noise = _rounding(sa, sb) + (sa.v + sb.v) * 1e-9
    app = min_separation(sa, sb, lo, hi)
    assert lo <= app.t <= hi
    assert app.distance == pytest.approx(_distance(sa, sb, app.t), abs=noise)
    ts = np.linspace(lo, hi, n)
    d = sample_separation(sa, sb, ts)
    assert app.distance <= d.min() + noise
    # refine the deepest sampled local minima: none beats the reported one
    step = ts[1] - ts[0]
    loc = np.nonzero((d[1:-1] < d[:-2]) & (d[1:-1] <= d[2:]))[0] + 1
    for k in loc[np.argsort(d[loc])][:4]:
        dk = _zoom_min(sa, sb, max(lo, ts[k] - step), min(hi, ts[k] + step))
        assert app.distance <= dk + 1e-9 + noise
    # shapely: the distance between the paths (ignoring time) is a lower bound
    tp = np.linspace(lo, hi, 1001)
    pa = np.column_stack(sample_positions(sa, tp))
    pb = np.column_stack(sample_positions(sb, tp))
    geom_a = shapely.Point(pa[0]) if sa.v == 0.0 else shapely.LineString(pa)
    geom_b = shapely.LineString(pb)
    # a chord of a sampled arc lies within its sagitta r (1 - cos(dtheta / 2)) of the arc
    sagitta = sum(s.r * (1.0 - math.cos(0.5 * abs(s.turn_rate) * (tp[1] - tp[0])))
                  for s in (sa, sb) if isinstance(s, Arc))
    assert shapely.distance(geom_a, geom_b) <= app.distance + sagitta + noise


def test_min_separation_of_canonical_encounters():
    """Closest approaches of the straight canonical pairs are their designed values."""
    for enc, want in ((head_on_offset(2.0), 2.0), (crossing_90(), 0.0),
                      (overtaking(lateral=2.0), 2.0), (shallow_crossing(), 0.0)):
        a, b = straight_segments(enc)
        app = min_separation(a, b, 0.0, 1000.0)
        assert app.t == pytest.approx(enc.closest, rel=1e-9)
        assert app.distance == pytest.approx(want, abs=1e-9)
    a, b = straight_segments(head_on())
    assert min_separation(a, b, 0.0, 100.0) == (100.0, pytest.approx(100.0 - 200.0 * V))


def test_min_separation_of_an_arc_about_a_point():
    """A full turn about a point at distance 5 from the centre of a radius-3 arc: 2 mi."""
    arc = Arc(0.0, 0.0, 0.0, 3.0, -1, 0.0, V)
    app = min_separation(arc, fixed_point(5.0 * math.cos(2.0), 5.0 * math.sin(2.0)),
                         0.0, 2 * math.pi * 3.0 / V)
    assert app.distance == pytest.approx(2.0, abs=1e-12)
    assert app.t == pytest.approx((2 * math.pi - 2.0) * 3.0 / V, abs=1e-6)


# ---------------------------------------------------------------------------------------
# conflict entry
# ---------------------------------------------------------------------------------------

def _predicted_conflict(rx: float, ry: float, wx: float, wy: float, r_des: float) -> bool:
    """The RIPNA conflict predicate from the ZEM module: t_go > 0 and ZEM < r_des.

    As documented in ``in_conflict``, a ZEM within ZEM_MARGIN (relative) of r_des counts
    as r_des and a relative speed below W_FLOOR is never a conflict.
    """
    p = predict(rx, ry, wx, wy)
    return (math.hypot(wx, wy) >= W_FLOOR and p.t_go > 0.0
            and p.zem < r_des * (1.0 - ZEM_MARGIN))


def _conflict_samples(sa: Segment, sb: Segment, r_des: float,
                      ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the predicted-conflict predicate on the true states at the times ts.

    And where it is clear: not within rounding of t_go = 0, of the ZEM threshold or of
    W_FLOOR.
    """
    out = np.empty(ts.shape, dtype=bool)
    clear = np.empty(ts.shape, dtype=bool)
    edge = r_des * (1.0 - ZEM_MARGIN)
    for k, t in enumerate(ts):
        va, vb = sa.velocity(float(t)), sb.velocity(float(t))
        pa, pb = sa.position(float(t)), sb.position(float(t))
        r_w = (pb.x - pa.x, pb.y - pa.y, vb.x - va.x, vb.y - va.y)
        out[k] = _predicted_conflict(*r_w, r_des)
        p = predict(*r_w)
        clear[k] = (abs(p.t_go) > 1e-6 and abs(p.zem - edge) > 1e-7
                    and abs(math.hypot(r_w[2], r_w[3]) - W_FLOOR) > 1e-12)
    return out, clear


# two turning aircraft whose relative speed passes through zero: the conflict begins where
# |w| rises through W_FLOOR, not at a root of f1 or f2 (a direct solve once jumped past it)
W_FLOOR_ONSET = (
    Arc(t0=352.0979642423072, cx=-7.0642219612890385, cy=5.449099098649031,
        r=1.5915494309189535, sense=1, phase0=0.9409377604881319, v=0.1388888888888889),
    Arc(t0=352.3867323378303, cx=-4.646565502008289, cy=-0.8527305279067301,
        r=2.520311726671272, sense=1, phase0=0.9679399817505381, v=0.1388888888888889),
    NEAR_MISS, 352.3867323378303, 352.48673233783035)


@settings(max_examples=150)
@given(encounters(kinds=("line", "arc", "arc", "point")), st.sampled_from([R_DES, 3.0]))
@example(W_FLOOR_ONSET, R_DES)
def test_first_conflict_matches_dense_sampling(enc, r_des):
    """The first conflict time is the first sampled conflict (or a genuine earlier one)."""
    check_first_conflict(*enc, r_des)


def check_first_conflict(sa, sb, radius, lo, hi, r_des, n: int = 2001) -> None:
    """first_conflict against the ZEM module's predicate sampled densely."""
    t = first_conflict(sa, sb, r_des, lo, hi)
    ts = np.linspace(lo, hi, n)
    conf, clear = _conflict_samples(sa, sb, r_des, ts)
    hits = np.nonzero(conf & clear)[0]
    if t is None:
        assert hits.size == 0, ts[hits[:3]]
        return
    assert lo <= t <= hi
    if hits.size:
        assert t <= ts[hits[0]] + 1e-9
    # no clear conflict before it, and the predicate holds at it (unless within rounding)
    before = ts < t - 1e-7
    assert not (conf & clear)[before].any()
    at, at_clear = _conflict_samples(sa, sb, r_des, np.array([t]))
    assert at[0] or not at_clear[0]


@pytest.mark.slow
def test_closest_approach_and_conflict_onset_in_two_thousand_encounters():
    """min_separation and first_conflict against dense sampling, 2,000 seeded encounters."""
    rng = np.random.default_rng(7)
    for k in range(2_000):
        enc = _random_encounter(rng)
        try:
            check_min_separation(*enc)
            check_first_conflict(*enc, R_DES if k % 2 else 3.0, n=2001)
        except AssertionError as err:
            raise AssertionError(f"encounter {k}: {enc!r}") from err


def test_first_conflict_of_straight_pairs():
    """Straight pairs are in conflict from the start or never (ZEM is constant)."""
    a, b = straight_segments(head_on_offset(2.0))
    assert first_conflict(a, b, R_DES, 0.0, 100.0) == 0.0
    assert first_conflict(a, b, R_DES, 400.0, 500.0) is None  # past closest approach
    a, b = straight_segments(head_on_offset(8.0))
    assert first_conflict(a, b, R_DES, 0.0, 500.0) is None


def test_first_conflict_when_a_turn_brings_the_pair_onto_collision():
    """A threat that turns onto a collision course enters conflict during the turn."""
    a = Line(0.0, 0.0, 0.0, 0.0, V)  # east
    # b starts 40 mi north-east heading north (diverging), turning left at 5 deg/s
    b = segment_from_state(0.0, 40.0, 20.0, math.pi / 2, V, OMEGA_MAX)
    t = first_conflict(a, b, R_DES, 0.0, 60.0)
    assert t is not None
    assert 0.0 < t < 60.0
    ts = np.linspace(0.0, 60.0, 6001)
    conf, _ = _conflict_samples(a, b, R_DES, ts)
    assert ts[np.nonzero(conf)[0][0]] == pytest.approx(t, abs=ts[1] - ts[0])


@settings(max_examples=300)
@given(st.floats(-20, 20), st.floats(-20, 20), st.floats(-0.3, 0.3), st.floats(-0.3, 0.3))
@example(3.0, 0.0, 0.0, 0.0)  # w = 0 is never a conflict
def test_in_conflict_agrees_with_the_zem_prediction(rx, ry, wx, wy):
    """in_conflict(r, w) is t_go > 0 and ZEM < R_des as predicted by the ZEM module."""
    p = predict(rx, ry, wx, wy)
    edge = R_DES * (1.0 - ZEM_MARGIN)
    assume(wx == wy == 0.0 or (abs(p.zem - edge) > 1e-9 and abs(rx * wx + ry * wy) > 1e-12))
    assert in_conflict(rx, ry, wx, wy, R_DES) == _predicted_conflict(rx, ry, wx, wy, R_DES)


@pytest.mark.parametrize("module", [geometry, relative, roots, approach, conflict],
                         ids=lambda m: m.__name__)
def test_docstring_examples_run(module):
    """The doctests of the geometry package and its search modules pass."""
    assert doctest.testmod(module, raise_on_error=False).failed == 0


def test_w_floor_parameter_sets_the_slowest_conflict():
    """A pair closing at 5e-7 mi/s straight at each other is a conflict only below w_floor."""
    rx, ry, wx, wy = 8.0, 0.0, -5e-7, 0.0
    assert not in_conflict(rx, ry, wx, wy, R_DES)  # the default floor, 1e-6 mi/s
    assert in_conflict(rx, ry, wx, wy, R_DES, w_floor=1e-9)
    a = Line(0.0, 0.0, 0.0, 0.0, V)
    b = Line(0.0, 8.0, 0.0, 0.0, V - 5e-7)
    assert first_conflict(a, b, R_DES, 0.0, 10.0) is None
    assert first_conflict(a, b, R_DES, 0.0, 10.0, w_floor=1e-9) == 0.0
