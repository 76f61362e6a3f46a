"""Crash-safe sweep output: one JSON line per run, appended as each run finishes.

A sweep's file (``--out FILE.jsonl``) gets one line per finished run, written, flushed
and fsynced before the next result is taken, so a crash or ``kill -9`` loses at most the
runs still in flight. A kill can cut the last line short; :func:`read_rows` drops such a
torn line, and :meth:`RunStore.open` with ``resume=True`` truncates it away before
appending. Every line records its run's ``seed`` and its ``params``, so
:func:`resume_plan` can check that stored runs belong to the sweep being resumed and say
which seeds are still missing. It compares parameters by their dotted names
(:func:`ripna_events.model.params.flatten`), so a file written when the law options were flat
fields (``sgta_q``) resumes under the nested records written now (``{"sgta": {"q": ...}}``).

The command line and the analysis scripts that run sweeps write through this module.
"""

from __future__ import annotations

import errno
import json
import math
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, fields
from pathlib import Path
from typing import IO, Any

from ..core import code_identity
from ..model.metrics import Metrics
from ..model.params import ParameterError, legacy_values, with_legacy_values

__all__ = [
    "RUN_FIELDS", "Contents", "Plan", "RunStore", "StoreError", "check_rows",
    "differing_fields", "dump_line", "json_ready", "normalized", "read_rows", "resume_plan",
    "with_later_defaults",
]


class StoreError(ValueError):
    """A sweep file that cannot be written or resumed; the message says why."""


def json_ready(obj: Any) -> Any:
    """``obj`` with every non-finite float (JSON has no inf or nan) written as None.

    >>> json_ready({"a": [1.0, float("inf")]})
    {'a': [1.0, None]}
    """
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_ready(v) for v in obj]
    return obj


def dump_line(row: Mapping[str, Any]) -> str:
    """Return the JSON line (keys sorted, no trailing newline) that stores ``row``."""
    return json.dumps(json_ready(dict(row)), sort_keys=True, allow_nan=False)


def normalized(row: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``row`` exactly as it reads back from a file.

    A fresh run and a stored one compare equal only after both went through JSON (tuples
    become lists, inf becomes None).
    """
    out: dict[str, Any] = json.loads(dump_line(row))
    return out


@dataclass(frozen=True, slots=True)
class Contents:
    """What a sweep file holds.

    Its complete rows, and whether a torn last line was dropped (with the byte offset
    where the complete lines end).
    """

    rows: tuple[dict[str, Any], ...]
    torn: bool
    good_bytes: int
    lines: tuple[int, ...] = ()  # the line number (from 1) of each row


def read_rows(path: str | Path) -> Contents:
    """Read a sweep file.

    A last line without its newline (cut off by a kill while it was written) is dropped
    and flagged ``torn``.

    Any other line that is not a JSON object is an error: that file was not written by
    this module, and guessing would risk losing data or mixing sweeps.
    """
    p = Path(path)
    try:
        data = p.read_bytes()
    except IsADirectoryError:
        raise StoreError(f"{p} is a folder, not a sweep file") from None
    except OSError as exc:
        raise StoreError(f"cannot read {p}: {exc.strerror}") from None
    rows: list[dict[str, Any]] = []
    lines: list[int] = []
    pos = 0  # bytes of complete, parsed lines so far
    chunks = data.split(b"\n")
    for k, chunk in enumerate(chunks):
        last = k == len(chunks) - 1 or all(not c.strip() for c in chunks[k + 1:])
        if not chunk.strip():
            if k < len(chunks) - 1:
                pos += len(chunk) + 1
            continue
        complete = k < len(chunks) - 1  # a newline follows: the whole line was written
        row: Any = None
        if complete:
            try:
                row = json.loads(chunk.decode("utf-8"))
            except (UnicodeDecodeError, json.JSONDecodeError, RecursionError):
                row = None
        if not isinstance(row, dict):
            if last and not complete:  # cut off by a kill mid-write: no newline yet
                return Contents(tuple(rows), True, pos, tuple(lines))
            raise StoreError(f"{p}: line {k + 1} is not a JSON object; not a sweep file")
        rows.append(row)
        lines.append(k + 1)
        pos += len(chunk) + 1
    return Contents(tuple(rows), False, pos, tuple(lines))


def _kind(annotation: str) -> str:
    """Return the kind of a Metrics field ("int", "number", "number?") from its annotation."""
    base = "int" if annotation.startswith("int") else "number"
    return base + ("?" if "None" in annotation else "")


RUN_FIELDS: dict[str, str] = {
    "params": "dict", "seed": "int", "engine": "str", "law": "str",
    **{f.name: _kind(str(f.type)) for f in fields(Metrics)},
    "window_start": "number", "window_end": "number", "events": "int",
    "stale_events": "int", "event_counts": "dict", "wall_s": "number", "cpu_s": "number",
}
"""Every field of a run's stored row (its ``params`` and :meth:`RunResult.to_dict`) and its
kind: "int", "number"
(an int or a float), "bool", "str", "dict", or with "?" also null (JSON's null stands for a
missing value or a non-finite float)."""


def _problem(row: Mapping[str, Any], code: Mapping[str, str],
             kinds: Mapping[str, str]) -> str | None:
    """Return what is wrong with a stored row (None if nothing): its code, or a field."""
    if row.get("code") != code:
        stored = row.get("code")
        made = "no code (written before rows recorded it)" if stored is None else (
            f"code {stored!r}")
        return f"a run of {made}, not of this code {dict(code)!r}"
    for name, kind in kinds.items():
        if name not in row:
            return f"no {name}"
        v = row[name]
        base = kind.rstrip("?")
        if v is None and kind.endswith("?"):
            continue
        ok = {"int": isinstance(v, int) and not isinstance(v, bool),
              "number": isinstance(v, int | float) and not isinstance(v, bool),
              "bool": isinstance(v, bool), "str": isinstance(v, str),
              "dict": isinstance(v, dict)}[base]
        if not ok or (name == "seed" and v < 0):
            want = {"int": "a whole number", "number": "a number", "bool": "true or false",
                    "str": "a name", "dict": "an object"}[base]
            return f"{name} is {v!r}, not {want}"
    return None


def check_rows(path: str | Path, contents: Contents, kinds: Mapping[str, str] = RUN_FIELDS,
               belongs: Callable[[Mapping[str, Any]], bool] | None = None) -> None:
    """Raise :class:`StoreError` naming the first line of ``contents`` that cannot be kept.

    A row is kept only if it was written by this code (its ``code`` equals
    :func:`ripna_events.core.code_identity`) and holds every field of ``kinds`` with a
    value of its kind. ``belongs`` picks the rows to check (default
    all).
    """
    code = code_identity()
    numbers = contents.lines or tuple(range(1, len(contents.rows) + 1))
    for line, row in zip(numbers, contents.rows, strict=True):
        if belongs is not None and not belongs(row):
            continue
        problem = _problem(row, code, kinds)
        if problem is not None:
            raise StoreError(f"{path}: line {line}: {problem}; the file was left as it is "
                             "(--resume keeps only complete runs of this code)")


class RunStore:
    """An open sweep file: append one row per finished run, each flushed and fsynced.

    >>> import tempfile, pathlib
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "runs.jsonl"
    >>> with RunStore.open(path) as store:
    ...     _ = store.append({"seed": 0, "params": {"density": 2}})
    >>> [r["seed"] for r in read_rows(path).rows]
    [0]
    """

    def __init__(self, path: Path, fh: IO[str], rows: Sequence[dict[str, Any]], torn: bool):
        self.path = path
        self.code = code_identity()
        self._fh = fh
        self.rows: list[dict[str, Any]] = list(rows)
        self.torn = torn
        self._failed = False  # a write failed: what is still buffered is lost anyway

    @property
    def torn_note(self) -> str:
        """What to tell the user when ``torn``.

        The note says that the line a kill cut short is gone, and that its run is done
        again.
        """
        return (f"{self.path}: dropped a torn last line (a run cut off mid-write); that run "
                "is done again")

    @classmethod
    def open(cls, path: str | Path, resume: bool = False, overwrite: bool = False,
             kinds: Mapping[str, str] | None = RUN_FIELDS,
             belongs: Callable[[Mapping[str, Any]], bool] | None = None) -> RunStore:
        """Open ``path`` for a sweep.

        A new file, or with ``overwrite`` an emptied one, or with ``resume`` the rows
        already there, a torn last line cut off, new rows appended after them. Each row
        appended records this code (:func:`ripna_events.core.code_identity`) as
        ``code``; resuming, every stored row (of those ``belongs`` picks) must be of this
        code and hold the fields of ``kinds`` (:func:`check_rows`; None checks the code
        and params alone).

        Raises :class:`StoreError` at once for a folder, a missing parent folder, a
        path that cannot be written, a file that already holds rows (without ``resume``
        or ``overwrite``) or a row that cannot be kept, so that no run is wasted and no
        run is lost.
        """
        p = Path(path)
        try:
            return cls._open(p, str(path), resume, overwrite, kinds, belongs)
        except OSError as exc:  # a name too long, a loop of links, ...: even for root
            raise StoreError(f"cannot write {p}: {exc.strerror}") from None

    @classmethod
    def _open(cls, p: Path, path: str, resume: bool, overwrite: bool,
              kinds: Mapping[str, str] | None,
              belongs: Callable[[Mapping[str, Any]], bool] | None) -> RunStore:
        if p.is_dir() or path.endswith(("/", os.sep)):
            raise StoreError(f"{p} is a folder; give a file name such as {p / 'runs.jsonl'}")
        if not p.parent.exists():
            raise StoreError(f"folder {p.parent} does not exist")
        if not p.parent.is_dir():
            raise StoreError(f"{p.parent} is not a folder")
        rows: tuple[dict[str, Any], ...] = ()
        torn = False
        mode = "w"
        if resume and p.exists():
            contents = read_rows(p)
            check_rows(p, contents, kinds or {}, belongs)
            rows, torn = contents.rows, contents.torn
            mode = "a"
            if torn:
                try:
                    os.truncate(p, contents.good_bytes)
                except OSError as exc:
                    raise StoreError(f"cannot cut the torn line off {p}: {exc.strerror}"
                                     ) from None
        elif not overwrite and p.is_file() and p.stat().st_size > 0:
            try:
                held = sum(1 for line in p.read_bytes().splitlines() if line.strip())
            except OSError as exc:
                raise StoreError(f"cannot read {p}: {exc.strerror}") from None
            raise StoreError(f"{p} already holds {held} line(s): --resume continues that "
                             "sweep, --overwrite replaces it")
        try:
            fh = p.open(mode, encoding="utf-8")
        except OSError as exc:
            raise StoreError(f"cannot write {p}: {exc.strerror}") from None
        if mode == "a" and p.stat().st_size > 0:
            with p.open("rb") as check:  # a file that ended without a newline
                check.seek(-1, os.SEEK_END)
                if check.read(1) != b"\n":
                    fh.write("\n")
        return cls(p, fh, rows, torn)

    def append(self, row: Mapping[str, Any]) -> dict[str, Any]:
        """Write ``row`` and this code's ``code`` as one line, flush and fsync it.

        Returns the row as it reads back.
        """
        line = dump_line({**row, "code": self.code})
        try:
            self._fh.write(line + "\n")
            self._fh.flush()
            try:
                os.fsync(self._fh.fileno())
            except OSError as exc:  # a device such as /dev/null cannot be synced
                if exc.errno not in (errno.EINVAL, errno.ENOTSUP):
                    raise
        except OSError as exc:
            self._failed = True
            raise StoreError(f"cannot write {self.path}: {exc.strerror}") from None
        out: dict[str, Any] = json.loads(line)
        self.rows.append(out)
        return out

    def close(self) -> None:
        """Close the file (every row is already on disk).

        A failed write leaves its line in the buffer, and closing tries it again: that
        second failure is not news (the first raised StoreError). Any other failure to
        close raises StoreError.
        """
        try:
            self._fh.close()
        except OSError as exc:
            if not self._failed:
                raise StoreError(f"cannot write {self.path}: {exc.strerror}") from None

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def with_later_defaults(stored: Mapping[str, Any]) -> dict[str, Any]:
    """Return flat parameters ``stored`` with each parameter added since at its old value.

    A stored run without one of :func:`ripna_events.model.params.legacy_values` was made
    at that value, the behaviour from before it existed.

    >>> with_later_defaults({"density": 20})["spawn_wait"]
    'none'
    """
    return {**legacy_values(), **stored}


def differing_fields(stored: Mapping[str, Any], current: Mapping[str, Any],
                     ignore: Iterable[str] = ()) -> list[str]:
    """Return the names whose values differ between two parameter records (keys of either).

    >>> differing_fields({"a": 1, "b": 2, "seeds": [0]}, {"a": 1, "b": 3}, ignore=["seeds"])
    ['b']
    """
    skip = set(ignore)
    names = (set(stored) | set(current)) - skip
    missing = object()
    return sorted(n for n in names if stored.get(n, missing) != current.get(n, missing))


def _flat(record: Mapping[str, Any]) -> dict[str, Any]:
    """Return a parameter record flattened, a parameter added since it was made at its old value."""
    try:
        return with_legacy_values(record)
    except ParameterError as exc:  # an option under two names: no version wrote that
        raise StoreError(f"a stored run's parameters do not read: {exc}") from None


@dataclass(frozen=True, slots=True)
class Plan:
    """What a resumed sweep has and still needs: stored rows by seed, missing seeds."""

    done: dict[int, dict[str, Any]]
    missing: list[int]


def resume_plan(rows: Iterable[Mapping[str, Any]], params: Mapping[str, Any],
                seeds: Sequence[int],
                belongs: Callable[[Mapping[str, Any]], bool] | None = None,
                ignore: Iterable[str] = ("seeds",)) -> Plan:
    """Which of ``seeds`` the stored ``rows`` already hold, for the sweep ``params``.

    ``belongs(row)`` picks the rows of this sweep (default: all rows); each of them must
    carry parameters equal to ``params`` (fields in ``ignore`` aside), otherwise
    :class:`StoreError` names the fields that differ, law options by their dotted names
    (``sgta.q``), whether the records nest them or use the old flat names. A seed stored
    twice keeps its first row. Rows of seeds not asked for are left alone.
    """
    current = with_later_defaults(_flat(normalized(params)))
    ignored = tuple(ignore)
    done: dict[int, dict[str, Any]] = {}
    for row in rows:
        if belongs is not None and not belongs(row):
            continue
        stored = row.get("params")
        seed = row.get("seed")
        if not isinstance(stored, dict) or not isinstance(seed, int):
            raise StoreError("a stored run has no seed or no params; not a sweep file")
        stored = with_later_defaults(_flat(stored))
        diff = differing_fields(stored, current, ignored)
        if diff:
            shown = ", ".join(f"{n} (stored {stored.get(n)!r}, now {current.get(n)!r})"
                              for n in diff[:4])
            more = f" and {len(diff) - 4} more" if len(diff) > 4 else ""
            raise StoreError(f"the stored runs were made with other parameters: {shown}{more}")
        done.setdefault(seed, dict(row))
    wanted = set(seeds)
    return Plan({s: r for s, r in done.items() if s in wanted},
                [s for s in seeds if s not in done])
