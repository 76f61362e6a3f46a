"""The command line's BlueSky options: reading ``--scenario FILE.scn`` and ``--export-scn``.

``--scn-band LOW:HIGH`` keeps the flights of a ``.scn`` file created inside an altitude
band; ``--export-scn FILE.scn`` writes a run's traffic (random flights included) as a
BlueSky scenario, about ``--scn-ref LAT,LON`` at flight level ``--scn-level``. The
notices of a ``.scn`` file (settings ignored, the altitudes' spread) go to stderr, one
line each. Bad values raise :class:`ScenarioError`, which the command line reports with
exit code 2.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from collections.abc import Callable
from pathlib import Path

from ..engines.common import RunResult
from ..model.bluesky import DEFAULT_LEVEL, DEFAULT_REFERENCE, ScnError, parse_altitude, write_scn
from ..model.params import Params
from ..model.scenario import Flight, ScenarioError, ScenarioNotice, load_flights, toward

__all__ = ["add_arguments", "export", "load"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    """Add the BlueSky options to the command line's parser."""
    lat, lon = DEFAULT_REFERENCE
    p.add_argument("--scn-band", default=None, metavar="LOW:HIGH",
                   help="with a .scn scenario: fly only the flights created between two "
                        "altitudes, ft or FLnnn (such as FL300:FL340)")
    p.add_argument("--export-scn", default=None, metavar="FILE.scn",
                   help="write the run's traffic (random flights included) as a BlueSky "
                        "scenario: a CRE and a DEST per flight")
    p.add_argument("--scn-ref", default=None, metavar="LAT,LON",
                   help=f"with --export-scn: where the plane's origin lies, deg (default "
                        f"{lat:g},{lon:g})")
    p.add_argument("--scn-level", type=int, default=DEFAULT_LEVEL, metavar="FL",
                   help=f"with --export-scn: the flight level of every flight (default "
                        f"{DEFAULT_LEVEL})")


def _band(text: str) -> tuple[float, float]:
    low, sep, high = text.partition(":")
    try:
        band = parse_altitude(low), parse_altitude(high)
    except ValueError:
        band = (math.nan, math.nan)
    if not sep or not band[0] <= band[1]:
        raise ScenarioError(f"--scn-band expects LOW:HIGH in ft or FLnnn with LOW <= HIGH, "
                            f"got {text!r}")
    return band


def _reference(text: str | None) -> tuple[float, float]:
    if text is None:
        return DEFAULT_REFERENCE
    try:
        lat, lon = (float(v) for v in text.split(","))
    except ValueError:
        lat = lon = math.nan
    if not (-80.0 <= lat <= 80.0 and -180.0 <= lon <= 180.0):
        raise ScenarioError(f"--scn-ref expects LAT,LON in degrees, latitude within 80 of "
                            f"the equator, got {text!r}")
    return lat, lon


def load(ns: argparse.Namespace,
         read: Callable[[str, tuple[float, float] | None], list[Flight]] = load_flights,
         ) -> list[Flight] | None:
    """Return the flights of ``--scenario`` (None for random flights); check the options.

    ``read`` reads the scenario (a file, or whatever else the command line names) with the
    altitude band; a ``.scn`` file's notices are printed to stderr.
    """
    if ns.scn_band is not None and not (ns.scenario or "").lower().endswith(".scn"):
        raise ScenarioError("--scn-band needs --scenario FILE.scn")
    if ns.export_scn is None and (ns.scn_ref is not None or ns.scn_level != DEFAULT_LEVEL):
        raise ScenarioError("--scn-ref and --scn-level need --export-scn FILE.scn")
    if ns.export_scn is not None:
        _reference(ns.scn_ref)
        if not 0 <= ns.scn_level <= 650:
            raise ScenarioError(f"--scn-level must be in [0, 650], got {ns.scn_level}")
        if ns.runs != 1:
            raise ScenarioError("--export-scn writes the traffic of one run; use --runs 1")
        target = Path(ns.export_scn)
        if target.is_dir() or not target.parent.is_dir():
            raise ScenarioError(f"--export-scn: cannot write {target} (a folder, or its "
                                "folder does not exist)")
    if not ns.scenario:
        return None
    band = _band(ns.scn_band) if ns.scn_band is not None else None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ScenarioNotice)
        flights = read(ns.scenario, band)
    for w in caught:
        print(f"ripna_events: note: {w.message}", file=sys.stderr)
    return flights


def export(ns: argparse.Namespace, params: Params, flights: list[Flight] | None,
           res: RunResult) -> None:
    """Write the traffic of run ``res`` to ``--export-scn`` (ScenarioError if it cannot)."""
    traffic = list(flights) if flights is not None else [
        toward(f.x, f.y, f.dest_x, f.dest_y, f.spawn_time, f.speed) for f in res.flights]
    what = f"scenario {ns.scenario}" if ns.scenario else f"random flights, density {params.density}"
    header = [f"ripna_events traffic: {what}, seed {res.seed}, law {res.law}, "
              f"{len(traffic)} flights"]
    try:
        write_scn(ns.export_scn, traffic, params.speed, _reference(ns.scn_ref),
                  ns.scn_level, header)
    except ScnError as exc:
        raise ScenarioError(f"--export-scn: {exc}") from None
    except OSError as exc:
        raise ScenarioError(f"--export-scn: cannot write {ns.export_scn}: "
                            f"{exc.strerror or exc}") from None
    if not ns.quiet:
        print(f"BlueSky scenario written to {ns.export_scn}", file=sys.stderr, flush=True)
