"""Law options blocks in Params: names, records, aliases of the old flat names, values.

Each law owns a frozen block (``params.sgta``, ``params.ripna``, ...). Records nest them
by law name; the flat names they had before (``sgta_q``, ``rule``, ``lam``) are aliases,
and the files under docs/data, written with those names, still read.
"""

from __future__ import annotations

import json
import pickle
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from ripna_events.app.cli import main
from ripna_events.laws.mvp import MvpOptions
from ripna_events.laws.ripna import RipnaOptions
from ripna_events.laws.sgta import SgtaOptions
from ripna_events.laws.vo import VoOptions
from ripna_events.model.params import (
    ParameterError,
    Params,
    canonical_name,
    flatten,
    legacy_flat,
    legacy_values,
    recorded_params,
)

DATA = Path(__file__).resolve().parent.parent / "docs" / "data"
QUICK = ["--density", "2", "--window", "30", "--quiet"]


def test_each_law_owns_its_block() -> None:
    """Params carries one default block per law with options, under the law's name."""
    p = Params()
    assert (p.ripna, p.sgta, p.mvp, p.vo) == (RipnaOptions(), SgtaOptions(), MvpOptions(),
                                              VoOptions())
    assert (p.ripna.rule, p.ripna.lam, p.sgta.q, p.mvp.rpz, p.vo.lookahead) == (
        "paper", 0.5, 1.0, 5.0, 120.0)
    with pytest.raises(AttributeError):
        _ = p.warp  # neither a field nor a law


def test_records_nest_every_option_and_read_back() -> None:
    """to_dict nests each law's options under its name; from_dict rebuilds an equal Params."""
    p = Params(density=7).updated({"sgta.q": 0.5, "ripna.rule": "gradient",
                                   "vo.reciprocal": True, "mvp.margin": 1.5})
    d = p.to_dict()
    assert d["density"] == 7
    assert d["sgta"]["q"] == 0.5
    assert d["ripna"]["rule"] == "gradient"
    assert d["vo"] == {"lookahead": 120.0, "reciprocal": True, "keep_right": 0.5}
    assert "law_options" not in d
    assert "sgta_q" not in d
    assert Params.from_dict(d) == p
    assert Params.from_dict(json.loads(json.dumps(d))) == p


@pytest.mark.parametrize(("flat", "dotted", "value"), [
    ("sgta_q", "sgta.q", 0.5), ("sgta_conflict_gate", "sgta.conflict_gate", False),
    ("rule", "ripna.rule", "gradient"), ("lam", "ripna.lam", 1.25),
    ("mvp_rpz", "mvp.rpz", 4.0), ("vo_lookahead", "vo.lookahead", 60.0),
    ("vo_keep_right", "vo.keep_right", 0.0),
])
def test_old_flat_names_are_aliases_of_the_dotted_ones(flat, dotted, value) -> None:
    """A flat name from before the blocks sets the same option as its dotted name.

    This holds in from_dict and updated alike.
    """
    assert canonical_name(flat) == dotted
    law, option = dotted.split(".")
    by_flat = Params.from_dict({flat: value})
    assert getattr(getattr(by_flat, law), option) == value
    assert by_flat == Params().updated({dotted: value}) == Params.from_dict(
        {law: {option: value}})


def test_unknown_and_doubled_names_are_refused() -> None:
    """Unknown keys stay an error, nested or not, and one option under two names too."""
    for bad, words in (({"warp": 9}, "warp"), ({"sgta": {"zz": 1}}, r"sgta\.zz"),
                       ({"sgta.zz": 1}, r"sgta\.zz"), ({"sgta": 3}, "sgta"),
                       ({"ripna_rule": "paper"}, "ripna_rule"),
                       ({"sgta_q": 1.0, "sgta": {"q": 2.0}}, r"sgta\.q is given twice")):
        with pytest.raises(ParameterError, match=words):
            Params.from_dict(bad)


def test_params_are_values_hashable_comparable_and_picklable() -> None:
    """Equal parameters are equal and hash equal however they were built.

    They survive pickling (process pools and Dask send them); a changed option makes
    them differ.
    """
    a = Params().updated({"sgta.q": 0.5})
    b = Params().with_options(sgta=replace(Params().sgta, q=0.5))
    c = Params.from_dict({"sgta_q": 0.5})
    assert a == b == c
    assert hash(a) == hash(b) == hash(c)
    assert pickle.loads(pickle.dumps(a)) == a
    assert pickle.loads(pickle.dumps(a)).sgta.q == 0.5
    assert a != Params()
    assert len({a, b, c, Params()}) == 2
    with pytest.raises(AttributeError):
        a.sgta.q = 2.0  # type: ignore[misc]


def test_replace_keeps_the_blocks_and_with_options_swaps_them() -> None:
    """dataclasses.replace changes shared fields and keeps every law block.

    with_options replaces whole blocks and refuses an unknown law.
    """
    p = Params().updated({"vo.reciprocal": True})
    q = replace(p, density=3)
    assert q.density == 3
    assert q.vo.reciprocal is True
    assert q.sgta == p.sgta
    r = q.with_options(mvp=MvpOptions(rpz=4.0))
    assert r.mvp.rpz == 4.0
    assert r.vo == q.vo
    assert r.density == 3
    with pytest.raises(ParameterError, match="unknown law options: warp"):
        q.with_options(warp=MvpOptions())


def test_a_block_of_the_wrong_law_is_refused() -> None:
    """validate() refuses a block that is not the one its law registered."""
    with pytest.raises(ParameterError, match="sgta must be the options block"):
        Params().with_options(sgta=MvpOptions()).validate()


def _flat_record() -> dict[str, Any]:
    """Parameters as they were recorded before the law blocks: one of the engine comparison."""
    doc = json.loads((DATA / "compare" / "compare_engines.json").read_text(encoding="utf-8"))
    return dict(doc["params"]["event d=20 tau=0.5"])


def test_every_parameter_is_recorded_under_the_old_flat_names_too() -> None:
    """legacy_flat of a record has exactly the keys the flat Params recorded before blocks.

    Those keys are the ones of a record made before (the engine comparison's
    parameters, docs/data/compare), so result digests compare across the change; the
    parameters added since (legacy_values) come on top, at their defaults
    (``ripna.tie_band`` is no longer at the value that behaves as before it).
    """
    old = _flat_record()
    flat = legacy_flat(Params().to_dict())
    since = legacy_flat(legacy_values())
    assert {name for name in since if name in flat} == set(since)
    for name in since:
        flat.pop(name)
    assert set(flat) == set(old)


def test_saved_records_under_docs_data_still_load() -> None:
    """Parameters saved with the flat names load, with the values they recorded.

    The files are the engine comparison's parameters and the SGTA sensitivity documents.
    """
    old = _flat_record()
    loaded = Params.from_dict(recorded_params(old))
    assert {k: v for k, v in legacy_flat(loaded.to_dict()).items() if k in old} == old
    assert loaded.ripna.rule == old["rule"]
    for name, law, option, value in (("sgta_q=0.5", "sgta", "q", 0.5),
                                     ("sgta_options=7", "sgta", "options", 7),
                                     ("sgta_period=2.5", "sgta", "period", 2.5)):
        doc = json.loads((DATA / "sgta_sens" / f"{name}.json").read_text(encoding="utf-8"))
        p = Params.from_dict(recorded_params(doc["params"]))
        assert getattr(getattr(p, law), option) == value
        assert flatten(doc["params"])[f"{law}.{option}"] == value


@pytest.mark.parametrize("setting", ["sgta.q=0.5", "sgta_q=0.5"])
def test_the_command_line_sets_an_option_by_dotted_or_flat_name(capsys, setting) -> None:
    """--set sgta.q=0.5 and its alias --set sgta_q=0.5 set the same option.

    The option is recorded nested.
    """
    assert main([*QUICK, "--law", "sgta", "--set", setting, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["params"]["sgta"]["q"] == 0.5
    assert "sgta_q" not in doc["params"]


def test_the_ripna_flags_and_set_agree(capsys) -> None:
    """--rule, --set ripna.rule and --set rule set the one option; a later --set wins."""
    for argv in (["--rule", "gradient"], ["--set", "ripna.rule=gradient"],
                 ["--set", "rule=gradient"], ["--rule", "paper", "--set", "rule=gradient"]):
        assert main([*QUICK, *argv]) == 0
        assert "law ripna (rule gradient, lam 0.5, tie_band 1e-09)," in capsys.readouterr().out
    assert main([*QUICK, "--lam", "1.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["params"]["ripna"]["lam"] == 1.5


@pytest.mark.parametrize(("setting", "words"), [
    ("sgta.q=-1", "sgta.q must be in [0, 1000]"),
    ("sgta_q=-1", "sgta.q must be in [0, 1000]"),
    ("sgta.options=4", "sgta.options must be an odd whole number"),
    ("sgta.q=lots", "--set sgta.q: expected a float"),
    ("ripna.rule=sideways", "ripna.rule must be one of paper, gradient"),
    ("sgta.zz=1", "--set expects NAME=VALUE"),
    ("sgta=1", "--set expects NAME=VALUE"),
    ("law_options=1", "--set expects NAME=VALUE"),
])
def test_bad_option_settings_exit_2_with_one_line(capsys, setting, words) -> None:
    """A bad value or name of a law option is exit 2 with one line naming it."""
    assert main([*QUICK, "--set", setting]) == 2
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert out == "", err
    assert len(lines) == 1, err
    assert words in lines[0], err


def test_a_sweep_file_with_flat_names_resumes(capsys, tmp_path) -> None:
    """A --out file whose lines record the old flat names resumes.

    It resumes under today's nested records; one whose options differ is refused naming
    the dotted option.
    """
    out = tmp_path / "runs.jsonl"
    assert main([*QUICK, "--out", str(out)]) == 0
    capsys.readouterr()
    rows = [json.loads(line) for line in out.read_text(encoding="utf-8").splitlines()]
    for row in rows:  # as an earlier version wrote them
        row["params"] = legacy_flat(row["params"])
    assert "sgta_q" in rows[0]["params"]
    assert "sgta" not in rows[0]["params"]
    old = "".join(json.dumps(r, sort_keys=True) + "\n" for r in rows)
    out.write_text(old, encoding="utf-8")
    assert main([*QUICK, "--runs", "2", "--out", str(out), "--resume", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert [r["seed"] for r in doc["runs"]] == [0, 1]
    assert out.read_text(encoding="utf-8").startswith(old)  # the old line is kept
    assert main([*QUICK, "--runs", "3", "--set", "sgta.q=2", "--out", str(out),
                 "--resume"]) == 2
    assert "sgta.q (stored 1.0, now 2.0)" in capsys.readouterr().err
