"""A replay of one recorded run as one self-contained HTML page (docs/replay.md).

``write_replay(result, "run.html")`` writes a page that holds the run's exact segment
chains (every line and arc with its start time, as the engine flew it) and evaluates
positions in closed form at whatever time is shown; it holds no pre-sampled frames. The
page's script and style are inline and it loads nothing, so it works offline and can be
shared as one file.

The package never imports this module on its own (``ripna_events.write_replay`` imports
it when called). The format of the embedded data, the position formulas and the page's
script hook (``window.replay``) are described in docs/replay.md.

Columns. Segment k of the run is the row k of seven columns: ``t0`` (s), ``kind`` (0: a
line, +1: a left arc, -1: a right arc), ``a``, ``b``, ``c`` (line: x0, y0 in mi and
heading psi in rad; arc: centre cx, cy in mi and phase0, the polar angle about the centre
at t0, in rad), ``r`` (arc radius, mi; 0 on a line) and ``v`` (speed, mi/s). Each column is
stored exactly: its little-endian bytes, byte-shuffled (byte j of every value together,
which lets deflate find the repeats in exponents and leading digits), deflated (zlib) and
base64-encoded. A density-60, 3000 s run (about 85 000 segments) gives a page of about 3 MB.
"""

from __future__ import annotations

import base64
import json
import math
import zlib
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..engines.common import RunResult
from ..geometry.approach import min_separation
from ..geometry.segments import Arc, Line, Segment
from ..model.metrics import Incident

__all__ = [
    "FORMAT",
    "KNOWN_MODES",
    "PLACEHOLDER_DATA",
    "PLACEHOLDER_SCRIPT",
    "Chain",
    "encode_column",
    "replay_data",
    "replay_html",
    "window_minimum",
    "write_replay",
]

FORMAT = "ripna_events replay 1"
PLACEHOLDER_DATA = "/*REPLAY_DATA*/"
PLACEHOLDER_SCRIPT = "/*REPLAY_SCRIPT*/"
KNOWN_MODES = ("straight", "dubins", "tail", "avoid")


def encode_column(values: Any, dtype: str) -> str:
    """Encode a column of numbers as text, losslessly.

    Base64 text of the deflated, byte-shuffled little-endian array of ``dtype`` ("<f8",
    "<i4" or "i1").

    >>> list(zlib.decompress(base64.b64decode(encode_column([1, 258], "<i4"))))
    [1, 2, 0, 1, 0, 0, 0, 0]
    """
    arr = np.ascontiguousarray(np.asarray(values, dtype=dtype))
    size = arr.dtype.itemsize
    raw = arr.view(np.uint8).reshape(-1, size).T.tobytes() if size > 1 else arr.tobytes()
    return base64.b64encode(zlib.compress(raw, 9)).decode("ascii")


def _finite(x: float | None) -> float | None:
    return None if x is None or not math.isfinite(x) else x


Chain = tuple[tuple[Segment, float, float], ...]


def _pieces(chain: Chain, lo: float, hi: float) -> list[tuple[Segment, float, float]]:
    """Return the pieces of ``chain`` that overlap [lo, hi], clipped to it."""
    return [(seg, max(s, lo), min(e, hi)) for seg, s, e in chain if e >= lo and s <= hi]


def _exact_minimum(ca: Chain, cb: Chain, lo: float, hi: float,
                   tol: float) -> tuple[float, float]:
    """Closest approach (distance mi, time s) of two chains over [lo, hi], exactly."""
    best = (math.inf, lo)
    pa, pb = _pieces(ca, lo, hi), _pieces(cb, lo, hi)
    i = j = 0
    while i < len(pa) and j < len(pb):
        (sa, a0, a1), (sb, b0, b1) = pa[i], pb[j]
        s, e = max(a0, b0), min(a1, b1)
        if e >= s:
            ap = min_separation(sa, sb, s, e, tol)
            if ap.distance < best[0]:
                best = (ap.distance, ap.t)
        if a1 <= b1:
            i += 1
        else:
            j += 1
    return best


def _sampled_minimum(ca: Chain, cb: Chain, inc: Incident, lo: float, hi: float,
                     grid0: float, dt: float, near: float) -> tuple[float, float]:
    """Return the stepped engine's closest sample (mi, s) of the pair in [lo, hi].

    That engine samples separations at its step boundaries grid0 + k dt (and a new
    aircraft's at its spawn, the incident's start when it began at one); the samples of
    an incident are those below ``near``.
    """
    times = [grid0 + k * dt for k in range(math.ceil((lo - grid0) / dt - 1e-9),
                                            math.floor((hi - grid0) / dt + 1e-9) + 1)]
    if lo <= inc.start <= hi:
        times.append(inc.start)
    best = (math.inf, lo)
    for t in sorted(times):
        pa, pb = _position(ca, t), _position(cb, t)
        if pa is None or pb is None:
            continue
        d = math.hypot(pb[0] - pa[0], pb[1] - pa[1])
        if d < near and d < best[0]:
            best = (d, t)
    return best


def _position(chain: Chain, t: float) -> tuple[float, float] | None:
    """Position on the chain at t (the later piece at a junction), None outside it."""
    for seg, s, e in reversed(chain):
        if s <= t <= e:
            p = seg.position(t)
            return p.x, p.y
    return None


def window_minimum(result: RunResult, inc: Incident) -> tuple[float, float] | None:
    """Return an incident's closest approach within the measurement window: (mi, s).

    The run's metrics count an incident when it overlaps the window (start < window_end
    and end > window_start, :func:`ripna_events.model.metrics.summarize`) and measure
    separations only inside the window, so a counted incident that began in the ramp-up
    can have a larger in-window minimum than its whole minimum. None for an incident that
    is not counted. The event engine's minimum is exact on the recorded chains; the
    stepped engine's is its closest sample, as that engine measures. Needs a recorded run.

    >>> import ripna_events as rp
    >>> res = rp.simulate(rp.Params(density=20), seed=3, record=True)
    >>> [round(window_minimum(res, i)[0], 6) for i in res.incidents if window_minimum(res, i)]
    [4.870768]
    >>> round(res.metrics.min_separation, 6)
    4.870768
    """
    ws, we = result.window_start, result.window_end
    if not (inc.start < we and inc.end > ws):
        return None
    lo, hi = max(inc.start, ws), min(inc.end, we)
    if inc.start >= ws and inc.t_min <= we:
        return inc.min_separation, inc.t_min
    if result.chains is None:
        raise ValueError("the in-window minimum needs a recorded run: simulate(..., record=True)")
    ca, cb = result.chains[inc.a], result.chains[inc.b]
    if result.engine == "stepped":
        grid0 = min(c[0][1] for c in result.chains.values() if c)
        best = _sampled_minimum(ca, cb, inc, lo, hi, grid0, float(result.params["dt"]),
                                float(result.params["near_miss"]))
    else:
        best = _exact_minimum(ca, cb, lo, hi, float(result.params["root_tol"]))
    return best if math.isfinite(best[0]) else None


def replay_data(result: RunResult) -> dict[str, Any]:
    """Return the document a replay page embeds for ``result``.

    ``result`` is a run recorded with ``record=True``; the document holds run facts,
    flights, incidents and the encoded segment columns.

    Raises ValueError when the run was not recorded or a chain is not contiguous.
    """
    if result.chains is None:
        raise ValueError("a replay needs a recorded run: simulate(..., record=True)")
    modes = result.modes or {}
    mode_names = list(KNOWN_MODES)
    t0: list[float] = []
    kind: list[int] = []
    a: list[float] = []
    b: list[float] = []
    c: list[float] = []
    r: list[float] = []
    v: list[float] = []
    mt: list[float] = []
    mc: list[int] = []
    mth: list[int] = []
    ids: list[int] = []
    ends: list[float] = []
    seg_off = [0]
    mode_off = [0]
    xs: list[float] = []
    ys: list[float] = []
    for ident in sorted(result.chains):
        chain = result.chains[ident]
        if not chain:
            continue
        for k, (seg, start, end) in enumerate(chain):
            if seg.t0 != start or (k and chain[k - 1][2] != start):
                raise ValueError(f"chain of aircraft {ident} is not contiguous at t = {start}")
            t0.append(start)
            v.append(seg.v)
            if isinstance(seg, Arc):
                kind.append(seg.sense)
                a.append(seg.cx)
                b.append(seg.cy)
                c.append(seg.phase0)
                r.append(seg.r)
            else:
                assert isinstance(seg, Line)
                kind.append(0)
                a.append(seg.x0)
                b.append(seg.y0)
                c.append(seg.psi)
                r.append(0.0)
            for t in (start, 0.5 * (start + end), end):  # for the view's bounds only
                px, py = seg.position(t)
                xs.append(px)
                ys.append(py)
        for t, mode, threat in modes.get(ident, ()):
            if mode not in mode_names:
                mode_names.append(mode)
            mt.append(t)
            mc.append(mode_names.index(mode))
            mth.append(threat)
        ids.append(ident)
        ends.append(chain[-1][2])
        seg_off.append(len(t0))
        mode_off.append(len(mt))
    for f in result.flights:
        xs.append(f.dest_x)
        ys.append(f.dest_y)
    bounds = [min(xs), max(xs), min(ys), max(ys)] if xs else [-1.0, 1.0, -1.0, 1.0]
    doc: dict[str, Any] = {
        "format": FORMAT,
        "engine": result.engine, "law": result.law, "seed": result.seed,
        "params": {k: (_finite(x) if isinstance(x, float) else x)
                   for k, x in result.params.items()},
        "window_start": _finite(result.window_start), "window_end": _finite(result.window_end),
        "t_first": min(t0) if t0 else 0.0, "t_last": max(ends) if ends else 0.0,
        "bounds": bounds,
        "mode_names": mode_names,
        "aircraft": {"ids": ids, "end": ends, "seg_offset": seg_off, "mode_offset": mode_off},
        "columns": {
            "t0": encode_column(t0, "<f8"), "kind": encode_column(kind, "i1"),
            "a": encode_column(a, "<f8"), "b": encode_column(b, "<f8"),
            "c": encode_column(c, "<f8"), "r": encode_column(r, "<f8"),
            "v": encode_column(v, "<f8"),
            "mode_t": encode_column(mt, "<f8"), "mode_code": encode_column(mc, "i1"),
            "mode_threat": encode_column(mth, "<i4"),
        },
        "flights": [
            {"ident": f.ident, "spawn_time": f.spawn_time, "x": f.x, "y": f.y,
             "dest_x": f.dest_x, "dest_y": f.dest_y, "speed": f.speed,
             "t_ideal": _finite(f.t_ideal), "arrival": _finite(f.arrival),
             "efficiency": _finite(f.efficiency)} for f in result.flights],
        "incidents": [_incident(result, i) for i in result.incidents],
    }
    if result.engine == "stepped":
        doc["dt"] = result.params.get("dt")
    return doc


def _incident(result: RunResult, inc: Incident) -> dict[str, Any]:
    """Return an incident as the page holds it: its fields, ``counted``, the window's."""
    low = window_minimum(result, inc)
    return {"a": inc.a, "b": inc.b, "start": inc.start, "end": inc.end,
            "min_separation": _finite(inc.min_separation), "t_min": _finite(inc.t_min),
            "spawn_born": inc.spawn_born, "censored": inc.censored,
            "counted": low is not None,
            "window_min_separation": None if low is None else _finite(low[0]),
            "window_t_min": None if low is None else _finite(low[1])}


def _script_safe(text: str) -> str:
    # inside <script> only "</" can end the element early; the escapes stay valid JSON
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")


def replay_html(result: RunResult, title: str | None = None) -> str:
    """Return the replay page of ``result`` as one HTML string (see :func:`write_replay`)."""
    doc = replay_data(result)
    if title is None:
        title = f"ripna_events replay: {result.law}, {result.engine} engine, seed {result.seed}"
    doc["title"] = title
    pkg = resources.files("ripna_events.app")
    page = pkg.joinpath("viewer_page.html").read_text(encoding="utf-8")
    script = pkg.joinpath("viewer_page.js").read_text(encoding="utf-8")
    data = _script_safe(json.dumps(doc, separators=(",", ":"), allow_nan=False))
    page = page.replace("<title></title>", f"<title>{_escape(title)}</title>")
    page = page.replace(PLACEHOLDER_SCRIPT, script.replace("</", "<\\/"))
    return page.replace(PLACEHOLDER_DATA, data)


def _escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def write_replay(result: RunResult, path: str | Path, title: str | None = None) -> Path:
    """Write the replay page of a recorded run to ``path`` (an .html file) and return it.

    The page holds the exact segment chains and evaluates each aircraft's position in
    closed form at the time shown; open it in any current browser, offline. ``result``
    must come from a run with ``record=True`` (either engine); ValueError otherwise.

    >>> import ripna_events as rp, tempfile, os
    >>> res = rp.simulate(rp.Params(), flights=[rp.toward(0.0, 0.0, 30.0, 0.0)], record=True)
    >>> out = rp.write_replay(res, os.path.join(tempfile.mkdtemp(), "one.html"))
    >>> out.stat().st_size > 10_000
    True
    """
    out = Path(path)
    out.write_text(replay_html(result, title), encoding="utf-8")
    return out
