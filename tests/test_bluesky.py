"""BlueSky scenario files: reading, refusing, the conversions and the export round trip."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

import ripna_events as rp
from ripna_events.app.cli import main
from ripna_events.model.bluesky import (
    EARTH_RADIUS,
    EXTENT_MAX,
    FT,
    KT,
    LocalPlane,
    ScnError,
    cas_to_tas,
    read_scn,
    scn_text,
    tas_to_cas,
)
from ripna_events.model.params import MPH
from ripna_events.model.scenario import (
    ScenarioError,
    ScenarioNotice,
    load_flights,
    ring_encounter,
    toward,
)

DATA = Path(__file__).parent / "data" / "scn"
EXAMPLE = Path(__file__).parent.parent / "docs" / "examples" / "headon_crossing.scn"

# BlueSky 1.1.1's own conversions (bluesky.tools.aero), an independent implementation of
# the ISA airspeeds, in mph: (speed as written, altitude ft) -> true airspeed
BLUESKY_TAS_MPH = {
    ("M0.5", 10000.0): 367.2904816177606,
    ("280", 12000.0): 382.45487228417875,
    ("0.78", 34000.0): 519.7351575448706,
    ("250", 20000.0): 386.59857713346213,
    ("M0.6", 20000.0): 424.16589427156885,
}


def haversine_plane(lat0: float, lon0: float, lat: float, lon: float) -> tuple[float, float]:
    """Oracle: the azimuthal equidistant point by haversine distance and initial bearing."""
    p0, p1, dl = math.radians(lat0), math.radians(lat), math.radians(lon - lon0)
    h = math.sin((p1 - p0) / 2) ** 2 + math.cos(p0) * math.cos(p1) * math.sin(dl / 2) ** 2
    d = 2 * EARTH_RADIUS * math.asin(math.sqrt(h))
    b = math.atan2(math.sin(dl) * math.cos(p1),
                   math.cos(p0) * math.sin(p1) - math.sin(p0) * math.cos(p1) * math.cos(dl))
    return d * math.sin(b), d * math.cos(b)


def oracle_psi(lat0: float, lon0: float, lat: float, lon: float, hdg: float) -> float:
    """Oracle: the plane direction of a heading by a small step north/east in degrees."""
    step = 1e-6  # deg of arc along the heading, split into its north and east parts
    dlat = step * math.cos(math.radians(hdg))
    dlon = step * math.sin(math.radians(hdg)) / math.cos(math.radians(lat))
    x0, y0 = haversine_plane(lat0, lon0, lat - dlat, lon - dlon)
    x1, y1 = haversine_plane(lat0, lon0, lat + dlat, lon + dlon)
    return math.atan2(y1 - y0, x1 - x0)


def read(path: Path, band: tuple[float, float] | None = None) -> tuple[list[rp.Flight], list[str]]:
    """Load a scenario file, returning its flights and the notices it issued."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        flights = load_flights(path, band)
    return flights, [str(w.message) for w in caught if w.category is ScenarioNotice]


def test_mixed_file_flights_field_by_field() -> None:
    """The hand-written file's flights have the positions, headings, times and speeds written."""
    flights, notices = read(DATA / "mixed.scn")
    assert len(flights) == 3
    rows = [  # start, destination, heading, speed key, spawn time
        ((40.1, -75.0), (39.9, -75.0), 180.0, ("M0.5", 10000.0), 10.5),
        ((40.0, -75.3), (40.0, -74.7), 90.0, ("280", 12000.0), 60.0),
        ((40.05, -75.05), (39.95, -74.95), 45.0, ("0.78", 34000.0), 3600.25),
    ]
    by_time = sorted(flights, key=lambda f: f.spawn_time)
    for f, (start, dest, hdg, key, t) in zip(by_time, rows, strict=True):
        x, y = haversine_plane(40.0, -75.0, *start)
        dx, dy = haversine_plane(40.0, -75.0, *dest)
        assert (f.x, f.y, f.dest_x, f.dest_y) == pytest.approx((x, y, dx, dy), abs=1e-9)
        assert math.remainder(f.psi - oracle_psi(40.0, -75.0, *start, hdg), math.tau) \
            == pytest.approx(0.0, abs=1e-6)
        assert f.speed == pytest.approx(BLUESKY_TAS_MPH[key] * MPH, rel=2e-5)
        assert f.spawn_time == t
        assert f.r_min is None  # from the run's turn rate: speed / omega_max
    assert any("ZOOM" in n and "2 ZOOM" in n for n in notices)  # one notice for two lines
    assert any("ECHO" in n for n in notices)
    assert sum("spread of 24000 ft" in n for n in notices) == 1


def test_band_selects_flights() -> None:
    """An altitude band keeps only the flights created inside it, with a notice."""
    flights, notices = read(DATA / "mixed.scn", (10000.0, 12000.0))
    assert sorted(f.spawn_time for f in flights) == [10.5, 60.0]
    assert any("kept the 2 of 3 flights" in n for n in notices)
    assert sum("spread of 2000 ft" in n for n in notices) == 1  # still wider than 1000 ft
    with pytest.raises(ScenarioError, match="no flight was created"):
        read(DATA / "mixed.scn", (50000.0, 60000.0))


def test_example_flights_field_by_field() -> None:
    """The shipped head-on-plus-crossing example reads as the three flights it describes."""
    flights, notices = read(EXAMPLE)
    lat0 = math.degrees(math.atan2(  # the centre: mean unit vector of the six points
        sum(math.sin(math.radians(la)) for la, _ in
            [(52, 3), (52, 5), (52, 5), (52, 3), (51.5, 4.6), (52.5, 4.6)]),
        math.hypot(*[sum(math.cos(math.radians(la)) * f(math.radians(lo)) for la, lo in
                         [(52, 3), (52, 5), (52, 5), (52, 3), (51.5, 4.6), (52.5, 4.6)])
                     for f in (math.cos, math.sin)])))
    lon0 = math.degrees(math.atan2(*[
        sum(math.cos(math.radians(la)) * f(math.radians(lo)) for la, lo in
            [(52, 3), (52, 5), (52, 5), (52, 3), (51.5, 4.6), (52.5, 4.6)])
        for f in (math.sin, math.cos)]))
    head1, head2, cross = flights
    assert (head1.x, head1.y) == pytest.approx(haversine_plane(lat0, lon0, 52.0, 3.0), abs=1e-9)
    assert (head1.dest_x, head1.dest_y) == pytest.approx((head2.x, head2.y), abs=1e-12)
    assert (head2.dest_x, head2.dest_y) == pytest.approx((head1.x, head1.y), abs=1e-12)
    assert (cross.x, cross.y) == pytest.approx(haversine_plane(lat0, lon0, 51.5, 4.6), abs=1e-9)
    assert head1.speed == pytest.approx(BLUESKY_TAS_MPH[("250", 20000.0)] * MPH, rel=2e-5)
    assert cross.speed == pytest.approx(BLUESKY_TAS_MPH[("M0.6", 20000.0)] * MPH, rel=2e-5)
    assert (head1.spawn_time, head2.spawn_time, cross.spawn_time) == (0.0, 0.0, 150.0)
    assert math.remainder(head1.psi - oracle_psi(lat0, lon0, 52.0, 3.0, 90.0), math.tau) \
        == pytest.approx(0.0, abs=1e-6)
    assert len(notices) == 3  # ASAS, RESO, FF
    assert not any("spread" in n for n in notices)


def test_example_head_on_pair_needs_avoidance() -> None:
    """Without avoidance the example's head-on pair loses separation; RIPNA keeps 5 mi."""
    flights, _ = read(EXAMPLE)
    none = rp.simulate(rp.Params(), flights=flights, law="none")
    assert any({i.a, i.b} == {0, 1} and i.min_separation < 1.0 for i in none.incidents)
    ripna = rp.simulate(rp.Params(), flights=flights, law="ripna")
    assert ripna.metrics.min_separation >= 5.0
    assert ripna.metrics.near_misses == 0


@pytest.mark.parametrize(("text", "line", "what"), [
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n00:00:00>ADDWPT A 52 6\n",
     3, "several waypoints"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n# c\n00:05:00>SPD A 300\n",
     4, "SPD A 300: a speed change"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n00:01:00>HDG A 10\n",
     3, "HDG"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n00:01:00>ALT A FL300\n",
     3, "ALT"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n00:01:00>VS A 1000\n",
     3, "VS"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n00:01:00>DEL A\n",
     3, "DEL"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A EHAM\n", 2, "navigation database"),
    ("00:00:00>CRE A,B744,SPY,4,90,FL200,250\n", 1, "navigation database"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n00:00:00>FOO 1\n",
     3, "unsupported command FOO"),
    ("00:00:00>CRE A,B744,52,4,90,FL200\n", 1, "CRE needs"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n", 1, "no destination"),
    ("CRE A,B744,52,4,90,FL200,250\n", 1, "expected HH:MM:SS.ss>COMMAND"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n"
     "00:00:00>CRE B,B744,52,4,90,FL200,250\n00:00:00>DEST B 60,5\n", 4, "from the scenario"),
    ("00:00:00>CRE A,B744,52,4,90,FL200,250\n00:00:00>DEST A 52,5\n00:00:00>LNAV A OFF\n",
     3, "LNAV"),
])
def test_refused_commands_name_file_and_line(tmp_path: Path, text: str, line: int,
                                             what: str) -> None:
    """A command the model cannot fly is refused with the file, its line and the command."""
    path = tmp_path / "bad.scn"
    path.write_text(text)
    with pytest.raises(ScnError) as info:
        read_scn(path)
    assert str(info.value).startswith(f"{path}:{line}: ")
    assert what in str(info.value)


@pytest.mark.parametrize(("name", "line", "command"), [
    ("bad_waypoints.scn", 3, "ADDWPT ALPHA 52.1 5.5"), ("bad_speed.scn", 4, "SPD ALPHA 300")])
def test_cli_refuses_with_exit_2(capsys: pytest.CaptureFixture[str], name: str, line: int,
                                 command: str) -> None:
    """The command line exits 2 with one line naming the file, the line and the command."""
    path = DATA / name
    assert main(["--scenario", str(path), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"{path}:{line}: {command}" in err


def test_cli_prints_notices_once_per_kind(capsys: pytest.CaptureFixture[str]) -> None:
    """Through the command line the ignored settings are one note line per kind on stderr."""
    assert main(["--scenario", str(EXAMPLE), "--quiet", "--law", "none"]) == 0
    notes = [ln for ln in capsys.readouterr().err.splitlines() if "note:" in ln]
    assert len(notes) == 3
    assert sorted(n.split("ignored 1 ")[1].split()[0] for n in notes) == ["ASAS", "FF", "RESO"]


def test_extent_refused(tmp_path: Path) -> None:
    """A flight farther than the stated extent from the centre is refused, naming the line."""
    path = tmp_path / "far.scn"
    path.write_text("00:00:00>PAN 52,4\n00:00:00>CRE A,B744,52,4,90,FL200,250\n"
                    "00:00:00>DEST A 52,14\n")
    with pytest.raises(ScnError, match=rf"far.scn:3: .* within {EXTENT_MAX:g} mi"):
        read_scn(path)


@given(st.floats(-70, 70), st.floats(-180, 180), st.floats(0, 2 * math.pi),
       st.floats(0, EXTENT_MAX * 0.99))
def test_projection_against_haversine(lat0: float, lon0: float, az: float, d: float) -> None:
    """The plane point has the haversine distance and bearing from the centre, and inverts."""
    plane = LocalPlane(lat0, lon0)
    lat, lon = plane.to_geo(d * math.sin(az), d * math.cos(az))
    assert haversine_plane(lat0, lon0, lat, lon) == pytest.approx(
        (d * math.sin(az), d * math.cos(az)), abs=1e-7)
    x, y = plane.to_plane(lat, lon)
    assert (x, y) == pytest.approx((d * math.sin(az), d * math.cos(az)), abs=1e-8)


@given(st.floats(50, 600), st.floats(0, 60000))
def test_cas_tas_inverse(cas_kt: float, alt_ft: float) -> None:
    """CAS to TAS and back is the identity; TAS exceeds CAS above sea level."""
    tas = cas_to_tas(cas_kt * KT, alt_ft * FT)
    assert tas >= cas_kt * KT * (1 - 1e-12)
    assert tas_to_cas(tas, alt_ft * FT) / KT == pytest.approx(cas_kt, rel=1e-12)


def _round_trip(flights: list[rp.Flight], tmp_path: Path) -> list[rp.Flight]:
    path = tmp_path / "out.scn"
    path.write_text(scn_text(flights, rp.Params().speed, (47.0, -122.0), 250))
    return read(path)[0]


def test_export_import_gives_same_flights(tmp_path: Path) -> None:
    """A random run's traffic, exported and read back, is the same flights to round-off."""
    res = rp.simulate(rp.Params(density=20, window=900.0), seed=4, law="none")
    flights = [toward(f.x, f.y, f.dest_x, f.dest_y, f.spawn_time, f.speed)
               for f in res.flights]
    back = _round_trip(flights, tmp_path)
    assert len(back) == len(flights) > 20  # replacements included
    for a, b in zip(flights, back, strict=True):
        assert (b.x, b.y, b.dest_x, b.dest_y) == pytest.approx(
            (a.x, a.y, a.dest_x, a.dest_y), abs=1e-7)
        assert math.remainder(b.psi - a.psi, math.tau) == pytest.approx(0.0, abs=1e-9)
        assert b.spawn_time == pytest.approx(a.spawn_time, abs=1e-8)
        assert b.speed == pytest.approx(a.speed, rel=1e-10)


def test_export_import_same_min_separation(tmp_path: Path) -> None:
    """Exported and read back, a RIPNA encounter and a random run keep their minimum separation."""
    ring = ring_encounter(8, seed=3)
    before = rp.simulate(rp.Params(), flights=ring, law="ripna")
    after = rp.simulate(rp.Params(), flights=_round_trip(ring, tmp_path), law="ripna")
    assert abs(after.metrics.min_separation - before.metrics.min_separation) < 0.01
    p = rp.Params(density=20, window=900.0)
    res = rp.simulate(p, seed=4, law="none")
    back = _round_trip([toward(f.x, f.y, f.dest_x, f.dest_y, f.spawn_time, f.speed)
                        for f in res.flights], tmp_path)
    again = rp.simulate(p.updated({"window": res.window_end}), flights=back, law="none")
    inside = [i.min_separation for i in again.incidents
              if res.window_start <= i.t_min <= res.window_end]
    assert abs(min(inside) - res.metrics.min_separation) < 0.01


def test_cli_export_reads_back(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--export-scn writes the run's traffic: CREs, DESTs, the PAN origin, one level."""
    out = tmp_path / "traffic.scn"
    assert main(["--density", "5", "--window", "200", "--export-scn", str(out),
                 "--scn-ref", "10,20", "--scn-level", "300", "--quiet"]) == 0
    text = out.read_text()
    assert text.count(">CRE ") == text.count(">DEST ") >= 5  # with the replacements
    assert "00:00:00.00>PAN 10.0000000000,20.0000000000" in text
    assert all(",FL300," in ln for ln in text.splitlines() if ">CRE " in ln)
    assert len(read(out)[0]) == text.count(">CRE ")
    assert main(["--density", "5", "--runs", "2", "--export-scn", str(out)]) == 2
    assert "--runs 1" in capsys.readouterr().err


def test_peer_benchmark_without_bluesky(monkeypatch: pytest.MonkeyPatch,
                                        capsys: pytest.CaptureFixture[str]) -> None:
    """Without BlueSky installed the peer benchmark says so in one line and exits 0."""
    import importlib.util

    from benchmarks import vs_bluesky

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "bluesky" else real(name, *a))
    assert vs_bluesky.main(["--no-write"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") == 1
    assert "BlueSky is not installed" in out


@pytest.mark.parametrize(("args", "message"), [
    (["--scenario", str(DATA / "mixed.scn"), "--scn-band", "FL300"], "--scn-band expects"),
    (["--scenario", str(DATA / "mixed.scn"), "--scn-band", "FL340:FL300"], "LOW <= HIGH"),
    (["--scn-band", "0:1000"], "needs --scenario FILE.scn"),
    (["--scn-ref", "10,20"], "need --export-scn"),
    (["--export-scn", "x.scn", "--scn-ref", "95,0"], "--scn-ref expects"),
    (["--export-scn", "x.scn", "--scn-level", "900"], "--scn-level must be"),
    (["--export-scn", "/nonexistent-folder/x.scn"], "cannot write"),
])
def test_cli_bad_scn_options(capsys: pytest.CaptureFixture[str], args: list[str],
                             message: str) -> None:
    """Bad BlueSky options are exit 2 with one line, before any run."""
    assert main([*args, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert message in err


def test_cli_band_flies_the_band(capsys: pytest.CaptureFixture[str]) -> None:
    """--scn-band flies only the flights created in the band, and notes how many."""
    assert main(["--scenario", str(DATA / "mixed.scn"), "--scn-band", "FL300:FL350",
                 "--law", "none", "--json", "--quiet"]) == 0
    captured = capsys.readouterr()
    assert '"spawned": 1' in captured.out
    assert "kept the 1 of 3 flights" in captured.err
