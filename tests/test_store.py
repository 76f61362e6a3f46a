"""The sweep file: lines written as runs finish, torn last lines, resume plans."""

from __future__ import annotations

import json
import re
import tempfile
from pathlib import Path

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from ripna_events.app.store import (
    RUN_FIELDS,
    RunStore,
    StoreError,
    check_rows,
    differing_fields,
    normalized,
    read_rows,
    resume_plan,
)
from ripna_events.core import code_identity

PARAMS = {"density": 4, "lam": 0.5, "law": "ripna", "seeds": [0, 1, 2]}


def _row(seed: int, **params: object) -> dict[str, object]:
    return {"seed": seed, "params": {**PARAMS, **params}, "near_misses": seed % 2,
            "code": code_identity()}


def test_append_writes_one_line_per_row_and_reads_back(tmp_path: Path) -> None:
    """Each appended row is one newline-terminated line that reads back equal."""
    path = tmp_path / "runs.jsonl"
    with RunStore.open(path) as store:
        first = store.append(_row(0))
        store.append(_row(1))
    data = path.read_text(encoding="utf-8")
    assert data.endswith("\n")
    assert data.count("\n") == 2
    contents = read_rows(path)
    assert not contents.torn
    assert [r["seed"] for r in contents.rows] == [0, 1]
    assert contents.rows[0] == first == normalized(_row(0))


def test_append_is_on_disk_before_close(tmp_path: Path) -> None:
    """A row is readable from the file as soon as append returns (flushed, fsynced)."""
    path = tmp_path / "runs.jsonl"
    store = RunStore.open(path)
    store.append(_row(0))
    assert [r["seed"] for r in read_rows(path).rows] == [0]
    store.close()


def test_non_finite_floats_are_stored_as_null(tmp_path: Path) -> None:
    """Infinities and nan become null, so every line is strict JSON."""
    path = tmp_path / "runs.jsonl"
    with RunStore.open(path) as store:
        back = store.append({"seed": 0, "params": {}, "x": float("inf"), "y": float("nan")})
    assert back["x"] is None
    assert back["y"] is None
    json.loads(path.read_text(encoding="utf-8"), parse_constant=pytest.fail)


@settings(max_examples=100)
@given(st.integers(1, 5), st.data())
@example(3, None)
def test_a_cut_anywhere_loses_only_the_cut_line(n: int, data: st.DataObject | None) -> None:
    """Cutting a file at any byte keeps every complete line and flags a partial one."""
    lines = [json.dumps(_row(k), sort_keys=True) + "\n" for k in range(n)]
    blob = "".join(lines).encode()
    cut = len(blob) - 7 if data is None else data.draw(st.integers(0, len(blob)))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "runs.jsonl"
        path.write_bytes(blob[:cut])
        contents = read_rows(path)
        ends = [sum(len(x) for x in lines[:k + 1]) for k in range(n)]
        complete = sum(1 for e in ends if e <= cut)
        assert [r["seed"] for r in contents.rows] == list(range(complete))
        assert contents.torn == (cut not in (0, *ends))
        assert contents.good_bytes == (ends[complete - 1] if complete else 0)


def test_a_bad_line_before_the_end_is_an_error(tmp_path: Path) -> None:
    """A line that is not JSON in the middle of a file is refused, not skipped."""
    path = tmp_path / "runs.jsonl"
    path.write_text(json.dumps(_row(0)) + "\nnot json\n" + json.dumps(_row(1)) + "\n",
                    encoding="utf-8")
    with pytest.raises(StoreError, match="line 2"):
        read_rows(path)


def test_a_complete_bad_last_line_is_an_error(tmp_path: Path) -> None:
    """A whole last line that is not JSON makes the file refused, not cut.

    A last line with its newline was written whole; the file may not be a sweep file at
    all.
    """
    path = tmp_path / "notes.txt"
    path.write_text("shopping list\n", encoding="utf-8")
    with pytest.raises(StoreError, match="line 1"):
        RunStore.open(path, resume=True)
    assert path.read_text(encoding="utf-8") == "shopping list\n"


def test_resume_cuts_the_torn_line_and_appends_after_it(tmp_path: Path) -> None:
    """Opening with resume drops a torn last line, so appended rows start a clean line."""
    path = tmp_path / "runs.jsonl"
    path.write_text(json.dumps(_row(0)) + "\n" + json.dumps(_row(1))[:20], encoding="utf-8")
    with RunStore.open(path, resume=True, kinds=None) as store:
        assert store.torn
        assert [r["seed"] for r in store.rows] == [0]
        store.append(_row(1))
    contents = read_rows(path)
    assert not contents.torn
    assert [r["seed"] for r in contents.rows] == [0, 1]


def test_open_with_overwrite_empties_the_file(tmp_path: Path) -> None:
    """A new sweep with overwrite on a file that holds runs starts it afresh."""
    path = tmp_path / "runs.jsonl"
    path.write_text(json.dumps(_row(0)) + "\n", encoding="utf-8")
    with RunStore.open(path, overwrite=True) as store:
        assert store.rows == []
    assert path.read_text(encoding="utf-8") == ""


def test_open_without_resume_or_overwrite_refuses_a_file_with_runs(tmp_path: Path) -> None:
    """A file that holds runs is neither resumed nor replaced unless asked: StoreError."""
    path = tmp_path / "runs.jsonl"
    text = json.dumps(_row(0)) + "\n" + json.dumps(_row(1)) + "\n"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(StoreError, match="already holds 2 line"):
        RunStore.open(path)
    assert path.read_text(encoding="utf-8") == text
    path.write_text("", encoding="utf-8")  # an empty file holds nothing to lose
    RunStore.open(path).close()


def _full_row(seed: int) -> dict[str, object]:
    row: dict[str, object] = {name: 0 for name in RUN_FIELDS}
    row.update(seed=seed, engine="event", law="ripna", event_counts={}, params=PARAMS,
               code=code_identity())
    return row


@pytest.mark.parametrize(("change", "says"), [
    ({"code": {"version": "0.0.9", "digest": "0123456789abcdef"}}, "code"),
    ({"code": None}, "no code"),
    ({"near_misses": "3"}, "near_misses is '3', not a whole number"),
    ({"efficiency": True}, "efficiency is True, not a number"),
    ({"seed": -1}, "seed is -1"),
    ({"params": [1]}, "params is [1], not an object"),
    ({"engine": 3}, "engine is 3, not a name"),
])
def test_resume_refuses_a_row_of_other_code_or_shape_naming_its_line(
        tmp_path: Path, change: dict[str, object], says: str) -> None:
    """A row of another code, or with a field missing or of the wrong kind: its line named."""
    path = tmp_path / "runs.jsonl"
    bad = {**_full_row(1), **change}
    text = "".join(json.dumps(r) + "\n" for r in (_full_row(0), bad, _full_row(2)))
    path.write_text(text, encoding="utf-8")
    with pytest.raises(StoreError, match=r"line 2: .*" + re.escape(says)):
        RunStore.open(path, resume=True)
    assert path.read_text(encoding="utf-8") == text


def test_resume_refuses_a_row_missing_a_metric(tmp_path: Path) -> None:
    """A row without one of the run's fields is refused by check_rows, naming the field."""
    path = tmp_path / "runs.jsonl"
    row = _full_row(0)
    del row["min_separation"]
    path.write_text(json.dumps(_full_row(1)) + "\n" + json.dumps(row) + "\n",
                    encoding="utf-8")
    with pytest.raises(StoreError, match="line 2: no min_separation"):
        check_rows(path, read_rows(path))
    check_rows(path, read_rows(path), belongs=lambda r: r["seed"] == 1)  # only the good one


def test_nullable_fields_may_be_null() -> None:
    """min_separation and the efficiencies may be null (no pair seen, no arrival)."""
    nullable = sorted(n for n, k in RUN_FIELDS.items() if k.endswith("?"))
    assert nullable == ["efficiency", "efficiency_median", "min_separation"]


@pytest.mark.parametrize("where", ["folder", "slash", "missing parent", "parent is a file"])
def test_unusable_paths_are_refused_at_open(tmp_path: Path, where: str) -> None:
    """A folder, a missing parent or a file as parent raise StoreError at once."""
    (tmp_path / "plain.txt").write_text("x", encoding="utf-8")
    path = {"folder": str(tmp_path), "slash": str(tmp_path / "new") + "/",
            "missing parent": str(tmp_path / "no" / "runs.jsonl"),
            "parent is a file": str(tmp_path / "plain.txt" / "runs.jsonl")}[where]
    with pytest.raises(StoreError):
        RunStore.open(path)


def test_a_path_that_cannot_be_opened_is_refused_at_open(tmp_path: Path) -> None:
    """A path the system will not open, even for root (a 300-byte name), raises StoreError.

    It replaces a check of a folder without write permission, which root bypasses.
    """
    target = tmp_path / ("x" * 300 + ".jsonl")
    with pytest.raises(StoreError, match=r"cannot write .*: File name too long"):
        RunStore.open(target)


def test_resume_plan_lists_the_missing_seeds() -> None:
    """Stored seeds are kept (first copy of a duplicate), the rest are missing."""
    rows = [_row(2), _row(0), {**_row(0), "near_misses": 99}, _row(7)]
    plan = resume_plan(rows, {**PARAMS, "seeds": [0, 1, 2, 3]}, [0, 1, 2, 3])
    assert sorted(plan.done) == [0, 2]
    assert plan.done[0]["near_misses"] == 0
    assert plan.missing == [1, 3]


def test_resume_plan_names_the_fields_that_differ() -> None:
    """Stored runs with other parameters are an error naming each differing field."""
    with pytest.raises(StoreError, match=r"density .*lam"):
        resume_plan([_row(0, lam=0.7, density=5)], PARAMS, [0, 1])


def test_resume_plan_only_checks_the_rows_that_belong() -> None:
    """With ``belongs`` the rows of other cells are neither kept nor checked."""
    rows = [{**_row(0, lam=9.0), "cell": "b"}, {**_row(1), "cell": "a"}]
    plan = resume_plan(rows, PARAMS, [0, 1], belongs=lambda r: r.get("cell") == "a")
    assert sorted(plan.done) == [1]
    assert plan.missing == [0]


def test_differing_fields_sees_missing_keys() -> None:
    """A field present on one side only counts as differing."""
    assert differing_fields({"a": 1}, {"a": 1, "b": None}) == ["b"]
