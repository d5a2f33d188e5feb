// vkbrdf explore: the page. Every number drawn comes from the server (`POST /api/view`); the page
// only maps values to pixels. One request per view is in flight at a time: a slider moved while
// one runs marks the view stale, and the newest position is sent when the answer arrives.
"use strict";

const COLORS = ["#0969da", "#cf222e", "#1a7f37", "#8250df"];
const VIEWS = ["polar", "sphere", "rusinkiewicz", "slice", "albedo", "metrics"];
const FAMILIES = ["diffuse", "specular", "d", "g", "f", "ms", "weight"];
const TERM_DEFAULTS = { diffuse: "lambert", specular: "microfacet", d: "ggx", g: "smith-correlated", f: "schlick", ms: "none", weight: "sum" };

const state = {
  index: null,
  models: [],
  client: Math.random().toString(36).slice(2),
  seq: 0,
  inflight: {},
  stale: {},
  responses: {},
  draws: {},
  timing: {},
  errors: [],
  nextId: 1,
};
// For tests and the curious: the last answer of each view and how often each was drawn.
window.vkbrdf = state;

const $ = (id) => document.getElementById(id);

async function api(path, body) {
  const init = body === undefined ? {} : { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) };
  const r = await fetch(path, init);
  const ct = r.headers.get("Content-Type") || "";
  if (!r.ok) {
    const j = ct.includes("json") ? await r.json() : { error: await r.text() };
    const e = new Error(j.error || r.statusText);
    e.status = r.status;
    throw e;
  }
  return ct.includes("json") ? r.json() : r.blob();
}

// A binary answer (`"binary": true`): u32 header length, the JSON header, then each series'
// values and errors as f32, read in place.
async function viewAnswer(body) {
  const r = await fetch("/api/view", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
  if (!r.ok) {
    const j = await r.json().catch(() => ({ error: r.statusText }));
    const e = new Error(j.error || r.statusText);
    e.status = r.status;
    throw e;
  }
  const buf = await r.arrayBuffer();
  const n = new DataView(buf).getUint32(0, true);
  const resp = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, n)));
  let off = 4 + n;
  for (const s of resp.series) {
    s.data = new Float32Array(buf, off, s.floats[0]);
    off += 4 * s.floats[0];
    s.errData = new Float32Array(buf, off, s.floats[1]);
    off += 4 * s.floats[1];
  }
  return resp;
}

const lum = (v, i) => 0.2126 * v[3 * i] + 0.7152 * v[3 * i + 1] + 0.0722 * v[3 * i + 2];

function setStatus(text, error) {
  const s = $("status");
  s.textContent = text;
  s.classList.toggle("error", !!error);
}

// ---- controls ----

function globals() {
  return {
    theta_i: parseFloat($("theta_i").value),
    phi_i: parseFloat($("phi_i").value),
    roughness: parseFloat($("roughness").value),
  };
}

function bindOutput(input) {
  const out = input.parentElement.querySelector("output");
  const show = () => { if (out) out.textContent = input.value; };
  show();
  input.addEventListener("input", show);
}

function option(sel, value, text, disabled) {
  const o = document.createElement("option");
  o.value = value;
  o.textContent = text;
  if (disabled) o.disabled = true;
  sel.appendChild(o);
  return o;
}

function termsSpec(m) {
  const t = m.terms;
  let parts = [`diffuse=${t.diffuse}`, `specular=${t.specular}`];
  if (t.specular === "microfacet") parts.push(`d=${t.d}`, `g=${t.g}`, `f=${t.f}`, `ms=${t.ms}`);
  parts.push(`weight=${t.weight}`);
  return parts.join(",");
}

function setList(m) {
  return Object.entries(m.set).map(([k, v]) => `${k}=${v.join(",")}`);
}

// `sets` as `--set` gives them: "NAME=V[,V,V]".
function addModel(spec, sets = []) {
  const set = {};
  sets.forEach((kv) => {
    const [k, v] = kv.split("=");
    // Numbers as numbers for the sliders; a name (sampler=ggx-vndf) as the server reads it.
    if (k && v !== undefined) set[k.trim()] = v.split(",").map((x) => (Number.isFinite(Number(x)) ? Number(x) : x));
  });
  const m = { id: state.nextId++, choice: spec, spec, set, info: null, error: null, terms: { ...TERM_DEFAULTS } };
  if (spec === "terms") m.spec = termsSpec(m);
  state.models.push(m);
  renderModels();
  loadModel(m);
}

function renderModels() {
  const box = $("models");
  box.textContent = "";
  state.models.forEach((m, k) => box.appendChild(modelCard(m, k)));
  $("add_model").disabled = state.models.length >= (state.index ? state.index.max_models : 4);
}

function modelCard(m, k) {
  const card = document.createElement("div");
  card.className = "model";
  const head = document.createElement("div");
  head.className = "head";
  const sw = document.createElement("span");
  sw.className = "swatch";
  sw.style.background = COLORS[k % COLORS.length];
  head.appendChild(sw);
  const sel = document.createElement("select");
  sel.setAttribute("aria-label", `model ${k + 1}`);
  const cat = state.index.catalogue;
  const g1 = document.createElement("optgroup");
  g1.label = "presets";
  cat.presets.forEach((p) => option(g1, p.name, p.name));
  sel.appendChild(g1);
  option(sel, "terms", "terms…");
  if (state.index.files.length) {
    const g2 = document.createElement("optgroup");
    g2.label = "files";
    state.index.files.forEach((f) => option(g2, f.spec, f.error ? `${f.spec} (failed)` : f.spec));
    sel.appendChild(g2);
  }
  // A spec given on the command line that is neither a preset nor a file: its own entry.
  if (![...sel.options].some((o) => o.value === m.choice)) option(sel, m.choice, m.choice);
  sel.value = m.choice;
  sel.addEventListener("change", () => {
    m.choice = sel.value;
    m.spec = m.choice === "terms" ? termsSpec(m) : m.choice;
    m.set = {};
    renderModels();
    loadModel(m);
  });
  head.appendChild(sel);
  if (state.models.length > 1) {
    const rm = document.createElement("button");
    rm.type = "button";
    rm.textContent = "remove";
    rm.addEventListener("click", () => {
      state.models = state.models.filter((x) => x !== m);
      renderModels();
      schedule();
    });
    head.appendChild(rm);
  }
  card.appendChild(head);
  if (m.choice === "terms") {
    FAMILIES.forEach((fam) => {
      const l = document.createElement("label");
      l.textContent = fam;
      const s = document.createElement("select");
      cat[fam].forEach((t) => option(s, t.name, t.name));
      s.value = m.terms[fam];
      s.addEventListener("change", () => {
        m.terms[fam] = s.value;
        m.spec = termsSpec(m);
        m.set = {};
        renderModels();
        loadModel(m);
      });
      l.appendChild(s);
      card.appendChild(l);
    });
  }
  const spec = document.createElement("div");
  spec.className = "muted";
  spec.textContent = m.spec;
  card.appendChild(spec);
  if (m.error) {
    const e = document.createElement("div");
    e.className = "error";
    e.textContent = m.error;
    card.appendChild(e);
  }
  if (m.info) m.info.params.forEach((p) => card.appendChild(paramControl(m, p)));
  return card;
}

function paramControl(m, p) {
  const wrap = document.createElement("div");
  const changed = (vals) => { m.set[p.name] = vals; schedule(); };
  const value = m.set[p.name] || p.value;
  const unset = !value || value.length === 0;
  if (p.kind === "bool") {
    const l = document.createElement("label");
    const c = document.createElement("input");
    c.type = "checkbox";
    c.checked = !unset && value[0] > 0.5;
    c.addEventListener("change", () => changed([c.checked ? 1 : 0]));
    l.append(c, ` ${p.name}`);
    wrap.appendChild(l);
    return wrap;
  }
  if (p.kind === "choice") {
    const l = document.createElement("label");
    l.append(`${p.name} `);
    const s = document.createElement("select");
    for (let v = p.min; v <= p.max; v++) option(s, String(v), String(v));
    s.value = String(unset ? p.min : value[0]);
    s.addEventListener("change", () => changed([parseInt(s.value, 10)]));
    l.appendChild(s);
    wrap.appendChild(l);
    return wrap;
  }
  // A range over decades moves in log scale.
  const logScale = p.min > 0 && p.max / p.min > 100;
  const channels = p.channels;
  const current = [];
  for (let c = 0; c < channels; c++) current.push(unset ? (logScale ? Math.sqrt(p.min * p.max) : (p.min + p.max) / 2) : value[Math.min(c, value.length - 1)]);
  const names = channels === 3 ? ["R", "G", "B"] : [""];
  for (let c = 0; c < channels; c++) {
    const l = document.createElement("label");
    l.title = p.help || "";
    l.append(`${p.name}${names[c] ? "." + names[c] : ""}${unset ? " (unset)" : ""} `);
    const r = document.createElement("input");
    r.type = "range";
    r.min = "0";
    r.max = "1000";
    r.step = "1";
    r.dataset.param = p.name;
    const hi = Number.isFinite(p.max) ? p.max : Math.max(10, 10 * p.min);
    const to01 = (x) => logScale ? Math.log(x / p.min) / Math.log(hi / p.min) : (x - p.min) / (hi - p.min);
    const from01 = (t) => logScale ? p.min * Math.pow(hi / p.min, t) : p.min + t * (hi - p.min);
    r.value = String(Math.round(1000 * Math.min(1, Math.max(0, to01(current[c])))));
    const out = document.createElement("output");
    out.textContent = current[c].toPrecision(3);
    r.addEventListener("input", () => {
      current[c] = from01(parseInt(r.value, 10) / 1000);
      out.textContent = current[c].toPrecision(3);
      changed(current.slice());
    });
    l.append(r, out);
    wrap.appendChild(l);
  }
  return wrap;
}

async function loadModel(m) {
  m.info = null;
  m.error = null;
  // The server builds the model's variant here (compiled, or read from its cache).
  setStatus(`compiling ${m.spec}…`);
  const t0 = performance.now();
  try {
    m.info = await api("/api/model", { spec: m.spec, set: setList(m) });
    setStatus(`${m.spec}: ready in ${(performance.now() - t0).toFixed(0)} ms`);
  } catch (e) {
    m.error = e.message;
    setStatus(`${m.spec}: ${e.message}`, true);
  }
  renderModels();
  schedule();
}

// ---- requests ----

function request(view) {
  const models = state.models.filter((m) => m.info).map((m) => ({ spec: m.spec, set: setList(m) }));
  return { view, models, ...globals(), client: state.client, seq: ++state.seq };
}

function ready(view) {
  const n = state.models.filter((m) => m.info).length;
  return view === "metrics" ? n >= 2 : n >= 1;
}

function schedule() {
  VIEWS.forEach((v) => {
    if (!ready(v)) {
      if (v === "metrics") clearMetrics();
      return;
    }
    if (state.inflight[v]) state.stale[v] = true;
    else send(v);
  });
}

async function send(view) {
  state.inflight[view] = true;
  state.stale[view] = false;
  const started = performance.now();
  const slow = setTimeout(() => setStatus(`evaluating the ${view} view… (a new variant compiles on first use)`), 300);
  try {
    const resp = await viewAnswer({ ...request(view), binary: true });
    const answered = performance.now();
    state.responses[view] = resp;
    draw(resp);
    state.draws[view] = (state.draws[view] || 0) + 1;
    state.timing[view] = { server_ms: resp.eval_ms, answer_ms: answered - started, draw_ms: performance.now() - answered };
    const ms = (performance.now() - started).toFixed(0);
    setStatus(resp.compiled.length ? `compiled ${resp.compiled.join(", ")} (${ms} ms)` : `${view}: ${resp.eval_ms.toFixed(1)} ms on the device, ${ms} ms in all`);
  } catch (e) {
    state.errors.push(`${view}: ${e.message}`);
    setStatus(`${view}: ${e.message}`, true);
  } finally {
    clearTimeout(slow);
    state.inflight[view] = false;
    if (state.stale[view] && ready(view)) send(view);
  }
}

// ---- drawing ----

function draw(resp) {
  ({ polar: drawPolar, sphere: drawImages, rusinkiewicz: drawImages, slice: drawImages, albedo: drawAlbedo, metrics: drawMetrics })[resp.view](resp);
  drawTools(resp);
}

function drawTools(resp) {
  const box = document.querySelector(`.tools[data-view="${resp.view}"]`);
  box.textContent = "";
  resp.series.forEach((s) => {
    const c = document.createElement("code");
    c.textContent = s.command;
    box.appendChild(c);
  });
  const image = ["sphere", "rusinkiewicz", "slice"].includes(resp.view);
  const formats = image ? ["npy", "exr", "png"] : ["npy"];
  formats.forEach((f) => {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = `save .${f}`;
    b.addEventListener("click", () => save(resp.view, f));
    box.appendChild(b);
  });
  if (resp.view === "polar" || resp.view === "albedo") {
    const b = document.createElement("button");
    b.type = "button";
    b.textContent = "save plot .png";
    b.addEventListener("click", () => $(resp.view).toBlob((blob) => download(blob, `${resp.view}-plot.png`)));
    box.appendChild(b);
  }
}

function download(blob, name) {
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = name;
  document.body.appendChild(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}

async function save(view, format) {
  try {
    const blob = await api(`/api/save?format=${format}`, request(view));
    download(blob, `${view}.${format}`);
  } catch (e) {
    setStatus(`save: ${e.message}`, true);
  }
}

function axes(ctx, w, h) {
  ctx.clearRect(0, 0, w, h);
  ctx.fillStyle = "#fff";
  ctx.fillRect(0, 0, w, h);
  ctx.strokeStyle = "#d0d7de";
  ctx.fillStyle = "#6a737d";
  ctx.font = "11px system-ui, sans-serif";
}

function drawPolar(resp) {
  const cv = $("polar");
  const ctx = cv.getContext("2d");
  const w = cv.width, h = cv.height;
  axes(ctx, w, h);
  const log = $("polar_log").checked;
  const series = resp.series.map((s) => s.data);
  let max = 0;
  series.forEach((v) => { for (let i = 0; i < resp.width; i++) { const y = lum(v, i); if (Number.isFinite(y)) max = Math.max(max, y); } });
  const decades = 4;
  const lo = Math.log10(Math.max(max, 1e-30)) - decades;
  const radius = (y) => !(y > 0) || !Number.isFinite(y) ? 0 : log ? Math.max(0, (Math.log10(y) - lo) / decades) : y / (max || 1);
  const cx = w / 2, cy = h - 20, R = Math.min(w / 2 - 20, h - 40);
  for (let k = 1; k <= 4; k++) { ctx.beginPath(); ctx.arc(cx, cy, (R * k) / 4, Math.PI, 2 * Math.PI); ctx.stroke(); }
  ctx.beginPath(); ctx.moveTo(cx - R, cy); ctx.lineTo(cx + R, cy); ctx.moveTo(cx, cy); ctx.lineTo(cx, cy - R); ctx.stroke();
  const ti = (globals().theta_i * Math.PI) / 180;
  ctx.strokeStyle = "#e3b341";
  ctx.lineWidth = 2;
  ctx.beginPath(); ctx.moveTo(cx, cy); ctx.lineTo(cx - R * Math.sin(ti), cy - R * Math.cos(ti)); ctx.stroke();
  ctx.fillText(log ? `log scale, ${decades} decades below ${max.toPrecision(3)}` : `linear, outer ring ${max.toPrecision(3)} sr⁻¹`, 8, 14);
  series.forEach((v, k) => {
    ctx.strokeStyle = COLORS[k % COLORS.length];
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    for (let i = 0; i < resp.width; i++) {
      const t = (resp.axis[i] * Math.PI) / 180;
      const r = R * radius(lum(v, i));
      const x = cx + r * Math.sin(t), y = cy - r * Math.cos(t);
      if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y);
    }
    ctx.stroke();
  });
}

const VIRIDIS = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
function viridis(t) {
  const x = Math.min(1, Math.max(0, t)) * 4;
  const i = Math.min(3, Math.floor(x));
  const f = x - i;
  return VIRIDIS[i].map((a, c) => Math.round(a + (VIRIDIS[i + 1][c] - a) * f));
}
// sRGB encoding by table: 4096 steps of the clamped linear value.
const SRGB = new Uint8Array(4097).map((_, i) => {
  const x = i / 4096;
  return Math.round(255 * (x <= 0.0031308 ? 12.92 * x : 1.055 * Math.pow(x, 1 / 2.4) - 0.055));
});
const srgb = (v) => SRGB[Math.round(4096 * Math.min(1, Math.max(0, Number.isFinite(v) ? v : 0)))];

function imageCanvas(w, h, label, pixel) {
  const fig = document.createElement("figure");
  const cv = document.createElement("canvas");
  cv.width = w;
  cv.height = h;
  const scale = Math.max(1, Math.floor(256 / Math.max(w, h)));
  cv.style.width = `${w * scale}px`;
  cv.style.height = `${h * scale}px`;
  const ctx = cv.getContext("2d");
  const img = ctx.createImageData(w, h);
  for (let i = 0; i < w * h; i++) {
    const [r, g, b] = pixel(i);
    img.data[4 * i] = r; img.data[4 * i + 1] = g; img.data[4 * i + 2] = b; img.data[4 * i + 3] = 255;
  }
  ctx.putImageData(img, 0, 0);
  const cap = document.createElement("figcaption");
  cap.textContent = label;
  fig.append(cv, cap);
  return fig;
}

function drawImages(resp) {
  const row = $(resp.view);
  row.textContent = "";
  const n = resp.width * resp.height;
  const series = resp.series.map((s) => s.data);
  const radiance = resp.view === "sphere";
  const logPixel = (l, max) => {
    const lo = Math.log10(Math.max(max, 1e-30)) - 4;
    return l > 0 && Number.isFinite(l) ? viridis((Math.log10(l) - lo) / 4) : viridis(0);
  };
  const maxOf = (f) => { let m = 0; for (let i = 0; i < n; i++) { const x = f(i); if (Number.isFinite(x)) m = Math.max(m, x); } return m; };
  series.forEach((v, k) => {
    const max = maxOf((i) => lum(v, i));
    const px = radiance ? (i) => [srgb(v[3 * i]), srgb(v[3 * i + 1]), srgb(v[3 * i + 2])] : (i) => logPixel(lum(v, i), max);
    row.appendChild(imageCanvas(resp.width, resp.height, resp.series[k].label, px));
  });
  if (series.length >= 2) {
    const [a, b] = series;
    const d = (i) => Math.abs(lum(a, i) - lum(b, i));
    const max = maxOf((i) => Math.max(lum(a, i), lum(b, i)));
    row.appendChild(imageCanvas(resp.width, resp.height, "|first − second| (log, first's scale)", (i) => logPixel(d(i), max)));
  }
}

function drawAlbedo(resp) {
  const cv = $("albedo");
  const ctx = cv.getContext("2d");
  const w = cv.width, h = cv.height;
  axes(ctx, w, h);
  const x0 = 40, x1 = w - 10, y0 = h - 25, y1 = 10;
  const series = resp.series.map((s) => [s.data, s.errData]);
  let top = 1;
  series.forEach(([v]) => { for (let i = 0; i < resp.width; i++) top = Math.max(top, lum(v, i)); });
  const X = (t) => x0 + ((x1 - x0) * t) / 90, Y = (e) => y0 - ((y0 - y1) * e) / top;
  ctx.beginPath(); ctx.moveTo(x0, y1); ctx.lineTo(x0, y0); ctx.lineTo(x1, y0); ctx.stroke();
  for (let e = 0; e <= top + 1e-9; e += 0.25) { ctx.fillText(e.toFixed(2), 4, Y(e) + 4); }
  for (let t = 0; t <= 90; t += 15) { ctx.fillText(`${t}°`, X(t) - 8, h - 8); }
  ctx.strokeStyle = "#d0d7de";
  ctx.beginPath(); ctx.moveTo(x0, Y(1)); ctx.lineTo(x1, Y(1)); ctx.stroke();
  series.forEach(([v, err], k) => {
    const color = COLORS[k % COLORS.length];
    ctx.strokeStyle = color;
    ctx.globalAlpha = 0.2;
    ctx.fillStyle = color;
    ctx.beginPath();
    for (let i = 0; i < resp.width; i++) ctx.lineTo(X(resp.axis[i]), Y(lum(v, i) + 2 * lum(err, i)));
    for (let i = resp.width - 1; i >= 0; i--) ctx.lineTo(X(resp.axis[i]), Y(lum(v, i) - 2 * lum(err, i)));
    ctx.fill();
    ctx.globalAlpha = 1;
    ctx.lineWidth = 1.5;
    ctx.beginPath();
    for (let i = 0; i < resp.width; i++) { const x = X(resp.axis[i]), y = Y(lum(v, i)); if (i === 0) ctx.moveTo(x, y); else ctx.lineTo(x, y); }
    ctx.stroke();
  });
}

function clearMetrics() {
  const t = $("metrics");
  t.innerHTML = '<tbody><tr><td class="muted">add a second model to compare</td></tr></tbody>';
  document.querySelector('.tools[data-view="metrics"]').textContent = "";
}

function drawMetrics(resp) {
  const t = $("metrics");
  t.textContent = "";
  const head = t.createTHead().insertRow();
  ["model (against the first)", ...resp.metrics].forEach((m) => { const th = document.createElement("th"); th.textContent = m; head.appendChild(th); });
  const body = t.createTBody();
  resp.series.forEach((s) => {
    const r = body.insertRow();
    r.insertCell().textContent = s.label;
    s.data.forEach((x) => { r.insertCell().textContent = x.toExponential(3); });
  });
}

// ---- start ----

async function start() {
  ["theta_i", "phi_i", "roughness"].forEach((id) => {
    const el = $(id);
    bindOutput(el);
    el.addEventListener("input", schedule);
  });
  $("polar_log").addEventListener("change", () => { if (state.responses.polar) drawPolar(state.responses.polar); });
  $("add_model").addEventListener("click", () => addModel(state.models.length ? "terms" : "ue4"));
  try {
    state.index = await api("/api/index");
  } catch (e) {
    setStatus(`cannot reach the server: ${e.message}`, true);
    return;
  }
  $("device").textContent = state.index.device;
  // `?model=A&set=K=V&model=B`: each set goes with the model before it.
  const given = [];
  for (const [k, v] of new URLSearchParams(location.search)) {
    if (k === "model") given.push({ spec: v, sets: [] });
    else if (k === "set" && given.length) given[given.length - 1].sets.push(v);
  }
  (given.length ? given : [{ spec: "ue4", sets: [] }]).forEach((g) => addModel(g.spec, g.sets));
}

start();
