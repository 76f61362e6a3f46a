// ripna_events replay page. Units: miles, seconds, radians; headings CCW from +x.
//
// The page holds the run's exact segment chains and nothing pre-sampled. Segment k is
// row k of the columns t0, kind, a, b, c, r, v (see docs/replay.md). Its pose at time t,
// the only position formula of this page (poseOnSegment below):
//   line (kind 0):   d = v * (t - t0);  x = a + d cos c;  y = b + d sin c;  heading = c
//   arc (kind +-1):  th = c + kind * v / r * (t - t0);
//                    x = a + r cos th;  y = b + r sin th;  heading = th + kind * pi / 2
// with headings wrapped to (-pi, pi] (wrap below).
// (a, b, c are x0, y0, psi on a line and the centre cx, cy and phase0 on an arc.)
// Aircraft i flies segments seg_offset[i] .. seg_offset[i+1]-1, each from its t0 to the
// next one's t0, the last to end[i]; at a shared instant the later segment is used.
//
// Hook for scripts and tests: window.replay (see docs/replay.md).
(function () {
  "use strict";

  const doc = JSON.parse(document.getElementById("replay-data").textContent);
  const AC = doc.aircraft;
  const N = AC.ids.length;
  const P = doc.params;
  const MODE_COLOURS = { straight: "#4e79a7", dubins: "#59a14f", tail: "#9c6ade", avoid: "#e15759" };
  const OTHER_COLOUR = "#8c8c8c";
  const SPEEDS = [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000];
  const TRAILS = [0, 10, 30, 60, 120, 300, 600];
  const flightById = new Map(doc.flights.map((f) => [f.ident, f]));
  const indexById = new Map(AC.ids.map((id, i) => [id, i]));
  let T0, KIND, A, B, C, R, V, MT, MCODE, MTHREAT;

  // ---------------------------------------------------------------- decoding
  // Each column: base64 of the zlib-deflated, byte-shuffled little-endian array.
  async function decodeColumn(text, size, read) {
    const bin = atob(text);
    const packed = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) packed[i] = bin.charCodeAt(i);
    const stream = new Blob([packed]).stream().pipeThrough(new DecompressionStream("deflate"));
    const shuffled = new Uint8Array(await new Response(stream).arrayBuffer());
    const n = shuffled.length / size;
    const bytes = new Uint8Array(shuffled.length);
    for (let j = 0; j < size; j++) {
      for (let i = 0; i < n; i++) bytes[i * size + j] = shuffled[j * n + i];
    }
    const view = new DataView(bytes.buffer);
    return read(view, n);
  }
  const f64 = (view, n) => {
    const out = new Float64Array(n);
    for (let i = 0; i < n; i++) out[i] = view.getFloat64(8 * i, true);
    return out;
  };
  const i32 = (view, n) => {
    const out = new Int32Array(n);
    for (let i = 0; i < n; i++) out[i] = view.getInt32(4 * i, true);
    return out;
  };
  const i8 = (view, n) => {
    const out = new Int8Array(n);
    for (let i = 0; i < n; i++) out[i] = view.getInt8(i);
    return out;
  };

  async function decodeAll() {
    const c = doc.columns;
    [T0, KIND, A, B, C, R, V, MT, MCODE, MTHREAT] = await Promise.all([
      decodeColumn(c.t0, 8, f64), decodeColumn(c.kind, 1, i8), decodeColumn(c.a, 8, f64),
      decodeColumn(c.b, 8, f64), decodeColumn(c.c, 8, f64), decodeColumn(c.r, 8, f64),
      decodeColumn(c.v, 8, f64), decodeColumn(c.mode_t, 8, f64),
      decodeColumn(c.mode_code, 1, i8), decodeColumn(c.mode_threat, 4, i32),
    ]);
  }

  // ---------------------------------------------------------------- exact positions
  function wrap(a) {
    // to (-pi, pi], as the engine reports headings
    a = (a + Math.PI) % (2 * Math.PI);
    if (a <= 0) a += 2 * Math.PI;
    return a - Math.PI;
  }

  function poseOnSegment(k, t) {
    const kind = KIND[k];
    if (kind === 0) {
      const d = V[k] * (t - T0[k]);
      return [A[k] + d * Math.cos(C[k]), B[k] + d * Math.sin(C[k]), wrap(C[k])];
    }
    const th = C[k] + kind * V[k] / R[k] * (t - T0[k]);
    return [A[k] + R[k] * Math.cos(th), B[k] + R[k] * Math.sin(th), wrap(th + kind * Math.PI / 2)];
  }

  // the last index k in [lo, hi) with arr[k] <= t, or lo - 1
  function lastAtOrBefore(arr, lo, hi, t) {
    let a = lo, b = hi;
    while (a < b) {
      const m = (a + b) >> 1;
      if (arr[m] <= t) a = m + 1; else b = m;
    }
    return a - 1;
  }

  // segment index flown by aircraft i (index, not id) at t, or -1 when not airborne
  function segmentAt(i, t) {
    const lo = AC.seg_offset[i], hi = AC.seg_offset[i + 1];
    if (!(t >= T0[lo] && t <= AC.end[i])) return -1;
    return lastAtOrBefore(T0, lo, hi, t);
  }

  function poseOf(i, t) {
    const k = segmentAt(i, t);
    return k < 0 ? null : poseOnSegment(k, t);
  }

  function positionsAt(t) {
    const out = {};
    for (let i = 0; i < N; i++) {
      const p = poseOf(i, t);
      if (p) out[AC.ids[i]] = p;
    }
    return out;
  }

  function modeOf(i, t) {
    const lo = AC.mode_offset[i], hi = AC.mode_offset[i + 1];
    const k = lastAtOrBefore(MT, lo, hi, t);
    if (k < lo) return { mode: doc.mode_names[0], threat: -1 };
    return { mode: doc.mode_names[MCODE[k]], threat: MTHREAT[k] };
  }

  // ---------------------------------------------------------------- state
  const tFirst = doc.t_first, tLast = doc.t_last;
  // the page opens where the measurement starts: the window's start (the ramp-up before
  // it is not measured), or the first spawn when the run has no window
  const tOpen = doc.window_start !== null && doc.window_start >= tFirst && doc.window_start <= tLast ?
    doc.window_start : tFirst;
  const state = {
    t: tOpen, playing: false, speed: 10, trail: 60, sen: false, des: false,
    snap: doc.engine === "stepped", selected: null, incident: -1, follow: false,
    ids: false, hover: null, view: null, lastFrame: null,
  };
  // what the run's metrics count: the incidents that overlap the window
  const counted = doc.incidents.filter((inc) => inc.counted).length;
  const el = (id) => document.getElementById(id);
  const canvas = el("view"), ctx = canvas.getContext("2d");
  const strip = el("timeline"), sctx = strip.getContext("2d");

  // time drawn: for the stepped engine with "step samples only", the last step boundary
  function shownTime() {
    if (state.snap && doc.engine === "stepped" && doc.dt > 0) {
      return tFirst + Math.floor((state.t - tFirst) / doc.dt + 1e-9) * doc.dt;
    }
    return state.t;
  }

  function setTime(t) {
    state.t = Math.min(tLast, Math.max(tFirst, Number(t)));
    el("slider").value = String(state.t);
    draw();
  }

  function select(id) {
    state.selected = id === null || id === undefined || !indexById.has(id) ? null : id;
    draw();
  }

  // pause, jump to the incident's start and zoom on the pair there
  function selectIncident(k) {
    const inc = doc.incidents[k];
    if (!inc) return;
    state.incident = k;
    state.playing = false;
    state.selected = inc.a;
    for (const [j, row] of incidentRows.entries()) row.classList.toggle("selected", j === k);
    const pa = poseOf(indexById.get(inc.a), inc.start), pb = poseOf(indexById.get(inc.b), inc.start);
    if (pa && pb) {
      const sep = Math.hypot(pa[0] - pb[0], pa[1] - pb[1]);
      zoomTo((pa[0] + pb[0]) / 2, (pa[1] + pb[1]) / 2, Math.max(8 * P.near_miss, 3 * sep));
    }
    if (incidentRows[k]) incidentRows[k].scrollIntoView({ block: "nearest" });
    setTime(inc.start);
  }

  function zoomTo(x, y, width) {
    state.view = { scale: canvas.clientWidth / Number(width), cx: Number(x), cy: Number(y) };
  }

  // the scale bar: the longest of 1, 2, 5 x 10^k mi that fits in 140 px
  function scaleBar() {
    const most = 140 / state.view.scale;
    const p = Math.pow(10, Math.floor(Math.log10(most)));
    const miles = [5, 2, 1].map((m) => m * p).find((v) => v <= most);
    return [miles, miles * state.view.scale];
  }

  // ---------------------------------------------------------------- drawing
  function fitView() {
    const [x0, x1, y0, y1] = doc.bounds;
    const w = canvas.clientWidth, h = canvas.clientHeight;
    const pad = 12;
    const scale = Math.min((w - 2 * pad) / Math.max(x1 - x0, 1e-9), (h - 2 * pad) / Math.max(y1 - y0, 1e-9));
    state.view = { scale, cx: (x0 + x1) / 2, cy: (y0 + y1) / 2 };
  }

  const toScreen = (x, y) => [
    canvas.clientWidth / 2 + (x - state.view.cx) * state.view.scale,
    canvas.clientHeight / 2 - (y - state.view.cy) * state.view.scale,
  ];
  const toWorld = (sx, sy) => [
    state.view.cx + (sx - canvas.clientWidth / 2) / state.view.scale,
    state.view.cy - (sy - canvas.clientHeight / 2) / state.view.scale,
  ];

  function resize() {
    const dpr = window.devicePixelRatio || 1;
    for (const c of [canvas, strip]) {
      c.width = Math.round(c.clientWidth * dpr);
      c.height = Math.round(c.clientHeight * dpr);
    }
    if (!state.view) fitView();
    draw();
  }

  function circle(g, x, y, rad) {
    g.beginPath();
    g.arc(x, y, rad, 0, 2 * Math.PI);
  }

  function colourOf(mode) {
    return MODE_COLOURS[mode] || OTHER_COLOUR;
  }

  // [from, to] cut where aircraft i's mode changes: [[a, b, mode], ...] in time order
  function modeSpans(i, from, to) {
    const lo = AC.mode_offset[i], hi = AC.mode_offset[i + 1];
    const name = (k) => (k < lo ? doc.mode_names[0] : doc.mode_names[MCODE[k]]);
    const out = [];
    let k = lastAtOrBefore(MT, lo, hi, from), a = from;
    while (a < to) {
      let j = k + 1;  // the next entry that changes the mode
      while (j < hi && MT[j] < to && name(j) === name(k)) j++;
      const b = j < hi ? Math.min(Math.max(MT[j], a), to) : to;
      if (b > a) out.push([a, b, name(k)]);
      a = b;
      k = j;
      if (j >= hi) break;
    }
    return out;
  }

  // the exact chain of aircraft i over [a, b], drawn at steps of at most 0.5 s
  function trail(g, i, a, b, colour) {
    const steps = Math.max(1, Math.ceil((b - a) / 0.5));
    g.strokeStyle = colour;
    g.beginPath();
    let first = true;
    for (let k = 0; k <= steps; k++) {
      const q = poseOf(i, a + (b - a) * k / steps);
      if (!q) continue;
      const [x, y] = toScreen(q[0], q[1]);
      if (first) g.moveTo(x, y); else g.lineTo(x, y);
      first = false;
    }
    g.stroke();
  }

  function draw() {
    if (!T0 || !state.view) return;
    const dpr = window.devicePixelRatio || 1;
    const g = ctx, s = state.view.scale, t = shownTime();
    if (state.follow && state.selected !== null) {
      const p = poseOf(indexById.get(state.selected), t);
      if (p) { state.view.cx = p[0]; state.view.cy = p[1]; }
    }
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, canvas.clientWidth, canvas.clientHeight);
    // the outer (spawn) and inner (destination) circles, centred on the origin
    const [ox, oy] = toScreen(0, 0);
    g.lineWidth = 1;
    g.strokeStyle = "#b8c2cc";
    for (const rad of [P.outer_radius, P.inner_radius]) {
      if (rad > 0) { circle(g, ox, oy, rad * s); g.stroke(); }
    }
    const poses = [];
    for (let i = 0; i < N; i++) {
      const p = poseOf(i, t);
      if (p) poses.push([i, p]);
    }
    const pair = state.incident >= 0 ? doc.incidents[state.incident] : null;
    // discs
    for (const [on, rad, colour] of [[state.sen, P.r_sen, "rgba(78,121,167,0.07)"],
      [state.des, P.r_des, "rgba(225,87,89,0.10)"]]) {
      if (!on) continue;
      g.fillStyle = colour;
      g.strokeStyle = colour.replace(/0\.\d+\)$/, "0.45)");
      for (const [, p] of poses) {
        const [x, y] = toScreen(p[0], p[1]);
        circle(g, x, y, rad * s); g.fill(); g.stroke();
      }
    }
    // trails: the exact chain over the last `trail` seconds, each part coloured by the
    // mode the aircraft flew in then (its recorded mode log)
    if (state.trail > 0) {
      g.lineWidth = 1.6;
      for (const [i] of poses) {
        const start = Math.max(T0[AC.seg_offset[i]], t - state.trail);
        for (const [a, b, mode] of modeSpans(i, start, t)) trail(g, i, a, b, colourOf(mode) + "b3");
      }
    }
    // the selected aircraft's destination
    if (state.selected !== null) {
      const f = flightById.get(state.selected);
      const i = indexById.get(state.selected);
      const p = poseOf(i, t);
      if (f) {
        const [dx, dy] = toScreen(f.dest_x, f.dest_y);
        g.strokeStyle = "#333";
        g.lineWidth = 1.5;
        g.beginPath();
        g.moveTo(dx - 5, dy - 5); g.lineTo(dx + 5, dy + 5);
        g.moveTo(dx - 5, dy + 5); g.lineTo(dx + 5, dy - 5);
        g.stroke();
        if (p) {
          const [x, y] = toScreen(p[0], p[1]);
          g.setLineDash([4, 4]);
          g.lineWidth = 1;
          g.beginPath(); g.moveTo(x, y); g.lineTo(dx, dy); g.stroke();
          g.setLineDash([]);
        }
      }
    }
    // the incident pair: rings and the line between them, labelled with the separation
    if (pair) {
      const pa = poseOf(indexById.get(pair.a), t), pb = poseOf(indexById.get(pair.b), t);
      g.strokeStyle = "#c2185b";
      g.lineWidth = 2;
      for (const p of [pa, pb]) {
        if (!p) continue;
        const [x, y] = toScreen(p[0], p[1]);
        circle(g, x, y, Math.max(10, (P.near_miss / 2) * s)); g.stroke();
      }
      if (pa && pb) {
        const [xa, ya] = toScreen(pa[0], pa[1]), [xb, yb] = toScreen(pb[0], pb[1]);
        g.lineWidth = 1;
        g.beginPath(); g.moveTo(xa, ya); g.lineTo(xb, yb); g.stroke();
        const d = Math.hypot(pa[0] - pb[0], pa[1] - pb[1]);
        g.fillStyle = "#c2185b";
        g.font = "12px system-ui, sans-serif";
        g.fillText(d.toFixed(3) + " mi", (xa + xb) / 2 + 12, (ya + yb) / 2 - 8);
      }
    }
    // aircraft: heading-oriented glyphs coloured by mode
    for (const [i, p] of poses) {
      const [x, y] = toScreen(p[0], p[1]);
      const h = p[2];
      g.save();
      g.translate(x, y);
      g.rotate(-h);
      g.beginPath();
      g.moveTo(8, 0); g.lineTo(-5, 4.5); g.lineTo(-2.5, 0); g.lineTo(-5, -4.5); g.closePath();
      g.fillStyle = colourOf(modeOf(i, t).mode);
      g.fill();
      g.restore();
      if (AC.ids[i] === state.selected) {
        g.strokeStyle = "#111"; g.lineWidth = 1.5;
        circle(g, x, y, 11); g.stroke();
      }
      if (state.ids || AC.ids[i] === state.hover) {
        g.fillStyle = "#1d232a";
        g.font = "11px system-ui, sans-serif";
        g.fillText(String(AC.ids[i]), x + 9, y - 7);
      }
    }
    // the scale bar, bottom left
    const [miles, px] = scaleBar();
    const y0 = canvas.clientHeight - 14;
    g.strokeStyle = "#1d232a";
    g.lineWidth = 2;
    g.beginPath();
    g.moveTo(14, y0 - 5); g.lineTo(14, y0); g.lineTo(14 + px, y0); g.lineTo(14 + px, y0 - 5);
    g.stroke();
    g.fillStyle = "#1d232a";
    g.font = "12px system-ui, sans-serif";
    g.fillText(miles + " mi", 14 + px + 6, y0 + 1);
    drawStrip();
    updateReadouts(t, poses.length);
  }

  function drawStrip() {
    const dpr = window.devicePixelRatio || 1;
    const w = strip.clientWidth, h = strip.clientHeight, g = sctx;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    const span = Math.max(tLast - tFirst, 1e-9);
    const xOf = (t) => (t - tFirst) / span * w;
    if (doc.window_start !== null && doc.window_end !== null) {
      // outside the window (the ramp-up, and after it): grey hatching; the window itself
      // filled and edged, with its label
      const w0 = xOf(Math.max(doc.window_start, tFirst)), w1 = xOf(Math.min(doc.window_end, tLast));
      g.fillStyle = "#e3e6ea";
      g.fillRect(0, 0, w0, h);
      g.fillRect(w1, 0, w - w1, h);
      g.fillStyle = "rgba(78,121,167,0.22)";
      g.fillRect(w0, 0, w1 - w0, h);
      g.fillStyle = "#4e79a7";
      g.fillRect(w0, 0, 2, h);
      g.fillRect(w1 - 2, 0, 2, h);
      g.fillStyle = "#2b4d70";
      g.font = "11px system-ui, sans-serif";
      const label = "measurement window " + fmt(doc.window_start, 0) + "\u2013" + fmt(doc.window_end, 0) + " s";
      if (w1 - w0 > g.measureText(label).width + 12) g.fillText(label, w0 + 6, h - 5);
    }
    const bar = (inc, colour) => {
      const x0 = xOf(inc.start), x1 = Math.max(xOf(inc.end), x0 + 2);
      g.fillStyle = colour;
      g.fillRect(x0, 3, x1 - x0, h - 6);
    };
    for (const inc of doc.incidents) {
      bar(inc, !inc.counted ? "#9aa3ad" : inc.spawn_born ? "#f28e2b" : "#e15759");
    }
    if (state.incident >= 0) bar(doc.incidents[state.incident], "#c2185b");  // on top
    g.fillStyle = "#111";
    g.fillRect(xOf(state.t) - 1, 0, 2, h);
  }

  function fmt(x, digits) {
    return x === null || x === undefined ? "-" : Number(x).toFixed(digits);
  }

  function updateReadouts(t, airborne) {
    let text = "t = " + fmt(state.t, 2) + " s";
    if (doc.engine === "stepped" && doc.dt > 0) {
      text += ", step " + Math.floor((state.t - tFirst) / doc.dt + 1e-9);
      if (state.snap) text += " (drawn at " + fmt(t, 2) + " s)";
    }
    if (doc.window_start !== null && state.t < doc.window_start) text += " (ramp-up)";
    else if (doc.window_end !== null && state.t > doc.window_end) text += " (after the window)";
    el("clock").textContent = text + ", " + airborne + " airborne";
    el("link").setAttribute("href", "#" + fragment());
    el("play").textContent = state.playing ? "pause" : "play";
    const info = el("info");
    const inc = state.incident >= 0 ? doc.incidents[state.incident] : null;
    if (inc) {
      const pa = poseOf(indexById.get(inc.a), t), pb = poseOf(indexById.get(inc.b), t);
      const closest = inc.counted ?
        "counted; closest in the window " + fmt(inc.window_min_separation, 3) + " mi at " +
          fmt(inc.window_t_min, 2) + " s (whole incident " + fmt(inc.min_separation, 3) + " mi)" :
        "not counted (outside the measurement window); closest " + fmt(inc.min_separation, 3) +
          " mi at " + fmt(inc.t_min, 2) + " s";
      el("incident-info").textContent = "Incident " + inc.a + " \u2013 " + inc.b + ": " +
        fmt(inc.start, 2) + "\u2013" + fmt(inc.end, 2) + " s, " + closest +
        (inc.spawn_born ? ", began at a spawn" : "") + (inc.censored ? ", still open at the end" : "") +
        (pa && pb ? "; now " + fmt(Math.hypot(pa[0] - pb[0], pa[1] - pb[1]), 3) + " mi" : "");
    } else {
      el("incident-info").textContent = "";
    }
    if (state.selected === null) {
      info.innerHTML = '<span class="muted">Click an aircraft.</span>';
      return;
    }
    const id = state.selected, f = flightById.get(id), i = indexById.get(id);
    const p = poseOf(i, t);
    const rows = [["aircraft", String(id)]];
    if (p) {
      const m = modeOf(i, t);
      rows.push(["mode", m.mode]);
      rows.push(["threat", m.threat >= 0 ? "aircraft " + m.threat : "none"]);
      rows.push(["position", fmt(p[0], 3) + ", " + fmt(p[1], 3) + " mi"]);
      rows.push(["heading", fmt(p[2] * 180 / Math.PI, 1) + "\u00b0"]);
    } else {
      rows.push(["mode", "not airborne at this time"]);
    }
    if (f) {
      rows.push(["destination", fmt(f.dest_x, 3) + ", " + fmt(f.dest_y, 3) + " mi"]);
      const end = f.arrival === null ? AC.end[i] : f.arrival;
      rows.push(["flight time", fmt(Math.max(0, Math.min(t, end) - f.spawn_time), 1) + " s"]);
      rows.push(["ideal time", fmt(f.t_ideal, 1) + " s"]);
      rows.push(["spawned", fmt(f.spawn_time, 2) + " s"]);
      rows.push(["arrival", f.arrival === null ? "not in this run" : fmt(f.arrival, 2) + " s"]);
      if (f.efficiency !== null) rows.push(["efficiency", fmt(f.efficiency, 4)]);
    }
    info.replaceChildren(table(rows));
  }

  function table(rows) {
    const tab = document.createElement("table");
    for (const [k, v] of rows) {
      const tr = tab.insertRow();
      tr.insertCell().textContent = k;
      tr.insertCell().textContent = v;
    }
    return tab;
  }

  // ---------------------------------------------------------------- controls
  const incidentRows = [];

  function buildControls() {
    el("title").textContent = doc.title || "ripna_events replay";
    let facts = "law " + doc.law + ", engine " + doc.engine +
      (doc.engine === "stepped" ? " (dt " + doc.dt + " s: commands held per step, " +
        "separations sampled at step ends)" : " (exact events, tau " + P.tau + " s)") +
      ", seed " + doc.seed + ", " + N + " flights";
    if (doc.window_start !== null) {
      facts += ", window " + fmt(doc.window_start, 1) + "\u2013" + fmt(doc.window_end, 1) + " s";
    }
    el("facts").textContent = facts;
    const speed = el("speed");
    for (const v of SPEEDS) speed.add(new Option(v + "x", String(v), false, v === state.speed));
    speed.addEventListener("change", () => { state.speed = Number(speed.value); });
    const trail = el("trail");
    for (const v of TRAILS) trail.add(new Option(v ? v + " s" : "none", String(v), false, v === state.trail));
    trail.addEventListener("change", () => { state.trail = Number(trail.value); draw(); });
    el("show-sen").addEventListener("change", (e) => { state.sen = e.target.checked; draw(); });
    el("show-des").addEventListener("change", (e) => { state.des = e.target.checked; draw(); });
    if (doc.engine === "stepped") {
      el("snap-label").hidden = false;
      el("snap").checked = state.snap;
      el("snap").addEventListener("change", (e) => { state.snap = e.target.checked; draw(); });
    }
    // buttons give the focus back, so that space means play / pause and not "click again"
    el("play").addEventListener("click", (e) => { togglePlay(); e.currentTarget.blur(); });
    el("fit").addEventListener("click", (e) => { fitView(); draw(); e.currentTarget.blur(); });
    el("follow").addEventListener("change", (e) => { state.follow = e.target.checked; draw(); });
    el("show-ids").addEventListener("change", (e) => { state.ids = e.target.checked; draw(); });
    const slider = el("slider");
    slider.min = String(tFirst);
    slider.max = String(tLast);
    slider.step = "any";
    slider.value = String(state.t);
    slider.addEventListener("input", () => setTime(Number(slider.value)));
    const legend = el("legend");
    const names = [["straight", "straight"], ["dubins", "Dubins"], ["avoid", "avoid"],
      ["tail", "proportional tail"]];
    for (const [mode, label] of names) {
      const span = document.createElement("span");
      const sw = document.createElement("i");
      sw.style.background = colourOf(mode);
      span.append(sw, label);
      legend.append(span);
    }
    const outside = doc.incidents.length - counted;
    el("incidents-title").textContent = "Near misses: " + counted + " counted" +
      (outside ? " (" + outside + " more outside the measurement window)" : "");
    const body = document.querySelector("#incidents tbody");
    doc.incidents.forEach((inc, k) => {
      const tr = body.insertRow();
      tr.dataset.index = String(k);
      tr.classList.toggle("outside", !inc.counted);
      tr.title = (inc.counted ? "counted: overlaps the measurement window; closest in the window " +
        fmt(inc.window_min_separation, 4) + " mi at t = " + fmt(inc.window_t_min, 2) + " s; " +
        "whole incident " : "not counted: outside the measurement window; closest ") +
        fmt(inc.min_separation, 4) + " mi at t = " + fmt(inc.t_min, 2) + " s" +
        (inc.censored ? "; still open when the run stopped" : "");
      for (const v of [inc.a + " \u2013 " + inc.b, fmt(inc.start, 2), fmt(inc.end, 2),
        fmt(inc.counted ? inc.window_min_separation : inc.min_separation, 3),
        inc.counted ? "in" : "out", inc.spawn_born ? "yes" : "no"]) {
        tr.insertCell().textContent = v;
      }
      tr.addEventListener("click", () => selectIncident(k));
      incidentRows.push(tr);
    });
    strip.addEventListener("click", (e) => {
      const r = strip.getBoundingClientRect();
      setTime(tFirst + (e.clientX - r.left) / r.width * (tLast - tFirst));
    });
    // click selects the nearest aircraft within 12 px; a drag pans; the wheel zooms
    let down = null;
    canvas.addEventListener("mousedown", (e) => {
      down = { x: e.clientX, y: e.clientY, cx: state.view.cx, cy: state.view.cy, moved: false };
    });
    canvas.addEventListener("mousemove", (e) => {
      if (down) return;
      const id = nearest(e);
      if (id !== state.hover) { state.hover = id; draw(); }
    });
    canvas.addEventListener("mouseleave", () => { state.hover = null; draw(); });
    window.addEventListener("mousemove", (e) => {
      if (!down) return;
      const dx = e.clientX - down.x, dy = e.clientY - down.y;
      if (Math.abs(dx) + Math.abs(dy) > 3) down.moved = true;
      if (down.moved) {
        state.view.cx = down.cx - dx / state.view.scale;
        state.view.cy = down.cy + dy / state.view.scale;
        draw();
      }
    });
    window.addEventListener("mouseup", (e) => {
      if (down && !down.moved && e.target === canvas) pick(e);
      down = null;
    });
    canvas.addEventListener("wheel", (e) => {
      e.preventDefault();
      const r = canvas.getBoundingClientRect();
      const sx = e.clientX - r.left, sy = e.clientY - r.top;
      const [wx, wy] = toWorld(sx, sy);
      state.view.scale *= Math.exp(-e.deltaY * 0.0015);
      const [nx, ny] = toWorld(sx, sy);
      state.view.cx += wx - nx;
      state.view.cy += wy - ny;
      draw();
    }, { passive: false });
    window.addEventListener("keydown", onKey, true);
    window.addEventListener("resize", resize);
    window.addEventListener("hashchange", () => openFragment(location.hash));
  }

  // the id of the aircraft drawn nearest the pointer, within 12 px, or null
  function nearest(e) {
    const r = canvas.getBoundingClientRect();
    const sx = e.clientX - r.left, sy = e.clientY - r.top, t = shownTime();
    let best = null, bestD = 12;
    for (let i = 0; i < N; i++) {
      const p = poseOf(i, t);
      if (!p) continue;
      const [x, y] = toScreen(p[0], p[1]);
      const d = Math.hypot(x - sx, y - sy);
      if (d < bestD) { best = AC.ids[i]; bestD = d; }
    }
    return best;
  }

  function pick(e) {
    const best = nearest(e);
    if (best === null) clearIncident();
    select(best);
  }

  // links to a moment: #t=SECONDS, #incident=K (row K of the list, from 0, zoomed on its
  // pair at its start) or both (#t=...&incident=K: that incident, at time t)
  function fragment() {
    let text = "t=" + Number(state.t.toFixed(3));
    if (state.incident >= 0) text += "&incident=" + state.incident;
    return text;
  }

  function openFragment(hash) {
    const args = new URLSearchParams(String(hash || "").replace(/^#/, ""));
    const k = args.has("incident") ? Number(args.get("incident")) : NaN;
    const t = args.has("t") ? Number(args.get("t")) : NaN;
    if (Number.isInteger(k) && k >= 0 && k < doc.incidents.length) selectIncident(k);
    if (Number.isFinite(t)) { state.playing = false; setTime(t); }
  }

  function clearIncident() {
    state.incident = -1;
    for (const row of incidentRows) row.classList.remove("selected");
  }

  function togglePlay() {
    if (!state.playing && state.t >= tLast) state.t = tFirst;
    state.playing = !state.playing;
    state.lastFrame = null;
    draw();
  }

  function onKey(e) {
    const k = e.key;
    // a drop-down keeps its own keys (it is navigated with them)
    if (e.target instanceof HTMLSelectElement || e.altKey || e.ctrlKey || e.metaKey) return;
    if (k === " ") togglePlay();
    else if (k === "ArrowRight") setTime(state.t + (e.shiftKey ? 60 : 1));
    else if (k === "ArrowLeft") setTime(state.t - (e.shiftKey ? 60 : 1));
    else if (k === "ArrowUp" || k === "ArrowDown") {
      const j = SPEEDS.indexOf(state.speed) + (k === "ArrowUp" ? 1 : -1);
      state.speed = SPEEDS[Math.min(SPEEDS.length - 1, Math.max(0, j))];
      el("speed").value = String(state.speed);
    } else if (k === "]" || k === "[") {
      const n = doc.incidents.length;
      if (n) selectIncident(k === "]" ? (state.incident + 1) % n : (state.incident - 1 + n) % n);
    } else return;
    e.preventDefault();
    e.stopPropagation();
  }

  function frame(now) {
    if (state.playing) {
      if (state.lastFrame !== null) {
        const t = state.t + (now - state.lastFrame) / 1000 * state.speed;
        if (t >= tLast) state.playing = false;
        setTime(t);
      }
      state.lastFrame = now;
    } else {
      state.lastFrame = null;
    }
    requestAnimationFrame(frame);
  }

  // ---------------------------------------------------------------- the hook
  const ready = decodeAll().then(() => {
    buildControls();
    resize();
    openFragment(location.hash);
    requestAnimationFrame(frame);
  });

  window.replay = {
    ready,
    format: doc.format,
    engine: doc.engine, law: doc.law, seed: doc.seed, dt: doc.dt === undefined ? null : doc.dt,
    tFirst, tLast,
    windowStart: doc.window_start, windowEnd: doc.window_end,
    incidents: doc.incidents,
    counted,
    positionsAt,
    modeAt(id, t) {
      const i = indexById.get(id);
      if (i === undefined || segmentAt(i, t) < 0) return null;
      const m = modeOf(i, t);
      return [m.mode, m.threat];
    },
    setTime,
    time: () => state.t,
    screenOf: (x, y) => toScreen(x, y),
    zoomTo(x, y, width) { zoomTo(x, y, width); draw(); },
    view: () => ({ cx: state.view.cx, cy: state.view.cy, width: canvas.clientWidth / state.view.scale }),
    scaleBar,
    modeSpans(id, from, to) {
      const i = indexById.get(id);
      return i === undefined ? [] : modeSpans(i, Number(from), Number(to));
    },
    fragment,
    showIds(on) { state.ids = Boolean(on); el("show-ids").checked = state.ids; draw(); },
    hovered: () => state.hover,
    play() { if (!state.playing) togglePlay(); },
    pause() { if (state.playing) togglePlay(); },
    playing: () => state.playing,
    setSpeed(x) { state.speed = Number(x); el("speed").value = String(state.speed); },
    select,
    selected: () => state.selected,
    selectIncident,
    selectedIncident: () => state.incident,
    highlighted: () => (state.incident >= 0 ?
      [doc.incidents[state.incident].a, doc.incidents[state.incident].b] : []),
  };
})();
