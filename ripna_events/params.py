"""Every tunable number of a simulation, with the SPEC's defaults and their units.

Internal units are miles, seconds and radians; headings are counter-clockwise from +x.
The one exception is ``heading_noise_deg``, which is given in degrees as in the paper's
Table IV. A :class:`Params` is immutable; derive variants with :func:`dataclasses.replace`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

__all__ = [
    "IDEAL_TIMES", "MPH", "RANGES", "REACTIONS", "RULES", "SGTA_ORDERS", "ParameterError",
    "Params",
]

MPH = 1.0 / 3600.0  # one mile per hour in miles per second

RULES = ("paper", "gradient")
IDEAL_TIMES = ("capture", "centre")
REACTIONS = ("onset", "grid", "synchronous")
SGTA_ORDERS = ("ident", "all")


class ParameterError(ValueError):
    """A parameter value that the model cannot run with; the message says which and why."""


@dataclass(frozen=True, slots=True)
class Params:
    """Parameters of one simulation (SPEC §1). Units are in each field's comment.

    >>> p = Params()
    >>> round(p.r_min, 4)
    1.5915
    """

    # --- aircraft (defaults; a flight may carry its own speed and R_min) ---
    speed: float = 500.0 * MPH  # mi/s
    omega_max: float = math.radians(5.0)  # rad/s, maximum turn rate
    # --- RIPNA ---
    r_sen: float = 10.0  # mi, sensor range
    r_des: float = 6.0  # mi, desired separation (ZEM threshold)
    lam: float = 0.5  # -, lambda of eq. (5)
    w_floor: float = 1e-6  # mi/s, relative speed below which a pair is never in conflict
    zem_margin: float = 1e-6  # relative: a ZEM within this of r_des counts as r_des
    flat_zem: float = 2e-7  # relative band of ZEM^2 around the threshold that is the boundary
    flat_w: float = 1e-6  # relative band of |w| around w_floor that is the boundary
    rule: str = "paper"  # turn-direction rule: "paper" or "gradient"
    # --- Dubins to destination, epsilon handover, proportional tail ---
    epsilon: float = 0.05  # rad; 0 disables the handover (exact Dubins CS path)
    k_gain: float = 1.0  # 1/s, proportional heading gain of the tail
    straight_tol: float = 1e-5  # rad; heading error below which the tail flies straight
    capture: float = 1.0  # mi, arrival capture radius
    tau: float = 0.5  # s, re-evaluation period of a law whose command varies continuously
    # when the law is asked: conflicts and periodic holds on the common tau "grid", or at
    # their "onset"; "synchronous": every decision on the grid, Dubins switches too
    reaction: str = "grid"
    # --- metrics ---
    near_miss: float = 5.0  # mi
    ideal_time: str = "capture"  # t_ideal to the capture circle ("capture") or to D ("centre")
    # --- random-flights test case ---
    density: int = 20  # aircraft airborne during the window
    outer_radius: float = 120.0  # mi
    inner_radius: float = 100.0  # mi
    spawn_interval: float = 5.0  # s
    window: float = 3000.0  # s
    # --- sensing noise (SPEC §3) ---
    pos_noise: float = 0.0  # mi, std dev added to each observed coordinate
    heading_noise_deg: float = 0.0  # deg, std dev added to each observed heading
    # --- SGTA (satisficing baseline), see docs/sgta.md ---
    sgta_q: float = 1.0  # index of caution
    sgta_options: int = 5  # heading-rate options, evenly spread over [-omega_max, omega_max]
    sgta_period: float = 5.0  # s, decision period
    sgta_horizon: float = 600.0  # s, look-ahead of the closest-approach prediction
    sgta_social: bool = True  # second round with neighbours' announced choices
    sgta_power: float = 1.0  # -, exponent of the separation shortfall in rejectability
    sgta_chords: int = 2  # chords per decision period in the closest-approach prediction
    sgta_floor: float = 0.001  # -, background rejectability added to every option
    sgta_order: str = "ident"  # whose announced choices count: "ident" (lower ids) or "all"
    sgta_right_margin: float = 0.05  # -, a right turn this close to the best score wins
    sgta_conflict_gate: bool = True  # deliberate only about neighbours in RIPNA's conflict
    # --- MVP (Modified Voltage Potential baseline), see docs/model.md ---
    mvp_rpz: float = 5.0  # mi, protected-zone radius (the near-miss separation)
    mvp_margin: float = 1.05  # -, resolution factor: the zone defended is mvp_rpz * mvp_margin
    mvp_lookahead: float = 300.0  # s, a conflict's closest approach must come within this
    # --- VO (velocity-obstacle heading selection), see docs/model.md ---
    vo_lookahead: float = 120.0  # s, truncation of the collision cones
    vo_reciprocal: bool = False  # take half the avoidance (reciprocal velocity obstacles)
    vo_keep_right: float = 0.5  # rad: the right way out wins unless the left is this much nearer
    # --- engine numerics ---
    dt: float = 0.1  # s, step of the time-stepped reference engine
    broadphase_period: float = 30.0  # s, how often far pairs are re-screened
    root_tol: float = 1e-9  # s, time resolution of root isolation on arcs
    max_events_per_instant: int = 100_000  # Zeno guard

    @property
    def r_min(self) -> float:
        """Minimum turn radius V/omega_max of the default aircraft, in miles."""
        return self.speed / self.omega_max

    @property
    def heading_noise(self) -> float:
        """Heading noise standard deviation in radians."""
        return math.radians(self.heading_noise_deg)

    @property
    def noisy(self) -> bool:
        """True when observations carry noise (and so are refreshed every ``tau``)."""
        return self.pos_noise > 0.0 or self.heading_noise_deg > 0.0

    def validate(self) -> Params:
        """Return ``self`` or raise :class:`ParameterError` naming the first bad value.

        Every number must be finite, of its field's type and inside the range of
        :data:`RANGES`; combinations that cannot be flown are refused too (the capture
        circle inside the inner circle, k_gain * tau < 2, ...). R_des at or beyond R_sen
        can be flown (the paper's Fig. 4 flies R_des = 7 mi with R_sen = 6 mi).
        """
        for f in fields(self):
            value = getattr(self, f.name)
            kind = type(getattr(_DEFAULTS, f.name))
            if kind is bool:
                if not isinstance(value, bool):
                    raise ParameterError(f"{f.name} must be true or false, got {value!r}")
            elif kind is int:
                if not isinstance(value, int) or isinstance(value, bool):
                    raise ParameterError(f"{f.name} must be a whole number, got {value!r}")
            elif kind is float:
                if not isinstance(value, int | float) or isinstance(value, bool):
                    raise ParameterError(f"{f.name} must be a number, got {value!r}")
                if not math.isfinite(value):
                    raise ParameterError(f"{f.name} must be a finite number, got {value!r}")
            elif not isinstance(value, str):
                raise ParameterError(f"{f.name} must be a name, got {value!r}")
            if f.name in RANGES:
                _check_range(f.name, value)
        if self.rule not in RULES:
            raise ParameterError(f"rule must be one of {', '.join(RULES)}, got {self.rule!r}")
        if self.reaction not in REACTIONS:
            raise ParameterError(
                f"reaction must be one of {', '.join(REACTIONS)}, got {self.reaction!r}")
        if self.ideal_time not in IDEAL_TIMES:
            raise ParameterError(
                f"ideal_time must be one of {', '.join(IDEAL_TIMES)}, got {self.ideal_time!r}"
            )
        if self.sgta_order not in SGTA_ORDERS:
            raise ParameterError(
                f"sgta_order must be one of {', '.join(SGTA_ORDERS)}, got {self.sgta_order!r}")
        if self.k_gain * self.tau >= 2.0:
            raise ParameterError(
                f"k_gain * tau = {self.k_gain * self.tau:g} >= 2: the sampled proportional "
                "tail would oscillate; lower tau or k_gain"
            )
        if self.inner_radius > self.outer_radius:
            raise ParameterError("inner_radius must not exceed outer_radius")
        if self.capture >= self.inner_radius:
            raise ParameterError(
                f"capture ({self.capture:g} mi) must be smaller than inner_radius "
                f"({self.inner_radius:g} mi)")
        if self.sgta_options % 2 == 0:
            raise ParameterError(
                f"sgta_options must be an odd whole number >= 3, got {self.sgta_options!r}"
            )
        if self.sgta_horizon < self.sgta_period:
            raise ParameterError("sgta_horizon must not be shorter than sgta_period")
        return self

    def to_dict(self) -> dict[str, Any]:
        """All fields as a plain dict, for recording in outputs."""
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Params:
        """Build from a dict such as :meth:`to_dict` wrote; unknown keys are an error."""
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ParameterError(f"unknown parameter(s): {', '.join(unknown)}")
        return cls(**data).validate()


_DEFAULTS = Params()

# (low, high, whether low itself is allowed) of every numeric field; units as in Params.
# The SPEC gives defaults, not ranges: these bounds keep a run finite and meaningful
# (docs/cli.md lists them with the reasons).
RANGES: dict[str, tuple[float, float, bool]] = {
    "speed": (0.0, 1.0, False),  # mi/s: up to 3600 mph
    "omega_max": (0.0, math.pi / 2, False),  # rad/s
    "r_sen": (0.0, 1000.0, False),
    "r_des": (0.0, 1000.0, False),
    "lam": (0.0, 10.0, True),  # keeps the avoidance radius below e^10 times R_min
    "w_floor": (0.0, 1.0, True),
    "zem_margin": (0.0, 0.01, True),
    "flat_zem": (0.0, 0.01, True),
    "flat_w": (0.0, 0.01, True),
    "epsilon": (0.0, math.pi / 2, True),
    "k_gain": (0.0, 100.0, False),
    "straight_tol": (0.0, 0.1, True),
    "capture": (0.0, 1000.0, False),
    "tau": (0.0, 60.0, False),
    "near_miss": (0.0, 1000.0, False),
    "density": (1, 10_000, True),
    "outer_radius": (0.0, 1e5, False),
    "inner_radius": (0.0, 1e5, False),
    "spawn_interval": (0.0, 1e4, False),
    "window": (0.0, 1e6, False),
    "pos_noise": (0.0, 100.0, True),
    "heading_noise_deg": (0.0, 180.0, True),
    "sgta_q": (0.0, 1000.0, True),
    "sgta_options": (3, 101, True),
    "sgta_period": (0.0, 600.0, False),
    "sgta_horizon": (0.0, 1e5, False),
    "sgta_power": (0.0, 10.0, False),
    "sgta_chords": (1, 100, True),
    "sgta_floor": (0.0, 1.0, True),
    "sgta_right_margin": (0.0, 1.0, True),
    "mvp_rpz": (0.0, 1000.0, False),
    "mvp_margin": (1.0, 10.0, True),  # below 1 would defend less than the protected zone
    "mvp_lookahead": (0.0, 1e5, False),
    "vo_lookahead": (0.0, 1e5, False),
    "vo_keep_right": (0.0, math.pi, True),
    "dt": (0.0, 60.0, False),
    "broadphase_period": (0.0, 3600.0, False),
    "root_tol": (0.0, 1e-3, False),
    "max_events_per_instant": (1, 10**9, True),
}


_OPEN_TOP = {"epsilon"}  # the handover needs a heading error below a right angle


def _check_range(name: str, value: float) -> None:
    low, high, closed = RANGES[name]
    below_top = value < high if name in _OPEN_TOP else value <= high
    if (low <= value if closed else low < value) and below_top:
        return
    if name == "epsilon":
        raise ParameterError(f"epsilon must be in [0, pi/2) rad, got {value!r}")
    lo = "[" if closed else "("
    raise ParameterError(f"{name} must be in {lo}{low:g}, {high:g}], got {value!r}")
