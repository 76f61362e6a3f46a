"""The Earth as BlueSky models it: the ISA atmosphere, airspeeds and a local plane.

What :mod:`.bluesky` needs to turn a scenario file's latitudes, longitudes, altitudes and
airspeeds into this model's plane in miles and its true airspeeds, and back:

* the ISA atmosphere up to 20 km (:func:`isa`) and the airspeeds at an altitude in it
  (:func:`cas_to_tas`, :func:`tas_to_cas`, :func:`mach_to_tas`), in SI units;
* :class:`LocalPlane`, an azimuthal equidistant projection about a centre on the sphere of
  radius :data:`EARTH_RADIUS`, accurate to :data:`SCALE_ERROR_MAX` within
  :data:`EXTENT_MAX` of it, and :func:`centre_of`, the centre of a set of positions.

An altitude outside the layers modelled, or a centre that is not a position, is a
:class:`ScnError` (the reader adds the file and line). This module imports nothing from
the package; :mod:`.bluesky` re-exports its public names.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

__all__ = [
    "EARTH_RADIUS", "EXTENT_MAX", "FT", "ISA_TOP", "KT", "MILE", "NM", "SCALE_ERROR_MAX",
    "LocalPlane", "ScnError", "cas_to_tas", "centre_of", "isa", "mach_to_tas", "tas_to_cas",
]

MILE = 1609.344  # m, one statute mile (the model's distance unit)
NM = 1852.0  # m, one nautical mile
FT = 0.3048  # m, one foot
KT = NM / 3600.0  # m/s, one knot
EARTH_RADIUS = 6371000.0 / MILE  # mi: BlueSky's spherical Earth (6371 km)
EXTENT_MAX = 300.0  # mi: the farthest a position may lie from the scenario's centre
SCALE_ERROR_MAX = (EXTENT_MAX / EARTH_RADIUS) ** 2 / 6.0  # relative, ~9.6e-4 at 300 mi


class ScnError(ValueError):
    """A scenario file this model cannot fly; the message names the file and line.

    Raised here too, without them, for an altitude or a plane's centre that cannot be
    converted.
    """


# ---------------------------------------------------------------------------------------
# the ISA atmosphere and airspeeds
# ---------------------------------------------------------------------------------------

_T0, _P0, _G0, _R_AIR, _LAPSE = 288.15, 101325.0, 9.80665, 287.05287, -0.0065
_H_TROPOPAUSE = 11000.0  # m: the top of the troposphere
ISA_TOP = 20000.0  # m: the top of the two layers modelled
_RHO0 = _P0 / (_R_AIR * _T0)
_KAPPA = 1.4  # ratio of specific heats of air


def isa(h: float) -> tuple[float, float, float]:
    """Return the ISA temperature (K), pressure (Pa) and density (kg/m^3) at ``h`` metres.

    The troposphere (lapse 6.5 K/km) and the isothermal layer above it, up to 20 km.

    >>> [round(v, 3) for v in isa(11000.0)]
    [216.65, 22632.04, 0.364]
    """
    if not -1000.0 <= h <= ISA_TOP:
        raise ScnError(f"altitude {h / FT:.0f} ft is outside the ISA layers modelled "
                       f"(-1000 to {ISA_TOP / FT:.0f} ft)")
    if h <= _H_TROPOPAUSE:
        t = _T0 + _LAPSE * h
        p = _P0 * (t / _T0) ** (-_G0 / (_LAPSE * _R_AIR))
    else:
        t = _T0 + _LAPSE * _H_TROPOPAUSE
        p11 = _P0 * (t / _T0) ** (-_G0 / (_LAPSE * _R_AIR))
        p = p11 * math.exp(-_G0 * (h - _H_TROPOPAUSE) / (_R_AIR * t))
    return t, p, p / (_R_AIR * t)


def cas_to_tas(cas: float, h: float) -> float:
    """Return the true airspeed (m/s) of calibrated airspeed ``cas`` (m/s) at ``h`` m (ISA).

    Compressible flow: the impact pressure of ``cas`` at sea level, then the speed that
    makes it at the local pressure and density.

    >>> round(cas_to_tas(250 * KT, 0.0) / KT, 9)
    250.0
    """
    _, p, rho = isa(h)
    e = (_KAPPA - 1.0) / _KAPPA
    qc = _P0 * ((1.0 + cas * cas * _RHO0 * e / (2.0 * _P0)) ** (1.0 / e) - 1.0)
    return math.sqrt(2.0 * p / (e * rho) * ((qc / p + 1.0) ** e - 1.0))


def tas_to_cas(tas: float, h: float) -> float:
    """Return the calibrated airspeed (m/s) of true airspeed ``tas`` (m/s) at ``h`` m (ISA).

    The inverse of :func:`cas_to_tas`.
    """
    _, p, rho = isa(h)
    e = (_KAPPA - 1.0) / _KAPPA
    qc = p * ((1.0 + tas * tas * rho * e / (2.0 * p)) ** (1.0 / e) - 1.0)
    return math.sqrt(2.0 * _P0 / (e * _RHO0) * ((qc / _P0 + 1.0) ** e - 1.0))


def mach_to_tas(mach: float, h: float) -> float:
    """Return the true airspeed (m/s) of Mach number ``mach`` at ``h`` m (ISA)."""
    t, _, _ = isa(h)
    return mach * math.sqrt(_KAPPA * _R_AIR * t)


# ---------------------------------------------------------------------------------------
# the local plane
# ---------------------------------------------------------------------------------------


class LocalPlane:
    """An azimuthal equidistant projection about (lat0, lon0), in miles (x east, y north).

    On the sphere of radius :data:`EARTH_RADIUS`. :meth:`to_plane` and :meth:`to_geo` are
    inverses to round-off (about 1e-9 mi at 300 mi).

    >>> plane = LocalPlane(52.0, 4.0)
    >>> [round(v, 9) for v in plane.to_geo(*plane.to_plane(52.5, 3.0))]
    [52.5, 3.0]
    """

    def __init__(self, lat0: float, lon0: float) -> None:
        if not (math.isfinite(lat0) and math.isfinite(lon0) and -90.0 < lat0 < 90.0):
            raise ScnError(f"reference position {lat0}, {lon0} is not a latitude in "
                           "(-90, 90) and a finite longitude")
        self.lat0, self.lon0 = lat0, lon0
        self._s0, self._c0 = math.sin(math.radians(lat0)), math.cos(math.radians(lat0))

    def to_plane(self, lat: float, lon: float) -> tuple[float, float]:
        """Return (x, y) in mi of the point at ``lat``, ``lon`` (deg)."""
        phi, dlam = math.radians(lat), math.radians(lon - self.lon0)
        s, c = math.sin(phi), math.cos(phi)
        east = c * math.sin(dlam)
        north = self._c0 * s - self._s0 * c * math.cos(dlam)
        dot = self._s0 * s + self._c0 * c * math.cos(dlam)
        ang = math.atan2(math.hypot(east, north), dot)  # central angle, well conditioned
        az = math.atan2(east, north)
        return EARTH_RADIUS * ang * math.sin(az), EARTH_RADIUS * ang * math.cos(az)

    def to_geo(self, x: float, y: float) -> tuple[float, float]:
        """Return (lat, lon) in deg of the plane point (x, y) in mi."""
        ang, az = math.hypot(x, y) / EARTH_RADIUS, math.atan2(x, y)
        s = self._s0 * math.cos(ang) + self._c0 * math.sin(ang) * math.cos(az)
        phi = math.asin(max(-1.0, min(1.0, s)))
        dlam = math.atan2(math.sin(az) * math.sin(ang) * self._c0,
                          math.cos(ang) - self._s0 * s)
        lon = self.lon0 + math.degrees(dlam)
        return math.degrees(phi), (lon + 180.0) % 360.0 - 180.0

    _STEP = 1e-2  # mi: half the chord, centred on the point, that turns a heading around

    def _ahead(self, lat: float, lon: float, az: float, dist: float) -> tuple[float, float]:
        """Return (lat, lon) deg ``dist`` mi from ``lat``, ``lon`` along true bearing ``az`` rad."""
        ang, phi = dist / EARTH_RADIUS, math.radians(lat)
        s = math.sin(phi) * math.cos(ang) + math.cos(phi) * math.sin(ang) * math.cos(az)
        dlam = math.atan2(math.sin(az) * math.sin(ang) * math.cos(phi),
                          math.cos(ang) - math.sin(phi) * s)
        return math.degrees(math.asin(s)), lon + math.degrees(dlam)

    def heading_to_psi(self, lat: float, lon: float, hdg: float) -> float:
        """Return the plane direction (rad CCW from +x) of true heading ``hdg`` (deg) there.

        The direction of the chord between the points half a chord behind and ahead.
        """
        az = math.radians(hdg)
        x0, y0 = self.to_plane(*self._ahead(lat, lon, az, -self._STEP))
        x1, y1 = self.to_plane(*self._ahead(lat, lon, az, self._STEP))
        return math.atan2(y1 - y0, x1 - x0)

    def psi_to_heading(self, x: float, y: float, psi: float) -> float:
        """Return the true heading (deg in [0, 360)) of plane direction ``psi`` at (x, y)."""
        c, s = self._STEP * math.cos(psi), self._STEP * math.sin(psi)
        lat0, lon0 = self.to_geo(x - c, y - s)
        lat1, lon1 = self.to_geo(x + c, y + s)
        # the bearing of the chord at its midpoint: the mean of its two end bearings
        p0, p1, dlam = math.radians(lat0), math.radians(lat1), math.radians(lon1 - lon0)
        cd = math.cos(dlam)
        fwd = math.atan2(math.sin(dlam) * math.cos(p1),
                         math.cos(p0) * math.sin(p1) - math.sin(p0) * math.cos(p1) * cd)
        back = math.atan2(-math.sin(dlam) * math.cos(p0),
                          math.cos(p1) * math.sin(p0) - math.sin(p1) * math.cos(p0) * cd)
        end = back + math.pi  # the bearing at the far end, continuing the same way
        mean = fwd + math.remainder(end - fwd, 2.0 * math.pi) / 2.0
        return math.degrees(mean) % 360.0

    def distance_from_centre(self, lat: float, lon: float) -> float:
        """Return the great-circle distance (mi) of ``lat``, ``lon`` from the centre."""
        return math.hypot(*self.to_plane(lat, lon))


def centre_of(points: Sequence[tuple[float, float]]) -> tuple[float, float]:
    """Return the (lat, lon) of the normalised mean of the points' unit vectors."""
    sx = sy = sz = 0.0
    for lat, lon in points:
        phi, lam = math.radians(lat), math.radians(lon)
        sx += math.cos(phi) * math.cos(lam)
        sy += math.cos(phi) * math.sin(lam)
        sz += math.sin(phi)
    return math.degrees(math.atan2(sz, math.hypot(sx, sy))), math.degrees(math.atan2(sy, sx))
