"""Movies of a run (ripna_events.app.movie): frame count, and aircraft where the engine puts them.

These need the 'movie' extra (matplotlib, Pillow, imageio-ffmpeg). Without it they are
skipped with the reason; under CI (the CI variable set) they fail instead, so CI can never
skip them silently. The checks of the command line's bad input need no extra.
"""

from __future__ import annotations

import importlib.util
import itertools
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import ripna_events as rp
from ripna_events.app.cli import main

from .common import chain_poses

RUN = rp.Params(density=20)
SEED = 3  # one counted near miss and two in the ramp-up


def need_extra(mp4: bool = False) -> None:
    """Skip (fail under CI) unless the movie extra is installed."""
    names = ["matplotlib", "PIL"] + (["imageio_ffmpeg"] if mp4 else [])
    absent = [n for n in names if importlib.util.find_spec(n) is None]
    if absent:
        reason = (f"the 'movie' extra is not installed (pip install -e '.[movie]'); "
                  f"missing {', '.join(absent)}")
        if os.environ.get("CI"):
            pytest.fail(f"CI must run the movie tests, but {reason}")
        pytest.skip(reason)


@pytest.fixture(scope="module")
def run() -> rp.RunResult:
    """Density 20, seed 3, recorded."""
    return rp.simulate(RUN, seed=SEED, record=True)


def hex_rgb(colour: str) -> tuple[int, int, int]:
    """'#rrggbb' as integers."""
    return int(colour[1:3], 16), int(colour[3:5], 16), int(colour[5:7], 16)


def lonely(run: rp.RunResult, t: float, gap: float) -> int:
    """An aircraft airborne at t with no other within ``gap`` mi (a pixel only it colours)."""
    poses = chain_poses(run.chains or {}, t)
    for ident, (x, y, _) in sorted(poses.items()):
        if all(math.hypot(x - u, y - v) > gap for j, (u, v, _) in poses.items() if j != ident):
            return ident
    raise AssertionError("no lonely aircraft")


def test_frame_times_step_by_speed_over_fps() -> None:
    """Frame k is at start + k speed / fps, up to the end of the range."""
    from ripna_events.app.movie import frame_times

    times = frame_times(100.0, 160.0, 30.0, 20)
    assert len(times) == 41
    assert times[0] == 100.0
    assert abs(times[-1] - 160.0) <= 1e-9
    assert max(abs(b - a - 1.5) for a, b in itertools.pairwise(times)) <= 1e-9


def test_gif_has_one_frame_per_time_and_shows_the_aircraft(run: rp.RunResult,
                                                           tmp_path: Path) -> None:
    """A GIF over 100-130 s at 30x has 21 frames; frame 10 has a dot where the engine puts it."""
    need_extra()
    from PIL import Image

    from ripna_events.app.movie import MODE_COLOURS, Movie, write_movie

    out = write_movie(run, tmp_path / "run.gif", 100.0, 130.0, speed=30.0, fps=20, size_px=360)
    frames = Image.open(out)
    assert frames.n_frames == 21
    assert frames.size == (360, 360)
    t = 100.0 + 10 * 1.5
    frames.seek(10)
    rgb = frames.convert("RGB")
    movie = Movie(run, size_px=360)
    frame = movie.draw(t)
    ident = lonely(run, t, 14.0)
    x, y, _ = chain_poses(run.chains or {}, t)[ident]
    k = frame.ids.index(ident)
    assert math.hypot(frame.xy[k][0] - x, frame.xy[k][1] - y) <= 1e-9
    # the figure's pixel of the engine's position (matplotlib's y axis points up)
    px, py = movie.ax.transData.transform((x, y))
    height = movie.figure.bbox.height
    got = rgb.getpixel((round(px - 0.5), round(height - py - 0.5)))
    assert isinstance(got, tuple)
    want = hex_rgb(MODE_COLOURS[frame.modes[k]])
    assert max(abs(g - w) for g, w in zip(got, want, strict=True)) <= 24, (got, want)
    # and a pixel 12 mi away, where no aircraft is, is not that colour
    px2, py2 = movie.ax.transData.transform((x + 12.0, y))
    far = rgb.getpixel((round(px2 - 0.5), round(height - py2 - 0.5)))
    assert isinstance(far, tuple)
    assert max(abs(g - w) for g, w in zip(far, want, strict=True)) > 24


def test_every_frame_draws_the_engine_positions(run: rp.RunResult) -> None:
    """At any time the frame's dots are the airborne aircraft at their closed-form positions."""
    need_extra()
    from ripna_events.app.movie import Movie

    movie = Movie(run)
    for t in (0.0, 17.25, 95.0, 1234.5, run.window_end):
        frame = movie.draw(t)
        want = chain_poses(run.chains or {}, t)
        assert sorted(frame.ids) == sorted(want)
        for ident, (x, y) in zip(frame.ids, frame.xy, strict=True):
            assert math.hypot(x - want[ident][0], y - want[ident][1]) <= 1e-9, (t, ident)
    inc = run.incidents[0]
    assert (inc.a, inc.b) in movie.draw(0.5 * (inc.start + inc.end)).pairs


def test_mp4_has_one_frame_per_time(run: rp.RunResult, tmp_path: Path) -> None:
    """An MP4 through imageio-ffmpeg's binary has the frames of its range and speed."""
    need_extra(mp4=True)
    import imageio_ffmpeg

    from ripna_events.app.movie import write_movie

    out = write_movie(run, tmp_path / "run.mp4", 100.0, 130.0, speed=30.0, fps=20,
                      size_px=360)
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == 21


def test_cli_writes_a_gif_with_a_progress_bar(tmp_path: Path,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """--replay run.gif --movie-range 100:104 --movie-speed 20: 5 frames, a bar on stderr."""
    need_extra()
    from PIL import Image

    out = tmp_path / "run.gif"
    assert main(["--density", "20", "--seed", "3", "--replay", str(out),
                 "--movie-range", "100:104", "--movie-speed", "20"]) == 0
    _, err = capsys.readouterr()
    assert Image.open(out).n_frames == 5
    assert "movie run.gif" in err
    assert "frame" in err


@pytest.mark.parametrize(("args", "words"), [
    (["--replay", "x.gif", "--movie-range", "9:3"], "--movie-range"),
    (["--replay", "x.gif", "--movie-range", "abc"], "--movie-range"),
    (["--replay", "x.mp4", "--movie-speed", "0"], "--movie-speed"),
    (["--replay", "x.html", "--movie-speed", "10"], "need --replay FILE.mp4"),
])
def test_cli_bad_movie_options_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                      args: list[str], words: str) -> None:
    """A bad movie option: one line on stderr naming it, exit 2, nothing written."""
    args = [a if not a.startswith("x.") else str(tmp_path / a) for a in args]
    assert main(["--density", "5", "--quiet", *args]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert len(err.strip().splitlines()) == 1
    assert words in err
    assert list(tmp_path.iterdir()) == []


def test_cli_without_the_extra_names_it(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                        monkeypatch: pytest.MonkeyPatch) -> None:
    """Without imageio-ffmpeg an MP4 gets one line naming the 'movie' extra, exit 2."""
    real = importlib.util.find_spec

    def find_spec(name: str, *args: Any) -> Any:
        return None if name == "imageio_ffmpeg" else real(name, *args)

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    assert main(["--density", "5", "--quiet", "--replay", str(tmp_path / "run.mp4")]) == 2
    _, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert "'movie' extra" in lines[0]
    assert "imageio_ffmpeg" in lines[0]
    assert list(tmp_path.iterdir()) == []


def test_command_line_leaves_the_movie_module_out() -> None:
    """The command line imports the movie module (and matplotlib) only for a movie."""
    code = ("import sys; from ripna_events.app.cli import main; "
            "main(['--density', '3', '--window', '30', '--quiet']); "
            "print('ripna_events.app.movie' in sys.modules, 'matplotlib' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip().splitlines()[-1] == "False False"


def test_missing_extra_skips_here_and_fails_under_ci(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without the extra the movie tests skip, except under CI, where they fail."""
    real = importlib.util.find_spec

    def find_spec(name: str, *args: Any) -> Any:
        return None if name == "PIL" else real(name, *args)

    monkeypatch.setattr(importlib.util, "find_spec", find_spec)
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="'movie' extra"):
        need_extra()
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match="'movie' extra"):
        need_extra()
