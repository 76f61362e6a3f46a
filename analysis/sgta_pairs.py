"""SGTA on pair encounters: the canonical pairs and a grid of crossings, as stored data.

    python -m analysis.docs --record sgta   # fly both and store them (seconds)
    python -m analysis.docs --show sgta/grid

The grid crosses two aircraft at every angle of :data:`ANGLES` (degrees between their
tracks; 180 is head-on), with the second aircraft :data:`DELAYS` mi further from the
crossing point than the first, so that the shallow crossings start inside sensor range
and already in conflict. Aircraft A flies east from (-START, 0) to (START, 0) and B
along the line through the origin at the angle, from START + delay before the crossing
to START past it. Each variant is one law with one option changed; every pair is flown
by the event engine to arrival with the defaults otherwise (capture 1 mi, efficiency
from the capture circle, docs/model.md). The canonical pairs are flown by both engines.

>>> len(grid_flights())
84
>>> [round(f.x, 6) for f in grid_flights()[0]]
[-12.0, -11.59111]
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ripna_events.app.report import fixed
from ripna_events.app.runner import run_one
from ripna_events.model.params import Params
from ripna_events.model.scenario import Flight, toward

from ._report import markdown_table, write_json
from ._report import provenance as made_by

__all__ = ["ANGLES", "CANONICAL", "DELAYS", "START", "VARIANTS", "angles_table",
           "canonical_table", "grid_flights", "grid_table", "record"]

START = 12.0  # mi: A's distance to the crossing point at the start, and both past it
ANGLES = tuple(range(15, 181, 15))  # deg between the two tracks
DELAYS = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0)  # mi: how much further B starts
VARIANTS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("none", "none", {}),
    ("RIPNA", "ripna", {}),
    ("**SGTA defaults**", "sgta", {}),
    ("`sgta.conflict_gate=false`", "sgta", {"sgta.conflict_gate": False}),
    ("`sgta.horizon=60`", "sgta", {"sgta.horizon": 60.0}),
    ("`sgta.social=false`", "sgta", {"sgta.social": False}),
    ("`sgta.order=all`", "sgta", {"sgta.order": "all"}),
    ("`sgta.right_margin=0`", "sgta", {"sgta.right_margin": 0.0}),
    ("`sgta.power=2`", "sgta", {"sgta.power": 2.0}),
    ("`sgta.q=0.5`", "sgta", {"sgta.q": 0.5}),
    ("`sgta.q=2`", "sgta", {"sgta.q": 2.0}),
    ("`sgta.period=2.5`", "sgta", {"sgta.period": 2.5}),
    ("`sgta.period=10`", "sgta", {"sgta.period": 10.0}),
    ("`sgta.options=3`", "sgta", {"sgta.options": 3}),
    ("`sgta.options=7`", "sgta", {"sgta.options": 7}),
    ("`sgta.floor=0`", "sgta", {"sgta.floor": 0.0}),
    ("`sgta.chords=4`", "sgta", {"sgta.chords": 4}),
)
"""(label, law, option overrides) of each row of the grid table."""

CANONICAL: tuple[tuple[str, tuple[tuple[float, float, float, float], ...]], ...] = (
    ("head-on, starting 24 mi apart", ((-12.0, 0.0, 12.0, 0.0), (12.0, 0.0, -12.0, 0.0))),
    ("90° crossing, both 10 mi from the crossing point",
     ((-10.0, 0.0, 10.0, 0.0), (0.0, -10.0, 0.0, 10.0))),
)
"""(name, flights as (x, y, dest_x, dest_y)) of the canonical pairs."""

CANONICAL_RUNS = (("RIPNA", "ripna", "event"), ("SGTA", "sgta", "event"),
                  ("SGTA", "sgta", "stepped"))


def grid_flights() -> list[list[Flight]]:
    """Return the grid's pairs, angle-major: for each angle of ANGLES, each delay of DELAYS."""
    pairs = []
    for angle in ANGLES:
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        for delay in DELAYS:
            back = START + delay
            pairs.append([toward(-START, 0.0, START, 0.0),
                          toward(-back * c, -back * s, START * c, START * s)])
    return pairs


def _fly(law: str, overrides: dict[str, Any], flights: Sequence[Flight],
         engine: str = "event") -> dict[str, Any]:
    res = run_one(Params().updated(overrides), 0, law, engine, flights)
    return {"min_separation": res.metrics.min_separation,
            "efficiencies": [f.efficiency for f in res.flights]}


def record(folder: Path) -> None:
    """Fly the grid under every variant and the canonical pairs; store them in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    pairs = grid_flights()
    grid = [{"label": label, "law": law, "set": overrides,
             "pairs": [_fly(law, overrides, pair) for pair in pairs]}
            for label, law, overrides in VARIANTS]
    write_json(folder / "grid.json", {"start_mi": START, "angles_deg": list(ANGLES),
                                      "delays_mi": list(DELAYS), "seed": 0,
                                      "params": Params().to_dict(), "variants": grid})
    canonical = [{"encounter": name, "law": law, "engine": engine,
                  **_fly(law, {}, [toward(*f) for f in flights], engine)}
                 for name, flights in CANONICAL for _, law, engine in CANONICAL_RUNS]
    write_json(folder / "canonical.json", {"seed": 0, "params": Params().to_dict(),
                                           "runs": canonical})
    write_json(folder / "provenance.json", made_by("python -m analysis.docs --record sgta"))


def grid_table(doc: dict[str, Any]) -> str:
    """Render the grid: pairs below 5 and 3 mi, least and median separation, efficiencies."""
    rows = []
    for v in doc["variants"]:
        seps = [p["min_separation"] for p in v["pairs"]]
        effs = [e for p in v["pairs"] for e in p["efficiencies"] if e is not None]
        airborne = sum(e is None for p in v["pairs"] for e in p["efficiencies"])
        rows.append([v["label"], len(seps), sum(s < 5.0 for s in seps),
                     sum(s < 3.0 for s in seps), fixed(min(seps)),
                     fixed(statistics.median(seps)), fixed(statistics.fmean(effs), 3),
                     fixed(min(effs), 3), airborne])
    return markdown_table(["variant", "pairs", "< 5 mi", "< 3 mi", "least (mi)",
                           "median (mi)", "mean efficiency", "least efficiency",
                           "not arrived"], rows)


def canonical_table(doc: dict[str, Any]) -> str:
    """Render the canonical pairs: least separation by law and engine."""
    columns = [f"{name} ({engine})" for name, _, engine in CANONICAL_RUNS]
    rows = []
    for encounter, _ in CANONICAL:
        runs = {(r["law"], r["engine"]): r for r in doc["runs"] if r["encounter"] == encounter}
        rows.append([encounter, *(f"{fixed(runs[(law, engine)]['min_separation'])} mi"
                                  for _, law, engine in CANONICAL_RUNS)])
    return markdown_table(["encounter", *columns], rows)


def angles_table(doc: dict[str, Any], labels: Sequence[str] = ("RIPNA", "**SGTA defaults**")
                 ) -> str:
    """Render, per crossing angle over the delays, each variant's least separation, efficiency."""
    variants = {v["label"]: v for v in doc["variants"]}
    per = len(doc["delays_mi"])
    rows = []
    for i, angle in enumerate(doc["angles_deg"]):
        row: list[Any] = [f"{angle}°"]
        for label in labels:
            pairs = variants[label]["pairs"][i * per:(i + 1) * per]
            effs = [e for p in pairs for e in p["efficiencies"] if e is not None]
            row += [fixed(min(p["min_separation"] for p in pairs)),
                    fixed(min(effs), 3) if effs else "-"]
        rows.append(row)
    names = [label.strip("*") for label in labels]
    header = ["angle", *(f"{n} {what}" for n in names
                         for what in ("least (mi)", "least efficiency"))]
    return markdown_table(header, rows)
