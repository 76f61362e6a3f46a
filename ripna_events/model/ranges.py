"""The shared parameters' ranges, units and named choices, and the check of one value.

The tables are by field name of :class:`~ripna_events.model.params.Params`: numeric
ranges (:data:`RANGES`), units as messages name them (:data:`UNITS`) and the names a
field may take (:data:`CHOICES`). :func:`check_value` checks one value of a shared field
or of a law's option (whose block carries its own tables) and raises
:class:`ParameterError` naming it. Internal units are miles, seconds and radians
(:data:`MPH` converts a speed in mph).

This module imports nothing from the package; :mod:`.options` and :mod:`.params` build
on it, and :mod:`.params` re-exports its public names.
"""

from __future__ import annotations

import math
from typing import Any

__all__ = [
    "CHOICES", "IDEAL_TIMES", "MPH", "RANGES", "REACTIONS", "SPAWN_WAITS", "UNITS",
    "ParameterError", "Range", "check_value", "parse_value",
]

MPH = 1.0 / 3600.0  # one mile per hour in miles per second

IDEAL_TIMES = ("capture", "centre")
REACTIONS = ("onset", "grid", "synchronous")
SPAWN_WAITS = ("none", "r_sen", "near_miss")

Range = tuple[float, float, bool]  # (low, high, whether low itself is allowed)


class ParameterError(ValueError):
    """A parameter value that the model cannot run with; the message says which and why."""


# (low, high, whether low itself is allowed) of every numeric shared field; units as in
# Params; each law's block has its own RANGES.
# The model gives defaults, not ranges: these bounds keep a run finite and meaningful
# (docs/cli.md lists them with the reasons).
RANGES: dict[str, Range] = {
    "speed": (0.0, 1.0, False),  # mi/s: up to 3600 mph
    "omega_max": (0.0, math.pi / 2, False),  # rad/s
    "r_sen": (0.0, 1000.0, False),
    "r_des": (0.0, 1000.0, False),
    "w_floor": (0.0, 1.0, True),
    "zem_margin": (0.0, 0.01, True),
    "flat_zem": (0.0, 0.01, True),
    "flat_w": (0.0, 0.01, True),
    "epsilon": (0.0, math.pi / 2, True),
    "k_gain": (0.0, 100.0, False),
    "straight_tol": (0.0, 0.1, True),
    "capture": (0.0, 1000.0, False),
    "tau": (1e-3, 60.0, True),  # a floor: below it a run is millions of decisions per s
    "near_miss": (0.0, 1000.0, False),
    "near_miss_hysteresis": (0.0, 1000.0, True),
    "density": (1, 100_000, True),
    "outer_radius": (0.0, 1e5, False),
    "inner_radius": (0.0, 1e5, False),
    "spawn_interval": (0.0, 1e4, False),
    "window": (0.0, 1e6, False),
    "pos_noise": (0.0, 100.0, True),
    "heading_noise_deg": (0.0, 180.0, True),
    "dt": (1e-3, 60.0, True),  # a floor, as for tau
    "broadphase_period": (0.0, 3600.0, False),
    "root_tol": (1e-12, 1e-3, True),  # a floor: below it, beyond float resolution
    "max_events_per_instant": (1, 10**6, True),  # a Zeno loop is stopped within seconds
}


# the unit of every numeric shared field, as messages name it ("" for a pure number)
UNITS: dict[str, str] = {
    "speed": "mi/s", "omega_max": "rad/s", "r_sen": "mi", "r_des": "mi", "w_floor": "mi/s",
    "zem_margin": "", "flat_zem": "", "flat_w": "", "epsilon": "rad", "k_gain": "1/s",
    "straight_tol": "rad", "capture": "mi", "tau": "s", "near_miss": "mi",
    "near_miss_hysteresis": "mi", "density": "aircraft",
    "outer_radius": "mi", "inner_radius": "mi", "spawn_interval": "s", "window": "s",
    "pos_noise": "mi", "heading_noise_deg": "deg", "dt": "s", "broadphase_period": "s",
    "root_tol": "s", "max_events_per_instant": "",
}

# what a message adds where a flag takes a field in other units than --set does
_OTHER_UNITS = {"speed": " (--speed takes mph: 1 mi/s is 3600 mph)"}

# the named choices of the shared fields
CHOICES: dict[str, tuple[str, ...]] = {"reaction": REACTIONS, "ideal_time": IDEAL_TIMES,
                                       "spawn_wait": SPAWN_WAITS}

_OPEN_TOP = {"epsilon"}  # the handover needs a heading error below a right angle


def check_value(name: str, value: Any, kind: type, bounds: Range | None,
                 choices: tuple[str, ...] | None, unit: str = "") -> None:
    """Raise ParameterError naming ``name`` unless ``value`` is valid.

    Valid means of ``kind`` (the type of the field's default), finite, inside ``bounds``
    and one of ``choices``.
    """
    if kind is bool:
        if not isinstance(value, bool):
            raise ParameterError(f"{name} must be true or false, got {value!r}")
    elif kind is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ParameterError(f"{name} must be a whole number, got {value!r}")
    elif kind is float:
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise ParameterError(f"{name} must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ParameterError(f"{name} must be a finite number, got {value!r}")
    elif not isinstance(value, str):
        raise ParameterError(f"{name} must be a name, got {value!r}")
    if bounds is not None:
        _check_range(name, value, bounds, unit)
    if choices is not None and value not in choices:
        raise ParameterError(f"{name} must be one of {', '.join(choices)}, got {value!r}")


def _check_range(name: str, value: float, bounds: Range, unit: str = "") -> None:
    low, high, closed = bounds
    below_top = value < high if name in _OPEN_TOP else value <= high
    if (low <= value if closed else low < value) and below_top:
        return
    if name == "epsilon":
        raise ParameterError(f"epsilon must be in [0, pi/2) rad, got {value!r}")
    lo = "[" if closed else "("
    unit = f" {unit}" if unit else ""
    raise ParameterError(f"{name} must be in {lo}{low:g}, {high:g}]{unit}, got {value!r}"
                         f"{unit}{_OTHER_UNITS.get(name, '')}")


_BOOLS = {"true": True, "1": True, "yes": True, "on": True,
          "false": False, "0": False, "no": False, "off": False}


def parse_value(name: str, kind: type, text: str) -> Any:
    """Return ``text`` read as a ``kind`` value of parameter ``name``.

    A bool is written true/false (or 1/0, yes/no, on/off). ParameterError, naming
    ``name``, for text that is not of the type; the range is not checked here.

    >>> parse_value("sgta.social", bool, "off"), parse_value("tau", float, "0.25")
    (False, 0.25)
    """
    if kind is bool:
        if text.lower() not in _BOOLS:
            raise ParameterError(f"{name}: expected true or false, got {text!r}")
        return _BOOLS[text.lower()]
    try:
        return kind(text)
    except ValueError:
        raise ParameterError(f"{name}: expected a {kind.__name__}, got {text!r}") from None
