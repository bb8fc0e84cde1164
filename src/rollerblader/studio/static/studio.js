// rollerblader studio: the page. Plain script, no build step, no network beyond its server.
// State the tests and benchmarks read is kept in window.studio.state.
"use strict";

const studio = (window.studio = { state: {
  resultId: 0, results: 0, end: null, lastLatencyMs: null, latencies: [], paintLatencies: [],
  fps: 0,
  frames: 0, errors: {}, drive: { on: false, pose: [0, 0, 0], pieces: 0, t: 0 },
  gait: null, source: null,
} });
const S = studio.state;

// ---------------------------------------------------------------------------------------
// Parameter ranges of the sliders (the number fields accept anything; the server checks).
const TAU = 2 * Math.PI;
const RANGES = {
  "gamma.offset": [-1.5, 1.5, 0.01], "gamma.amplitude": [-1.5, 1.5, 0.01],
  "gamma.period": [0.1, 5, 0.01], "gamma.phase": [0, TAU, 0.01],
  "d.offset": [0.15, 0.6, 0.001], "d.amplitude": [-0.45, 0.45, 0.001],
  "d.period": [0.1, 5, 0.01], "d.phase": [0, TAU, 0.01],
  "stroke.gamma": [-1.5, 1.5, 0.01], "stroke.d_start": [0.15, 0.6, 0.001],
  "stroke.d_end": [0.15, 0.6, 0.001], "stroke.offset": [0, 0.99, 0.01],
  "duration": [0.01, 1, 0.01], "period": [0.1, 5, 0.01], "cycles": [0.5, 50, 0.5],
};
const UNITS = { gamma: "rad", d: "m", period: "s", phase: "rad", d_start: "m", d_end: "m" };

const $ = (id) => document.getElementById(id);
const el = (tag, attrs = {}, ...kids) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") e.className = v; else if (k === "text") e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const k of kids) e.append(k);
  return e;
};
const fmt = (v, n = 4) => (v === null || v === undefined || !isFinite(v)) ? "–"
  : (Math.abs(v) < 1e-12 ? "0" : Number(v).toPrecision(n));

// ---------------------------------------------------------------------------------------
// The WebSocket: one in flight per kind, the newest pending request replaces older ones.
let ws = null, nextId = 1;
const inflight = { design: null, drive: null };
const pending = { design: null, drive: null };

function connect() {
  ws = new WebSocket(`ws://${location.host}/ws`);
  ws.onopen = () => { $("conn").textContent = "connected"; $("conn").className = "conn ok";
    document.body.dataset.status = "ready";
    let flushed = false;
    for (const k of ["design", "drive"]) if (pending[k]) { const m = pending[k];
      pending[k] = null; flushed = true; send(k, m); }
    if (!flushed) requestSimulation(); };
  ws.onclose = () => { $("conn").textContent = "disconnected (reload the page)";
    $("conn").className = "conn bad"; document.body.dataset.status = "closed"; };
  ws.onmessage = (ev) => onMessage(JSON.parse(ev.data));
}

function send(kind, msg) {
  if (!ws || ws.readyState !== 1) { pending[kind] = msg; return; }
  if (inflight[kind]) { pending[kind] = msg; return; }
  msg.id = nextId++;
  inflight[kind] = msg;
  ws.send(JSON.stringify(msg));
}

// No design request in flight or waiting: the drawing is the newest gait's.
studio.idle = () => !inflight.design && !pending.design;

function settle(kind) {
  inflight[kind] = null;
  if (pending[kind]) { const m = pending[kind]; pending[kind] = null; send(kind, m); }
}

function onMessage(m) {
  const kind = inflight.design && m.id === inflight.design.id ? "design"
    : inflight.drive && m.id === inflight.drive.id ? "drive" : null;
  if (m.type === "result") { const req = inflight.design; settle("design"); onResult(m, req); }
  else if (m.type === "drive") { const req = inflight.drive; settle("drive");
    if (req && req.epoch === drive.epoch) onDrivePiece(m); } // not from before a reset
  else if (m.type === "drive_reset") settle("drive");
  else if (m.type === "error") { if (kind) settle(kind);
    if (kind === "drive") { $("drive-status").textContent = m.message;
      $("drive-status").className = "status bad"; }
    else showError(m.field, m.message); }
  else if (m.type === "skipped") { if (kind) settle(kind); }
}

// ---------------------------------------------------------------------------------------
// Design: the gait as a table (what Gait.to_dict writes) <-> the form.
function defaultLeg(type, side) {
  const sign = side === "left" ? 1 : -1;
  if (type === "stroke") return { type: "stroke", gamma: 0.4 * sign, d_start: 0.27, d_end: 0.42,
    offset: side === "left" ? 0 : 0.5, phases: [{ kind: "PUSH", duration: 0.5 },
      { kind: "RETURN", duration: 0.5 }] };
  return { type: "sinusoidal", down: true,
    gamma: { offset: 0, amplitude: 0.3 * sign, period: 1, phase: 0 },
    d: { offset: 0.345, amplitude: 0.075, period: 1, phase: 1.5 * Math.PI } };
}

function numberRow(label, field, value, range, onchange) {
  const [lo, hi, step] = range;
  const slider = el("input", { type: "range", min: lo, max: hi, step, "data-field": field });
  const num = el("input", { type: "number", step: "any", "data-field": field });
  slider.value = value; num.value = value;
  slider.addEventListener("input", () => { num.value = slider.value;
    onchange(parseFloat(slider.value), slider); });
  num.addEventListener("input", () => { if (num.value !== "" && isFinite(num.value))
    slider.value = num.value; onchange(num.value === "" ? null : parseFloat(num.value), num); });
  const err = el("div", { class: "err", "data-error-for": field });
  const row = el("div", { class: "row", "data-field": field },
    el("label", { text: label }), slider, num);
  return el("div", {}, row, err);
}

function buildForm() {
  const g = S.gait, form = $("gait-form");
  form.replaceChildren();
  const top = el("fieldset", {}, el("legend", { text: "gait" }));
  const name = el("input", { type: "text", value: g.name || "custom", "data-field": "gait.name",
    spellcheck: "false" });
  name.addEventListener("input", () => { g.name = name.value; changed(name); });
  const desc = el("input", { type: "text", value: g.description || "",
    "data-field": "gait.description", spellcheck: "false" });
  desc.addEventListener("input", () => { g.description = desc.value; changed(desc); });
  top.append(el("div", { class: "row" }, el("label", { text: "name" }), name),
    el("div", { class: "err", "data-error-for": "gait.name" }),
    el("div", { class: "row" }, el("label", { text: "description" }), desc),
    el("div", { class: "err", "data-error-for": "gait.description" }));
  top.append(numberRow("period T [s]", "gait.period", g.period, RANGES.period,
    (v) => { g.period = v; changed(); }));
  top.append(numberRow("cycles", "cycles", S.cycles, RANGES.cycles,
    (v) => { S.cycles = v; changed(); }));
  form.append(top);
  for (const side of ["left", "right"]) form.append(legForm(side));
}

function legForm(side) {
  const g = S.gait, leg = g[side], w = `gait.${side}`;
  const fs = el("fieldset", { "data-field": w },
    el("legend", { text: side === "left" ? "left leg (1)" : "right leg (2)" }));
  const type = el("select", { "data-field": `${w}.type` },
    el("option", { value: "sinusoidal", text: "sinusoidal (Type II)" }),
    el("option", { value: "stroke", text: "stroke (Type I)" }));
  type.value = leg.type || "sinusoidal";
  type.addEventListener("change", () => { g[side] = defaultLeg(type.value, side);
    buildForm(); changed(); });
  fs.append(el("div", { class: "row" }, el("label", { text: "family" }), type),
    el("div", { class: "err", "data-error-for": `${w}.type` }));
  if ((leg.type || "sinusoidal") === "sinusoidal") {
    const down = el("input", { type: "checkbox", "data-field": `${w}.down` });
    down.checked = leg.down !== false;
    down.addEventListener("change", () => { leg.down = down.checked; changed(down); });
    fs.append(el("div", { class: "row" }, el("label", { text: "blade down" }), down),
      el("div", { class: "err", "data-error-for": `${w}.down` }));
    for (const v of ["gamma", "d"]) {
      if (typeof leg[v] === "number") leg[v] = { offset: leg[v], amplitude: 0,
        period: g.period, phase: 0 };
      fs.append(el("div", { class: "group-title", text: v === "gamma" ? "γ [rad]" : "d [m]" }),
        el("div", { class: "err", "data-error-for": `${w}.${v}` }));
      for (const k of ["offset", "amplitude", "period", "phase"]) {
        if (leg[v][k] === undefined) leg[v][k] = k === "period" ? g.period : 0;
        fs.append(numberRow(`${k} [${k === "period" ? "s" : k === "phase" ? "rad" : UNITS[v]}]`, `${w}.${v}.${k}`,
          leg[v][k], RANGES[`${v}.${k}`], (x) => { leg[v][k] = x; changed(); }));
      }
    }
  } else {
    for (const k of ["gamma", "d_start", "d_end", "offset"]) {
      const unit = k === "offset" ? "cycle" : UNITS[k];
      fs.append(numberRow(`${k} [${unit}]`, `${w}.${k}`, leg[k], RANGES[`stroke.${k}`],
        (x) => { leg[k] = x; changed(); }));
    }
    fs.append(el("div", { class: "group-title", text: "phases (fractions of T)" }),
      el("div", { class: "err", "data-error-for": `${w}.phases` }));
    leg.phases.forEach((ph, i) => {
      const f = `${w}.phases[${i}]`;
      const kind = el("select", { "data-field": `${f}.kind` },
        ...["PUSH", "COAST", "RETURN"].map((k) => el("option", { value: k, text: k })));
      kind.value = ph.kind;
      kind.addEventListener("change", () => { ph.kind = kind.value; changed(kind); });
      const dur = el("input", { type: "number", step: "any", value: ph.duration,
        "data-field": `${f}.duration` });
      dur.addEventListener("input", () => { ph.duration = dur.value === "" ? null
        : parseFloat(dur.value); changed(dur); });
      const rm = el("button", { type: "button", title: "remove this phase", text: "−" });
      rm.addEventListener("click", () => { leg.phases.splice(i, 1); buildForm(); changed(); });
      fs.append(el("div", { class: "phase", "data-field": f }, kind, dur, rm),
        el("div", { class: "err", "data-error-for": f }),
        el("div", { class: "err", "data-error-for": `${f}.kind` }),
        el("div", { class: "err", "data-error-for": `${f}.duration` }));
    });
    const add = el("button", { type: "button", text: "+ phase" });
    add.addEventListener("click", () => { leg.phases.push({ kind: "COAST", duration: 0.1 });
      buildForm(); changed(); });
    fs.append(add);
  }
  return fs;
}

// Errors of the Python API, shown next to the field they name (or its nearest parent).
function clearErrors() {
  for (const e of document.querySelectorAll("[data-error-for], #source-error")) e.textContent = "";
  S.errors = {};
}

function showError(field, message) {
  clearErrors();
  S.errors = { field, message };
  let target = null;
  let f = field || "";
  while (f) {
    target = document.querySelector(`[data-error-for="${CSS.escape(f)}"]`);
    if (target) break;
    const cut = Math.max(f.lastIndexOf("."), f.lastIndexOf("["));
    f = cut > 0 ? f.slice(0, cut) : "";
  }
  (target || $("source-error")).textContent = message;
  document.body.dataset.status = "error";
}

let changeTime = null;
function changed() {
  changeTime = performance.now();
  requestSimulation();
}

function requestSimulation() {
  if (!S.gait) return;
  const msg = { type: "simulate", gait: JSON.parse(JSON.stringify(S.gait)), cycles: S.cycles,
    t0: changeTime ?? performance.now() };
  send("design", msg);
}

// ---------------------------------------------------------------------------------------
// Watch: the path with outlines and events, the three plots, the animation.
function outline(q, b) {
  // docs/conventions.md, Geometry: pivots at body (0, +-b),
  // legs w1 = R(th+g1)(0,1), w2 = R(th+g2)(0,-1)
  const [x, y, th, g1, d1, g2, d2] = q, c = Math.cos(th), s = Math.sin(th);
  const rad = 1.25 * b, plate = [];
  for (let k = 0; k < 7; k++) { const a = k * Math.PI / 3 + Math.PI / 6;
    const px = rad * Math.cos(a), py = rad * Math.sin(a);
    plate.push([x + c * px - s * py, y + s * px + c * py]); }
  const piv = [[x - s * b, y + c * b], [x + s * b, y - c * b]];
  const w = [[-Math.sin(th + g1), Math.cos(th + g1)], [Math.sin(th + g2), -Math.cos(th + g2)]];
  const d = [d1, d2], contacts = [0, 1].map((i) =>
    [piv[i][0] + d[i] * w[i][0], piv[i][1] + d[i] * w[i][1]]);
  const half = 0.035;
  const blades = [0, 1].map((i) => { const r = [-w[i][1], w[i][0]];
    return [[contacts[i][0] - half * r[0], contacts[i][1] - half * r[1]],
      [contacts[i][0] + half * r[0], contacts[i][1] + half * r[1]]]; });
  const heading = [[x, y], [x + 0.8 * rad * c, y + 0.8 * rad * s]];
  return { plate, legs: [[piv[0], contacts[0]], [piv[1], contacts[1]]], blades, contacts,
    heading, axles: w };
}
studio.outline = outline;

function qAt(sm, i) {
  return [sm.x[i], sm.y[i], sm.theta[i], sm.gamma1[i], sm.d1[i], sm.gamma2[i], sm.d2[i]];
}

function indexAt(t, ts) { // last index with ts[i] <= t
  let lo = 0, hi = ts.length - 1;
  if (t <= ts[0]) return 0;
  if (t >= ts[hi]) return hi;
  while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (ts[mid] <= t) lo = mid; else hi = mid; }
  return lo;
}

function interpQ(sm, t) {
  const i = indexAt(t, sm.t), j = Math.min(i + 1, sm.t.length - 1);
  const a = qAt(sm, i), bq = qAt(sm, j);
  const span = sm.t[j] - sm.t[i], f = span > 0 ? (t - sm.t[i]) / span : 0;
  return { q: a.map((v, k) => v + f * (bq[k] - v)),
    down: [sm.contact1[i] === 1, sm.contact2[i] === 1] };
}

function worldView(ctx, bounds, W, H, pad = 20) {
  const [x0, x1, y0, y1] = bounds;
  const sc = Math.min((W - 2 * pad) / Math.max(x1 - x0, 1e-6), (H - 2 * pad) / Math.max(y1 - y0, 1e-6));
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2;
  return { sc, X: (x) => W / 2 + (x - cx) * sc, Y: (y) => H / 2 - (y - cy) * sc };
}

function drawRobot(ctx, v, o, down, alpha = 1) {
  ctx.save(); ctx.globalAlpha = alpha; ctx.lineWidth = 1.2;
  ctx.strokeStyle = "#475467"; ctx.beginPath();
  o.plate.forEach(([x, y], k) => k ? ctx.lineTo(v.X(x), v.Y(y)) : ctx.moveTo(v.X(x), v.Y(y)));
  ctx.stroke();
  ctx.strokeStyle = "#98a2b3"; ctx.beginPath();
  ctx.moveTo(v.X(o.heading[0][0]), v.Y(o.heading[0][1]));
  ctx.lineTo(v.X(o.heading[1][0]), v.Y(o.heading[1][1])); ctx.stroke();
  for (const i of [0, 1]) {
    ctx.strokeStyle = "#344054"; ctx.beginPath();
    ctx.moveTo(v.X(o.legs[i][0][0]), v.Y(o.legs[i][0][1]));
    ctx.lineTo(v.X(o.legs[i][1][0]), v.Y(o.legs[i][1][1])); ctx.stroke();
    // the blade: a small rectangle along its rolling direction, solid when down
    const [p, q] = o.blades[i], ax = o.axles[i], wd = 0.008;
    const pts = [[p[0] - wd * ax[0], p[1] - wd * ax[1]], [q[0] - wd * ax[0], q[1] - wd * ax[1]],
      [q[0] + wd * ax[0], q[1] + wd * ax[1]], [p[0] + wd * ax[0], p[1] + wd * ax[1]]];
    ctx.beginPath();
    pts.forEach(([x, y], k) => k ? ctx.lineTo(v.X(x), v.Y(y)) : ctx.moveTo(v.X(x), v.Y(y)));
    ctx.closePath();
    const col = i === 0 ? "#c01048" : "#0e9384";
    if (down[i]) { ctx.fillStyle = col; ctx.fill(); }
    ctx.strokeStyle = col; ctx.lineWidth = 1.5; ctx.stroke(); ctx.lineWidth = 1.2;
  }
  ctx.restore();
}

function boundsOf(sm, extra = 0.55) {
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (let i = 0; i < sm.t.length; i++) {
    x0 = Math.min(x0, sm.x[i]); x1 = Math.max(x1, sm.x[i]);
    y0 = Math.min(y0, sm.y[i]); y1 = Math.max(y1, sm.y[i]);
  }
  return [x0 - extra, x1 + extra, y0 - extra, y1 + extra];
}

const PATH_COLOUR = "#1f6feb";
function drawPath(res) {
  const cv = $("path"), ctx = cv.getContext("2d"), W = cv.width, H = cv.height;
  ctx.clearRect(0, 0, W, H);
  const sm = res.samples, v = worldView(ctx, boundsOf(sm), W, H);
  // robot outlines at intervals: every quarter cycle, at most 40
  const tEnd = sm.t[sm.t.length - 1];
  let dt = res.period / 4;
  while (tEnd / dt > 40) dt *= 2;
  for (let t = 0; t <= tEnd + 1e-9; t += dt) {
    const { q, down } = interpQ(sm, t);
    drawRobot(ctx, v, outline(q, res.b), down, 0.45);
  }
  ctx.strokeStyle = PATH_COLOUR; ctx.lineWidth = 2.5; ctx.beginPath();
  for (let i = 0; i < sm.t.length; i++) {
    const X = v.X(sm.x[i]), Y = v.Y(sm.y[i]);
    i ? ctx.lineTo(X, Y) : ctx.moveTo(X, Y);
  }
  ctx.stroke();
  // events
  ctx.font = "12px sans-serif"; ctx.textAlign = "center"; ctx.textBaseline = "middle";
  for (const e of res.events) {
    const { q } = interpQ(sm, e.t);
    ctx.fillStyle = e.kind === "touchdown" ? "#067647" : "#dc6803";
    ctx.fillText(e.kind === "touchdown" ? "▲" : "▼", v.X(q[0]), v.Y(q[1]) - 8);
  }
  ctx.fillStyle = "#d92d20";
  for (const t of res.singular) { const { q } = interpQ(sm, t);
    ctx.fillText("✕", v.X(q[0]), v.Y(q[1]) + 8); }
  // scale bar
  const m = Math.pow(10, Math.floor(Math.log10(120 / v.sc)));
  ctx.strokeStyle = "#101828"; ctx.lineWidth = 2; ctx.beginPath();
  ctx.moveTo(10, H - 10); ctx.lineTo(10 + m * v.sc, H - 10); ctx.stroke();
  ctx.fillStyle = "#101828"; ctx.textAlign = "left"; ctx.fillText(`${m} m`, 14 + m * v.sc, H - 10);
}

function drawPlot(id, t, series, res) {
  const cv = $(id), ctx = cv.getContext("2d"), W = cv.width, H = cv.height;
  ctx.clearRect(0, 0, W, H);
  const L = 46, R = 6, T = 8, B = 18;
  let lo = Infinity, hi = -Infinity;
  for (const s of series) for (const v of s.y) { if (isFinite(v)) { lo = Math.min(lo, v); hi = Math.max(hi, v); } }
  if (!isFinite(lo)) { lo = 0; hi = 1; }
  if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
  const t0 = t[0], t1 = t[t.length - 1] || 1;
  const X = (x) => L + (x - t0) / (t1 - t0 || 1) * (W - L - R);
  const Y = (y) => H - B - (y - lo) / (hi - lo) * (H - T - B);
  ctx.strokeStyle = "#d0d5dd"; ctx.lineWidth = 1; ctx.strokeRect(L, T, W - L - R, H - T - B);
  ctx.fillStyle = "#475467"; ctx.font = "10px sans-serif"; ctx.textAlign = "right";
  ctx.textBaseline = "middle";
  ctx.fillText(fmt(hi, 3), L - 3, T + 4); ctx.fillText(fmt(lo, 3), L - 3, H - B - 2);
  if (lo < 0 && hi > 0) { ctx.strokeStyle = "#eaecf0"; ctx.beginPath();
    ctx.moveTo(L, Y(0)); ctx.lineTo(W - R, Y(0)); ctx.stroke(); }
  ctx.textAlign = "center"; ctx.textBaseline = "top";
  ctx.fillText("0", X(t0), H - B + 3); ctx.fillText(`${fmt(t1, 3)} s`, X(t1) - 14, H - B + 3);
  if (res) { // events as vertical lines
    for (const e of res.events) { ctx.strokeStyle = e.kind === "touchdown" ? "#75e0a7" : "#fec84b";
      ctx.beginPath(); ctx.moveTo(X(e.t), T); ctx.lineTo(X(e.t), H - B); ctx.stroke(); }
    ctx.setLineDash([2, 3]); ctx.strokeStyle = "#f97066";
    for (const s of res.singular) { ctx.beginPath(); ctx.moveTo(X(s), T); ctx.lineTo(X(s), H - B);
      ctx.stroke(); }
    ctx.setLineDash([]);
  }
  for (const s of series) {
    ctx.strokeStyle = s.colour; ctx.lineWidth = 1.5; ctx.beginPath();
    for (let i = 0; i < t.length; i++) { const px = X(t[i]), py = Y(s.y[i]);
      i ? ctx.lineTo(px, py) : ctx.moveTo(px, py); }
    ctx.stroke();
  }
}

function drawPlots(res) {
  const sm = res.samples;
  drawPlot("plot-theta", sm.t, [{ y: sm.theta, colour: "#101828" }], res);
  drawPlot("plot-xi", sm.t, [{ y: sm.xi_x, colour: "#1f6feb" }, { y: sm.xi_y, colour: "#d97706" },
    { y: sm.xi_theta, colour: "#7a2ec7" }], res);
  drawPlot("plot-energy", sm.t, [{ y: sm.energy, colour: "#067647" }], res);
}

function onResult(res, req) {
  clearErrors();
  S.result = res; S.results += 1; S.resultId = res.id;
  drawPath(res);
  drawPlots(res);
  const s = res.summary, pc = s.per_cycle;
  $("summary").textContent =
    `${res.gait}: ${fmt(res.cycles, 3)} cycle(s), end x = ${res.end.x.toFixed(4)} m, ` +
    `y = ${res.end.y.toFixed(4)} m, θ = ${res.end.theta.toFixed(4)} rad\n` +
    `per cycle dx = ${fmt(pc.x)} m, dy = ${fmt(pc.y)} m, dθ = ${fmt(pc.theta)} rad · energy ` +
    `${fmt(s.energy_start)} → ${fmt(s.energy_final)} J` +
    (s.touchdown_loss ? ` · touchdown loss ${fmt(s.touchdown_loss)} J` : "");
  S.end = res.end;
  document.body.dataset.endX = res.end.x; document.body.dataset.endY = res.end.y;
  document.body.dataset.status = "ready";
  if (req && req.t0 !== undefined) {
    S.lastLatencyMs = performance.now() - req.t0;
    S.latencies.push(S.lastLatencyMs);
    const t0 = req.t0; // and until the next frame is presented with it
    requestAnimationFrame(() => S.paintLatencies.push(performance.now() - t0));
  }
  anim.t0 = performance.now();
}

// ---------------------------------------------------------------------------------------
// The animation loop (requestAnimationFrame; the display's rate, 60 fps on most screens).
const anim = { t0: performance.now(), frameTimes: [] };
function frame(now) {
  S.frames += 1;
  const ft = anim.frameTimes; ft.push(now);
  while (ft.length > 1 && now - ft[0] > 1000) ft.shift();
  if (ft.length > 1) S.fps = (ft.length - 1) * 1000 / (now - ft[0]);
  if (S.frames % 15 === 0) $("fps").textContent = S.fps.toFixed(0);
  pollGamepad();
  if (S.drive.on) drawDrive(now); else drawAnimation(now);
  requestAnimationFrame(frame);
}

function drawAnimation(now) {
  const res = S.result, cv = $("anim"), ctx = cv.getContext("2d");
  ctx.clearRect(0, 0, cv.width, cv.height);
  if (!res) return;
  const sm = res.samples, tEnd = sm.t[sm.t.length - 1];
  const t = ((now - anim.t0) / 1000) % (tEnd || 1);
  const { q, down } = interpQ(sm, t);
  const v = worldView(ctx, boundsOf(sm), cv.width, cv.height);
  ctx.strokeStyle = "#b2ccff"; ctx.lineWidth = 1.5; ctx.beginPath();
  const k = indexAt(t, sm.t);
  for (let i = 0; i <= k; i++) { const X = v.X(sm.x[i]), Y = v.Y(sm.y[i]);
    i ? ctx.lineTo(X, Y) : ctx.moveTo(X, Y); }
  ctx.stroke();
  drawRobot(ctx, v, outline(q, res.b), down, 1);
  ctx.fillStyle = "#475467"; ctx.font = "12px sans-serif"; ctx.textAlign = "left";
  ctx.textBaseline = "top"; ctx.fillText(`t = ${t.toFixed(2)} s`, 8, 8);
}

// ---------------------------------------------------------------------------------------
// Drive: keyboard and gamepad -> a command; pieces of simulation played in real time.
const keys = new Set();
const drive = { pieces: [], tPlay: 0, last: null, trail: [], cmd: { forward: 0, turn: 0, brake: false },
  pad: null, epoch: 0 };
const KEYMAP = { ArrowUp: "f", KeyW: "f", ArrowDown: "b", KeyS: "b", ArrowLeft: "l", KeyA: "l",
  ArrowRight: "r", KeyD: "r", Space: "brake" };

function typing(e) { const t = e.target; return t && (t.tagName === "INPUT" || t.tagName === "SELECT"); }
window.addEventListener("keydown", (e) => { if (!S.drive.on || typing(e) || !KEYMAP[e.code]) return;
  keys.add(KEYMAP[e.code]); e.preventDefault(); });
window.addEventListener("keyup", (e) => { if (!KEYMAP[e.code]) return;
  keys.delete(KEYMAP[e.code]); if (S.drive.on && !typing(e)) e.preventDefault(); });
window.addEventListener("blur", () => keys.clear());

function pollGamepad() {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  drive.pad = null;
  for (const p of pads) if (p && p.connected) { drive.pad = p; break; }
  $("gamepad").textContent = drive.pad ? `gamepad: ${drive.pad.id.slice(0, 30)}` : "";
}

function command() {
  const dz = (v) => Math.abs(v) < 0.15 ? 0 : Math.max(-1, Math.min(1, v));
  let forward = (keys.has("f") ? 1 : 0) - (keys.has("b") ? 1 : 0);
  let turn = (keys.has("l") ? 1 : 0) - (keys.has("r") ? 1 : 0);
  let brake = keys.has("brake");
  const p = drive.pad;
  if (p && forward === 0 && turn === 0) {
    forward = dz(-(p.axes[1] || 0)); turn = dz(-(p.axes[0] || 0));
    brake = brake || !!(p.buttons[0] && p.buttons[0].pressed);
  }
  return { forward, turn, brake };
}

function queuedTime() {
  let s = 0; for (const p of drive.pieces) s += p.duration; return s - drive.tPlay;
}

function drawDrive(now) {
  const cv = $("anim"), ctx = cv.getContext("2d");
  const dtReal = drive.last === null ? 0 : (now - drive.last) / 1000;
  drive.last = now;
  // ask for the next piece while less than 0.3 s of motion is queued
  if (queuedTime() < 0.3 && !inflight.drive) {
    drive.cmd = command();
    send("drive", { type: "drive", command: drive.cmd, epoch: drive.epoch });
  }
  // advance playback through the queued pieces (waits when starved)
  if (drive.pieces.length) {
    drive.tPlay += dtReal;
    while (drive.pieces.length > 1 && drive.tPlay > drive.pieces[0].duration) {
      drive.tPlay -= drive.pieces[0].duration; drive.pieces.shift();
    }
    drive.tPlay = Math.min(drive.tPlay, drive.pieces[0].duration);
  }
  ctx.clearRect(0, 0, cv.width, cv.height);
  const piece = drive.pieces[0];
  if (!piece) return;
  const sm = piece.samples, t = sm.t[0] + drive.tPlay;
  const { q, down } = interpQ(sm, t);
  S.drive.pose = [q[0], q[1], q[2]]; S.drive.t = t;
  document.body.dataset.driveX = q[0]; document.body.dataset.driveY = q[1];
  const tr = drive.trail;
  if (!tr.length || Math.hypot(tr[tr.length - 1][0] - q[0], tr[tr.length - 1][1] - q[1]) > 0.005)
    tr.push([q[0], q[1]]);
  if (tr.length > 3000) tr.shift();
  // a view that follows the robot, 3 m across, with a grid
  const span = 3, v = worldView(ctx, [q[0] - span / 2, q[0] + span / 2, q[1] - span / 2,
    q[1] + span / 2], cv.width, cv.height, 0);
  ctx.strokeStyle = "#f2f4f7"; ctx.lineWidth = 1;
  for (let gx = Math.floor(q[0] - span); gx <= q[0] + span; gx += 0.5) { ctx.beginPath();
    ctx.moveTo(v.X(gx), 0); ctx.lineTo(v.X(gx), cv.height); ctx.stroke(); }
  for (let gy = Math.floor(q[1] - span); gy <= q[1] + span; gy += 0.5) { ctx.beginPath();
    ctx.moveTo(0, v.Y(gy)); ctx.lineTo(cv.width, v.Y(gy)); ctx.stroke(); }
  ctx.strokeStyle = PATH_COLOUR; ctx.lineWidth = 2; ctx.beginPath();
  tr.forEach(([x, y], k) => k ? ctx.lineTo(v.X(x), v.Y(y)) : ctx.moveTo(v.X(x), v.Y(y)));
  ctx.stroke();
  drawRobot(ctx, v, outline(q, piece.b), down, 1);
  ctx.fillStyle = "#475467"; ctx.font = "12px sans-serif"; ctx.textAlign = "left";
  ctx.textBaseline = "top";
  ctx.fillText(`drive t = ${t.toFixed(2)} s  x = ${q[0].toFixed(2)} m  y = ${q[1].toFixed(2)} m`, 8, 8);
}

function onDrivePiece(m) {
  if (!S.drive.on) return;
  drive.pieces.push(m);
  S.drive.pieces += 1;
  const c = m.commanded, a = m.achieved;
  $("cmd-x").textContent = fmt(c[0], 3); $("cmd-y").textContent = fmt(c[1], 3);
  $("cmd-t").textContent = fmt(c[2], 3);
  $("ach-x").textContent = fmt(a[0], 3); $("ach-y").textContent = fmt(a[1], 3);
  $("ach-t").textContent = fmt(a[2], 3);
  const g = m.gait;
  $("drive-status").className = "status";
  $("drive-status").textContent = g.name === "coast" ? "coasting on the right blade"
    : `gait: γ1c = ${fmt(g.gamma1_amplitude, 3)}, γ2c = ${fmt(g.gamma2_amplitude, 3)} rad, T = ${fmt(g.period, 3)} s`;
}

function setDriving(on) {
  S.drive.on = on;
  $("drive-toggle").textContent = on ? "Stop driving" : "Start driving";
  $("drive-toggle").classList.toggle("on", on);
  $("anim-caption").firstChild.textContent = on ? "drive (blades down solid, lifted hollow) · "
    : "animation (blades down solid, lifted hollow) · ";
  drive.last = null;
  if (on) $("anim").focus();
}

function resetDrive() {
  drive.epoch += 1; drive.pieces = []; drive.tPlay = 0; drive.trail = []; S.drive.pieces = 0;
  S.drive.pose = [0, 0, 0];
  send("drive", { type: "drive_reset" });
}

// ---------------------------------------------------------------------------------------
// Loading, saving, the gait list.
async function api(path, body) {
  const r = await fetch(path, body === undefined ? {} : { method: "POST",
    headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
  const data = await r.json();
  if (!r.ok) throw Object.assign(new Error(data.error.message), { field: data.error.field });
  return data;
}

async function refreshList(select) {
  const data = await api("/api/gaits");
  $("folder").textContent = `folder: ${data.dir}`;
  const src = $("source");
  src.replaceChildren();
  const gb = el("optgroup", { label: "built in" });
  for (const g of data.builtin) gb.append(el("option", { value: `builtin:${g.name}`, text: g.name,
    title: g.description }));
  const gf = el("optgroup", { label: "files in the folder" });
  for (const f of data.files) gf.append(el("option", { value: `file:${f}`, text: f }));
  src.append(gb, gf);
  if (select) src.value = select;
  S.files = data.files;
  return data;
}

async function loadSource(value) {
  const [kind, name] = [value.slice(0, value.indexOf(":")), value.slice(value.indexOf(":") + 1)];
  try {
    const data = await api(`/api/gait?${kind}=${encodeURIComponent(name)}`);
    S.gait = data.gait; S.source = value;
    if (kind === "file") $("save-path").value = name;
    buildForm(); clearErrors(); changed();
  } catch (e) { showError(e.field || "gait", e.message); }
}

async function saveGait() {
  const st = $("save-status");
  try {
    const data = await api("/api/save", { path: $("save-path").value.trim(), gait: S.gait });
    st.className = "status ok"; st.textContent = `saved ${data.saved}`;
    await refreshList(`file:${data.saved}`);
    S.lastSaved = data.saved;
  } catch (e) { st.className = "status bad"; st.textContent = e.message; }
}

// ---------------------------------------------------------------------------------------
// Analyse: a sweep's plot (GET /api/sweeps, GET /api/sweep-plot -> a PNG drawn by the
// sweep package). One request in flight; a change made meanwhile asks again after it.
const SW = (S.sweeps = { list: [], plots: 0, busy: false, again: false, url: null, error: null });

function showSweepError(field, message) {
  for (const e of document.querySelectorAll("[data-sweep-error-for]")) e.textContent = "";
  SW.error = message === null ? null : { field, message };
  if (message === null) return;
  const f = ["dir", "x", "y", "color"].includes(field) ? field : "";
  document.querySelector(`[data-sweep-error-for="${f}"]`).textContent = message;
}

const withUnit = (name, unit) => unit ? `${name} [${unit}]` : name;

async function refreshSweeps() {
  const keep = $("sweep-dir").value;
  let data;
  try { data = await api("/api/sweeps"); }
  catch (e) { showSweepError(e.field || "dir", e.message); return; }
  SW.list = data.sweeps;
  const sel = $("sweep-dir");
  sel.replaceChildren(el("option", { value: "", text: data.sweeps.length ? "– choose a sweep –"
    : "(no sweep folders in the studio folder)" }));
  for (const sw of data.sweeps) sel.append(el("option", { value: sw.name, text: sw.error ? `${sw.name} (unreadable)`
    : `${sw.name} (${sw.gait}, ${sw.kind}, ${sw.runs} runs)` }));
  if (data.sweeps.some((sw) => sw.name === keep)) sel.value = keep;
  chooseSweep();
}

function chooseSweep() {
  const sw = SW.list.find((s) => s.name === $("sweep-dir").value);
  for (const id of ["sweep-x", "sweep-y", "sweep-color"]) $(id).replaceChildren();
  showSweepError(null, null);
  if (!sw) { $("sweep-status").textContent = ""; return; }
  if (sw.error) { showSweepError("dir", sw.error); return; }
  const ps = sw.parameters;
  for (const p of ps) $("sweep-x").append(el("option", { value: p.path, text: withUnit(p.path, p.unit) }));
  $("sweep-y").append(el("option", { value: "", text: "– none: a line over x –" }));
  for (const p of ps) $("sweep-y").append(el("option", { value: p.path, text: withUnit(p.path, p.unit) }));
  for (const c of sw.columns) $("sweep-color").append(el("option", { value: c.name, text: withUnit(c.name, c.unit) }));
  $("sweep-x").value = ps[0].path;
  $("sweep-y").value = ps.length > 1 ? ps[1].path : "";
  $("sweep-color").value = sw.default_color;
  plotSweep();
}

function sweepUrl() {
  const sw = SW.list.find((s) => s.name === $("sweep-dir").value);
  const x = $("sweep-x").value, y = $("sweep-y").value;
  const q = new URLSearchParams({ dir: sw.name, x, color: $("sweep-color").value });
  if (y) q.set("y", y); else q.set("line", "1");
  // a grid's other parameters are held at their first value (the title says so)
  if (sw.kind === "grid") for (const p of sw.parameters)
    if (p.path !== x && p.path !== y) q.append("at", `${p.path}=${p.values[0]}`);
  return `/api/sweep-plot?${q}`;
}

async function plotSweep() {
  if (!$("sweep-dir").value) return;
  if (SW.busy) { SW.again = true; return; }
  SW.busy = true; SW.again = false;
  const st = $("sweep-status");
  st.className = "status"; st.textContent = "drawing…";
  try {
    const r = await fetch(sweepUrl());
    if (!r.ok) { const data = await r.json(); throw Object.assign(new Error(data.error.message),
      { field: data.error.field }); }
    const blob = await r.blob();
    const url = URL.createObjectURL(blob), img = $("sweep-img");
    await new Promise((ok, bad) => { img.onload = ok; img.onerror = () => bad(new Error(
      "the plot could not be shown")); img.src = url; });
    if (SW.url) URL.revokeObjectURL(SW.url);
    SW.url = url; SW.plots += 1;
    showSweepError(null, null);
    st.textContent = "";
  } catch (e) { showSweepError(e.field || "", e.message); st.textContent = ""; }
  finally { SW.busy = false; if (SW.again) plotSweep(); }
}

// ---------------------------------------------------------------------------------------
// Analyse: the connection fields (GET /api/connection-plot -> the geometry package's
// figure as a PNG). Drawn on the button; one request in flight.
const SHAPE = ["gamma1", "d1", "gamma2", "d2"];
const SHAPE_UNIT = { gamma1: "rad", d1: "m", gamma2: "rad", d2: "m" };
const CN = (S.connection = { plots: 0, busy: false, url: null, error: null,
  at: { gamma1: 0.3, d1: 0.345, gamma2: -0.2, d2: 0.345 } });

function showConnError(field, message) {
  for (const e of document.querySelectorAll("[data-conn-error-for]")) e.textContent = "";
  CN.error = message === null ? null : { field, message };
  if (message === null) return;
  const f = ["vary", "at", "grid", "range"].includes(field) ? field : "";
  document.querySelector(`[data-conn-error-for="${f}"]`).textContent = message;
}

function connFixed() {
  const u = $("conn-u").value, v = $("conn-v").value;
  return SHAPE.filter((n) => n !== u && n !== v);
}

function buildConnAt() {
  const box = $("conn-at");
  box.replaceChildren(el("label", { text: "at" }));
  for (const n of connFixed()) {
    const input = el("input", { type: "number", step: "any", value: String(CN.at[n]) });
    input.id = `conn-at-${n}`; input.dataset.field = "at";
    input.addEventListener("change", () => { CN.at[n] = input.value; });
    box.append(el("span", { text: ` ${n} [${SHAPE_UNIT[n]}] ` }), input);
  }
}

function connUrl() {
  const q = new URLSearchParams({ vary: `${$("conn-u").value},${$("conn-v").value}`,
    at: connFixed().map((n) => `${n}=${$(`conn-at-${n}`).value.trim()}`).join(","),
    grid: $("conn-grid").value.trim() });
  const range = $("conn-range").value.trim();
  if (range) q.set("range", range);
  return `/api/connection-plot?${q}`;
}

async function plotConnection() {
  if (CN.busy) return;
  CN.busy = true;
  const st = $("conn-status");
  st.className = "status"; st.textContent = "computing and drawing…";
  try {
    const r = await fetch(connUrl());
    if (!r.ok) { const data = await r.json(); throw Object.assign(new Error(data.error.message),
      { field: data.error.field }); }
    const url = URL.createObjectURL(await r.blob()), img = $("conn-img");
    await new Promise((ok, bad) => { img.onload = ok; img.onerror = () => bad(new Error(
      "the figure could not be shown")); img.src = url; });
    if (CN.url) URL.revokeObjectURL(CN.url);
    CN.url = url; CN.plots += 1;
    showConnError(null, null);
    st.textContent = "";
  } catch (e) { showConnError(e.field || "", e.message); st.textContent = ""; }
  finally { CN.busy = false; }
}

function setupConnection() {
  for (const id of ["conn-u", "conn-v"]) {
    for (const n of SHAPE) $(id).append(el("option", { value: n, text: withUnit(n, SHAPE_UNIT[n]) }));
    $(id).addEventListener("change", buildConnAt);
  }
  $("conn-u").value = "gamma1"; $("conn-v").value = "gamma2";
  buildConnAt();
  $("conn-draw").addEventListener("click", plotConnection);
}

async function start() {
  S.cycles = 5;
  setupConnection();
  $("source").addEventListener("change", () => loadSource($("source").value));
  $("reload-list").addEventListener("click", () => refreshList($("source").value));
  $("save").addEventListener("click", saveGait);
  $("drive-toggle").addEventListener("click", () => setDriving(!S.drive.on));
  $("drive-reset").addEventListener("click", resetDrive);
  $("sweep-dir").addEventListener("change", chooseSweep);
  $("sweep-reload").addEventListener("click", refreshSweeps);
  for (const id of ["sweep-x", "sweep-y", "sweep-color"]) $(id).addEventListener("change", plotSweep);
  refreshSweeps();
  const params = new URLSearchParams(location.search);
  await refreshList();
  const first = params.get("gait") || "builtin:symmetric";
  $("source").value = first;
  connect();
  await loadSource(first);
  requestAnimationFrame(frame);
}
start();
