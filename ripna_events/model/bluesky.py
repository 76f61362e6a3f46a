"""BlueSky scenario files (``.scn``): the subset that describes 2-D constant-speed traffic.

BlueSky (TU Delft's open air-traffic simulator) writes traffic as timed commands, one a
line: ``HH:MM:SS.ss>COMMAND arg,arg ...``. :func:`read_scn` turns the commands that
create a flight and give it one destination into the records of this package's scenario
files (``model/scenario.py``: x, y, dest_x, dest_y in mi, spawn_time in s, heading in deg
counter-clockwise from +x, speed in mph); :func:`write_scn` writes flights the other way.

The conversions (docs/model.md, "BlueSky scenario files"):

* positions: an azimuthal equidistant projection about the scenario's centre (the
  file's first ``PAN lat,lon``, else the mean direction of its starts and destinations),
  on the sphere of radius :data:`EARTH_RADIUS` (the sphere BlueSky moves its aircraft on).
  Distances and bearings from the centre are exact; other distances are stretched by at
  most a factor 1 + (d/R)^2 / 6 for points within d of the centre, which is below
  :data:`SCALE_ERROR_MAX` inside :data:`EXTENT_MAX`; points farther out are refused;
* speeds: CAS (knots) or Mach at the flight's altitude to true airspeed in the ISA
  atmosphere (:func:`cas_to_tas`, :func:`mach_to_tas`, and :func:`tas_to_cas` back);
* altitudes: the model is 2-D; every flight flies in one plane. A spread of the creation
  altitudes over more than :data:`ALTITUDE_BAND` gets one notice with the spread, and
  ``band`` keeps only the flights inside an altitude band.

The atmosphere, the airspeeds and the local plane are in :mod:`.earth`, whose names this
module re-exports. It reads nothing else but :mod:`.params`; errors are
:class:`ScnError`, notices are returned in :attr:`ScnScenario.notices` (the scenario
loader turns them into warnings).
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

# re-exported (``X as X``): their users import them from here
from .earth import EARTH_RADIUS as EARTH_RADIUS
from .earth import EXTENT_MAX as EXTENT_MAX
from .earth import FT as FT
from .earth import ISA_TOP, centre_of
from .earth import KT as KT
from .earth import MILE as MILE
from .earth import NM as NM
from .earth import SCALE_ERROR_MAX as SCALE_ERROR_MAX
from .earth import LocalPlane as LocalPlane
from .earth import ScnError as ScnError
from .earth import cas_to_tas as cas_to_tas
from .earth import isa as isa
from .earth import mach_to_tas as mach_to_tas
from .earth import tas_to_cas as tas_to_cas
from .params import MPH

__all__ = [
    "ALTITUDE_BAND", "DEFAULT_LEVEL", "DEFAULT_REFERENCE", "IGNORED", "FlightLike",
    "ScnScenario", "parse_altitude", "read_scn", "scn_text", "write_scn",
]

ALTITUDE_BAND = 1000.0  # ft: a wider spread of altitudes gets a notice
DEFAULT_REFERENCE = (52.0, 4.0)  # deg: where an export puts the plane's origin (North Sea)
DEFAULT_LEVEL = 200  # flight level of an export (FL200, 20,000 ft)

# ---------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------

# Settings that have no meaning here: the simulator's own conflict detection and
# resolution, its time step and speed-up, display and logging. Ignored, one notice a kind.
IGNORED: dict[str, str] = {
    **dict.fromkeys(
        ("ASAS", "CDMETHOD", "RESO", "RESOOFF", "PRIORULES", "RMETHH", "RMETHV", "ZONER",
         "ZONEDH", "DTLOOK", "DTNOLOOK", "RFACH", "RFACV", "NORESO", "RESOFACH"),
        "conflict detection and resolution are chosen here with --law and --set"),
    **dict.fromkeys(("DT", "DTMULT", "FF", "FIXDT", "RTF", "HOLD", "OP", "SEED", "BATCH",
                     "BENCHMARK", "DATE", "TIME", "UTC", "SCEN", "RESET"),
                    "the event engine has no time step, speed-up or run control to set"),
    **dict.fromkeys(("ZOOM", "SWRAD", "TRAIL", "TRAILS", "SYMBOL", "LABEL", "FILTERALT",
                     "ECHO", "COLOR", "COLOUR", "SHOWWPT", "SHOWAPT", "MAP", "DUMPRTE",
                     "CIRCLE", "LINE", "POLY", "POLYGON", "BOX", "DEFWPT"),
                    "display only"),
    **dict.fromkeys(("LOG", "CRELOG", "CONFLOG", "FLSTLOG", "LOSLOG", "SNAPLOG", "SKYLOG",
                     "PLUGIN", "PLUGINS", "IMPL", "PERF", "PLOT"),
                    "logging, plug-ins and performance models do not apply"),
    **dict.fromkeys(("VNAV", "ORIG"), "the model is 2-D and starts each flight at its CRE "
                    "(VNAV acid OFF, level flight, is read without a notice)"),
    "PAN": "display only (the first PAN lat,lon is the local plane's origin)",
}

# Commands that change a flight in a way this constant-speed, one-destination model
# cannot follow: refused.
_CHANGES = {
    "SPD": "a speed change", "HDG": "a heading command", "ALT": "an altitude change",
    "VS": "a vertical speed", "DEL": "a deletion", "MOVE": "a jump", "DELWPT": "a route change",
    "DELRTE": "a route change", "DIRECT": "a route change", "AFTER": "a route change",
    "AT": "a conditional command", "ATALT": "a conditional command",
    "ATSPD": "a conditional command", "ATDIST": "a conditional command",
    "MCRE": "random traffic BlueSky draws itself", "WIND": "wind", "PCALL": "another file",
    "IC": "another file", "AREA": "an area that deletes flights",
    "BANK": "a bank limit (the model's turn rate is omega_max)",
}

_TIMESTAMP = re.compile(r"^\s*(?:(\d+):)?(?:(\d+):)?(\d+(?:\.\d*)?)\s*$")
_FLIGHT_LEVEL = re.compile(r"^FL(\d{2,3})$", re.IGNORECASE)
_MACH = re.compile(r"^M(0?\.\d+|\d+(?:\.\d*)?)$", re.IGNORECASE)


@dataclass
class _Pending:
    """A flight as the file builds it: where (deg), when (s), how high (ft), how fast (mi/s)."""

    line: int
    spawn_time: float
    lat: float
    lon: float
    hdg: float
    alt_ft: float
    tas: float  # mi/s
    dest: tuple[float, float] | None = None
    dest_line: int = 0


@dataclass
class ScnScenario:
    """What :func:`read_scn` read.

    ``records``: one per flight, in the fields and units of the scenario files
    (``model/scenario.py``), plus the BlueSky callsign under ``acid`` and the creation
    altitude in ft under ``alt_ft``; ``centre``: the projection's origin (lat, lon in deg);
    ``notices``: what was ignored or adjusted, one line each.
    """

    records: list[dict[str, Any]]
    centre: tuple[float, float]
    notices: list[str] = field(default_factory=list)


def parse_altitude(text: str) -> float:
    """Return an altitude in ft from ``FLnnn`` or a number of feet (ValueError otherwise).

    >>> parse_altitude("FL350"), parse_altitude("12000")
    (35000.0, 12000.0)
    """
    m = _FLIGHT_LEVEL.match(text.strip())
    if m:
        return 100.0 * float(m.group(1))
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def _seconds(text: str) -> float:
    m = _TIMESTAMP.match(text)
    if not m:
        raise ValueError(text)
    parts = [g for g in m.groups()[:2] if g is not None]
    seconds = float(m.group(3))
    if len(parts) == 2:
        return 3600.0 * int(parts[0]) + 60.0 * int(parts[1]) + seconds
    if len(parts) == 1:
        return 60.0 * int(parts[0]) + seconds
    return seconds


def _tas(text: str, alt_ft: float) -> float:
    """Return the true airspeed (mi/s) of a CRE speed: CAS in knots, or Mach (``M0.8``, ``0.8``)."""
    m = _MACH.match(text.strip())
    value = float(m.group(1)) if m else float(text)
    if not math.isfinite(value) or value <= 0.0:
        raise ValueError(text)
    if m or 0.1 < value < 1.0:  # BlueSky reads 0.1 < spd < 1 as a Mach number
        return mach_to_tas(value, alt_ft * FT) / MILE
    return cas_to_tas(value * KT, alt_ft * FT) / MILE


def _position(args: list[str]) -> tuple[float, float] | None:
    """Return (lat, lon) of the arguments ``lat lon`` in degrees, or None if they are not."""
    if len(args) != 2:
        return None
    try:
        lat, lon = _number(args[0]), _number(args[1])
    except ValueError:
        return None
    return (lat, lon) if -90.0 < lat < 90.0 else None


def _number(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def read_scn(source: str | Path, band: tuple[float, float] | None = None,
             text: str | None = None) -> ScnScenario:
    """Read a BlueSky scenario file into flight records (see the module docstring).

    ``band``: (low, high) in ft; only flights created inside it are kept. ``text``: the
    file's content, when it is already read (``source`` then only names it in messages).
    Raises :class:`ScnError` naming the file, the line and the command for anything the
    model cannot fly.
    """
    name = str(source)
    if text is None:
        try:
            text = Path(source).read_text(encoding="utf-8-sig")
        except OSError as exc:
            raise ScnError(f"cannot read scenario file {name}: {exc.strerror}") from None
        except UnicodeDecodeError:
            raise ScnError(f"{name}: not a text file (expected a BlueSky .scn)") from None
    flights: dict[str, _Pending] = {}
    ignored: dict[str, list[int]] = {}
    centre: tuple[float, float] | None = None

    def refuse(line: int, command: str, why: str) -> ScnError:
        return ScnError(f"{name}:{line}: {command.strip()[:80]}: {why}")

    for number, raw in enumerate(text.splitlines(), start=1):
        body = raw.split("#", 1)[0].strip()
        if not body:
            continue
        stamp, sep, command = body.partition(">")
        if not sep:
            raise refuse(number, body, "expected HH:MM:SS.ss>COMMAND")
        try:
            t = _seconds(stamp)
        except ValueError:
            raise refuse(number, body, f"bad timestamp {stamp.strip()!r} "
                         "(expected HH:MM:SS.ss)") from None
        args = [a for a in re.split(r"[,\s]+", command.strip()) if a]
        if not args:
            continue
        cmd = args[0].upper()
        if cmd == "PAN" and centre is None and _position(args[1:]) is not None:
            centre = _position(args[1:])  # where the view is centred: the plane's origin
        elif cmd in IGNORED:
            ignored.setdefault(cmd, []).append(number)
        elif cmd == "CRE":
            _create(flights, args[1:], number, t, command, refuse)
        elif cmd in ("DEST", "ADDWPT"):
            _destination(flights, cmd, args[1:], number, command, refuse)
        elif cmd == "VNAV" and len(args) == 3 and args[2].upper() in ("OFF", "FALSE", "0"):
            pass  # level flight: what this 2-D model flies anyway
        elif cmd == "LNAV":
            if len(args) != 3 or args[2].upper() not in ("ON", "TRUE", "1"):
                raise refuse(number, command, "only LNAV acid ON is understood (a flight "
                             "here always flies to its destination)")
            ignored.setdefault(cmd, []).append(number)
        elif cmd in _CHANGES:
            raise refuse(number, command, f"{_CHANGES[cmd]} cannot be flown by this "
                         "constant-speed model with one destination per flight")
        else:
            raise refuse(number, command, f"unsupported command {cmd}")
    if not flights:
        raise ScnError(f"{name}: no flights (no CRE line)")
    for acid, f in flights.items():
        if f.dest is None:
            raise refuse(f.line, f"CRE {acid}", "no destination (add DEST acid lat,lon)")
    notices = [f"{name}: ignored {len(lines)} {cmd} line(s) (first at line {lines[0]}): "
               f"{IGNORED.get(cmd, 'a flight here always flies to its destination')}"
               for cmd, lines in ignored.items()]
    kept = flights
    if band is not None:
        low, high = band
        kept = {a: f for a, f in flights.items() if low <= f.alt_ft <= high}
        if not kept:
            raise ScnError(f"{name}: no flight was created between {low:g} and {high:g} ft")
        if len(kept) < len(flights):
            notices.append(f"{name}: kept the {len(kept)} of {len(flights)} flights created "
                           f"between {low:g} and {high:g} ft")
    alts = [f.alt_ft for f in kept.values()]
    if max(alts) - min(alts) > ALTITUDE_BAND:
        notices.append(
            f"{name}: the flights were created between {min(alts):g} and {max(alts):g} ft "
            f"(a spread of {max(alts) - min(alts):g} ft, more than {ALTITUDE_BAND:g}); this "
            "2-D model flies them all in one plane (an altitude band selects some)")
    if centre is None:
        points = [(f.lat, f.lon) for f in kept.values()]
        points += [f.dest for f in kept.values() if f.dest is not None]
        centre = centre_of(points)
    plane = LocalPlane(*centre)
    records = []
    for acid, f in kept.items():
        assert f.dest is not None
        for (lat, lon), line in (((f.lat, f.lon), f.line), (f.dest, f.dest_line)):
            if plane.distance_from_centre(lat, lon) > EXTENT_MAX:
                raise ScnError(
                    f"{name}:{line}: {acid} at {lat:g}, {lon:g} lies "
                    f"{plane.distance_from_centre(lat, lon):.0f} mi from the scenario's "
                    f"centre ({centre[0]:.4f}, {centre[1]:.4f}); the local plane is "
                    f"accurate to {SCALE_ERROR_MAX:.1e} only within {EXTENT_MAX:g} mi")
        x, y = plane.to_plane(f.lat, f.lon)
        dx, dy = plane.to_plane(*f.dest)
        psi = plane.heading_to_psi(f.lat, f.lon, f.hdg)
        records.append({"acid": acid, "alt_ft": f.alt_ft, "x": x, "y": y, "dest_x": dx,
                        "dest_y": dy, "spawn_time": f.spawn_time,
                        "heading": math.degrees(psi), "speed": f.tas / MPH})
    return ScnScenario(records, centre, notices)


class _Refuse(Protocol):
    def __call__(self, line: int, command: str, why: str) -> ScnError: ...


def _create(flights: dict[str, _Pending], args: list[str], number: int, t: float,
            command: str, refuse: _Refuse) -> None:
    """Add the flight of a CRE line (acid, type, lat, lon, hdg, alt, spd)."""
    if len(args) != 7:
        raise refuse(number, command, "CRE needs acid,type,lat,lon,hdg,alt,spd "
                     f"(got {len(args)} argument(s))")
    acid = args[0].upper()
    if acid in flights:
        raise refuse(number, command, f"{acid} is created twice")
    try:
        lat, lon = _number(args[2]), _number(args[3])
    except ValueError:
        raise refuse(number, command, f"position {args[2]} {args[3]} is not a latitude "
                     "and longitude in degrees (a named position needs a navigation "
                     "database)") from None
    if not (-90.0 < lat < 90.0 and -180.0 <= lon <= 360.0):
        raise refuse(number, command, f"latitude {lat:g} or longitude {lon:g} out of range")
    try:
        hdg = _number(args[4])
    except ValueError:
        raise refuse(number, command, f"heading {args[4]!r} is not a number of degrees") from None
    try:
        alt_ft = parse_altitude(args[5])
    except ValueError:
        raise refuse(number, command, f"altitude {args[5]!r} is neither feet nor FLnnn") from None
    try:
        tas = _tas(args[6], alt_ft)
    except ScnError as exc:
        raise refuse(number, command, str(exc)) from None
    except ValueError:
        raise refuse(number, command, f"speed {args[6]!r} is neither a CAS in knots nor "
                     "a Mach number") from None
    flights[acid] = _Pending(number, t, lat, lon, hdg, alt_ft, tas)


def _destination(flights: dict[str, _Pending], cmd: str, args: list[str], number: int,
                 command: str, refuse: _Refuse) -> None:
    """Set the destination of a DEST acid lat,lon or ADDWPT acid lat lon line."""
    if not args:
        raise refuse(number, command, f"{cmd} needs an aircraft and a position")
    acid = args[0].upper()
    if acid not in flights:
        raise refuse(number, command, f"{acid} has not been created")
    f = flights[acid]
    if len(args) == 2:
        raise refuse(number, command, f"{args[1]} is a named waypoint or airport, which "
                     "needs a navigation database; give lat,lon in degrees")
    if len(args) != 3:
        raise refuse(number, command, f"{cmd} takes exactly acid lat lon here (altitude "
                     "or speed constraints cannot be flown)")
    try:
        lat, lon = _number(args[1]), _number(args[2])
    except ValueError:
        raise refuse(number, command, f"{args[1]} {args[2]} is not a latitude and "
                     "longitude in degrees") from None
    if f.dest is not None:
        raise refuse(number, command, f"{acid} already has a destination (line "
                     f"{f.dest_line}); several waypoints cannot be flown here")
    f.dest, f.dest_line = (lat, lon), number


# ---------------------------------------------------------------------------------------
# writing
# ---------------------------------------------------------------------------------------


class FlightLike(Protocol):
    """What :func:`scn_text` reads of a flight (``model.scenario.Flight`` has it)."""

    @property
    def x(self) -> float: ...  # noqa: D102
    @property
    def y(self) -> float: ...  # noqa: D102
    @property
    def psi(self) -> float: ...  # noqa: D102
    @property
    def dest_x(self) -> float: ...  # noqa: D102
    @property
    def dest_y(self) -> float: ...  # noqa: D102
    @property
    def spawn_time(self) -> float: ...  # noqa: D102
    @property
    def speed(self) -> float | None: ...  # noqa: D102


def _stamp(t: float) -> str:
    """Return ``HH:MM:SS.sssssssss`` for ``t`` seconds (to the nanosecond)."""
    nano = round(t * 1e9)
    hours, rest = divmod(nano, 3600 * 10**9)
    minutes, rest = divmod(rest, 60 * 10**9)
    return f"{hours:02d}:{minutes:02d}:{rest / 1e9:012.9f}"


def scn_text(flights: Iterable[FlightLike], default_speed: float,
             reference: tuple[float, float] = DEFAULT_REFERENCE,
             level: int = DEFAULT_LEVEL, header: Sequence[str] = ()) -> str:
    """Return a BlueSky scenario of ``flights``: a CRE and a DEST for each, in spawn order.

    Each DEST is followed by ``VNAV acid OFF``, without which BlueSky descends toward
    the destination as toward an airport.

    The plane's origin lies at ``reference`` (lat, lon in deg); every flight flies at
    flight level ``level`` with its speed (``default_speed`` mi/s where it has none)
    written as the CAS (knots) that gives that true airspeed there in the ISA atmosphere.
    ``header``: comment lines to write first. Callsigns are ``RP0001``, ``RP0002``, ...
    in spawn order.
    """
    if not 0 <= level <= ISA_TOP / FT / 100.0:
        raise ScnError(f"flight level {level} is outside FL000 to FL{ISA_TOP / FT / 100.0:.0f}")
    plane = LocalPlane(*reference)
    alt = level * 100.0 * FT
    lines = [f"# {h}" for h in header]
    lines.append(f"# every flight at FL{level:03d}; speeds are CAS (kt); PAN: the plane's origin")
    lines.append(f"00:00:00.00>PAN {reference[0]:.10f},{reference[1]:.10f}")
    ordered = sorted(enumerate(flights), key=lambda kf: (kf[1].spawn_time, kf[0]))
    for n, (_, f) in enumerate(ordered, start=1):
        for px, py in ((f.x, f.y), (f.dest_x, f.dest_y)):
            if math.hypot(px, py) > EXTENT_MAX:
                raise ScnError(f"flight {n}: position ({px:g}, {py:g}) mi lies more than "
                               f"{EXTENT_MAX:g} mi from the reference position")
        lat, lon = plane.to_geo(f.x, f.y)
        dlat, dlon = plane.to_geo(f.dest_x, f.dest_y)
        hdg = plane.psi_to_heading(f.x, f.y, f.psi)
        v = f.speed if f.speed is not None else default_speed
        cas = tas_to_cas(v * MILE, alt) / KT
        acid, stamp = f"RP{n:04d}", _stamp(f.spawn_time)
        lines.append(f"{stamp}>CRE {acid},B744,{lat:.10f},{lon:.10f},{hdg:.9f},"
                     f"FL{level:03d},{cas:.9f}")
        lines.append(f"{stamp}>DEST {acid} {dlat:.10f},{dlon:.10f}")
        lines.append(f"{stamp}>VNAV {acid} OFF")  # BlueSky would descend toward a DEST
    return "\n".join(lines) + "\n"


def write_scn(path: str | Path, flights: Iterable[FlightLike], default_speed: float,
              reference: tuple[float, float] = DEFAULT_REFERENCE,
              level: int = DEFAULT_LEVEL, header: Sequence[str] = ()) -> None:
    """Write :func:`scn_text` of ``flights`` to ``path`` (OSError when it cannot)."""
    Path(path).write_text(scn_text(flights, default_speed, reference, level, header),
                          encoding="utf-8")
