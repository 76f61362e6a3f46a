"""The compiled core: built where CI says it must be, and equal to the plain-Python source.

The modules of :data:`ripna_events.core.COMPILED` are plain Python that Cython compiles.
Whatever was compiled here must give exactly the results of the same source run by the
interpreter, and a law written in plain Python must fly exactly as a compiled one.
"""

from __future__ import annotations

import gc
import importlib.util
import json
import math
import os
import pickle
import random
import shutil
import struct
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

import ripna_events
from ripna_events import LawSpec, Params
from ripna_events.app.runner import result_digest, run_one
from ripna_events.core import (
    ANNOTATIONS_ARE_C_TYPES,
    ANNOTATIONS_ARE_HINTS,
    COMPILED,
    UNTYPED,
    compiled,
    source_of,
)
from ripna_events.engines.queue import Event
from ripna_events.geometry.dubins import DubinsPlan
from ripna_events.geometry.relative import hypot
from ripna_events.geometry.segments import Arc, Line, Point, record
from ripna_events.geometry.zem import Prediction
from ripna_events.laws.base import Command, Observation, Own
from ripna_events.model.scenario import ring_encounter

from .common import plain_module

PACKAGE = Path(ripna_events.__file__).parent

# small cases that pass through every compiled module: random flights with each law and
# both engines, and a recorded ring encounter of five aircraft with both RIPNA rules
CASES = """
import json, sys
from dataclasses import replace
from ripna_events import Params
from ripna_events.core import compiled
from ripna_events.app.runner import result_digest, run_one
from ripna_events.model.scenario import ring_encounter

p = Params(density=12, window=400.0)
out = {"compiled": any(compiled().values())}
for law in ("ripna", "sgta", "none"):
    out[law] = result_digest(run_one(p, 3, law=law))
out["stepped"] = result_digest(run_one(replace(p, dt=0.5), 3, engine="stepped"))
flights = ring_encounter(5, seed=2)
for rule in ("paper", "gradient"):
    q = Params.from_dict({"capture": 0.1, "tau": 0.05, "reaction": "onset", "rule": rule})
    out["ring-" + rule] = result_digest(run_one(q, 2, flights=flights, record=True))
json.dump(out, sys.stdout)
"""


def _digests(where: Path) -> dict[str, object]:
    """Return the digests of CASES run in a fresh interpreter from folder ``where``.

    ``where`` comes first on its path: a copy of the package there is the one imported.
    """
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    done = subprocess.run([sys.executable, "-c", CASES], env=env, cwd=where,
                          capture_output=True, text=True, timeout=600, check=True)
    out: dict[str, object] = json.loads(done.stdout)
    return out


def test_the_core_is_compiled_under_ci() -> None:
    """CI installs with a C compiler: every module of the core must have been compiled.

    Elsewhere a plain-Python install is legitimate and this test says so.
    """
    built = compiled()
    if not os.environ.get("CI") and not all(built.values()):
        pytest.skip("compiled core not built here (plain-Python install)")
    assert all(built.values()), [name for name, ok in built.items() if not ok]


def test_compiled_and_plain_core_give_identical_results(tmp_path: Path) -> None:
    """The compiled package and its Python sources alone give the same digests.

    The installed (compiled) package and a copy of its Python sources alone, run by the
    interpreter, agree for cases through every compiled module.
    """
    if not any(compiled().values()):
        pytest.skip("compiled core not built here: nothing to compare the source with")
    source = tmp_path / "source"
    shutil.copytree(PACKAGE, source / "ripna_events",
                    ignore=shutil.ignore_patterns("*.so", "*.pyd", "*.c", "__pycache__"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    plain = _digests(source)
    built = _digests(elsewhere)
    assert built.pop("compiled") is True
    assert plain.pop("compiled") is False
    assert plain == built


@pytest.mark.parametrize("rule", ["paper", "gradient"])
def test_a_plain_python_law_flies_exactly_as_the_compiled_one(rule: str) -> None:
    """RIPNA's decide() loaded from its source as plain Python flies as the shipped law.

    Loaded that way (a user's own law, say), it flies a five-aircraft encounter exactly
    as the shipped, possibly compiled, law.
    """
    plain = plain_module("ripna_events.laws.ripna")
    assert not str(plain.__file__).endswith(".so")
    user_law = LawSpec("ripna_plain", plain.decide, "conflict", True, plain.preempts)
    p = Params(capture=0.1, tau=0.05, reaction="onset").updated({"ripna.rule": rule})
    flights = ring_encounter(5, seed=1)
    shipped = run_one(p, 1, law="ripna", flights=flights, record=True)
    own = run_one(p, 1, law=user_law, flights=flights, record=True)
    assert own.chains == shipped.chains
    assert own.modes == shipped.modes
    assert replace(own, law="ripna", wall_s=0.0, cpu_s=0.0) == replace(
        shipped, wall_s=0.0, cpu_s=0.0)
    assert result_digest(replace(own, law="ripna")) == result_digest(shipped)


# the NamedTuples that the hot path builds with record()
RECORDS = (Line, Arc, Event)
FIELD_VALUES = st.one_of(st.floats(allow_nan=False), st.integers(), st.text(max_size=3),
                         st.booleans())


@given(st.sampled_from(RECORDS), st.data())
def test_record_builds_what_tuple_new_builds(cls: type, data: st.DataObject) -> None:
    """record(cls, values), compiled or not, is the NamedTuple tuple.__new__ builds.

    The same class, fields and hash, and tracked by the garbage collector as every
    tuple is when it is made.
    """
    values = tuple(data.draw(FIELD_VALUES) for _ in cls._fields)  # type: ignore[attr-defined]
    made = record(cls, values)
    expected = tuple.__new__(cls, values)
    assert type(made) is cls
    assert made == expected
    assert hash(made) == hash(expected)
    assert made._asdict() == expected._asdict()  # type: ignore[attr-defined]
    assert gc.is_tracked(made)


def test_record_holds_one_reference_to_each_value() -> None:
    """A record holds one reference per field, and gives it back when it goes."""
    value = object()
    before = sys.getrefcount(value)
    made = [record(Line, (value,) * 5) for _ in range(100)]
    assert sys.getrefcount(value) == before + 500
    del made
    assert sys.getrefcount(value) == before


# the records with C fields (segments.Record), each with valid values for its fields
C_RECORDS = (
    (Own, (3, 1.5, -2.0, 4.25, 0.5, 0.1, 1.5)),
    (Observation, (7, 1.0, 2.0, -3.0, 0.125, 0.01)),
    (Command, (-0.05, math.inf, "avoid", True, True, 7)),
    (Prediction, (12.0, 3.5, -0.002)),
    (DubinsPlan, ("CS", -1, 2.0, 1.5, 10.625)),
)


@pytest.mark.parametrize(("cls", "values"), C_RECORDS, ids=lambda c: getattr(c, "__name__", ""))
def test_a_c_record_behaves_as_the_namedtuple_it_replaced(cls: type, values: tuple) -> None:
    """Built by position, keyword or record(); read, compared, copied and pickled by value."""
    made = cls(*values)
    by_name = cls(**dict(zip(cls._fields, values, strict=True)))  # type: ignore[attr-defined]
    assert made == by_name == record(cls, values) == pickle.loads(pickle.dumps(made))
    assert hash(made) == hash(by_name)
    assert tuple(made) == values
    assert made._asdict() == dict(zip(cls._fields, values, strict=True))  # type: ignore[attr-defined]
    assert [getattr(made, name) for name in cls._fields] == list(values)  # type: ignore[attr-defined]
    inner = ", ".join(f"{n}={v!r}" for n, v in zip(cls._fields, values, strict=True))  # type: ignore[attr-defined]
    assert repr(made) == f"{cls.__name__}({inner})"
    first = cls._fields[0]  # type: ignore[attr-defined]
    changed = made._replace(**{first: values[0]})  # type: ignore[attr-defined]
    assert changed == made
    assert changed is not made
    assert made != values  # not a tuple
    with pytest.raises(AttributeError, match="read-only"):
        setattr(made, first, values[0])


def test_own_and_command_keep_their_defaults_and_derived_values() -> None:
    """Command's last three fields default to (False, False, -1); Own derives omega_max."""
    assert Command(0.1, 2.0, "tail") == Command(0.1, 2.0, "tail", False, False, -1)
    assert Own(0, 0.0, 0.0, 0.0, 0.0, 0.1, 2.0).omega_max == 0.05
    assert Command(0.1, 2.0, "avoid", avoiding=True) != Command(0.1, 2.0, "avoid")


def test_the_positional_order_of_each_record_stays() -> None:
    """The field orders that positional construction and unpacking by position rely on.

    The engines unpack the destination Point by position (``cython.cast(tuple, ...)``)
    and build Events by position; users build Own, Observation and Command by position.
    A reordered record would be read wrongly there without an error.
    """
    assert Own._fields == ("ident", "t", "x", "y", "psi", "v", "r_min")
    assert Observation._fields == ("ident", "x", "y", "psi", "v", "u")
    assert Command._fields == ("u", "hold", "mode", "commit", "avoiding", "threat")
    assert Prediction._fields == ("t_go", "zem", "los_rate")
    assert Point._fields == ("x", "y")
    assert DubinsPlan._fields == ("kind", "sense", "first_arc", "handover", "length")
    assert Event._fields == ("t", "kind", "a", "b", "seq", "version")


def test_every_compiled_module_says_what_its_annotations_mean() -> None:
    """The first line of each compiled module: annotations are C types, or (UNTYPED) hints.

    setup.py compiles the modules of core.UNTYPED with annotation typing off and the
    others with it on, so the line is what the compiler does with the file.
    """
    for name in sorted(COMPILED):
        first = source_of(PACKAGE, name).read_text(encoding="utf-8").splitlines()[0]
        assert first == (ANNOTATIONS_ARE_HINTS if name in UNTYPED
                         else ANNOTATIONS_ARE_C_TYPES), name


def test_every_compiled_module_exists() -> None:
    """core.COMPILED names real modules of the package (setup.py compiles that list)."""
    for name in COMPILED:
        assert importlib.util.find_spec(name) is not None, name


def test_a_source_edited_after_compiling_runs_the_core_from_source(tmp_path: Path) -> None:
    """In a checkout, a stale compiled module makes the whole core run from source.

    A compiled module whose source is newer than its compiled file would shadow the
    edit: the package then runs the whole core from source, and warns.
    """
    if not all(compiled().values()):
        pytest.skip("compiled core not built here")
    shutil.copytree(PACKAGE, tmp_path / "ripna_events",
                    ignore=shutil.ignore_patterns("__pycache__"))
    source = tmp_path / "ripna_events" / "geometry" / "conflict.py"
    later = time.time() + 10.0  # after every compiled file
    os.utime(source, (later, later))
    probe = ("import json, ripna_events as rp\n"
             "r = rp.simulate(rp.Params(), flights=[rp.toward(0.0, 0.0, 30.0, 0.0)])\n"
             "print(json.dumps([any(rp.compiled().values()), r.metrics.flights_counted]))")
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    done = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300, check=True)
    assert json.loads(done.stdout) == [False, 1]
    assert "geometry/conflict.py changed since the core was compiled" in done.stderr


def test_stale_modules_compares_source_and_compiled_times(tmp_path: Path) -> None:
    """stale_modules names exactly the modules whose .py is newer than their compiled file.

    A module with no compiled file is never stale.
    """
    from importlib.machinery import EXTENSION_SUFFIXES

    from ripna_events.core import stale_modules

    (tmp_path / "geometry").mkdir()
    (tmp_path / "laws").mkdir()
    for rel, source_time, built_time in (("geometry/roots", 200.0, 100.0),
                                         ("geometry/zem", 100.0, 200.0),
                                         ("laws/ripna", 300.0, None)):
        py = tmp_path / f"{rel}.py"
        py.write_text("")
        os.utime(py, (source_time, source_time))
        if built_time is not None:
            so = tmp_path / f"{rel}{EXTENSION_SUFFIXES[0]}"
            so.write_text("")
            os.utime(so, (built_time, built_time))
    assert stale_modules(tmp_path) == {
        "ripna_events.geometry.roots": tmp_path / "geometry" / "roots.py"}


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def _needs_compiled_hypot() -> None:
    if not compiled()["ripna_events.geometry.relative"]:
        pytest.skip("plain Python: relative.hypot is math.hypot itself")


@given(st.floats(), st.floats())
def test_the_compiled_hypot_is_math_hypot_bit_for_bit(x: float, y: float) -> None:
    """Compiled, relative.hypot computes math.hypot's bits without calling it.

    Any doubles: NaN, infinities, zeros of either sign and subnormals included.
    """
    _needs_compiled_hypot()
    assert _bits(hypot(x, y)) == _bits(math.hypot(x, y))


def test_the_compiled_hypot_is_math_hypot_on_random_doubles() -> None:
    """The same, on 100,000 pairs of random bit patterns and 100,000 of random miles."""
    _needs_compiled_hypot()
    rng = random.Random(7)
    words = struct.unpack("<200000d", rng.randbytes(8 * 200000))
    miles = [rng.uniform(-100.0, 100.0) for _ in range(200000)]
    edges = [0.0, -0.0, 5e-324, 1e-310, 2.2250738585072014e-308, 1.0, 3.0, 4.0,
             1.7976931348623157e308, math.inf, -math.inf, math.nan]
    pairs = [*zip(words[::2], words[1::2], strict=True),
             *zip(miles[::2], miles[1::2], strict=True),
             *((a, b) for a in edges for b in edges)]
    wrong = [(x, y) for x, y in pairs if _bits(hypot(x, y)) != _bits(math.hypot(x, y))]
    assert wrong == []
