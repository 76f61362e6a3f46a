"""The replay page in a real browser: headless Chromium driven through selenium.

The page is asked, through its documented hook ``window.replay``, for the positions it
computes, and they are compared with the engine's. Without Chromium, chromedriver or
selenium the tests are skipped with the reason; under CI (the CI variable set) they fail
instead, so CI can never skip them silently.
"""

from __future__ import annotations

import math
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

import ripna_events as rp

from .common import chain_poses
from .test_viewer import angle_gap, check_times, recorded

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--window-size=1280,800")


def missing(reason: str) -> None:
    """No browser here: skip with the reason, or fail when running under CI."""
    if os.environ.get("CI"):
        pytest.fail(f"CI must run the browser tests, but: {reason}")
    pytest.skip(reason)


def _why_not() -> str | None:
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install '.[test]')"
    if not any(shutil.which(b) for b in BROWSERS) or not shutil.which("chromedriver"):
        return ("no Chromium with chromedriver on PATH "
                "(Debian: apt-get install chromium chromium-driver)")
    return None


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    """One headless Chromium for the module, with a fresh profile; None if unavailable."""
    if _why_not() is not None:
        yield None
        return
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = next(str(shutil.which(b)) for b in BROWSERS if shutil.which(b))
    profile = tempfile.mkdtemp(prefix="replay-test-profile-")
    for flag in (*FLAGS, f"--user-data-dir={profile}"):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(options=options, service=Service(shutil.which("chromedriver")))
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def need(browser: Any) -> Any:
    """The driver, or skip / fail (under CI) saying why there is none."""
    if browser is None:
        missing(_why_not() or "the browser did not start")
    return browser


def open_page(driver: Any, path: Path) -> None:
    """Load a replay page and wait until its data is decoded."""
    driver.get(path.resolve().as_uri())
    err = driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "window.replay.ready.then(() => done(null), (e) => done(String(e)));")
    assert err is None, err


def console_errors(driver: Any) -> list[dict[str, Any]]:
    """Console entries at level SEVERE since the last call."""
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


@pytest.mark.parametrize("kind", ["event-scenario", "event-random", "stepped-random"])
def test_browser_positions_match_the_engine(browser: Any, tmp_path: Path, kind: str) -> None:
    """window.replay.positionsAt(t) gives the engine's poses to 1e-6 mi, loading nothing."""
    driver = need(browser)
    res = recorded(kind)
    assert res.chains is not None
    path = rp.write_replay(res, tmp_path / "run.html")
    open_page(driver, path)
    times = check_times(res, 25)
    pages = driver.execute_script(
        "return arguments[0].map((t) => window.replay.positionsAt(t));", times)
    for t, page in zip(times, pages, strict=True):
        want = chain_poses(res.chains, t)
        got = {int(k): v for k, v in page.items()}
        assert set(got) == set(want), t
        for ident, (x, y, psi) in want.items():
            gx, gy, gpsi = got[ident]
            assert math.hypot(gx - x, gy - y) <= 1e-6, (t, ident)
            assert angle_gap(gpsi, psi) <= 1e-6, (t, ident)
            assert -math.pi < gpsi <= math.pi, (t, ident)
    assert driver.execute_script("return performance.getEntriesByType('resource').length") == 0
    assert console_errors(driver) == []


def test_clicking_an_incident_jumps_to_its_start(browser: Any, tmp_path: Path) -> None:
    """A click on an incident's row sets the time to its start and highlights its pair."""
    driver = need(browser)
    from selenium.webdriver.common.by import By

    res = recorded("event-random")
    assert len(res.incidents) >= 2
    open_page(driver, rp.write_replay(res, tmp_path / "run.html"))
    rows = driver.find_elements(By.CSS_SELECTOR, "#incidents tbody tr")
    assert len(rows) == len(res.incidents)
    for k in (1, 0):
        inc = res.incidents[k]
        rows[k].click()
        t = driver.execute_script("return window.replay.time();")
        assert abs(t - inc.start) <= 1e-9
        assert driver.execute_script("return window.replay.highlighted();") == [inc.a, inc.b]
        assert driver.execute_script("return window.replay.selected();") == inc.a
        assert "selected" in (rows[k].get_attribute("class") or "")
        both = driver.execute_script("return window.replay.positionsAt(arguments[0]);", t)
        (xa, ya, _), (xb, yb, _) = both[str(inc.a)], both[str(inc.b)]
        assert math.hypot(xb - xa, yb - ya) <= res.params["near_miss"] + 1e-6
    assert console_errors(driver) == []


def test_clicking_an_aircraft_shows_what_it_is_doing(browser: Any, tmp_path: Path) -> None:
    """A click on an aircraft selects it; the panel shows its id, mode, threat and times."""
    driver = need(browser)
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    res = recorded("event-scenario")
    assert res.modes is not None
    open_page(driver, rp.write_replay(res, tmp_path / "run.html"))
    # a moment when someone avoids someone, so that a threat is on show
    t = 1.0 + min(t0 for log in res.modes.values() for t0, m, _ in log if m == "avoid")
    driver.execute_script("window.replay.setTime(arguments[0]);", t)
    threats = []
    canvas = driver.find_element(By.ID, "view")
    for ident, (x, y, _) in chain_poses(res.chains or {}, t).items():
        px, py = driver.execute_script("return window.replay.screenOf(arguments[0], "
                                       "arguments[1]);", x, y)
        ActionChains(driver).move_to_element_with_offset(
            canvas, px - canvas.size["width"] / 2, py - canvas.size["height"] / 2).click().perform()
        assert driver.execute_script("return window.replay.selected();") == ident
        mode, threat = next((m, th) for t0, m, th in reversed(res.modes[ident]) if t0 <= t)
        threats.append(threat)
        assert driver.execute_script("return window.replay.modeAt(arguments[0], arguments[1]);",
                                     ident, t) == [mode, threat]
        panel = driver.find_element(By.ID, "info").text
        flight = next(f for f in res.flights if f.ident == ident)
        for words in (f"aircraft {ident}", f"mode {mode}", f"ideal time {flight.t_ideal:.1f} s",
                      f"flight time {t - flight.spawn_time:.1f} s",
                      f"threat {f'aircraft {threat}' if threat >= 0 else 'none'}"):
            assert words in panel.replace("\n", " "), (words, panel)
    assert len(threats) == 3
    assert max(threats) >= 0
    assert console_errors(driver) == []


def test_keyboard_plays_pauses_and_steps(browser: Any, tmp_path: Path) -> None:
    """Space toggles play, also after a click on play; the right arrow steps 1 s."""
    driver = need(browser)
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys

    open_page(driver, rp.write_replay(recorded("event-scenario"), tmp_path / "run.html"))
    body = driver.find_element(By.TAG_NAME, "body")
    body.send_keys(Keys.SPACE)
    assert driver.execute_script("return window.replay.playing();") is True
    body.send_keys(Keys.SPACE)
    assert driver.execute_script("return window.replay.playing();") is False
    driver.find_element(By.ID, "play").click()
    assert driver.execute_script("return window.replay.playing();") is True
    body.send_keys(Keys.SPACE)
    assert driver.execute_script("return window.replay.playing();") is False
    driver.execute_script("window.replay.setTime(100);")
    body.send_keys(Keys.ARROW_RIGHT)
    assert driver.execute_script("return window.replay.time();") == 101
    assert console_errors(driver) == []


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_counted_incidents_are_the_runs_near_misses(browser: Any, tmp_path: Path,
                                                    seed: int) -> None:
    """The page counts the run's near misses and shows each counted one's in-window minimum."""
    driver = need(browser)
    from selenium.webdriver.common.by import By

    res = rp.simulate(rp.Params(density=20), seed=seed, record=True)
    open_page(driver, rp.write_replay(res, tmp_path / "run.html"))
    page = driver.execute_script("return window.replay.incidents;")
    assert len(page) == len(res.incidents)
    flags = [bool(i["counted"]) for i in page]
    ws, we = res.window_start, res.window_end
    assert flags == [i.start < we and i.end > ws for i in res.incidents]
    assert sum(flags) == res.metrics.near_misses
    assert driver.execute_script("return window.replay.counted;") == res.metrics.near_misses
    heading = driver.find_element(By.ID, "incidents-title").text
    assert heading.startswith(f"Near misses: {res.metrics.near_misses} counted")
    # the closest approach inside the window belongs to a counted incident (it is below
    # near_miss), so the least in-window minimum is the run's minimum separation
    lows = [i["window_min_separation"] for i in page if i["counted"]]
    assert res.metrics.min_separation is not None
    assert abs(min(lows) - res.metrics.min_separation) <= 1e-9
    rows = driver.find_elements(By.CSS_SELECTOR, "#incidents tbody tr")
    for row, inc in zip(rows, page, strict=True):
        cells = [c.text for c in row.find_elements(By.TAG_NAME, "td")]
        low = inc["window_min_separation"] if inc["counted"] else inc["min_separation"]
        assert cells[3:5] == [f"{low:.3f}", "in" if inc["counted"] else "out"]
    assert console_errors(driver) == []


def test_seed_3_lists_one_counted_of_three(browser: Any, tmp_path: Path) -> None:
    """Density 20, seed 3: one counted incident of three, shown at 4.871 mi, not 4.824."""
    driver = need(browser)
    from selenium.webdriver.common.by import By

    res = rp.simulate(rp.Params(density=20), seed=3, record=True)
    assert (len(res.incidents), res.metrics.near_misses) == (3, 1)
    open_page(driver, rp.write_replay(res, tmp_path / "run.html"))
    heading = driver.find_element(By.ID, "incidents-title").text
    assert heading == "Near misses: 1 counted (2 more outside the measurement window)"
    first = driver.find_elements(By.CSS_SELECTOR, "#incidents tbody tr")[0].text.split()
    assert "4.871" in first
    assert "in" in first
    assert f"{res.incidents[0].min_separation:.3f}" == "4.824"


def test_page_opens_at_the_window_start(browser: Any, tmp_path: Path) -> None:
    """Without a fragment the page opens at the measurement window's start."""
    driver = need(browser)
    res = recorded("event-random")
    open_page(driver, rp.write_replay(res, tmp_path / "run.html"))
    assert res.window_start > res.flights[0].spawn_time
    assert driver.execute_script("return window.replay.time();") == res.window_start
    assert driver.execute_script("return window.replay.windowStart;") == res.window_start


def test_url_fragment_opens_the_page_there(browser: Any, tmp_path: Path) -> None:
    """#t=SECONDS opens at that time; &incident=K also selects incident K and zooms on it."""
    driver = need(browser)
    res = recorded("event-random")
    path = rp.write_replay(res, tmp_path / "run.html")
    driver.get(path.resolve().as_uri() + "#t=123.25")
    open_page_loaded(driver)
    assert driver.execute_script("return window.replay.time();") == 123.25
    assert driver.execute_script("return window.replay.selectedIncident();") == -1
    inc = res.incidents[1]
    at = 0.5 * (inc.start + inc.end)
    driver.get(path.resolve().as_uri() + f"#t={at!r}&incident=1")
    driver.refresh()
    open_page_loaded(driver)
    assert driver.execute_script("return window.replay.time();") == at
    assert driver.execute_script("return window.replay.selectedIncident();") == 1
    assert driver.execute_script("return window.replay.highlighted();") == [inc.a, inc.b]
    assert driver.execute_script("return window.replay.fragment();") == \
        f"t={round(at, 3)!r}&incident=1"
    # a change of the fragment in an open page moves it too
    later = res.window_start + 10.0
    driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "window.addEventListener('hashchange', () => setTimeout(done, 0), {once: true});"
        "location.hash = 't=' + arguments[0];", later)
    assert driver.execute_script("return window.replay.time();") == later
    assert console_errors(driver) == []


def open_page_loaded(driver: Any) -> None:
    """Wait until the page the driver has open has decoded its data."""
    err = driver.execute_async_script(
        "const done = arguments[arguments.length - 1];"
        "window.replay.ready.then(() => done(null), (e) => done(String(e)));")
    assert err is None, err


def test_clicking_an_incident_zooms_to_the_pair(browser: Any, tmp_path: Path) -> None:
    """After a click on an incident the view is centred on the pair, a few near_miss wide."""
    driver = need(browser)
    from selenium.webdriver.common.by import By

    res = recorded("event-random")
    open_page(driver, rp.write_replay(res, tmp_path / "run.html"))
    full = driver.execute_script("return window.replay.view();")
    rows = driver.find_elements(By.CSS_SELECTOR, "#incidents tbody tr")
    near = res.params["near_miss"]
    canvas = driver.find_element(By.ID, "view").size
    for k in (1, 0):
        inc = res.incidents[k]
        rows[k].click()
        both = chain_poses(res.chains or {}, inc.start)
        (xa, ya, _), (xb, yb, _) = both[inc.a], both[inc.b]
        view = driver.execute_script("return window.replay.view();")
        assert math.hypot(view["cx"] - (xa + xb) / 2, view["cy"] - (ya + yb) / 2) <= 1e-9
        assert abs(view["width"] - max(8 * near, 3 * math.hypot(xb - xa, yb - ya))) <= 1e-9
        assert view["width"] < full["width"] / 4
        for x, y in ((xa, ya), (xb, yb)):
            px, py = driver.execute_script(
                "return window.replay.screenOf(arguments[0], arguments[1]);", x, y)
            assert 0 < px < canvas["width"]
            assert 0 < py < canvas["height"]
    assert console_errors(driver) == []


def test_trails_take_the_mode_of_each_moment(browser: Any, tmp_path: Path) -> None:
    """A trail is cut where the recorded mode changes, each part in the mode flown then."""
    driver = need(browser)
    res = recorded("event-scenario")
    assert res.modes is not None
    open_page(driver, rp.write_replay(res, tmp_path / "run.html"))
    ident = next(i for i, log in res.modes.items() if any(m == "avoid" for _, m, _ in log))
    log = res.modes[ident]
    t0, t1 = log[0][0], log[-1][0] + 5.0
    spans = driver.execute_script("return window.replay.modeSpans(arguments[0], arguments[1], "
                                  "arguments[2]);", ident, t0, t1)
    # the oracle: the log's mode changes, merged where the mode stays the same
    want: list[list[Any]] = []
    for k, (t, mode, _) in enumerate(log):
        end = log[k + 1][0] if k + 1 < len(log) else t1
        if want and want[-1][2] == mode:
            want[-1][1] = end
        elif end > t:
            want.append([t, end, mode])
    assert spans == want
    assert len({m for _, _, m in spans}) >= 2


def test_hovering_an_aircraft_labels_it(browser: Any, tmp_path: Path) -> None:
    """With the pointer on an aircraft the page labels that one; off the map, none."""
    driver = need(browser)
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    res = recorded("event-scenario")
    open_page(driver, rp.write_replay(res, tmp_path / "run.html"))
    t = 30.0
    driver.execute_script("window.replay.setTime(arguments[0]);", t)
    canvas = driver.find_element(By.ID, "view")
    for ident, (x, y, _) in chain_poses(res.chains or {}, t).items():
        px, py = driver.execute_script("return window.replay.screenOf(arguments[0], "
                                       "arguments[1]);", x, y)
        ActionChains(driver).move_to_element_with_offset(
            canvas, px - canvas.size["width"] / 2, py - canvas.size["height"] / 2).perform()
        assert driver.execute_script("return window.replay.hovered();") == ident
    ActionChains(driver).move_to_element(driver.find_element(By.ID, "legend")).perform()
    assert driver.execute_script("return window.replay.hovered();") is None
    assert console_errors(driver) == []


def test_scale_bar_is_true_to_the_map(browser: Any, tmp_path: Path) -> None:
    """The scale bar's length in px is its miles as drawn on the map, a 1-2-5 length."""
    driver = need(browser)
    open_page(driver, rp.write_replay(recorded("event-random"), tmp_path / "run.html"))
    for width in (400.0, 37.0, 3.0):
        driver.execute_script("window.replay.zoomTo(0, 0, arguments[0]);", width)
        miles, px = driver.execute_script("return window.replay.scaleBar();")
        (x0, _), (x1, _) = driver.execute_script(
            "return [window.replay.screenOf(0, 0), window.replay.screenOf(arguments[0], 0)];",
            miles)
        assert abs((x1 - x0) - px) <= 1e-9
        assert 56 <= px <= 140
        mant = miles / 10 ** math.floor(math.log10(miles) + 1e-12)
        assert min(abs(mant - m) for m in (1, 2, 5)) <= 1e-9


def test_missing_browser_skips_here_and_fails_under_ci(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without a browser the tests skip, except under CI, where they fail."""
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="no browser"):
        missing("no browser")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="no browser"):
        missing("no browser")
