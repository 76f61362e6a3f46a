"""The shared report toolkit.

Interval formatting (ripna_events.app.report), the analysis scripts' option lists, writers
and lazy matplotlib, their stored cells of runs, and the engine comparison's match
statistics (analysis._report).
"""

from __future__ import annotations

import csv
import doctest
import json
import math
import statistics
import sys
from pathlib import Path

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import ripna_events as rp
from analysis import _report as rep
from analysis import compare_engines, compare_laws
from ripna_events.app import report
from ripna_events.app.report import adaptive, bounds, fixed, general, interval
from ripna_events.app.store import StoreError
from ripna_events.core import code_identity
from ripna_events.model.metrics import Estimate, estimate, method_of, t_quantile

NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize("module", [report, rep], ids=["ripna_events.app.report", "_report"])
def test_the_doctests_pass(module):
    """Every example in the two modules' docstrings runs as written."""
    result = doctest.testmod(module, raise_on_error=False)
    assert result.attempted > 0
    assert result.failed == 0

# ---------------------------------------------------------------------------------------
# numbers and intervals
# ---------------------------------------------------------------------------------------


def test_interval_reads_mean_then_bounds():
    """An estimate with an interval reads ``mean [low, high]``, from the object or its dict."""
    est = Estimate(2.0, 1.5, 2.5, 3)
    assert interval(est, fixed) == "2.00 [1.50, 2.50]"
    assert interval(est.to_dict(), fixed) == "2.00 [1.50, 2.50]"
    assert interval(est) == "2 [1.5, 2.5]"
    assert interval(est, adaptive) == "2 [1.5, 2.5]"


def test_a_single_run_reads_its_mean_alone():
    """One run has no interval: the mean alone, and no bounds column."""
    est = estimate([3.25], "log-t")
    assert interval(est, fixed) == "3.25"
    assert bounds(est) == ""


def test_an_empty_estimate_reads_a_dash():
    """No value at all (every run None) is ``-``, with or without a formatter."""
    est = estimate([None, None], "log-t")
    assert est.mean is None
    assert interval(est) == "-"
    assert interval(est, fixed) == "-"
    assert interval(estimate([], "t")) == "-"
    assert bounds(est) == ""


@pytest.mark.parametrize("bad", [NAN, INF, -INF, None])
def test_missing_or_non_finite_numbers_read_a_dash(bad):
    """None, nan and +-inf read ``-`` under every formatter and as a mean."""
    assert general(bad) == fixed(bad) == fixed(bad, 4) == adaptive(bad) == "-"
    assert interval(Estimate(bad, 1.0, 2.0, 2), fixed) == "-"


def test_a_non_finite_bound_reads_a_dash_in_its_place():
    """A bound that is not finite shows as ``-`` inside the brackets, the mean kept."""
    assert interval(Estimate(2.0, 1.0, INF, 2), fixed) == "2.00 [1.00, -]"
    assert bounds(Estimate(2.0, NAN, 3.0, 2), fixed) == "[-, 3.00]"


def test_number_formatters_by_size():
    """Each number formatter writes the digits its size calls for.

    general: 4 significant digits, whole from 1e4; adaptive: 0, 1 or 3 significant
    decimals by size; fixed: the digits asked for; ints are written as they are.
    """
    assert general(0.1234567) == "0.1235"
    assert general(9999.4) == "9999"
    assert general(12345.6) == "12346"
    assert general(-12345.6) == "-12346"
    assert general(7) == "7"
    assert general(0.5, 2) == "0.5"
    assert adaptive(150.4) == "150"
    assert adaptive(-150.4) == "-150"
    assert adaptive(12.34) == "12.3"
    assert adaptive(1.2345) == "1.23"
    assert adaptive(0) == "0"
    assert fixed(2.5) == "2.50"
    assert fixed(2.55, 1) == "2.5"
    assert fixed(3, 0) == "3"


finite = st.floats(-1e6, 1e6, allow_nan=False)


@given(st.lists(finite, min_size=3, max_size=8))
@example([0.0, 0.0, 1.0])
@example([1e6, -1e6, 0.0])
def test_interval_text_rounds_the_estimate(xs):
    """The numbers in ``mean [low, high]`` are the estimate's, rounded to the digits shown.

    They keep low <= mean <= high.
    """
    est = estimate(xs, "t")
    if est.low is None:  # no spread: the mean alone
        assert interval(est, fixed) == fixed(est.mean)
        return
    text = interval(est, fixed)
    mean, rest = text.split(" [")
    low, high = rest.rstrip("]").split(", ")
    for shown, exact in ((mean, est.mean), (low, est.low), (high, est.high)):
        assert exact is not None
        assert abs(float(shown) - exact) <= 0.005 + 1e-9 * abs(exact)
    assert float(low) <= float(mean) <= float(high)


# ---------------------------------------------------------------------------------------
# option lists, tables and files
# ---------------------------------------------------------------------------------------


def test_option_lists_skip_empty_items():
    """Comma-separated lists take spaces and empty items; a non-number is a ValueError."""
    assert rep.floats("0.1, 0.5,,1") == [0.1, 0.5, 1.0]
    assert rep.ints("20,40,") == [20, 40]
    assert rep.ints("") == []
    with pytest.raises(ValueError, match="invalid literal for int"):
        rep.ints("20,x")


def test_markdown_table_has_a_header_a_rule_and_one_line_per_row():
    """The header, the ``|---|`` rule with one dash group per column, then each row."""
    text = rep.markdown_table(["N", "law", "eff."], [[20, "ripna", "0.99"], [40, "vo", "-"]])
    assert text == ("| N | law | eff. |\n|---|---|---|\n| 20 | ripna | 0.99 |\n"
                    "| 40 | vo | - |")


cell = st.text(st.characters(blacklist_characters="|\n\r", blacklist_categories=("Cs",)),
               min_size=1, max_size=6).map(lambda s: s.strip() or "x")


@given(st.integers(1, 5).flatmap(lambda k: st.tuples(
    st.lists(cell, min_size=k, max_size=k),
    st.lists(st.lists(cell, min_size=k, max_size=k), max_size=4))))
def test_markdown_table_lines_all_have_the_header_width(table):
    """Every line of a table has as many cells as the header, and they read back."""
    header, rows = table
    lines = rep.markdown_table(header, rows).split("\n")
    assert len(lines) == 2 + len(rows)
    assert lines[1] == "|" + "---|" * len(header)
    for line, want in zip([lines[0], *lines[2:]], [header, *rows], strict=True):
        assert line.startswith("| ")
        assert line.endswith(" |")
        assert line[2:-2].split(" | ") == want


def test_csv_round_trip(tmp_path: Path):
    """write_csv reads back as its header and rows (None as an empty field)."""
    path = tmp_path / "t.csv"
    rep.write_csv(path, ["a", "b", "c"], [[1, 0.5, None], ["x,y", 'q"uote', 3]])
    with path.open(newline="", encoding="utf-8") as fh:
        assert list(csv.reader(fh)) == [["a", "b", "c"], ["1", "0.5", ""],
                                        ["x,y", 'q"uote', "3"]]


def test_dict_csv_round_trip(tmp_path: Path):
    """write_dict_csv writes the given columns in order; a missing value is empty."""
    path = tmp_path / "d.csv"
    rep.write_dict_csv(path, ["density", "mean"], [{"density": 20, "mean": 1.5},
                                                   {"density": 40, "mean": None}])
    with path.open(newline="", encoding="utf-8") as fh:
        assert list(csv.DictReader(fh)) == [{"density": "20", "mean": "1.5"},
                                            {"density": "40", "mean": ""}]


def test_write_table_writes_the_same_cells_as_markdown_and_csv(tmp_path: Path):
    """name.md is the bold title, a blank line and the table; name.csv the same cells."""
    text = rep.write_table(tmp_path, "t1", "Table", ["N", "x"], [[20, "1.00 [0.50, 1.50]"]])
    assert text == "**Table**\n\n| N | x |\n|---|---|\n| 20 | 1.00 [0.50, 1.50] |\n"
    assert (tmp_path / "t1.md").read_text(encoding="utf-8") == text
    assert (tmp_path / "t1.csv").read_bytes() == b'N,x\r\n20,"1.00 [0.50, 1.50]"\r\n'


def test_write_json_sorts_keys_and_writes_the_rest_as_text(tmp_path: Path):
    """The seeds-and-parameters record reads back; a value JSON lacks becomes a string."""
    path = tmp_path / "meta.json"
    rep.write_json(path, {"seeds": [0, 1], "out": Path("a/b"), "a": {"z": 1, "b": 2}})
    text = path.read_text(encoding="utf-8")
    assert json.loads(text) == {"a": {"b": 2, "z": 1}, "out": "a/b", "seeds": [0, 1]}
    assert text.index('"a"') < text.index('"out"') < text.index('"seeds"')
    assert text.index('"b"') < text.index('"z"')


def test_json_lines_round_trip_keeps_inf_and_earlier_rows(tmp_path: Path):
    """Rows appended (an unbounded gap included) read back; a new writer appends."""
    path = tmp_path / "cases.jsonl"
    with rep.JsonLines(path) as sink:
        sink.append({"seed": 0, "d_eff": INF})
    with rep.JsonLines(path) as sink:
        sink.append({"seed": 1, "d_eff": 0.25, "check": None})
    rows = rep.read_json_lines(path)
    assert [r.pop("code") for r in rows] == [code_identity()] * 2  # each row says its code
    assert rows == [{"seed": 0, "d_eff": INF}, {"check": None, "d_eff": 0.25, "seed": 1}]
    assert path.read_text(encoding="utf-8").splitlines()[1].startswith('{"check": null')


def test_a_torn_json_line_is_dropped_with_a_note(tmp_path: Path, capsys):
    """A line cut short by a kill is left out and named on stderr."""
    path = tmp_path / "cases.jsonl"
    path.write_text('{"seed": 0}\n{"seed": 1, "d_e', encoding="utf-8")
    assert rep.read_json_lines(path) == [{"seed": 0}]
    assert "dropped an incomplete line" in capsys.readouterr().err


def test_error_bars_are_the_distances_to_the_bounds():
    """Below and above each mean; 0 without an interval or a mean."""
    assert rep.error_bars([(2.0, 1.5, 3.0), (1.0, None, None), (None, None, None)]) == [
        [0.5, 0.0, 0.0], [1.0, 0.0, 0.0]]


# ---------------------------------------------------------------------------------------
# matplotlib, imported lazily
# ---------------------------------------------------------------------------------------


@pytest.fixture
def no_matplotlib(monkeypatch):
    """Imports of matplotlib fail, as where the plot extra is not installed."""
    for name in ("matplotlib", "matplotlib.pyplot"):
        monkeypatch.setitem(sys.modules, name, None)


def test_pyplot_without_matplotlib_says_how_to_install_it(no_matplotlib):
    """The error is an ImportError that names the plot extra."""
    with pytest.raises(rep.PlotUnavailable, match=r"pip install 'ripna_events\[plot\]'"):
        rep.pyplot()
    assert issubclass(rep.PlotUnavailable, ImportError)


def test_a_figure_without_matplotlib_is_skipped_with_one_line(no_matplotlib, tmp_path, capsys):
    """The scripts' figures are skipped with one line on stderr and no file."""
    assert rep.pyplot_or_skip() is None
    compare_laws.figure(tmp_path / "f.png", {}, 2)
    err = capsys.readouterr().err.splitlines()
    assert err == [f"{rep.MISSING_PLOT}: figure skipped, data written as CSV"] * 2
    with pytest.raises(rep.PlotUnavailable):
        compare_engines.plot(tmp_path / "g.png", [], "a title")
    assert not list(tmp_path.iterdir())


def test_pyplot_draws_to_files_only():
    """With matplotlib, pyplot is on the Agg backend (no display needed)."""
    pytest.importorskip("matplotlib")
    assert rep.pyplot().get_backend().lower() == "agg"


# ---------------------------------------------------------------------------------------
# metrics of runs and stored cells
# ---------------------------------------------------------------------------------------


def test_value_reads_metrics_and_result_fields():
    """A metric comes from the run's metrics, a timing from the result, as floats."""
    r = rp.simulate(rp.Params(), flights=[rp.toward(0.0, 0.0, 30.0, 0.0)])
    assert rep.value(r, "near_misses") == 0.0
    assert isinstance(rep.value(r, "near_misses"), float)
    assert rep.value(r, "cpu_s") == r.cpu_s
    assert rep.value(r, "min_separation") is None  # a lone flight has no neighbour
    est = rep.estimate_of([r, r], "efficiency", 100.0)
    assert est.mean == pytest.approx(100.0 * r.metrics.efficiency)
    assert est.n == 2
    assert rep.estimate_of([r], "min_separation").mean is None


CONFIGS = {"ripna": ("RIPNA", "ripna", {"ripna.rule": "paper"}), "none": ("none", "none", {})}


def test_cell_runner_keeps_stored_runs_when_resuming(tmp_path: Path):
    """A resumed cell reads its runs back from runs.jsonl and runs none again.

    A cell stored with other parameters is refused.
    """
    params = rp.Params(density=2, window=60.0)
    first = rep.CellRunner([0, 1], 1, tmp_path, True, False, "test", CONFIGS)
    try:
        fresh = first.cell("N=2", "ripna", params)
    finally:
        first.close()
    assert [r.seed for r in fresh] == [0, 1]
    rows = [json.loads(line) for line in (tmp_path / "runs.jsonl").read_text().splitlines()]
    assert [(r["cell"], r["config"], r["params"]["ripna"]["rule"]) for r in rows] == [
        ("N=2", "ripna", "paper")] * 2
    again = rep.CellRunner([0, 1], 1, tmp_path, True, True, "test", CONFIGS)
    try:
        kept = again.cell("N=2", "ripna", params)
        assert len(again.store.rows) == 2
        with pytest.raises(StoreError, match="lam"):
            again.cell("N=2", "ripna",
                       rp.Params(density=2, window=60.0).updated({"ripna.lam": 0.75}))
    finally:
        again.close()
    assert [r.to_dict() for r in kept] == [r.to_dict() for r in fresh]


# ---------------------------------------------------------------------------------------
# match statistics
# ---------------------------------------------------------------------------------------


def test_inside_interval_by_hand():
    """Inside, on and beyond the bounds; the relative tie; one run; no value."""
    est = {"mean": 2.0, "low": 1.0, "high": 3.0}
    assert rep.inside_interval(1.0, est)
    assert rep.inside_interval(3.0, est)
    assert rep.inside_interval(3.0 + 1e-12, est)  # rounding, not a difference
    assert not rep.inside_interval(3.001, est)
    assert not rep.inside_interval(0.5, est)
    single = {"mean": 2.0, "low": None, "high": None}
    assert rep.inside_interval(2.0, single)
    assert not rep.inside_interval(2.1, single)
    assert not rep.inside_interval(None, est)
    assert not rep.inside_interval(2.0, {"mean": None, "low": None, "high": None})


def _summary(**metrics: list[float | None]) -> dict:
    return {m: estimate(v, method_of(m)).to_dict() for m, v in metrics.items()}


def test_interval_match_by_hand():
    """Both means inside each other's interval for every metric; failures are named."""
    # near misses: 2 [0.58, 6.93] and 3 [1.31, 6.87] (log-t); pairs: 5 (no spread), 6 [3.97, 9.08]
    a = _summary(near_misses=[1.0, 2.0, 3.0], distinct_pairs=[5.0, 5.0, 5.0])
    b = _summary(near_misses=[2.0, 3.0, 4.0], distinct_pairs=[5.0, 6.0, 7.0])
    both = ["near_misses", "distinct_pairs"]
    assert rep.interval_failures(a, b, both) == ["distinct_pairs"]  # 6 is not a's 5
    assert rep.interval_match(a, b, ["near_misses"])
    assert rep.interval_match(b, a, ["near_misses"])
    assert not rep.interval_match(a, b, both)
    assert not rep.interval_match(b, a, ["distinct_pairs"])
    assert not rep.interval_match(a, _summary(near_misses=[None]), ["near_misses"])


def _rows(values: dict[int, float | None]) -> list[dict]:
    return [{"seed": s, "near_misses": v} for s, v in values.items()]


def test_paired_match_by_hand():
    """The interval of the per-seed differences must contain 0."""
    base = _rows({0: 1.0, 1: 2.0, 2: 3.0})
    assert rep.paired_match(base, base, ["near_misses"])  # differences 0, 0, 0
    # differences 1, 2, 3: mean 2, half-width 4.303 / sqrt(3) = 2.48 > 2 (paired: t)
    assert rep.paired_match(base, _rows({0: 0.0, 1: 0.0, 2: 0.0}), ["near_misses"])
    # differences 0.1 each: no spread, no interval: the mean 0.1 is not 0
    assert not rep.paired_match(base, _rows({0: 0.9, 1: 1.9, 2: 2.9}), ["near_misses"])
    # differences 3, 4, 5: mean 4, half-width 2.48
    assert not rep.paired_match(_rows({0: 4.0, 1: 6.0, 2: 8.0}), base, ["near_misses"])
    # seed 2 only on one side and seed 1's missing value are left out: one difference, 0
    assert rep.paired_match(base, _rows({0: 1.0, 1: None, 3: 9.0}), ["near_misses"])
    assert not rep.paired_match(base, _rows({0: 2.0, 3: 1.0}), ["near_misses"])
    assert not rep.paired_match(base, _rows({5: 1.0}), ["near_misses"])  # no common seed


def test_engine_paired_differences_by_hand():
    """paired_differences: per density, tau and dt, stepped - event seed by seed (t)."""
    rows = [{"density": 1, "engine": e, "setting": st_, "seed": k, "near_misses": v,
             "distinct_pairs": 1.0, "pair_seconds": 0.0, "min_separation": None,
             "efficiency": 0.9, "efficiency_median": 0.9, "cpu_s": c}
            for e, st_, vs, c in (("event", 0.5, [1.0, 2.0, 3.0], 1.0),
                                  ("stepped", 0.1, [2.0, 2.0, 5.0], 3.0))
            for k, v in enumerate(vs)]
    (p,) = compare_engines.paired_differences(rows, [1], [0.5], [0.1])
    assert (p["density"], p["tau"], p["dt"]) == (1, 0.5, 0.1)
    nm = p["near_misses"]  # differences 1, 0, 2
    half = t_quantile(2) * 1.0 / math.sqrt(3)
    assert (nm["mean"], nm["method"]) == (1.0, "t")
    assert (nm["low"], nm["high"]) == pytest.approx((1.0 - half, 1.0 + half))
    assert p["efficiency"]["method"] == "atanh-t"
    assert p["efficiency"]["note"] == "no spread: every run gave this value"
    assert p["min_separation"]["n"] == 0
    assert p["cpu_s"]["mean"] == 2.0


def _study(settings_values: dict[tuple[str, float], tuple[list[float], float]],
           densities=(1,)) -> tuple[list[dict], list[dict]]:
    """Return the rows and summaries of a study with metric ``x``.

    Given per (engine, setting): the values of seeds 0, 1, ... and the CPU seconds of
    each run, the same at every density.
    """
    rows, summaries = [], []
    for d in densities:
        for (engine, setting), (xs, cpu) in settings_values.items():
            group = [{"density": d, "engine": engine, "setting": setting, "seed": k,
                      "near_misses": v, "cpu_s": cpu} for k, v in enumerate(xs)]
            rows += group
            summaries.append({"density": d, "engine": engine, "setting": setting,
                              "near_misses": estimate(xs, "log-t").to_dict(),
                              "cpu_s": estimate([cpu] * len(xs), "log-t").to_dict()})
    return rows, summaries


def test_match_table_by_hand():
    """The interval match needs dt 0.2 (CPU ratio 2), the paired one 0.1 (ratio 4).

    Here dt 0.1 matches both ways, dt 0.2 only by intervals, dt 0.5 not at all.
    """
    rows, summ = _study({("event", 0.5): ([1.0, 2.0, 3.0], 1.0),
                         ("stepped", 0.1): ([1.0, 2.0, 3.0], 4.0),
                         ("stepped", 0.2): ([1.1, 2.1, 3.1], 2.0),
                         ("stepped", 0.5): ([10.0, 11.0, 12.0], 1.0)})
    table = rep.match_table(rows, summ, [1], [0.5], [0.1, 0.2, 0.5], ["near_misses"])
    per = table["0.5"]
    assert per["interval"] == {"match": {"0.1": [True], "0.2": [True], "0.5": [False]},
                               "dt_needed": 0.2, "cost_ratio": {1: 2.0}}
    assert per["paired"] == {"match": {"0.1": [True], "0.2": [False], "0.5": [False]},
                             "dt_needed": 0.1, "cost_ratio": {1: 4.0}}
    assert per["interval_failures"] == {"0.1": {"1": []}, "0.2": {"1": []},
                                        "0.5": {"1": ["near_misses"]}}
    assert per["dt_needed_by_metric"] == {"near_misses": 0.2}


def test_match_table_needs_every_smaller_dt_to_match():
    """A dt that matches above one that does not is not enough: nothing is needed."""
    rows, summ = _study({("event", 1.0): ([1.0, 2.0, 3.0], 1.0),
                         ("stepped", 0.1): ([10.0, 11.0, 12.0], 3.0),
                         ("stepped", 0.2): ([1.0, 2.0, 3.0], 2.0)})
    per = rep.match_table(rows, summ, [1], [1.0], [0.2, 0.1], ["near_misses"])["1"]
    for kind in ("interval", "paired"):
        assert per[kind]["match"] == {"0.2": [True], "0.1": [False]}
        assert per[kind]["dt_needed"] is None
        assert per[kind]["cost_ratio"] is None
    assert per["dt_needed_by_metric"] == {"near_misses": None}


# brute-force oracle: the definitions, written out from the raw runs


def _ci(xs: list[float], log: bool) -> tuple[float, float, float]:
    """Mean and interval (log-t for a count, t for a difference); the mean twice if none."""
    mean = statistics.fmean(xs)
    if len(xs) < 3 or statistics.stdev(xs) == 0.0:
        return mean, mean, mean
    half = t_quantile(len(xs) - 1) * statistics.stdev(xs) / math.sqrt(len(xs))
    if log:
        return mean, mean / math.exp(half / mean), mean * math.exp(half / mean)
    return mean, mean - half, mean + half


def _oracle_interval(xa: list[float], xb: list[float]) -> bool:
    (ma, la, ha), (mb, lb, hb) = _ci(xa, log=True), _ci(xb, log=True)
    slack_a, slack_b = rep.TIE * max(1.0, abs(ma)), rep.TIE * max(1.0, abs(mb))
    return lb - slack_b <= ma <= hb + slack_b and la - slack_a <= mb <= ha + slack_a


def _oracle_paired(xa: list[float], xb: list[float]) -> bool:
    _, low, high = _ci([a - b for a, b in zip(xa, xb, strict=True)], log=False)
    return low - rep.TIE <= 0.0 <= high + rep.TIE


DTS = (0.05, 0.1, 0.2, 0.5)


@st.composite
def studies(draw):
    """Draw two densities, two event periods, a subset of DTS, 2-4 seeds.

    The values are small integers, so that equal means and zero spreads are frequent.
    """
    seeds = draw(st.integers(2, 4))
    dts = draw(st.lists(st.sampled_from(DTS), min_size=1, max_size=4, unique=True))
    values = st.lists(st.integers(0, 4).map(float), min_size=seeds, max_size=seeds)
    data = {}
    for d in (1, 2):
        for key in [("event", 0.25), ("event", 1.0), *[("stepped", dt) for dt in dts]]:
            data[(d, *key)] = (draw(values), float(draw(st.integers(1, 9))))
    return dts, data


@settings(max_examples=150)
@given(studies())
def test_match_table_needs_the_largest_dt_at_and_below_which_all_match(study):
    """The match table agrees with the definitions applied by brute force.

    That is every flag, the dt each definition needs (the largest tested dt such that it
    and every smaller one match at every density) and its CPU ratio.
    """
    dts, data = study
    rows, summaries = [], []
    for (d, engine, setting), (xs, cpu) in data.items():
        rows += [{"density": d, "engine": engine, "setting": setting, "seed": k, "near_misses": v,
                  "cpu_s": cpu} for k, v in enumerate(xs)]
        summaries.append({"density": d, "engine": engine, "setting": setting,
                          "near_misses": estimate(xs, "log-t").to_dict(),
                          "cpu_s": estimate([cpu] * len(xs), "log-t").to_dict()})
    table = rep.match_table(rows, summaries, [1, 2], [0.25, 1.0], dts, ["near_misses"])
    for tau in (0.25, 1.0):
        per = table[f"{tau:g}"]
        oracles = {"interval": _oracle_interval, "paired": _oracle_paired}
        for kind, oracle in oracles.items():
            flags = {dt: [oracle(data[(d, "stepped", dt)][0], data[(d, "event", tau)][0])
                          for d in (1, 2)] for dt in dts}
            assert per[kind]["match"] == {f"{dt:g}": f for dt, f in flags.items()}
            good = [dt for dt in dts if all(all(flags[e]) for e in dts if e <= dt)]
            needed = max(good, default=None)
            assert per[kind]["dt_needed"] == needed
            if needed is None:
                assert per[kind]["cost_ratio"] is None
            else:
                assert per[kind]["cost_ratio"] == pytest.approx(
                    {d: data[(d, "stepped", needed)][1] / data[(d, "event", tau)][1]
                     for d in (1, 2)})
        by_metric = [dt for dt in dts
                     if all(per["interval"]["match"][f"{e:g}"] == [True, True]
                            for e in dts if e <= dt)]
        assert per["dt_needed_by_metric"] == {"near_misses": max(by_metric, default=None)}
