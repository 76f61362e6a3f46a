"""Every tunable number of a simulation, with its default and its unit.

Internal units are miles, seconds and radians; headings are counter-clockwise from +x.
The one exception is ``heading_noise_deg``, which is given in degrees as in the paper's
Table IV.

A :class:`Params` holds the parameters every law and engine share as plain fields, and
one frozen options block per guidance law (a :class:`LawOptions` subclass defined in the
law's own module): ``params.sgta.q``, ``params.ripna.rule``. This module does not know
the laws; the law registry (:func:`ripna_events.laws.register`) tells it each law's
block with :func:`register_options`. A parameter's name is a field name (``density``)
or a dotted law option (``sgta.q``); the names the law options had before they moved
into blocks (``sgta_q``, ``rule``, ``lam``, ...) are accepted as aliases.

A :class:`Params` is immutable. Derive variants with :func:`dataclasses.replace` for the
shared fields, :meth:`Params.with_options` for whole blocks, or :meth:`Params.updated`
by name (any mix of the three kinds of name).

The tables of the shared fields (ranges, units, choices) and the check of one value are
in :mod:`.ranges`, and the base of the law blocks in :mod:`.options`; this module
re-exports their public names (``from ripna_events.model.params import RANGES``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields, is_dataclass, replace
from typing import TYPE_CHECKING, Any

# re-exported (``X as X``): their users import them from here
from .options import LawOptions as LawOptions
from .ranges import CHOICES as CHOICES
from .ranges import IDEAL_TIMES as IDEAL_TIMES
from .ranges import MPH as MPH
from .ranges import RANGES as RANGES
from .ranges import REACTIONS as REACTIONS
from .ranges import SPAWN_WAITS as SPAWN_WAITS
from .ranges import UNITS as UNITS
from .ranges import ParameterError as ParameterError
from .ranges import Range as Range
from .ranges import check_value, parse_value

__all__ = [
    "GLOBAL_FIELDS",
    "LATER_PARAMS",
    "Params",
    "canonical_name",
    "choices_of",
    "default_value",
    "flatten",
    "legacy_flat",
    "legacy_values",
    "option_ranges",
    "parameter_names",
    "parse_setting",
    "recorded_params",
    "register_options",
    "unit_of",
    "with_legacy_values",
]

_OPTION_TYPES: dict[str, type[LawOptions]] = {}  # law name -> its options block


def register_options(law: str, kind: type[LawOptions]) -> None:
    """Make ``kind`` the options block of law ``law`` in every :class:`Params` built from now on.

    After this, ``Params().<law>`` is ``kind()``. The law registry calls this; ValueError
    for a block that is not a frozen LawOptions dataclass with defaults, or a name or
    alias that is taken.
    """
    earlier = getattr(Params, law, None)
    if not law.isidentifier() or law in _OPTION_TYPES or not (
            earlier is None or isinstance(earlier, _Block)):
        raise ValueError(f"law options name {law!r} is not an identifier or is taken")
    if not (isinstance(kind, type) and issubclass(kind, LawOptions) and is_dataclass(kind)
            and kind.__dataclass_params__.frozen):  # type: ignore[attr-defined]
        raise ValueError(f"the options of law {law!r} must be a frozen LawOptions dataclass")
    for f in fields(kind):
        if f.default is MISSING:
            raise ValueError(f"option {law}.{f.name} has no default")
    if kind.FLAT_PREFIX is not None:
        taken = set(GLOBAL_FIELDS) | set(_aliases())
        clash = sorted(taken & {kind.FLAT_PREFIX + f.name for f in fields(kind)})
        if clash:
            raise ValueError(f"flat names of law {law!r} are taken: {', '.join(clash)}")
    _OPTION_TYPES[law] = kind
    setattr(Params, law, _Block(law))


class _Block:
    """The attribute ``params.<law>`` of a registered law: its block in ``law_options``.

    A descriptor on the class rather than ``Params.__getattr__``, which Python reaches
    only after a failed lookup (an AttributeError built and dropped, about 20 times the
    cost of reading a field); the laws read their block at every decision. For type
    checkers these attributes are ``LawOptions`` (the ``__getattr__`` declared on
    Params), so that mypy still catches a misspelt shared field; a law reads its own
    block as ``cast(SgtaOptions, params.sgta)``.
    """

    __slots__ = ("law",)

    def __init__(self, law: str) -> None:
        self.law = law

    def __get__(self, obj: Params | None, owner: type | None = None) -> Any:
        if obj is None:
            return self
        for law, block in obj.law_options:
            if law == self.law:
                return block
        raise AttributeError(f"these Params were built before law {self.law!r} was "
                             "registered, or after it was removed")


def _aliases() -> dict[str, str]:
    """Map the flat names of law options from before blocks existed to their dotted names."""
    return {kind.FLAT_PREFIX + f.name: f"{law}.{f.name}"
            for law, kind in _OPTION_TYPES.items() if kind.FLAT_PREFIX is not None
            for f in fields(kind)}


@dataclass(frozen=True, slots=True)
class Params:
    """Parameters of one simulation (defaults: docs/model.md; ranges: docs/cli.md).

    Units are in each field's comment; each law's options (``params.ripna``,
    ``params.sgta``, ...) are in its own block.

    >>> p = Params()
    >>> round(p.r_min, 4), p.sgta.q, p.ripna.rule
    (1.5915, 1.0, 'paper')
    >>> p.updated({"sgta.q": 0.5, "density": 10}).sgta.q
    0.5
    """

    # --- aircraft (defaults; a flight may carry its own speed and R_min) ---
    speed: float = 500.0 * MPH  # mi/s
    omega_max: float = math.radians(5.0)  # rad/s, maximum turn rate
    # --- conflict detection (RIPNA's predicate; the engine's conflict events use it) ---
    r_sen: float = 10.0  # mi, sensor range
    r_des: float = 6.0  # mi, desired separation (ZEM threshold)
    w_floor: float = 1e-6  # mi/s, relative speed below which a pair is never in conflict
    zem_margin: float = 1e-6  # relative: a ZEM within this of r_des counts as r_des
    flat_zem: float = 2e-7  # relative band of ZEM^2 around the threshold that is the boundary
    flat_w: float = 1e-6  # relative band of |w| around w_floor that is the boundary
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
    # mi: an incident, once open, ends only when the separation exceeds near_miss + this
    near_miss_hysteresis: float = 0.0
    ideal_time: str = "capture"  # t_ideal to the capture circle ("capture") or to D ("centre")
    # --- random-flights test case ---
    density: int = 20  # aircraft airborne during the window
    outer_radius: float = 120.0  # mi
    inner_radius: float = 100.0  # mi
    spawn_interval: float = 5.0  # s
    window: float = 3000.0  # s
    # a spawn waits while an airborne aircraft is closer to its start point than this
    # radius: "none" (never waits), "r_sen" or "near_miss"; retried spawn_interval later
    spawn_wait: str = "none"
    # --- sensing noise (docs/model.md, "Sensing and noise") ---
    pos_noise: float = 0.0  # mi, std dev added to each observed coordinate
    heading_noise_deg: float = 0.0  # deg, std dev added to each observed heading
    # --- engine numerics ---
    dt: float = 0.1  # s, step of the time-stepped reference engine
    broadphase_period: float = 30.0  # s, how often far pairs are re-screened
    root_tol: float = 1e-9  # s, time resolution of root isolation on arcs
    max_events_per_instant: int = 100_000  # Zeno guard
    # --- each registered law's options block, by law name (filled in on construction) ---
    law_options: tuple[tuple[str, LawOptions], ...] = ()

    def __post_init__(self) -> None:
        # every registered law gets its block, its default unless one was given; sorted
        # by law name, so that equal parameters compare and hash equal
        blocks = dict(self.law_options)
        for law, kind in _OPTION_TYPES.items():
            blocks.setdefault(law, kind())
        object.__setattr__(self, "law_options", tuple(sorted(blocks.items())))

    if TYPE_CHECKING:  # ``params.sgta``: see _Block, which register_options installs
        def __getattr__(self, name: str) -> LawOptions: ...

    def with_options(self, **blocks: LawOptions) -> Params:
        """Return a copy with whole law blocks replaced, by law name.

        >>> from dataclasses import replace
        >>> p = Params()
        >>> p.with_options(sgta=replace(p.sgta, q=0.5)).sgta.q
        0.5
        """
        unknown = sorted(set(blocks) - {law for law, _ in self.law_options})
        if unknown:
            raise ParameterError(f"unknown law options: {', '.join(unknown)}")
        return replace(self, law_options=tuple({**dict(self.law_options), **blocks}.items()))

    def updated(self, changes: Mapping[str, Any]) -> Params:
        """Return a copy with parameters changed by name.

        A name is a shared field (``density``), a dotted law option (``sgta.q``), its
        flat alias (``sgta_q``, ``rule``) or a law's name with a mapping of its options
        (``{"sgta": {"q": 0.5}}``, as in :meth:`to_dict`). Values are not checked (call
        :meth:`validate`); an unknown name, or one given twice under two spellings, is a
        :class:`ParameterError`.
        """
        flat = flatten(changes, strict=True)
        shared = {k: v for k, v in flat.items() if "." not in k}
        per_law: dict[str, dict[str, Any]] = {}
        for name, value in flat.items():
            if "." in name:
                law, option = name.split(".", 1)
                per_law.setdefault(law, {})[option] = value
        blocks = {law: replace(getattr(self, law), **opts) for law, opts in per_law.items()}
        return replace(self, **shared).with_options(**blocks)

    @property
    def r_min(self) -> float:
        """Minimum turn radius V/omega_max of the default aircraft, in miles."""
        return self.speed / self.omega_max

    @property
    def spawn_wait_radius(self) -> float:
        """Radius (mi) around a start point that holds a spawn back; 0 when spawns never wait.

        >>> Params().spawn_wait_radius, Params(spawn_wait="r_sen").spawn_wait_radius
        (0.0, 10.0)
        """
        if self.spawn_wait == "r_sen":
            return self.r_sen
        if self.spawn_wait == "near_miss":
            return self.near_miss
        return 0.0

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
        can be flown (the paper's Fig. 4 flies R_des = 7 mi with R_sen = 6 mi). Then each
        law's block validates itself (:meth:`LawOptions.validate`), its messages naming
        the dotted option (``sgta.q``).
        """
        for f in fields(self):
            if f.name != "law_options":
                check_value(f.name, getattr(self, f.name), type(f.default),
                             RANGES.get(f.name), CHOICES.get(f.name), UNITS.get(f.name, ""))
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
        for law, block in self.law_options:
            kind = _OPTION_TYPES.get(law)
            if kind is None or type(block) is not kind:
                raise ParameterError(f"{law} must be the options block of a registered law, "
                                     f"got {block!r}")
            block.validate(law)
        return self

    def to_dict(self) -> dict[str, Any]:
        """Return every parameter as a plain dict, for recording in outputs.

        The dict holds the shared fields, and each law's options as a dict under the
        law's name.

        >>> d = Params().to_dict()
        >>> d["density"], d["sgta"]["q"], d["ripna"]["rule"]
        (20, 1.0, 'paper')
        """
        out: dict[str, Any] = {f.name: getattr(self, f.name) for f in fields(self)
                               if f.name != "law_options"}
        for law, block in self.law_options:
            out[law] = {f.name: getattr(block, f.name) for f in fields(block)}
        return out

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> Params:
        """Build and validate from a dict such as :meth:`to_dict` wrote.

        The dict may also use dotted or old flat names (``sgta_q``); missing names keep
        their defaults, unknown ones are an error.

        >>> Params.from_dict({"sgta_q": 2.0, "lam": 1.0}).to_dict()["sgta"]["q"]
        2.0
        """
        return cls().updated(data).validate()


LATER_PARAMS = ("near_miss_hysteresis", "spawn_wait")
"""Shared parameters added after sweep files and result digests were first written, whose
defaults keep the behaviour from before them. With the laws' ``LEGACY`` options they make
:func:`legacy_values`: a stored run without one was made at that value
(``app.store.resume_plan`` reads it so), and a result digest leaves one at that value out
(``app.runner.result_digest``), so that the digests of every earlier case are unchanged."""

GLOBAL_FIELDS = tuple(f.name for f in fields(Params) if f.name != "law_options")
"""The names of the parameters shared by every law (the plain fields of Params)."""


def flatten(record: Mapping[str, Any], strict: bool = False) -> dict[str, Any]:
    """Return ``record`` with every law option under its dotted name.

    A law's nested mapping (as :meth:`Params.to_dict` writes it) is spread out and old
    flat names are renamed. Other keys are kept as they are, or with ``strict`` refused
    as unknown parameters. CSV and markdown writers and the resume check compare
    parameters in this form.

    >>> flatten({"sgta": {"q": 1.0}, "lam": 0.5, "law": "sgta"})
    {'sgta.q': 1.0, 'ripna.lam': 0.5, 'law': 'sgta'}
    """
    aliases = _aliases()
    out: dict[str, Any] = {}
    unknown: list[str] = []

    def put(name: str, value: Any) -> None:
        if name in out:
            raise ParameterError(f"{name} is given twice")
        out[name] = value

    for key, value in record.items():
        kind = _OPTION_TYPES.get(key)
        if kind is not None and isinstance(value, Mapping):
            names = {f.name for f in fields(kind)}
            for option, v in value.items():
                if option in names or not strict:
                    put(f"{key}.{option}", v)
                else:
                    unknown.append(f"{key}.{option}")
        elif key in aliases:
            put(aliases[key], value)
        elif key in GLOBAL_FIELDS or _is_option(key) or not strict:
            put(key, value)
        else:
            unknown.append(key)
    if unknown:
        raise ParameterError(f"unknown parameter(s): {', '.join(sorted(unknown))}")
    return out


def _is_option(name: str) -> bool:
    law, _, option = name.partition(".")
    kind = _OPTION_TYPES.get(law)
    return kind is not None and option in {f.name for f in fields(kind)}


def canonical_name(name: str) -> str:
    """Return the name of parameter ``name`` as :func:`flatten` writes it.

    ``sgta_q`` becomes ``sgta.q``; ParameterError for a name that is no parameter.

    >>> canonical_name("rule"), canonical_name("sgta.q"), canonical_name("density")
    ('ripna.rule', 'sgta.q', 'density')
    """
    return next(iter(flatten({name: None}, strict=True)))


def default_value(name: str) -> Any:
    """Return the default of parameter ``name`` (any spelling :func:`canonical_name` takes)."""
    name = canonical_name(name)
    law, _, option = name.rpartition(".")
    return getattr(getattr(Params(), law) if law else Params(), option)


def legacy_values() -> dict[str, Any]:
    """Return the parameters added after the stored records and result digests were first made.

    By canonical name (:data:`LATER_PARAMS` at their defaults, and each law's ``LEGACY``),
    each with the value that behaves as before it existed: a stored record without one
    reads with that value (:func:`with_legacy_values`), and a result digest and the
    command line's header leave it out at that value, so that they read as before it.
    """
    shared = {name: default_value(name) for name in LATER_PARAMS}
    return {**shared, **{f"{law}.{name}": value for law, kind in sorted(_OPTION_TYPES.items())
                         for name, value in kind.LEGACY.items()}}


def with_legacy_values(record: Mapping[str, Any]) -> dict[str, Any]:
    """Return a flattened parameter record with every missing :func:`legacy_values` filled in."""
    return {**legacy_values(), **flatten(record)}


def parse_setting(item: str) -> tuple[str, Any]:
    """Return (canonical name, value) of a ``NAME=VALUE`` item, the value of NAME's type.

    A bool is written true/false (or 1/0, yes/no, on/off). ParameterError, saying why,
    for an item that is not NAME=VALUE with a parameter's name or whose value is not of
    the parameter's type; values are not range-checked (:meth:`Params.validate`).

    >>> parse_setting("zem_margin=0"), parse_setting("rule=gradient")
    (('zem_margin', 0.0), ('ripna.rule', 'gradient'))
    """
    name, sep, text = item.partition("=")
    try:
        name = canonical_name(name.strip()) if sep else ""
    except ParameterError:
        name = ""
    if not name:
        raise ParameterError(f"expected NAME=VALUE with a parameter name, got {item!r}")
    return name, parse_value(name, type(default_value(name)), text.strip())


def unit_of(name: str) -> str:
    """Return the unit of parameter ``name`` (``"mi"``, ``"s"``), ``"-"`` for a pure number.

    >>> unit_of("r_sen"), unit_of("sgta.period"), unit_of("ripna.lam")
    ('mi', 's', '-')
    """
    law, _, option = canonical_name(name).rpartition(".")
    units = _OPTION_TYPES[law].UNITS if law else UNITS
    return units.get(option) or "-"  # "" in UNITS: a pure number


def choices_of(name: str) -> tuple[str, ...] | None:
    """Return the names parameter ``name`` may take, or None for a number or a switch.

    >>> choices_of("ripna.rule"), choices_of("r_sen")
    (('paper', 'gradient'), None)
    """
    law, _, option = canonical_name(name).rpartition(".")
    return (_OPTION_TYPES[law].CHOICES if law else CHOICES).get(option)


def parameter_names() -> list[str]:
    """Return every parameter's name: the shared fields, then each law's dotted options."""
    return [*GLOBAL_FIELDS, *(f"{law}.{f.name}" for law, kind in sorted(_OPTION_TYPES.items())
                              for f in fields(kind))]


def option_ranges() -> dict[str, Range]:
    """Return the ranges of every numeric parameter by name.

    These are :data:`RANGES` and each registered law's ``RANGES`` under dotted names.
    """
    out = dict(RANGES)
    for law, kind in sorted(_OPTION_TYPES.items()):
        out.update({f"{law}.{name}": r for name, r in kind.RANGES.items()})
    return out


def recorded_params(record: Mapping[str, Any]) -> dict[str, Any]:
    """Return the parameters in ``record`` in the layout of :meth:`Params.to_dict`.

    ``record`` holds them as this or an earlier version stored them (nested, dotted or
    flat names); other keys are dropped and missing parameters stay missing.

    >>> recorded_params({"sgta_q": 2.0, "density": 4, "law": "sgta"})
    {'sgta': {'q': 2.0}, 'density': 4}
    """
    names = set(parameter_names())
    out: dict[str, Any] = {}
    for name, value in flatten(record).items():
        if name in names:
            law, _, option = name.rpartition(".")
            if law:
                out.setdefault(law, {})[option] = value
            else:
                out[name] = value
    return out


def legacy_flat(record: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``record`` with every law option under its old flat name.

    The old flat name is the one it had before law blocks existed (``sgta_q``, ``rule``);
    a law added since keeps its dotted name. Result digests hash parameters in this form, so
    that they compare across that change.
    """
    back = {dotted: flat for flat, dotted in _aliases().items()}
    return {back.get(k, k): v for k, v in flatten(record).items()}
