"""How numbers and 95 % intervals read in tables: one place for the CLI and the analysis.

A metric over runs is reported as its mean and, where it has one, its 95 % interval
(:func:`ripna_events.model.metrics.estimate`, by the metric's method), written
``mean [low, high]``; without an interval (fewer than three runs, no spread) the mean
alone. A formatter turns one number into text; a missing (None) or non-finite value reads
``-`` under every formatter, so a table never shows ``nan`` for a metric that no run had.

This module is a leaf: it imports nothing from the package but :mod:`ripna_events.model.metrics`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

from ..model.metrics import Estimate

__all__ = ["MISSING", "Formatter", "adaptive", "bounds", "fixed", "general", "interval"]

MISSING = "-"

Formatter = Callable[[Any], str]
"""Turns one value (a number, or None) into the text of a table cell."""


def _absent(v: Any) -> bool:
    return v is None or (isinstance(v, float) and not math.isfinite(v))


def general(v: Any, digits: int = 4) -> str:
    """Format ``v`` with ``digits`` significant digits, or as a whole number from 10,000 up.

    An int or any other non-float is written as ``str(v)``; None or non-finite as ``-``.

    >>> general(0.123456), general(12345.6), general(7), general(None)
    ('0.1235', '12346', '7', '-')
    """
    if _absent(v):
        return MISSING
    if isinstance(v, float):
        return f"{v:.{digits}g}" if abs(v) < 1e4 else f"{v:.0f}"
    return str(v)


def fixed(v: Any, digits: int = 2) -> str:
    """``v`` with ``digits`` digits after the point; None or non-finite as ``-``.

    >>> fixed(1.0), fixed(2.345, 1), fixed(float("nan"))
    ('1.00', '2.3', '-')
    """
    if _absent(v):
        return MISSING
    return f"{v:.{digits}f}"


def adaptive(v: Any) -> str:
    """Format ``v`` to a precision that suits its size.

    No decimals from 100 up, one from 10 up, else three significant digits; None or
    non-finite as ``-``.

    >>> adaptive(1234.5), adaptive(12.34), adaptive(0.012345)
    ('1234', '12.3', '0.0123')
    """
    if _absent(v):
        return MISSING
    a = abs(v)
    if a >= 100:
        return f"{v:.0f}"
    if a >= 10:
        return f"{v:.1f}"
    return f"{v:.3g}"


def _parts(est: Estimate | Mapping[str, Any]) -> tuple[Any, Any, Any]:
    if isinstance(est, Estimate):
        return est.mean, est.low, est.high
    return est["mean"], est["low"], est["high"]


def interval(est: Estimate | Mapping[str, Any], fmt: Formatter = general) -> str:
    """``mean [low, high]`` of an estimate (an :class:`Estimate` or its ``to_dict()``).

    ``-`` when the mean is missing or non-finite; the mean alone when a bound is missing
    (a single run has no interval). Each number is written by ``fmt``.

    >>> interval(Estimate(2.0, 1.5, 2.5, 3), fixed)
    '2.00 [1.50, 2.50]'
    >>> interval({"mean": 2.0, "low": None, "high": None, "n": 1}, fixed)
    '2.00'
    """
    mean, low, high = _parts(est)
    if _absent(mean):
        return MISSING
    if low is None or high is None:
        return fmt(mean)
    return f"{fmt(mean)} [{fmt(low)}, {fmt(high)}]"


def bounds(est: Estimate | Mapping[str, Any], fmt: Formatter = general) -> str:
    """Format an estimate's interval as ``[low, high]``, or as "" when it has none.

    The CLI's table gives the mean and the interval in separate columns.

    >>> bounds(Estimate(2.0, 1.5, 2.5, 3)), bounds(Estimate(2.0, None, None, 1))
    ('[1.5, 2.5]', '')
    """
    _, low, high = _parts(est)
    if low is None or high is None:
        return ""
    return f"[{fmt(low)}, {fmt(high)}]"
