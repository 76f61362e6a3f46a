"""The analysis scripts' flags: one name for one thing, every default stated, the figures' rules."""

from __future__ import annotations

import importlib
import re

import pytest

from analysis import compare_engines

SCRIPTS = ("compare_engines", "compare_laws", "convergence", "paper_gap", "replay_figure",
           "reproduce_paper")


def _options(capsys: pytest.CaptureFixture[str], script: str) -> dict[str, str]:
    """Return each option of ``script``'s --help with its help text, whitespace folded."""
    module = importlib.import_module(f"analysis.{script}")
    with pytest.raises(SystemExit) as stop:
        module.main(["--help"])
    assert stop.value.code == 0
    text = capsys.readouterr().out.split("options:", 1)[1]
    entries = re.split(r"\n  (?=-)", "\n" + text)
    return {e.split()[0].rstrip(","): " ".join(e.split()) for e in entries if e.strip()}


@pytest.mark.parametrize("script", SCRIPTS)
def test_every_script_states_each_default_in_its_help(capsys, script) -> None:
    """Each flag of each analysis script has help that states its default (-h aside)."""
    for flag, text in _options(capsys, script).items():
        if flag != "-h":
            assert "default" in text, f"{script} {flag}: {text}"


def test_the_first_seed_is_seed_in_every_script(capsys) -> None:
    """Every script's first seed is --seed; the old --seed0 and --first still work, hidden."""
    for script in SCRIPTS:
        assert "--seed" in _options(capsys, script), script
    assert "--seed0" not in _options(capsys, "compare_engines")  # hidden, deprecated
    assert "--first" not in _options(capsys, "convergence")  # likewise
    parser = compare_engines._parser()
    assert parser.parse_args([]).seed == 0
    assert parser.parse_args(["--seed0", "3"]).seed == 3
    assert parser.parse_args(["--seed", "4"]).seed == 4


@pytest.mark.parametrize(("metric", "est", "drawn"), [
    ("near_misses", {"mean": 0.25, "low": -0.3, "high": 0.8}, (0.25, 0.0, 0.8)),
    ("pair_seconds", {"mean": 10.0, "low": -5.0, "high": 30.0}, (10.0, 0.0, 30.0)),
    ("efficiency", {"mean": 0.995, "low": 0.98, "high": 1.004}, (99.5, 98.0, 100.0)),
    ("efficiency_median", {"mean": 1.0, "low": None, "high": None}, (100.0, None, None)),
])
def test_engine_figure_clips_intervals_to_the_range_and_shows_efficiency_in_percent(
        metric, est, drawn) -> None:
    """compare_engines' error bars stay inside each metric's range; efficiencies are in %."""
    assert compare_engines.clipped(metric, est) == pytest.approx(drawn)


def test_engine_figure_title_names_the_law_and_the_seeds() -> None:
    """compare_engines' figure title names RIPNA with its options, the seeds and the window."""
    title = compare_engines.figure_title([0, 1, 2, 3, 4, 5, 6, 7], 1500.0)
    assert "RIPNA (rule paper, lam 0.5)" in title
    assert "seeds 0..7 (8 runs per point" in title
    assert "window 1500 s" in title


def test_engine_figure_draws_no_series_on_another(tmp_path) -> None:
    """Where tau equals dt, the event and stepped series are drawn at distinct x positions."""
    pytest.importorskip("matplotlib")
    est = {"mean": 1.0, "low": 0.5, "high": 1.5}
    summaries = [{"density": d, "engine": e, "setting": x,
                  **{m: est for m in compare_engines.METRICS}}
                 for d in (20, 60) for e in ("event", "stepped") for x in (0.1, 0.5)]
    xs: list[tuple[float, ...]] = []
    from matplotlib.axes import Axes

    original = Axes.errorbar

    def spy(self, x, *args, **kwargs):  # type: ignore[no-untyped-def]
        xs.append(tuple(x))
        return original(self, x, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Axes, "errorbar", spy)
        compare_engines.plot(tmp_path / "f.png", summaries, "title")
    per_panel = xs[:4]  # the first panel's four series
    assert len({p[0] for p in per_panel}) == 4
    assert (tmp_path / "f.png").stat().st_size > 0


def test_fig4_explains_its_r_des_equal_to_the_near_miss_row() -> None:
    """Fig. 4's note says why R_des = 5 mi has many near misses: dips below 5 mi count."""
    from analysis import reproduce_paper

    note = " ".join(reproduce_paper.FIG4_NOTE.split())
    assert "R_des = 5 mi equals the near-miss threshold" in note
    assert "ZEM = R_des" in note
    assert "each dip counts as a near-miss incident" in note


def test_law_figure_draws_every_interval_to_its_ends(tmp_path) -> None:
    """compare_laws' near-miss axis holds every interval's ends (clipped at 0), not cut off."""
    pytest.importorskip("matplotlib")
    from types import SimpleNamespace

    from matplotlib.figure import Figure

    from analysis import compare_laws
    from analysis._report import estimate_of

    def runs(near_misses: list[int]) -> list[SimpleNamespace]:
        return [SimpleNamespace(metrics=SimpleNamespace(
            to_dict=lambda n=n: {"near_misses": n, "efficiency": 0.95})) for n in near_misses]

    cells = {(20, "ripna"): runs([0, 0, 1, 0]), (60, "none"): runs([200, 240, 260, 230])}
    limits: list[tuple[float, float]] = []
    original = Figure.savefig

    def spy(self, *args, **kwargs):  # type: ignore[no-untyped-def]
        limits.append(self.axes[0].get_ylim())
        return original(self, *args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Figure, "savefig", spy)
        compare_laws.figure(tmp_path / "laws.png", cells, 4)  # type: ignore[arg-type]
    (bottom, top), = limits
    for res in cells.values():
        est = estimate_of(res, "near_misses")  # type: ignore[arg-type]
        assert est.low is not None
        assert est.high is not None
        assert bottom <= max(est.low, 0.0)  # drawn clipped at 0: no count is negative
        assert est.high <= top
    assert bottom == 0.0
