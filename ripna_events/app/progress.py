"""Progress on stderr for the command line: one run in simulated time, a sweep in runs.

On a terminal both are tqdm bars (a run: simulated seconds with events per second and
an ETA; a sweep: runs done out of the total with an ETA). When stderr is a file or a
pipe, a bar's carriage returns would pile up, so a plain line is written instead: for a
run now and then (every ``every`` seconds of wall time), for a sweep once per finished
run. The engines never import this module; they only call the ``progress`` hook
(:data:`ripna_events.engines.common.Progress`).
"""

from __future__ import annotations

import io
import os
import time
from collections.abc import Callable
from typing import IO, Any

__all__ = ["LINE_EVERY", "RunProgress", "SweepProgress", "clock_time", "is_terminal"]

# tqdm is imported where a bar or a line is drawn, not here: importing it costs about
# 4.6 MB of resident memory, which a run that never draws one should not pay.

LINE_EVERY = 10.0  # s of wall time between progress lines when stderr is not a terminal


def _columns(stream: IO[str]) -> int:
    """Return the terminal's width, or 100 when it does not say (a pty without a size)."""
    try:
        return os.get_terminal_size(stream.fileno()).columns or 100
    except (AttributeError, ValueError, OSError, io.UnsupportedOperation):
        return 100


def clock_time(seconds: float) -> str:
    """``seconds`` as MM:SS, or H:MM:SS from an hour on (as tqdm shows an ETA).

    >>> clock_time(4.6), clock_time(3725.0)
    ('00:04', '1:02:05')
    """
    minutes, sec = divmod(int(seconds), 60)
    hours, minutes = divmod(minutes, 60)
    return f"{hours:d}:{minutes:02d}:{sec:02d}" if hours else f"{minutes:02d}:{sec:02d}"


def is_terminal(stream: IO[str]) -> bool:
    """Whether ``stream`` is an interactive terminal."""
    try:
        return bool(stream.isatty())
    except (AttributeError, ValueError):
        return False


class RunProgress:
    """The ``progress(t, t_end, count)`` hook of one run, drawn on ``stream``.

    ``t_end_guess`` (s) is where the run is expected to end before its window opens
    (for random flights: the ramp, density x spawn interval, plus the window); once the
    engine reports the window's end, that is used instead.
    """

    def __init__(self, stream: IO[str], t_end_guess: float | None, label: str = "run",
                 every: float | None = None, clock: Callable[[], float] = time.monotonic):
        self.stream = stream
        self.t_end = t_end_guess
        self.label = label
        self.every = LINE_EVERY if every is None else every
        self.clock = clock
        self.start = clock()
        self.last_line = self.start
        self.count = 0
        self.t = 0.0
        self.bar: Any = None
        if is_terminal(stream):
            from tqdm import tqdm

            self.bar = tqdm(total=self._total(), file=stream, unit="sim s", desc=label,
                            ncols=_columns(stream), leave=True,
                            bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f}"
                                       " sim s [{elapsed}<{remaining}{postfix}]")

    def _total(self) -> float | None:
        return None if self.t_end is None else max(self.t_end, 1e-9)

    def _rate(self, now: float) -> float:
        elapsed = now - self.start
        return self.count / elapsed if elapsed > 0.0 else 0.0

    def __call__(self, t: float, t_end: float | None, count: int) -> None:
        """Report simulated time t of t_end (s, None: unchanged) after ``count`` events."""
        if t_end is not None:
            self.t_end = t_end
        self.t, self.count = t, count
        now = self.clock()
        if self.bar is not None:
            total = self._total()
            if total != self.bar.total:
                self.bar.total = total
            self.bar.n = min(t, total) if total is not None else t
            self.bar.set_postfix_str(f"{self._rate(now):,.0f} events/s", refresh=False)
            self.bar.refresh()
            return
        if now - self.last_line >= self.every:
            self.last_line = now
            self.stream.write(self.line(now) + "\n")
            self.stream.flush()

    def line(self, now: float) -> str:
        """Return the plain progress line: simulated time of the total, events/s, the ETA."""
        from tqdm import tqdm

        elapsed = now - self.start
        meter = tqdm.format_meter(  # tqdm takes total=None (unknown); its stubs say a number
            n=self.t, total=self._total(), elapsed=elapsed, prefix=self.label, unit="sim s",  # type: ignore[arg-type]
            postfix=f"{self._rate(now):,.0f} events/s",
            bar_format="{desc}: {n:.0f}/{total:.0f} sim s ({percentage:.0f}%), "
                       "{elapsed} elapsed, ETA {remaining}, {postfix}"
            if self._total() is not None else "{desc}: {n:.0f} sim s, {elapsed} elapsed, "
                                              "{postfix}")
        return str(meter)

    def close(self) -> None:
        """End the bar at the run's end (a plain line stream needs nothing)."""
        if self.bar is not None:
            if self.bar.total is not None:
                self.bar.n = self.bar.total
            self.bar.refresh()
            self.bar.close()


class SweepProgress:
    """The ``progress(done, total, result)`` hook of ``run_many``, drawn on ``stream``.

    ``already`` runs were done before (a resumed sweep): they count as done but not in
    the ETA, which is taken from the runs finished by this invocation.
    """

    def __init__(self, stream: IO[str], total: int, already: int = 0,
                 clock: Callable[[], float] = time.monotonic):
        self.stream = stream
        self.total = total
        self.already = already
        self.clock = clock
        self.start = clock()
        self.bar: Any = None
        if is_terminal(stream):
            from tqdm import tqdm

            self.bar = tqdm(total=total, initial=already, file=stream, unit="run",
                            desc="sweep", ncols=_columns(stream), leave=True)

    def __call__(self, done: int, total: int, result: Any) -> None:
        """Report that ``done`` of ``total`` runs are finished, ``result`` the last."""
        if self.bar is not None:
            self.bar.update(1)
            return
        now = self.clock()
        left = self.total - self.already - done
        eta = (now - self.start) / done * left if done else 0.0
        seed = getattr(result, "seed", "?")
        wall = getattr(result, "wall_s", 0.0)
        self.stream.write(f"run {self.already + done}/{self.total} done (seed {seed}, "
                          f"{wall:.1f} s), ETA {clock_time(eta)}\n")
        self.stream.flush()

    def close(self) -> None:
        """Close the bar."""
        if self.bar is not None:
            self.bar.close()
