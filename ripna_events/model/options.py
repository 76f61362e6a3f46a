"""The base of a guidance law's options block.

Each law keeps its own options in a frozen dataclass derived from :class:`LawOptions`,
defined in the law's module; its class attributes say each option's range, choices,
unit and command-line flag, and :meth:`LawOptions.validate` checks a block by them, its
messages naming the dotted option (``sgta.q``). The law registry hands the block type
to :func:`ripna_events.model.params.register_options`, which is how a
:class:`~ripna_events.model.params.Params` comes to hold one per law;
:mod:`.params` re-exports :class:`LawOptions`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Self

from .ranges import Range, check_value

__all__ = ["LawOptions"]


@dataclass(frozen=True, slots=True)
class LawOptions:
    """Base of a guidance law's options block.

    A block is a frozen dataclass whose every field has a default, defined in the law's
    module and registered with its law.

    Subclasses declare their numeric ranges in ``RANGES`` and their named choices in
    ``CHOICES`` (by field name), and may override :meth:`check` for combinations.
    ``FLAT_PREFIX`` is for the laws whose options were flat fields of Params before
    blocks existed: ``"sgta_"`` makes ``sgta_q`` an alias of ``sgta.q``. A new law leaves
    it None.

    ``UNITS`` gives a field's unit (``"mi"``, ``"s"``; a field without one is a pure
    number). ``FLAGS`` names the fields that get a command-line flag of their own, each
    with the flag's help text: ``--`` and the flat name for a law with a ``FLAT_PREFIX``
    (RIPNA's ``--rule``), ``--LAW-FIELD`` otherwise; every field can be set with
    ``--set LAW.FIELD=VALUE`` as well.
    """

    RANGES: ClassVar[Mapping[str, Range]] = {}
    CHOICES: ClassVar[Mapping[str, tuple[str, ...]]] = {}
    UNITS: ClassVar[Mapping[str, str]] = {}  # by field name, as messages name them
    FLAT_PREFIX: ClassVar[str | None] = None
    FLAGS: ClassVar[Mapping[str, str]] = {}
    # options added after the stored records and result digests were first made, each
    # with the value that behaves as before it existed (params.legacy_values)
    LEGACY: ClassVar[Mapping[str, Any]] = {}

    def validate(self, law: str) -> Self:
        """Return ``self`` or raise :class:`ParameterError` naming the first bad value.

        The value is named by its dotted name (``law.field``). Each value's type,
        finiteness, range or choice are checked in that order, then the combinations of
        :meth:`check`.
        """
        for f in fields(self):
            check_value(f"{law}.{f.name}", getattr(self, f.name), type(f.default),
                         self.RANGES.get(f.name), self.CHOICES.get(f.name),
                         self.UNITS.get(f.name, ""))
        self.check(law)
        return self

    def check(self, law: str) -> None:
        """Raise :class:`ParameterError` for a combination of values that cannot be flown.

        Each value already has its type and range; messages name ``law.field``.
        """
