"""A movie of one recorded run, for talks: MP4 or GIF through matplotlib's animation writers.

``write_movie(result, "run.mp4")`` draws the run as the replay page does (docs/replay.md):
every position comes from the run's exact segment chains in closed form at the frame's
time, nothing is pre-sampled. A frame shows the spawn and destination circles, every
airborne aircraft as a dot with a heading tick coloured by its mode, trails coloured by
the mode flown at each point, the pairs in a near-miss incident joined by a line, a
scale bar and the time (with "ramp-up" before the measurement window opens).

Frame k shows the time ``start + k * speed / fps`` (s): ``speed`` simulated seconds per
second of video. GIFs are written by Pillow, MP4s (H.264) by the ffmpeg binary that the
imageio-ffmpeg package ships; nothing is downloaded. All of it is the optional extra
``movie`` (``pip install 'ripna_events[movie]'``); the package imports this module only
when a movie is asked for, and :func:`missing` tells, without importing them, whether
the extra is installed. Units: miles, seconds.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..engines.common import RunResult
from ..geometry.segments import Arc, Line, Segment

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "EXTRA", "FPS", "MODE_COLOURS", "OTHER_COLOUR", "PAIR_COLOUR", "SPEED", "SUFFIXES",
    "TRAIL", "TRAIL_STEP", "Frame", "Movie", "MovieError", "check_speed",
    "frame_times", "missing", "modes_at", "parse_range", "poses", "problem", "write_movie",
]

SUFFIXES = (".mp4", ".gif")
FPS = 20  # frames per second of video
SPEED = 60.0  # simulated seconds per second of video, unless asked otherwise
TRAIL = 60.0  # s of trail behind each aircraft
TRAIL_STEP = 1.0  # s between trail samples (each mode change is a sample too)
MODE_COLOURS = {"straight": "#4e79a7", "dubins": "#59a14f", "tail": "#9c6ade",
                "avoid": "#e15759"}
OTHER_COLOUR = "#8c8c8c"
PAIR_COLOUR = "#c2185b"
EXTRA = "movie"


class MovieError(ValueError):
    """A movie that cannot be made as asked (bad range or speed, or a missing extra)."""


def missing(path: str | Path) -> str | None:
    """Return a one-line reason why a movie at ``path`` cannot be written here, or None.

    A GIF needs matplotlib and Pillow, an MP4 also imageio-ffmpeg (its ffmpeg binary);
    all three come with the ``movie`` extra. Nothing is imported.
    """
    suffix = Path(path).suffix.lower()
    if suffix not in SUFFIXES:
        return f"a movie is an .mp4 or .gif file, got {Path(path).name!r}"
    needed = ["matplotlib", "PIL"] + (["imageio_ffmpeg"] if suffix == ".mp4" else [])
    absent = [name for name in needed if importlib.util.find_spec(name) is None]
    if absent:
        kind = "an MP4" if suffix == ".mp4" else "a GIF"
        return (f"{kind} movie needs the '{EXTRA}' extra "
                f"(pip install 'ripna_events[{EXTRA}]'); missing: {', '.join(absent)}")
    return None


def parse_range(text: str | None) -> tuple[float | None, float | None]:
    """Return the (start, end) in s of a range written ``T0:T1``; either side may be empty.

    >>> parse_range("300:900"), parse_range(":120"), parse_range(None)
    ((300.0, 900.0), (None, 120.0), (None, None))
    """
    if text is None:
        return None, None
    lo, sep, hi = text.partition(":")
    try:
        start = float(lo) if lo.strip() else None
        end = float(hi) if hi.strip() else None
    except ValueError:
        start = end = math.nan
    if not sep or any(v is not None and not math.isfinite(v) for v in (start, end)):
        raise MovieError(f"--movie-range expects T0:T1 in seconds (either may be left out), "
                         f"got {text!r}")
    if start is not None and end is not None and end <= start:
        raise MovieError(f"--movie-range: the end must come after the start, got {text!r}")
    return start, end


def check_speed(speed: float) -> float:
    """Return ``speed`` if it is a finite positive speed-up, else raise MovieError."""
    if not (math.isfinite(speed) and speed > 0):
        raise MovieError(f"--movie-speed must be a positive number of simulated seconds "
                         f"per second of video, got {speed}")
    return speed


def problem(path: str, range_text: str | None, speed: float | None) -> str | None:
    """Return the one-line reason why the command line's movie cannot be made, or None.

    ``path`` is --replay's file, ``range_text`` --movie-range, ``speed`` --movie-speed
    (None: the default). Checked before anything runs.
    """
    try:
        parse_range(range_text)
        check_speed(SPEED if speed is None else speed)
    except MovieError as exc:
        return str(exc)
    reason = missing(path)
    return f"--replay: {reason}" if reason else None


def frame_times(start: float, end: float, speed: float, fps: int = FPS) -> np.ndarray:
    """Return the times (s) of a movie's frames: start + k speed / fps up to end.

    >>> frame_times(0.0, 10.0, 5.0, 2).tolist()
    [0.0, 2.5, 5.0, 7.5, 10.0]
    """
    step = speed / fps
    n = math.floor((end - start) / step + 1e-9) + 1
    return start + step * np.arange(max(n, 1))


class _Track(NamedTuple):
    """One aircraft's chain as columns, for positions at many times at once."""

    ident: int
    t0: np.ndarray  # piece start times, s
    kind: np.ndarray  # 0 line, +1 / -1 left / right arc
    a: np.ndarray  # line: x0; arc: centre x (mi)
    b: np.ndarray  # line: y0; arc: centre y (mi)
    c: np.ndarray  # line: heading psi; arc: phase0 (rad)
    r: np.ndarray  # arc radius (mi), 0 on a line
    v: np.ndarray  # speed, mi/s
    end: float  # the chain's end, s
    mode_t: np.ndarray  # mode log: times (s) and mode names
    mode_names: tuple[str, ...]


def _track(ident: int, chain: Sequence[tuple[Segment, float, float]],
           modes: Sequence[tuple[float, str, int]]) -> _Track:
    cols: list[tuple[float, int, float, float, float, float, float]] = []
    for seg, start, _ in chain:
        if isinstance(seg, Arc):
            cols.append((start, seg.sense, seg.cx, seg.cy, seg.phase0, seg.r, seg.v))
        else:
            assert isinstance(seg, Line)
            cols.append((start, 0, seg.x0, seg.y0, seg.psi, 0.0, seg.v))
    arr = np.array(cols, dtype=float).T
    return _Track(ident, arr[0], arr[1].astype(int), arr[2], arr[3], arr[4], arr[5], arr[6],
                  chain[-1][2], np.array([m[0] for m in modes], dtype=float),
                  tuple(m[1] for m in modes))


def poses(track: _Track, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return x, y (mi) and heading (rad, unwrapped) of an aircraft at the times ``t``.

    The closed form of docs/replay.md, on the piece flown at each time (the later one at
    a junction); ``t`` must lie within the chain.
    """
    k = np.clip(np.searchsorted(track.t0, t, side="right") - 1, 0, len(track.t0) - 1)
    kind, a, b, c, r, v = (track.kind[k], track.a[k], track.b[k], track.c[k], track.r[k],
                           track.v[k])
    dt = t - track.t0[k]
    line = kind == 0
    safe_r = np.where(line, 1.0, r)
    th = c + kind * v / safe_r * dt
    x = np.where(line, a + v * dt * np.cos(c), a + r * np.cos(th))
    y = np.where(line, b + v * dt * np.sin(c), b + r * np.sin(th))
    psi = np.where(line, c, th + kind * (math.pi / 2))
    return x, y, psi


def modes_at(track: _Track, t: np.ndarray) -> list[str]:
    """Return the recorded mode of an aircraft at each of the times ``t``."""
    if not track.mode_names:
        return ["straight"] * len(t)
    k = np.searchsorted(track.mode_t, t, side="right") - 1
    return [track.mode_names[max(int(j), 0)] for j in k]


class Frame(NamedTuple):
    """What one frame draws, in data coordinates (mi), for tests and scripts."""

    t: float
    ids: list[int]  # airborne aircraft, drawn as dots at xy
    xy: np.ndarray  # (n, 2) positions, mi
    modes: list[str]
    pairs: list[tuple[int, int]]  # pairs in a near-miss incident at t


class Movie:
    """The figure of a run's movie and the drawing of one frame at a time.

    ``Movie(result).draw(t)`` draws the frame of time t (s) on ``figure`` and returns
    what it drew (:class:`Frame`). Needs matplotlib.
    """

    def __init__(self, result: RunResult, trail: float = TRAIL, size_px: int = 720,
                 title: str | None = None):
        if result.chains is None:
            raise ValueError("a movie needs a recorded run: simulate(..., record=True)")
        import matplotlib

        matplotlib.use("Agg")
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
        from matplotlib.patches import Circle
        from mpl_toolkits.axes_grid1.anchored_artists import AnchoredSizeBar

        self.result = result
        self.trail = trail
        modes: Mapping[int, Sequence[tuple[float, str, int]]] = result.modes or {}
        self.tracks = [_track(i, c, modes.get(i, ())) for i, c in sorted(result.chains.items())
                       if c]
        p = result.params
        dpi = 100
        self.figure: Figure = Figure(figsize=(size_px / dpi, size_px / dpi), dpi=dpi)
        ax = self.figure.add_axes((0.1, 0.08, 0.86, 0.86))
        self.ax = ax
        reach = max(float(p.get("outer_radius", 0.0)), 1.0)
        xs = [x for tr in self.tracks for x in (tr.a.min(), tr.a.max())]
        ys = [y for tr in self.tracks for y in (tr.b.min(), tr.b.max())]
        if p.get("outer_radius", 0.0) and all(abs(v) <= 1.5 * reach for v in xs + ys):
            lim = (-1.05 * reach, 1.05 * reach, -1.05 * reach, 1.05 * reach)
        else:  # a scenario far from the origin: its own extent
            lim = self._extent()
        ax.set_xlim(lim[0], lim[1])
        ax.set_ylim(lim[2], lim[3])
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x (mi)")
        ax.set_ylabel("y (mi)")
        for rad in (p.get("outer_radius", 0.0), p.get("inner_radius", 0.0)):
            if rad:
                ax.add_patch(Circle((0.0, 0.0), rad, fill=False, color="#b8c2cc", lw=1))
        width = lim[1] - lim[0]
        self.tick = 0.012 * width
        self.trails = LineCollection([], linewidths=1.4, alpha=0.75)
        self.links = LineCollection([], colors=PAIR_COLOUR, linewidths=1.6)
        self.heads = LineCollection([], linewidths=2.4)
        ax.add_collection(self.trails)
        ax.add_collection(self.links)
        ax.add_collection(self.heads)
        self.dots = ax.scatter([], [], s=18, zorder=3)
        bar = _nice(width / 5)
        ax.add_artist(AnchoredSizeBar(ax.transData, bar, f"{bar:g} mi", "lower left",
                                      frameon=False, size_vertical=0, pad=0.6))
        ax.legend(handles=[Line2D([], [], color=col, marker="o", lw=2, label=name)
                           for name, col in (("straight", MODE_COLOURS["straight"]),
                                             ("Dubins", MODE_COLOURS["dubins"]),
                                             ("avoid", MODE_COLOURS["avoid"]),
                                             ("proportional tail", MODE_COLOURS["tail"]),
                                             ("near miss", PAIR_COLOUR))],
                  loc="upper right", fontsize=8, framealpha=0.85)
        self.heading = title or (f"{result.law}, {result.engine} engine, seed {result.seed}")
        self.clock = ax.set_title("", fontsize=11)
        self.incidents = list(result.incidents)

    def _extent(self) -> tuple[float, float, float, float]:
        t_all = [np.linspace(tr.t0[0], tr.end, 64) for tr in self.tracks]
        pts = [poses(tr, t)[:2] for tr, t in zip(self.tracks, t_all, strict=True)]
        x = np.concatenate([q[0] for q in pts])
        y = np.concatenate([q[1] for q in pts])
        pad = 0.05 * max(x.max() - x.min(), y.max() - y.min(), 1.0)
        return x.min() - pad, x.max() + pad, y.min() - pad, y.max() + pad

    def draw(self, t: float) -> Frame:
        """Draw the frame of time t (s) and return what it shows."""
        ids: list[int] = []
        xy: list[tuple[float, float]] = []
        mode_now: list[str] = []
        heads: list[list[tuple[float, float]]] = []
        trails: list[np.ndarray] = []
        trail_colours: list[str] = []
        where: dict[int, tuple[float, float]] = {}
        for tr in self.tracks:
            if not tr.t0[0] <= t <= tr.end:
                continue
            x, y, psi = poses(tr, np.array([t]))
            mode = modes_at(tr, np.array([t]))[0]
            ids.append(tr.ident)
            xy.append((float(x[0]), float(y[0])))
            where[tr.ident] = xy[-1]
            mode_now.append(mode)
            heads.append([xy[-1], (xy[-1][0] + self.tick * math.cos(psi[0]),
                                   xy[-1][1] + self.tick * math.sin(psi[0]))])
            if self.trail > 0 and t > tr.t0[0]:
                pieces, names = self._trail(tr, max(tr.t0[0], t - self.trail), t)
                trails.append(pieces)
                trail_colours.extend(MODE_COLOURS.get(m, OTHER_COLOUR) for m in names)
        colours = [MODE_COLOURS.get(m, OTHER_COLOUR) for m in mode_now]
        self.dots.set_offsets(np.array(xy) if xy else np.empty((0, 2)))
        self.dots.set_facecolor(colours)
        self.dots.set_edgecolor(colours)
        self.heads.set_segments(heads)
        self.heads.set_colors(colours)
        self.trails.set_segments(list(np.concatenate(trails)) if trails else [])
        self.trails.set_colors(trail_colours)
        pairs = [(i.a, i.b) for i in self.incidents
                 if i.start <= t <= i.end and i.a in where and i.b in where]
        self.links.set_segments([[where[a], where[b]] for a, b in pairs])
        ws, we = self.result.window_start, self.result.window_end
        phase = " (ramp-up)" if t < ws else " (after the window)" if t > we else ""
        self.clock.set_text(f"{self.heading}   t = {t:7.1f} s{phase}")
        return Frame(t, ids, np.array(xy) if xy else np.empty((0, 2)), mode_now, pairs)

    def _trail(self, tr: _Track, lo: float, hi: float) -> tuple[np.ndarray, list[str]]:
        """Return the trail over [lo, hi] as short pieces (n, 2, 2) and each one's mode.

        Samples every TRAIL_STEP s and at every mode change, so that each piece lies
        within one mode and takes its colour.
        """
        n = max(1, math.ceil((hi - lo) / TRAIL_STEP))
        inner = tr.mode_t[(tr.mode_t > lo) & (tr.mode_t < hi)]
        times = np.union1d(np.linspace(lo, hi, n + 1), inner)
        x, y, _ = poses(tr, times)
        pts = np.column_stack((x, y))
        return np.stack((pts[:-1], pts[1:]), axis=1), modes_at(tr, times[:-1])


def _nice(most: float) -> float:
    """Return the largest of 1, 2, 5 x 10^k that is at most ``most`` (a scale bar's length)."""
    p = 10.0 ** math.floor(math.log10(most))
    return next(m * p for m in (5, 2, 1) if m * p <= most)


def write_movie(result: RunResult, path: str | Path, start: float | None = None,
                end: float | None = None, speed: float = SPEED, fps: int = FPS,
                trail: float = TRAIL, title: str | None = None, size_px: int = 720,
                progress: IO[str] | None = None) -> Path:
    """Write a movie (.mp4 or .gif) of a recorded run and return its path.

    ``start`` / ``end`` (s) default to the first spawn and the end of the run and are
    clipped to them; ``speed`` is simulated seconds per second of video, ``fps`` frames
    per second, ``trail`` the seconds of trail drawn behind each aircraft, ``size_px`` the
    frame's width and height in pixels (even, for MP4). ``progress``:
    a stream (stderr) for a progress bar, or None. Raises MovieError for an empty range,
    a bad speed or a missing extra, ValueError for a run without ``record=True``.
    """
    out = Path(path)
    reason = missing(out)
    if reason:
        raise MovieError(reason)
    check_speed(speed)
    if result.chains is None:
        raise ValueError("a movie needs a recorded run: simulate(..., record=True)")
    first = min(c[0][1] for c in result.chains.values() if c)
    last = max(c[-1][2] for c in result.chains.values() if c)
    lo = first if start is None else max(first, start)
    hi = last if end is None else min(last, end)
    if hi < lo:
        raise MovieError(f"the movie's range {lo:g}:{hi:g} s is outside the run "
                         f"({first:g} to {last:g} s)")
    times = frame_times(lo, hi, speed, fps)
    movie = Movie(result, trail, size_px, title)
    writer = _writer(out, fps)
    from tqdm import tqdm

    bar = tqdm(total=len(times), desc=f"movie {out.name}", unit="frame", file=progress,
               disable=progress is None, leave=False)
    try:
        with writer.saving(movie.figure, str(out), dpi=movie.figure.dpi):
            for t in times:
                movie.draw(float(t))
                writer.grab_frame()
                bar.update(1)
    finally:
        bar.close()
    return out


def _writer(out: Path, fps: int) -> Any:
    """Return the matplotlib animation writer of ``out``'s format."""
    from matplotlib import animation

    if out.suffix.lower() == ".gif":
        return animation.PillowWriter(fps=fps)
    import imageio_ffmpeg
    import matplotlib

    matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    return animation.FFMpegWriter(fps=fps, codec="libx264",
                                  extra_args=["-pix_fmt", "yuv420p"])
