"""The same traffic in BlueSky and here: near misses, efficiency, separation and CPU.

BlueSky (TU Delft's open air-traffic simulator, ``pip install '.[peers]'``, version
1.1.1) and this package fly identical flights:

1. a random-flights run of this package (law ``none``, ``--density``, ``--seed``, the
   ramp-up and a ``--window``) is written as a BlueSky scenario with ``--export-scn``:
   every flight it spawned, replacements included, with its spawn time;
2. this package flies that file (``--scenario traffic.scn``) with MVP, RIPNA and no
   avoidance, each in its own process of the command line;
3. BlueSky flies the same file headless, detached (no GUI, no network, no plug-ins), in
   a temporary working directory, with its MVP resolution and with none, each in its
   own process. Its navigation cache is built once before the timed runs.

Both are scored alike over the whole file (from the first spawn, ``ramp + window`` s):
a near miss is a maximal interval in which a pair is closer than 5 mi; a flight arrives
when it comes within the capture radius (1 mi) of its destination and is then removed
(in BlueSky also when its route ends, its waypoint logic having passed the destination
farther out, after an avoidance manoeuvre: BlueSky would fly it on straight for ever;
the table counts these arrivals apart);
efficiency is the mean over arrived flights of (|D - start| - capture) / V over the time
flown. BlueSky's separations are those of its positions at every time step (0.05 s),
projected onto the scenario's plane (model/bluesky.py).

Like for like: BlueSky's protected zone is set to 5 mi (the 5 nm default is 5.75 mi),
its look-ahead stays at 300 s and its margin at 1.05 (this package's MVP defaults);
its resolutions are heading-only (``RMETHH HDG``, as this package's MVP); and its bank
limit is set so that it turns at this model's 5 deg/s at each flight's speed
(``--bank native`` keeps BlueSky's 25 deg). CPU is the whole process's (user + system,
from the kernel, start-up included) and, separately, the simulation loop's alone.

Usage::

    python benchmarks/vs_bluesky.py                 # density 60, 600 s window (minutes)
    python benchmarks/vs_bluesky.py --window 3000   # the paper's full window
    python benchmarks/vs_bluesky.py --no-write      # print only

It writes ``docs/data/bluesky/vs_bluesky.json`` and ``.md`` with the commit, the
machine's load average and every figure. Without BlueSky installed it says so in one
line and exits 0. This is a script, not a test: timings depend on the machine.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
OUT_DIR = ROOT / "docs" / "data" / "bluesky"
MILE, NM, FT = 1609.344, 1852.0, 0.3048
EARTH_M = 6371000.0  # BlueSky's spherical Earth; the scenario plane uses the same sphere
G0 = 9.80665
NEAR_MISS, CAPTURE = 5.0, 1.0  # mi: this package's defaults, used for both
OUR_LAWS = ("mvp", "ripna", "none")
BLUESKY_RESO = ("MVP", "OFF")


# ---------------------------------------------------------------------------------------
# the BlueSky side: run in its own process (``--bluesky-worker``)
# ---------------------------------------------------------------------------------------


def _config(workdir: Path) -> Path:
    """Write BlueSky's settings for the run: its defaults, with no plug-ins loaded."""
    spec = importlib.util.find_spec("bluesky")
    assert spec is not None
    assert spec.submodule_search_locations
    default = Path(next(iter(spec.submodule_search_locations))) / "resources" / "default.cfg"
    lines = [("enabled_plugins = []" if ln.startswith("enabled_plugins") else ln)
             for ln in default.read_text().splitlines()]
    cfg = workdir / "settings.cfg"
    cfg.write_text("\n".join(lines) + "\n")
    return cfg


def bluesky_worker(job_path: str) -> None:
    """Fly a job's scenario in BlueSky and print its metrics as one JSON line on stdout."""
    import io
    from contextlib import redirect_stdout

    job = json.loads(Path(job_path).read_text())
    workdir = Path(job["workdir"])
    chatter = io.StringIO()  # BlueSky reports its start-up on stdout
    with redirect_stdout(chatter):
        import bluesky as bs
        import numpy as np
        from bluesky import stack

        bs.init(mode="sim", detached=True, workdir=str(workdir),
                configfile=str(_config(workdir)))
        if job.get("warm_up"):
            print(json.dumps({"warm_up": True}), file=sys.__stdout__)
            return
        stack.stack(f"IC {job['scenario']}")
    dest = {acid: (d[0], d[1]) for acid, d in job["dest"].items()}
    ideal = job["ideal"]
    lat0, lon0 = (math.radians(v) for v in job["centre"])
    s0, c0 = math.sin(lat0), math.cos(lat0)
    r_mi = EARTH_M / MILE
    omega = job["omega_max"]  # rad/s: the model's turn rate, for the bank limit
    until, bank_native = job["until"], job["bank"] == "native"
    spawn: dict[str, float] = job["spawn"]  # s: the file's spawn times
    seen: set[str] = set()
    arrived: dict[str, float] = {}
    below: set[tuple[str, str]] = set()
    incidents, min_sep, bookkeeping, by_route = 0, math.inf, 0.0, 0
    routed: set[str] = set()  # flights whose LNAV was on (their route is under way)
    known = 0
    cpu0 = time.process_time()
    while True:
        with redirect_stdout(chatter):
            bs.sim.step()
        t = bs.sim.simt
        b0 = time.process_time()
        traf = bs.traf
        n = traf.ntraf
        if n != known:
            ids = list(traf.id)
            seen.update(ids)
            if not bank_native:  # turn at omega: tan(bank) = omega V / g
                traf.ap.bankdef[:] = np.arctan(omega * np.maximum(traf.tas, 1.0) / G0)
        if n:
            phi, dlam = np.radians(traf.lat), np.radians(traf.lon) - lon0
            sp, cp = np.sin(phi), np.cos(phi)
            east = cp * np.sin(dlam)
            north = c0 * sp - s0 * cp * np.cos(dlam)
            ang = np.arctan2(np.hypot(east, north), s0 * sp + c0 * cp * np.cos(dlam))
            az = np.arctan2(east, north)
            x, y = r_mi * ang * np.sin(az), r_mi * ang * np.cos(az)
            ids = list(traf.id)
            dxy = np.array([dest[a] for a in ids])
            home = np.hypot(dxy[:, 0] - x, dxy[:, 1] - y) <= CAPTURE
            lnav = np.asarray(traf.swlnav, dtype=bool)
            for k in np.nonzero(lnav)[0]:
                routed.add(ids[k])
            # BlueSky's route ended (its waypoint logic passed the destination) outside
            # the capture radius: the flight arrived by BlueSky's own rule
            passed = ~lnav & ~home & np.array([a in routed for a in ids], dtype=bool)
            if passed.any():
                by_route += int(passed.sum())
                home |= passed
            if n > 1:
                d = np.hypot(x[:, None] - x[None, :], y[:, None] - y[None, :])
                iu = np.triu_indices(n, 1)
                sep = d[iu]
                min_sep = min(min_sep, float(sep.min()))
                close = np.nonzero(sep < NEAR_MISS)[0]
                now = {(ids[iu[0][k]], ids[iu[1][k]]) for k in close}
                incidents += len(now - below)
                below = now
            else:
                below = set()
            if home.any():
                gone = np.nonzero(home)[0]
                for k in gone:
                    arrived[ids[k]] = t
                traf.delete(list(gone))
                below = {p for p in below if p[0] not in arrived and p[1] not in arrived}
        known = traf.ntraf
        bookkeeping += time.process_time() - b0
        if t >= until - 1e-9:
            break
    loop_cpu = time.process_time() - cpu0
    eff = [ideal[a] / (t_arr - spawn[a]) for a, t_arr in arrived.items()]
    print(json.dumps({
        "near_misses": incidents, "min_separation": min_sep,
        "efficiency": sum(eff) / len(eff) if eff else None, "arrived": len(arrived),
        "arrived_by_route_end": by_route,
        "spawned": len(seen), "loop_cpu_s": loop_cpu, "bookkeeping_cpu_s": bookkeeping,
        "sim_t": t,
    }), file=sys.__stdout__)


# ---------------------------------------------------------------------------------------
# the driver
# ---------------------------------------------------------------------------------------


def _process(cmd: list[str], cwd: Path | None = None) -> tuple[str, float]:
    """Run ``cmd``; return its stdout and its whole-process CPU (user + system, s)."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=cwd,
                            text=True)
    out, err = proc.communicate()
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[:4])} ... exited {proc.returncode}:\n{err[-2000:]}")
    usage = _child_cpu()
    return out, usage


_last_children = [0.0]


def _child_cpu() -> float:
    """Return the CPU of the children reaped since the previous call (s)."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    total = r.ru_utime + r.ru_stime
    delta = total - _last_children[0]
    _last_children[0] = total
    return delta


def _commit() -> str:
    try:
        rev = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                             capture_output=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                               cwd=ROOT, text=True, capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return rev + ("+uncommitted" if dirty.strip() else "")


def _fmt(v: float | None, digits: int = 2) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def main(argv: list[str] | None = None) -> int:
    """Run the comparison; 0 also when BlueSky is not installed."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--density", type=int, default=60)
    ap.add_argument("--window", type=float, default=600.0,
                    help="window after the ramp-up, s (default 600; the paper's is 3000)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--bank", choices=("matched", "native"), default="matched",
                    help="BlueSky's bank limit: turn at 5 deg/s like this model, or its 25 deg")
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--out-dir", type=Path, default=OUT_DIR)
    ap.add_argument("--bluesky-worker", metavar="JOB.json", help=argparse.SUPPRESS)
    ns = ap.parse_args(argv)
    if ns.bluesky_worker:
        bluesky_worker(ns.bluesky_worker)
        return 0
    if importlib.util.find_spec("bluesky") is None:
        print("BlueSky is not installed (pip install '.[peers]'); nothing to compare.")
        return 0
    from ripna_events.model.bluesky import read_scn
    from ripna_events.model.params import Params

    params = Params(density=ns.density)
    until = ns.density * params.spawn_interval + ns.window  # ramp-up and window
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="vs_bluesky-") as tmp:
        work = Path(tmp)
        scn = work / "traffic.scn"
        py = [sys.executable]
        cli = [*py, "-m", "ripna_events.run", "--quiet"]
        _child_cpu()
        _process([*cli, "--density", str(ns.density), "--seed", str(ns.seed), "--law",
                  "none", "--window", str(ns.window), "--export-scn", str(scn)], cwd=work)
        _child_cpu()
        scenario = read_scn(scn)
        records = {r["acid"]: r for r in scenario.records}
        ideal = {a: (math.hypot(r["dest_x"] - r["x"], r["dest_y"] - r["y"]) - CAPTURE)
                 / (r["speed"] / 3600.0) for a, r in records.items()}
        rows: dict[str, dict[str, Any]] = {}
        for law in OUR_LAWS:
            out, cpu = _process([*cli, "--scenario", str(scn), "--law", law, "--window",
                                 str(until), "--json", "--workers", "1"], cwd=work)
            run = json.loads(out)["runs"][0]
            rows[f"ours {law}"] = {
                "near_misses": run["near_misses"], "efficiency": run["efficiency"],
                "min_separation": run["min_separation"], "process_cpu_s": cpu,
                "loop_cpu_s": run["cpu_s"], "arrived": run["flights_counted"]}
            print(f"ours {law}: done ({cpu:.2f} CPU s)", file=sys.stderr, flush=True)
        bsdir = work / "bluesky"
        bsdir.mkdir()
        scn_bs = bsdir / "traffic.scn"
        rpz_nm = NEAR_MISS * MILE / NM
        for reso in BLUESKY_RESO:
            settings = ["ASAS ON", f"RESO {reso}", f"ZONER {rpz_nm:.6f}", "RMETHH HDG",
                        "DTLOOK 300"] if reso != "OFF" else ["ASAS OFF"]
            scn_bs.write_text("".join(f"00:00:00.00>{s}\n" for s in settings)
                              + scn.read_text())
            base = {"workdir": str(bsdir), "scenario": str(scn_bs), "until": until,
                    "dest": {a: [r["dest_x"], r["dest_y"]] for a, r in records.items()},
                    "spawn": {a: r["spawn_time"] for a, r in records.items()},
                    "ideal": ideal, "centre": list(scenario.centre), "bank": ns.bank,
                    "omega_max": params.omega_max}
            job = work / "job.json"
            if not (bsdir / "cache").is_dir():  # build BlueSky's navigation cache, untimed
                job.write_text(json.dumps({**base, "warm_up": True}))
                _process([*py, __file__, "--bluesky-worker", str(job)], cwd=bsdir)
                _child_cpu()
            job.write_text(json.dumps(base))
            out, cpu = _process([*py, __file__, "--bluesky-worker", str(job)], cwd=bsdir)
            got = json.loads(out.strip().splitlines()[-1])
            name = "BlueSky MVP" if reso == "MVP" else "BlueSky none"
            rows[name] = {**got, "process_cpu_s": cpu}
            print(f"{name}: done ({cpu:.2f} CPU s)", file=sys.stderr, flush=True)
    load_after = os.getloadavg()
    table = _table(rows, ns, until, len(records))
    print(table)
    if not ns.no_write:
        ns.out_dir.mkdir(parents=True, exist_ok=True)
        doc = {
            "commit": _commit(), "bluesky_version": importlib.metadata.version(
                "bluesky-simulator"),
            "density": ns.density, "seed": ns.seed, "window_s": ns.window,
            "simulated_s": until, "flights": len(records), "bank": ns.bank,
            "load_average_1_5_15_before": load_before, "load_average_1_5_15_after": load_after,
            "cores": os.cpu_count(),
            "machine": "shared and busy: other work ran at the same time (load averages)",
            "command": "python benchmarks/vs_bluesky.py " + " ".join(argv or sys.argv[1:]),
            "rows": rows,
        }
        (ns.out_dir / "vs_bluesky.json").write_text(json.dumps(doc, indent=1, sort_keys=True)
                                                    + "\n")
        (ns.out_dir / "vs_bluesky.md").write_text(
            f"commit {doc['commit']}, BlueSky {doc['bluesky_version']}, {doc['cores']} "
            f"cores, load average before {load_before[0]:.2f} and after "
            f"{load_after[0]:.2f} (shared machine)\n\n{table}\n")
        print(f"written to {ns.out_dir}", file=sys.stderr)
    return 0


def _table(rows: dict[str, dict[str, Any]], ns: argparse.Namespace, until: float,
           flights: int) -> str:
    for r in rows.values():  # BlueSky's CPU without this script's scoring of it
        r["net_process_cpu_s"] = r["process_cpu_s"] - r.get("bookkeeping_cpu_s", 0.0)
        r["net_loop_cpu_s"] = r["loop_cpu_s"] - r.get("bookkeeping_cpu_s", 0.0)
    ref = rows["BlueSky MVP"]["net_process_cpu_s"]
    ref_loop = rows["BlueSky MVP"]["net_loop_cpu_s"]
    head = (f"density {ns.density}, seed {ns.seed}, {until:g} simulated s "
            f"({ns.density * 5} s ramp-up + {ns.window:g} s), {flights} flights, "
            f"BlueSky bank {ns.bank}\n\n"
            "| row | near misses | efficiency % | min sep. (mi) | arrived | of which at route "
            "end | process CPU s | loop CPU s | BlueSky MVP's process CPU / this row's "
            "| loop CPU ratio |\n"
            "|---|---|---|---|---|---|---|---|---|---|")
    lines = [head]
    order = [("MVP (like for like)", "ours mvp", "BlueSky MVP"),
             ("RIPNA", "ours ripna", None), ("no avoidance", "ours none", "BlueSky none")]
    for label, ours, peer in order:
        for name in (ours, peer):
            if name is None:
                continue
            r = rows[name]
            eff = None if r["efficiency"] is None else 100.0 * r["efficiency"]
            lines.append(
                f"| {label}: {'BlueSky' if name.startswith('BlueSky') else 'ripna_events'} "
                f"| {r['near_misses']} | {_fmt(eff)} | {_fmt(r['min_separation'])} "
                f"| {r['arrived']} | {r.get('arrived_by_route_end', '-')} "
                f"| {_fmt(r['net_process_cpu_s'])} "
                f"| {_fmt(r['net_loop_cpu_s'], 3)} | {_fmt(ref / r['net_process_cpu_s'], 1)} "
                f"| {_fmt(ref_loop / r['net_loop_cpu_s'], 1)} |")
    bk = rows["BlueSky MVP"]["bookkeeping_cpu_s"]
    lines.append(f"\nBlueSky's CPU is net of this script's scoring of its positions at "
                 f"every step ({bk:.2f} s with MVP, measured in its process and subtracted).")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
