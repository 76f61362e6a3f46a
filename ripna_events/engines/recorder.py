"""The replay recorder: every aircraft's chain of exact segments and its command log.

Both engines report what their aircraft fly to the flight observers registered with
``observe_flights`` (:class:`FlightObserver`); :class:`Recorder` is one. It keeps, per
aircraft, the chain of ``(segment, t_start, t_end)`` it flew (a segment flown for no
time left out) and the log of ``(t, mode, threat)`` of its commands, which a recorded
:class:`~ripna_events.engines.common.RunResult` holds (``chains`` and ``modes``) and
the replay page, the movie and the exact incidents read. An engine built with
``record=True`` registers one, as it registers its progress observer; nothing else in
the engine records. Times in s.
"""

from __future__ import annotations

from typing import Protocol

from ..geometry.segments import Segment

__all__ = ["Chain", "FlightObserver", "Modes", "Observed", "Recorder", "attach"]

Chain = tuple[tuple[Segment, float, float], ...]
Modes = tuple[tuple[float, str, int], ...]


class FlightObserver(Protocol):
    """What an engine reports of its aircraft to an observer of flights.

    ``flies`` is called when an aircraft starts flying a segment: at its spawn (the
    segment it enters on, which the event engine's first decision at the same instant
    replaces) and at every change of segment. ``commands`` is called with each command
    the aircraft's law gives that the engine logs: the event engine logs every command,
    the stepped engine every change of (mode, threat). ``left`` is called when the
    aircraft arrives, and ``ended`` once when the run ends, the aircraft still airborne
    flying on to then.
    """

    def flies(self, ident: int, t: float, segment: Segment) -> None:
        """Take note that aircraft ``ident`` flies ``segment`` from t (s) on."""

    def commands(self, ident: int, t: float, mode: str, threat: int) -> None:
        """Take note of a command of ``mode`` at t (s) (``threat`` avoided; -1: none)."""

    def left(self, ident: int, t: float) -> None:
        """Take note that aircraft ``ident`` arrived at t (s)."""

    def ended(self, t: float) -> None:
        """Take note that the run ended at t (s)."""


class Observed(Protocol):
    """An engine, as far as a recorder needs it: one with ``observe_flights``."""

    def observe_flights(self, observer: FlightObserver) -> None:
        """Report what every aircraft flies to ``observer``."""


class Recorder:
    """A :class:`FlightObserver` that keeps every aircraft's chain and command log.

    :meth:`attach` builds one and registers it with an engine.

    >>> from ripna_events.geometry import Line
    >>> rec = Recorder()
    >>> rec.flies(0, 0.0, Line(0.0, 0.0, 0.0, 0.0, 0.1))
    >>> rec.commands(0, 0.0, "dubins", -1)
    >>> rec.flies(0, 5.0, Line(5.0, 0.5, 0.0, 0.0, 0.1))
    >>> rec.ended(8.0)
    >>> [(a, b) for _, a, b in rec.chains()[0]], rec.modes()
    ([(0.0, 5.0), (5.0, 8.0)], {0: ((0.0, 'dubins', -1),)})
    """

    __slots__ = ("_chains", "_flying", "_modes")

    def __init__(self) -> None:
        self._chains: dict[int, list[tuple[Segment, float, float]]] = {}
        self._flying: dict[int, tuple[Segment, float]] = {}  # airborne: (segment, since)
        self._modes: dict[int, list[tuple[float, str, int]]] = {}

    @classmethod
    def attach(cls, engine: Observed) -> Recorder:
        """Return a new recorder, registered with ``engine`` (its ``observe_flights``)."""
        recorder = cls()
        engine.observe_flights(recorder)
        return recorder

    def flies(self, ident: int, t: float, segment: Segment) -> None:
        """Close the segment aircraft ``ident`` flew until t (s) and start ``segment``."""
        self._close(ident, t)
        self._chains.setdefault(ident, [])
        self._flying[ident] = (segment, t)

    def commands(self, ident: int, t: float, mode: str, threat: int) -> None:
        """Log the command of ``mode`` and ``threat`` of aircraft ``ident`` at t (s)."""
        self._modes.setdefault(ident, []).append((t, mode, threat))

    def left(self, ident: int, t: float) -> None:
        """Close the chain of aircraft ``ident`` at t (s), its arrival."""
        self._close(ident, t)
        del self._flying[ident]

    def ended(self, t: float) -> None:
        """Close the chains of the aircraft still airborne at t (s), the run's end."""
        for ident in sorted(self._flying):
            self._close(ident, t)
        self._flying.clear()

    def chains(self) -> dict[int, Chain]:
        """Return each aircraft's chain of (segment, t_start, t_end), by id."""
        return {ident: tuple(chain) for ident, chain in sorted(self._chains.items())}

    def modes(self) -> dict[int, Modes]:
        """Return each aircraft's log of (t, mode, threat), by id."""
        return {ident: tuple(log) for ident, log in sorted(self._modes.items())}

    def recorded(self) -> tuple[dict[int, Chain], dict[int, Modes]]:
        """Return :meth:`chains` and :meth:`modes`, as a recorded RunResult holds them."""
        return self.chains(), self.modes()

    def _close(self, ident: int, t: float) -> None:
        flying = self._flying.get(ident)
        if flying is not None and t > flying[1]:
            self._chains[ident].append((flying[0], flying[1], t))


def attach(engine: Observed) -> Recorder:
    """Return a new :class:`Recorder`, registered with ``engine`` (``Recorder.attach``).

    The engines call this for a recorded run, importing this module then only: a run
    without a recorder does not load it.
    """
    return Recorder.attach(engine)
