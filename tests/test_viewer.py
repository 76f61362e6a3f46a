"""The replay page's data: decoded here and evaluated with the page's own formulas.

The decoder and the position formula below are transcribed from the page's script
(ripna_events/app/viewer_page.js, documented in docs/replay.md), not taken from the engine,
so these tests check that the page, evaluated as the page evaluates it, gives the
engine's positions. Runs are tiny; the density-60 size check is marked slow.
"""

from __future__ import annotations

import base64
import bisect
import doctest
import json
import math
import re
import subprocess
import sys
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import ripna_events as rp
from ripna_events.app import viewer
from ripna_events.app.cli import main
from ripna_events.app.runner import run_one

from .common import chain_poses

SMALL = rp.Params(density=10, window=120.0)
SCENARIO = {"flights": [
    {"x": -40, "y": 0, "dest_x": 40, "dest_y": 0},
    {"x": 40, "y": 1, "dest_x": -40, "dest_y": 1},
    {"x": 0, "y": -40, "dest_x": 0, "dest_y": 40, "spawn_time": 20},
]}


def scenario_flights() -> list[rp.Flight]:
    """The tiny three-aircraft scenario as flights."""
    from ripna_events.model.scenario import flights_from_records

    return flights_from_records(SCENARIO["flights"])


# ---------------------------------------------------------------------------------------
# the page's decoder and position formula, transcribed from viewer_page.js
# ---------------------------------------------------------------------------------------

DATA = re.compile(r'<script type="application/json" id="replay-data">(.*?)</script>', re.S)


def page_document(html: str) -> dict[str, Any]:
    """The JSON document embedded in a replay page."""
    match = DATA.search(html)
    assert match is not None, "no replay-data element"
    return json.loads(match.group(1))


def column(text: str, dtype: str) -> np.ndarray:
    """decodeColumn: base64, inflate, un-shuffle the bytes, read little-endian values."""
    shuffled = np.frombuffer(zlib.decompress(base64.b64decode(text)), np.uint8)
    size = np.dtype(dtype).itemsize
    return shuffled.reshape(size, -1).T.copy().view(dtype).ravel()


def wrap(a: float) -> float:
    """The page's wrap takes an angle to (-pi, pi].

    JavaScript's % keeps the sign of the dividend, as math.fmod does.
    """
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


class Page:
    """A decoded page: its document and its columns, evaluated as the script does."""

    def __init__(self, html: str):
        self.doc = page_document(html)
        cols = self.doc["columns"]
        self.t0, self.a, self.b, self.c, self.r, self.v, self.mt = (
            column(cols[k], "<f8") for k in ("t0", "a", "b", "c", "r", "v", "mode_t"))
        self.kind = column(cols["kind"], "i1")
        self.mcode = column(cols["mode_code"], "i1")
        self.mthreat = column(cols["mode_threat"], "<i4")
        self.t0_list = self.t0.tolist()
        ac = self.doc["aircraft"]
        self.ids, self.end, self.off = ac["ids"], ac["end"], ac["seg_offset"]
        self.moff = ac["mode_offset"]

    def pose_on_segment(self, k: int, t: float) -> tuple[float, float, float]:
        """poseOnSegment(k, t)."""
        kind = int(self.kind[k])
        a, b, c, v, t0 = float(self.a[k]), float(self.b[k]), float(self.c[k]), \
            float(self.v[k]), self.t0_list[k]
        if kind == 0:
            d = v * (t - t0)
            return a + d * math.cos(c), b + d * math.sin(c), wrap(c)
        r = float(self.r[k])
        th = c + kind * v / r * (t - t0)
        return a + r * math.cos(th), b + r * math.sin(th), wrap(th + kind * math.pi / 2)

    def positions_at(self, t: float) -> dict[int, tuple[float, float, float]]:
        """positionsAt(t): every aircraft airborne at t, by id."""
        out = {}
        for i, ident in enumerate(self.ids):
            lo, hi = self.off[i], self.off[i + 1]
            if not self.t0_list[lo] <= t <= self.end[i]:
                continue
            k = bisect.bisect_right(self.t0_list, t, lo, hi) - 1
            out[ident] = self.pose_on_segment(k, t)
        return out

    def mode_log(self, i: int) -> list[tuple[float, str, int]]:
        """Aircraft i's (time, mode, threat) entries."""
        names = self.doc["mode_names"]
        return [(float(self.mt[k]), names[int(self.mcode[k])], int(self.mthreat[k]))
                for k in range(self.moff[i], self.moff[i + 1])]


def angle_gap(a: float, b: float) -> float:
    """|a - b| modulo 2 pi, in rad."""
    return abs(math.remainder(a - b, 2.0 * math.pi))


def check_times(res: rp.RunResult, n: int = 60) -> list[float]:
    """Random times over the run, plus segment joints, spawns and chain ends."""
    assert res.chains is not None
    starts = [c[0][1] for c in res.chains.values() if c]
    ends = [c[-1][2] for c in res.chains.values() if c]
    rng = np.random.default_rng(11)
    joints = [t0 for c in res.chains.values() for _, t0, _ in c[1:4]]
    return [*rng.uniform(min(starts), max(ends), n).tolist(), *joints, *starts, *ends]


def assert_page_matches(res: rp.RunResult, page: Page, tol: float = 1e-9) -> None:
    """The page's positions equal the engine's at every check time, same aircraft."""
    assert res.chains is not None
    for t in check_times(res):
        want = chain_poses(res.chains, t)
        got = page.positions_at(t)
        assert set(got) == set(want), t
        for ident, (x, y, psi) in want.items():
            gx, gy, gpsi = got[ident]
            assert math.hypot(gx - x, gy - y) <= tol, (t, ident)
            assert angle_gap(gpsi, psi) <= tol, (t, ident)
            assert -math.pi < gpsi <= math.pi, (t, ident)


def recorded(kind: str) -> rp.RunResult:
    """A small recorded run: random flights or the scenario, either engine."""
    if kind == "event-random":
        return rp.simulate(SMALL, seed=3, record=True)
    if kind == "event-scenario":
        return rp.simulate(rp.Params(), flights=scenario_flights(), record=True)
    return run_one(SMALL, 3, "ripna", "stepped", record=True)


# ---------------------------------------------------------------------------------------
# the data
# ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("kind", ["event-random", "event-scenario", "stepped-random"])
def test_page_data_gives_the_engine_positions(tmp_path: Path, kind: str) -> None:
    """Decoded and evaluated as the page does, the data gives the engine's poses to 1e-9 mi."""
    res = recorded(kind)
    path = rp.write_replay(res, tmp_path / "run.html")
    assert_page_matches(res, Page(path.read_text(encoding="utf-8")))


def test_page_data_holds_the_mode_log(tmp_path: Path) -> None:
    """Every aircraft's (time, mode, threat) log is in the page, exactly."""
    res = recorded("event-random")
    page = Page(rp.write_replay(res, tmp_path / "run.html").read_text(encoding="utf-8"))
    assert res.modes is not None
    for i, ident in enumerate(page.ids):
        assert page.mode_log(i) == list(res.modes[ident])
    assert any(m == "avoid" for log in res.modes.values() for _, m, _ in log)


def test_page_data_holds_incidents_flights_and_the_run(tmp_path: Path) -> None:
    """Incidents, flights, engine, law, seed and window are embedded as the run reports."""
    res = recorded("stepped-random")
    doc = Page(rp.write_replay(res, tmp_path / "run.html").read_text(encoding="utf-8")).doc
    detail = res.to_dict(detail=True)
    assert res.incidents
    extra = ("counted", "window_min_separation", "window_t_min")
    assert [{k: v for k, v in i.items() if k not in extra} for i in doc["incidents"]] == \
        detail["incidents"]
    assert doc["flights"] == detail["flights"]
    assert (doc["engine"], doc["law"], doc["seed"], doc["dt"]) == ("stepped", "ripna", 3,
                                                                     SMALL.dt)
    assert (doc["window_start"], doc["window_end"]) == (res.window_start, res.window_end)


def test_page_is_self_contained(tmp_path: Path) -> None:
    """The page references no file or URL and its content policy forbids loading any."""
    html = rp.write_replay(recorded("event-scenario"), tmp_path / "run.html").read_text(
        encoding="utf-8")
    assert "default-src 'none'" in html
    refs = re.findall(r"""\b(?:src|href)\s*=\s*["']([^"']*)""", html)
    assert all(ref.startswith("data:") for ref in refs), refs
    assert not re.search(r"https?://|@import|url\(", html)
    assert html.count("<script") == 2
    assert "/*REPLAY_" not in html


def test_replay_needs_a_recorded_run(tmp_path: Path) -> None:
    """A run without record=True is refused with a ValueError that says what to do."""
    res = rp.simulate(rp.Params(), flights=scenario_flights())
    with pytest.raises(ValueError, match="record=True"):
        rp.write_replay(res, tmp_path / "run.html")


def test_package_import_leaves_the_viewer_out() -> None:
    """Importing ripna_events does not import the viewer module (it loads on demand)."""
    code = "import sys, ripna_events; print('ripna_events.app.viewer' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def test_doctests() -> None:
    """The viewer module's doctests pass."""
    assert doctest.testmod(viewer, raise_on_error=False).failed == 0


@pytest.mark.slow
def test_density_60_page_is_a_few_megabytes(tmp_path: Path) -> None:
    """A full density-60 window's page stays under 5 MB and still matches the engine."""
    res = rp.simulate(rp.Params(density=60), seed=0, record=True)
    path = rp.write_replay(res, tmp_path / "run.html")
    assert path.stat().st_size < 5_000_000
    assert_page_matches(res, Page(path.read_text(encoding="utf-8")))


# ---------------------------------------------------------------------------------------
# the command line
# ---------------------------------------------------------------------------------------

QUICK = ["--density", "10", "--window", "120", "--quiet"]


def test_cli_replay_writes_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--replay FILE writes the page of the run the table reports."""
    out = tmp_path / "run.html"
    assert main([*QUICK, "--seed", "3", "--replay", str(out)]) == 0
    capsys.readouterr()
    assert_page_matches(recorded("event-random"), Page(out.read_text(encoding="utf-8")))


def test_cli_replay_of_a_scenario(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """--scenario FILE --replay writes the scenario's page."""
    scenario = tmp_path / "three.json"
    scenario.write_text(json.dumps(SCENARIO), encoding="utf-8")
    out = tmp_path / "three.html"
    assert main(["--scenario", str(scenario), "--quiet", "--replay", str(out)]) == 0
    capsys.readouterr()
    assert_page_matches(recorded("event-scenario"), Page(out.read_text(encoding="utf-8")))


def test_cli_replay_one_file_per_seed_whatever_the_workers(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """With several runs each seed gets its own page, byte-identical for 1 and 2 workers."""
    argv = [*QUICK, "--density", "4", "--runs", "2", "--seed", "5"]
    for workers in ("1", "2"):
        (tmp_path / workers).mkdir()
        assert main([*argv, "--workers", workers,
                     "--replay", str(tmp_path / workers / "run.html")]) == 0
    capsys.readouterr()
    names = sorted(p.name for p in (tmp_path / "1").iterdir())
    assert names == ["run-seed5.html", "run-seed6.html"]
    for name in names:
        page = (tmp_path / "1" / name).read_bytes()
        assert page == (tmp_path / "2" / name).read_bytes()
        assert page_document(page.decode("utf-8"))["seed"] == int(name[8])


@pytest.mark.parametrize("where", ["folder", "missing parent"])
def test_cli_replay_bad_path_exits_2_before_running(
        tmp_path: Path, capsys: pytest.CaptureFixture[str], where: str) -> None:
    """A folder or a file in a missing folder: one stderr line, exit 2, nothing run."""
    target = tmp_path if where == "folder" else tmp_path / "nope" / "run.html"
    code = main([*QUICK, "--replay", str(target)])
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith("ripna_events: error: --replay")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(("engine", "seed"), [("event", 1), ("event", 3), ("stepped", 3)])
def test_counted_incidents_carry_the_runs_window_minimum(engine: str, seed: int) -> None:
    """Counted incidents number the run's near misses; the least in-window minimum is its own."""
    # density 20 with a 300 s window: the ramp-up's incidents as in the full run, quicker
    res = run_one(rp.Params(density=20, window=300.0), seed, "ripna", engine, record=True)
    doc = viewer.replay_data(res)
    counted = [i for i in doc["incidents"] if i["counted"]]
    assert len(counted) == res.metrics.near_misses > 0
    assert len(doc["incidents"]) > len(counted)  # some fall in the ramp-up
    for inc in doc["incidents"]:
        overlaps = inc["start"] < res.window_end and inc["end"] > res.window_start
        assert inc["counted"] == overlaps
        if overlaps:
            assert inc["window_min_separation"] >= inc["min_separation"] - 1e-12
            assert res.window_start <= inc["window_t_min"] <= res.window_end
        else:
            assert inc["window_min_separation"] is None
    assert res.metrics.min_separation is not None
    low = min(i["window_min_separation"] for i in counted)
    assert abs(low - res.metrics.min_separation) <= 1e-9
