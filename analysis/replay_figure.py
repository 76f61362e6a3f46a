"""Make the README's replay screenshot, as headless Chromium shows the replay page.

A density-40 run, seed 3, with a near miss selected.

The incident shown is, of those the run counts (they overlap the measurement window)
and that did not begin at a spawn, the one with the smallest in-window minimum (else the
closest of all). The page is opened on it through its link fragment
(``#t=SECONDS&incident=K``), near the incident's end by default (``--at``: a fraction of
the way from its start to its end), zoomed on the pair with 120 s trails, aircraft ids
and the R_des discs, so the picture shows how the pair got there.

Usage (the README's and docs/replay.md's figure)::

    python -m analysis.replay_figure --seed 1 --out docs/figures/replay.png

Needs selenium (the test extra) and Chromium with chromedriver on PATH. The page is
written beside the figure as a temporary file and removed afterwards; pass --keep to
keep it. Units: miles, seconds.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

import ripna_events as rp
from ripna_events.app.faults import guarded
from ripna_events.app.viewer import window_minimum

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--hide-scrollbars")


def main(argv: Sequence[str] | None = None) -> int:
    """Take the screenshot; returns an exit code."""
    return guarded("replay_figure", lambda: _main(argv))


def _main(argv: Sequence[str] | None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.replay_figure",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/figures/replay.png",
                    help="the screenshot, PNG (default docs/figures/replay.png)")
    ap.add_argument("--density", type=int, default=40,
                    help="aircraft airborne at once in the run shown (default 40)")
    ap.add_argument("--seed", type=int, default=3, help="the run's seed (default 3)")
    ap.add_argument("--size", default="1280,760",
                    help="browser window size in px, W,H (default 1280,760)")
    ap.add_argument("--at", type=float, default=0.9,
                    help="when to show the incident: 0 its start, 1 its end (default 0.9)")
    ap.add_argument("--width", type=float, default=80.0,
                    help="width of the view around the pair, mi (default 80)")
    ap.add_argument("--keep", action="store_true",
                    help="keep the replay page beside the figure, OUT with .html "
                         "(default: removed)")
    ns = ap.parse_args(argv)

    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    res = rp.simulate(rp.Params(density=ns.density), seed=ns.seed, record=True)
    if not res.incidents:
        print("no near miss in this run", file=sys.stderr)
        return 1
    def rank(k: int) -> tuple[bool, bool, float]:
        inc = res.incidents[k]
        low = window_minimum(res, inc)
        return low is None, inc.spawn_born, inc.min_separation if low is None else low[0]

    pick = min(range(len(res.incidents)), key=rank)
    inc = res.incidents[pick]
    at = inc.start + ns.at * (inc.end - inc.start)
    out = Path(ns.out)
    page = out.with_suffix(".html")
    rp.write_replay(res, page, f"ripna_events replay: density {ns.density}, law ripna, "
                               f"event engine, seed {ns.seed}")
    options = webdriver.ChromeOptions()
    chrome = shutil.which("chromium") or shutil.which("google-chrome")
    if chrome:
        options.binary_location = chrome
    profile = tempfile.mkdtemp(prefix="replay-figure-")
    for flag in (*FLAGS, f"--user-data-dir={profile}", f"--window-size={ns.size}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options, service=Service(shutil.which("chromedriver")))
    try:
        driver.get(f"{page.resolve().as_uri()}#t={at:.3f}&incident={pick}")
        driver.execute_async_script("window.replay.ready.then(arguments[0]);")
        driver.execute_script("const s = document.getElementById('trail'); s.value = '120';"
                              "s.dispatchEvent(new Event('change'));"
                              "window.replay.showIds(true);")
        at = driver.execute_script("return window.replay.time();")
        pos = driver.execute_script("return window.replay.positionsAt(arguments[0]);", at)
        (xa, ya, _), (xb, yb, _) = pos[str(inc.a)], pos[str(inc.b)]
        driver.execute_script("window.replay.zoomTo(arguments[0], arguments[1], arguments[2]);"
                              "document.getElementById('show-des').click();",
                              (xa + xb) / 2, (ya + yb) / 2, ns.width)
        driver.save_screenshot(str(out))
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)
        if not ns.keep:
            page.unlink()
    print(f"{out}: incident {inc.a}-{inc.b} from {inc.start:.2f} s to {inc.end:.2f} s, "
          f"closest {inc.min_separation:.3f} mi at {inc.t_min:.2f} s; shown at {at:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
