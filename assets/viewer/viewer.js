// The twinpath viewer: a client of the public API only. It picks or creates
// a session, uploads a site, draws it, plans between two taps, fuses prompts,
// shows beliefs and the history, and follows the session's event stream so
// that every change made anywhere is drawn within a moment.
//
// Links it understands: /?session=<id>[&start=x,y&goal=x,y].

import { Problem, all, follow, key, request } from "/viewer/api.js";
import { SiteMap, colour, mm } from "/viewer/map.js";

const $ = (id) => document.getElementById(id);
const enc = encodeURIComponent;

const state = {
  session: null,        // id
  view: null,           // GET /v1/sessions/{id}
  obstacles: [],        // GET .../obstacles
  names: new Map(),     // obstacle id → name
  start: null,
  goal: null,
  plan: null,
  stream: null,         // AbortController of the event stream
  lastUpload: null,     // {file, storey} for an IFC storey change
};

const map = new SiteMap($("stage"), tap);

// ---- messages ---------------------------------------------------------------

function say(text, kind = "error") {
  const m = $("message");
  m.textContent = text;
  m.className = "message " + (kind === "info" ? "info" : "");
  m.hidden = !text;
}

function fail(e) {
  if (e instanceof Problem && e.status === 401) {
    $("key").closest(".key").classList.add("wanted");
    say("This server needs an API key: type it in the key field.");
    return;
  }
  say(e instanceof Problem ? `${e.message} (${e.code})` : String(e));
}

const path = (tail = "") => `/v1/sessions/${enc(state.session)}${tail}`;
const api = (method, tail, opts) => request(method, path(tail), opts);

// ---- sessions -----------------------------------------------------------------

async function listSessions() {
  const { items } = await all("/v1/sessions", "sessions", { limit: 100, maxPages: 10 });
  const select = $("session");
  const keep = state.session;
  select.replaceChildren(new Option("(none)", ""));
  for (const s of items) {
    const site = s.site ? `${s.site.name}, ${s.site.obstacles} obstacles` : "no site";
    const label = `${s.name || s.id.slice(0, 8)} · ${site} · ${s.created_at.slice(0, 16).replace("T", " ")}`;
    select.add(new Option(label, s.id));
  }
  if (keep && !items.some((s) => s.id === keep)) select.add(new Option(keep, keep));
  select.value = keep || "";
}

async function open(id, ends) {
  if (state.stream) state.stream.abort();
  Object.assign(state, { session: id || null, view: null, obstacles: [], plan: null, start: null, goal: null });
  $("session").value = id || "";
  $("share").disabled = !id;
  $("share-link").hidden = true;
  $("hint").textContent = "Tap a start, then a goal.";
  renderPlan();
  $("prompt-result").replaceChildren();
  if (!id) { map.setSite(null); $("beliefs").replaceChildren(); $("history").replaceChildren(); writeUrl(); return; }
  if (ends) [state.start, state.goal] = ends;
  writeUrl();
  // The stream first: whatever changes after it opens is heard, and the
  // state read below includes whatever happened before.
  await subscribe(id);
  await refresh({ site: true, beliefs: true, history: true });
}

function subscribe(id) {
  const control = new AbortController();
  state.stream = control;
  return new Promise((resolve) => {
    let settled = false;
    const settle = () => { if (!settled) { settled = true; resolve(); } };
    follow(id, onEvent, (s, problem) => {
      const live = $("live");
      live.className = "live " + s;
      live.textContent = { on: "live", retry: "reconnecting", off: "offline" }[s];
      if (problem) fail(problem);
      settle();
    }, control.signal);
  });
}

// ---- the event stream --------------------------------------------------------

function onEvent(type, data) {
  if (type === "observation" || type === "retraction") refresh({ beliefs: true, history: true, replan: true });
  else if (type === "site") {
    refresh({ site: true, beliefs: true, history: true, replan: true });
    listSessions().catch(fail);
  }
  else if (type === "reset") refresh({ site: true, beliefs: true, history: true, replan: true });
  else if (type === "deleted") {
    say(`This session was ${data && data.reason === "expired" ? "dropped after being idle" : "deleted"}.`, "info");
    open(null);
    listSessions().catch(fail);
  }
}

// Refreshes run one at a time; what is asked meanwhile is merged into the next.
let running = null;
let queued = null;

function refresh(what) {
  queued = Object.assign(queued || {}, what);
  if (!running) running = drain();
  return running;
}

async function drain() {
  while (queued) {
    const what = queued;
    queued = null;
    try {
      await load(what);
    } catch (e) {
      fail(e);
    }
  }
  running = null;
}

async function load(what) {
  const id = state.session;
  if (!id) return;
  if (what.site) await loadSite();
  if (state.session !== id || !state.view || !state.view.site) return;
  const jobs = [];
  if (what.beliefs) jobs.push(loadBeliefs());
  if (what.history) jobs.push(loadHistory());
  await Promise.all(jobs);
  if (what.site || what.replan) await replan();
}

async function loadSite() {
  state.view = await api("GET");
  const site = state.view.site;
  $("site-summary").textContent = site
    ? `${site.name}: ${site.obstacles} obstacles, ${mm(site.bounds.max[0] - site.bounds.min[0])} × ${mm(site.bounds.max[1] - site.bounds.min[1])} m, ` +
      `${site.grid.width} × ${site.grid.height} cells of ${site.resolution} m, robot radius ${site.robot_radius} m.`
    : "No site yet: upload one.";
  if (!site) { map.setSite(null); return; }
  const geojson = await api("GET", "/site.geojson");
  state.names = new Map(geojson.features.map((f) => [f.properties.id, f.properties.name || f.properties.id]));
  map.setSite(site, geojson);
  map.setEnds(state.start, state.goal);
  await raster("cells", "occupancy");
}

async function loadBeliefs() {
  state.obstacles = (await api("GET", "/obstacles")).obstacles;
  map.setBeliefs(state.obstacles);
  renderBeliefs();
  if (map.visible.heat) await raster("heat", "repulsive");
  else map.setLayer("heat", null);
}

/** A cost-map layer from the server, one pixel per cell, onto the canvas. */
async function raster(name, layer) {
  await map.setLayer(name, await api("GET", `/costmap.png?layer=${layer}`, { as: "blob" }));
}

// ---- site upload ---------------------------------------------------------------

/** The `format` query a file's name implies; `.json` is left to the server. */
function formatOf(name) {
  const ext = name.toLowerCase().split(".").pop();
  return { geojson: "geojson", ifc: "ifc", zip: "nav2" }[ext] || null;
}

async function upload(file, storey) {
  if (!state.session) await createSession(file.name.replace(/\.[^.]*$/, ""));
  const query = new URLSearchParams();
  const format = formatOf(file.name);
  if (format) query.set("format", format);
  if (storey) query.set("storey", storey);
  say(`Uploading ${file.name}…`, "info");
  const answer = await api("PUT", `/site${query.size ? "?" + query : ""}`, { body: file });
  say("");
  state.lastUpload = { file };
  const storeys = answer.ifc && answer.ifc.storeys;
  $("storey-field").hidden = !(storeys && storeys.length > 1);
  if (storeys) {
    const select = $("storey");
    select.replaceChildren(...storeys.map((s) => new Option(`${s.name} (${s.elevation} m, ${s.elements} elements)`, s.name)));
    if (answer.ifc.storey) select.value = answer.ifc.storey.name;
  }
  // The `site` event redraws this page too; drawn now for a stream that is down.
  await refresh({ site: true, beliefs: true, history: true, replan: true });
}

async function createSession(name) {
  const created = await request("POST", "/v1/sessions", { json: name ? { name } : {} });
  await open(created.id);
  await listSessions();
}

// ---- planning ---------------------------------------------------------------

function tap(point) {
  if (!state.start || state.goal) {
    state.start = point;
    state.goal = null;
    state.plan = null;
    map.clearRoutes();
    $("hint").textContent = "Now tap the goal.";
  } else {
    state.goal = point;
    $("hint").textContent = "Tap again for a new start.";
  }
  map.setEnds(state.start, state.goal);
  writeUrl();
  if (state.goal) replan().catch(fail);
  else renderPlan();
}

async function replan() {
  if (!state.start || !state.goal || !state.view || !state.view.site) return;
  try {
    state.plan = await api("POST", "/plans", { json: { start: state.start, goal: state.goal, baseline: true } });
  } catch (e) {
    state.plan = { problem: e };
  }
  map.setRoutes(state.plan.path ? state.plan : null, state.plan.baseline || null);
  map.setKeepout(state.plan.keepout);
  renderPlan();
}

const METRICS = [
  ["length", "length", "m", 2],
  ["cost", "cost", "", 2],
  ["min_clearance", "least clearance", "m", 3],
  ["mean_clearance", "mean clearance", "m", 3],
  ["expansions", "cells expanded", "", 0],
  ["millis", "time", "ms", 1],
  ["suboptimality_bound", "cost bound", "×", 1],
];

function renderPlan() {
  const box = $("plan-result");
  const plan = state.plan;
  if (!plan) {
    box.replaceChildren(p(state.start ? "Tap the goal." : "No plan yet: tap a start and a goal on the map.", "muted"));
    return;
  }
  if (plan.problem) {
    box.replaceChildren(p(`${plan.problem.message} (${plan.problem.code})`, "problem"));
    return;
  }
  const base = plan.baseline;
  const table = document.createElement("table");
  table.appendChild(row("th", ["", `plan (${plan.algorithm || "mha"})`, "A* baseline"], [0, 1, 2]));
  const rows = METRICS.map(([k, label, unit, digits]) => [label + (unit ? ` (${unit})` : ""), plan.metrics[k], base && base.metrics[k], digits, k]);
  if (plan.risk !== undefined) rows.splice(2, 0, ["risk (exposure)", plan.risk, base && base.risk, 3, "risk"]);
  for (const [label, a, b, digits, k] of rows) {
    const tr = row("td", [label, fmt(a, digits), fmt(b, digits)], [1, 2]);
    // Lower is better for everything but clearance.
    const better = k.includes("clearance") ? a > b : a < b;
    if (b !== undefined && a !== b && ["cost", "risk", "min_clearance", "mean_clearance"].includes(k) && better) tr.children[1].className += " better";
    table.appendChild(tr);
  }
  const parts = [table];
  if (plan.detour) parts.push(p("The risk budget asked for a detour: this is it.", "muted"));
  if (plan.keepout && plan.keepout.length) parts.push(p(`Keep-out active: ${plan.keepout.map(name).join(", ")}.`, "muted"));
  if (plan.exposure && plan.exposure.length) {
    const top = plan.exposure.slice(0, 3).map((x) => `${name(x.id)} ${x.exposure.toFixed(3)}`).join(", ");
    parts.push(p(`Most exposed: ${top}.`, "muted"));
  }
  box.replaceChildren(...parts);
}

const name = (id) => state.names.get(id) || id;

function fmt(v, digits) {
  if (v === undefined || v === null) return "–";
  return typeof v === "number" ? v.toFixed(digits) : String(v);
}

function p(text, cls) {
  const e = document.createElement("p");
  e.textContent = text;
  if (cls) e.className = cls;
  return e;
}

function row(cell, values, numeric = []) {
  const tr = document.createElement("tr");
  values.forEach((v, i) => {
    const c = document.createElement(cell);
    c.textContent = v;
    if (numeric.includes(i)) c.className = "num";
    tr.appendChild(c);
  });
  return tr;
}

// ---- prompts, beliefs, history -------------------------------------------------

async function sendPrompt(event) {
  event.preventDefault();
  const text = $("prompt-text").value.trim();
  if (!text || !state.session) return;
  const body = { text, source: "viewer" };
  if ($("sensor").value) body.sensor = $("sensor").value;
  if ($("trust").value !== "") body.trust = Number($("trust").value);
  const button = event.submitter || $("prompt").querySelector("button");
  button.disabled = true;
  try {
    const observation = await api("POST", "/prompts", { json: body });
    renderReading(observation);
    say("");
    await refresh({ beliefs: true, history: true, replan: true });
  } catch (e) {
    fail(e);
  } finally {
    button.disabled = false;
  }
}

function renderReading(o) {
  const table = document.createElement("table");
  table.appendChild(row("th", ["obstacle", "score", "why", "mean: before → after"], [1]));
  const updates = [...o.updates].sort((a, b) =>
    b.after.mean - a.after.mean || name(a.obstacle).localeCompare(name(b.obstacle), undefined, { numeric: true }));
  for (const u of updates) {
    const sd = o.score_sd && o.score_sd[u.obstacle];
    table.appendChild(row("td", [
      name(u.obstacle),
      u.score.toFixed(2) + (sd ? ` ± ${sd.toFixed(2)}` : ""),
      (o.reasons && o.reasons[u.obstacle]) || "",
      `${u.before.mean.toFixed(3)} → ${u.after.mean.toFixed(3)}`,
    ], [1]));
  }
  const parts = [p(`Read by ${o.sensor}, trust ${o.trust}: ${o.updates.length} obstacles scored.`, "muted"), table];
  if (o.note) parts.push(p(o.note, "muted"));
  if (o.missing.length) parts.push(p(`Not scored (left as they were): ${o.missing.length}.`, "muted small"));
  if (o.ignored.length) parts.push(p(`Named but not on this site: ${o.ignored.join(", ")}.`, "muted small"));
  $("prompt-result").replaceChildren(...parts);
}

function renderBeliefs() {
  const byName = (a, b) => (a.name || a.id).localeCompare(b.name || b.id, undefined, { numeric: true });
  const rows = [...state.obstacles].sort((a, b) => b.mean - a.mean || byName(a, b));
  $("beliefs").replaceChildren(...rows.map((o) => {
    const r = document.createElement("div");
    r.className = "belief";
    r.dataset.belief = o.id;
    const label = document.createElement("span");
    label.className = "name";
    label.textContent = o.name || o.id;
    label.title = `${o.id} · ${o.family} · α ${o.alpha.toFixed(2)}, β ${o.beta.toFixed(2)}`;
    const track = document.createElement("span");
    track.className = "track";
    const [lo, hi] = o.credible_interval_90;
    const band = document.createElement("span");
    band.className = "band";
    band.style.left = `${lo * 100}%`;
    band.style.width = `${(hi - lo) * 100}%`;
    band.style.background = colour(o.mean);
    const tick = document.createElement("span");
    tick.className = "tick";
    tick.style.left = `${o.mean * 100}%`;
    track.append(band, tick);
    const value = document.createElement("span");
    value.className = "value";
    value.textContent = o.mean.toFixed(2);
    r.append(label, track, value);
    return r;
  }));
}

async function loadHistory() {
  // The history pages oldest first: up to ten pages are read.
  const { items, complete } = await all(path("/observations"), "observations", { limit: 1000, maxPages: 10 });
  const list = $("history");
  const shown = items.slice(-200).reverse();
  list.replaceChildren(...shown.map((o) => {
    const li = document.createElement("li");
    li.dataset.observation = o.id;
    const meta = document.createElement("span");
    meta.className = "meta";
    meta.textContent = `#${o.id} · ${o.kind === "prompt" ? o.sensor : "scores"} · N ${o.trust}` +
      (o.source ? ` · ${o.source}` : "") + ` · ${o.created_at.slice(0, 19).replace("T", " ")}`;
    const text = document.createElement("span");
    text.className = "text";
    text.textContent = o.text || Object.entries(o.scores).map(([k, v]) => `${name(k)} ${v}`).join(", ");
    const button = document.createElement("button");
    button.type = "button";
    button.className = "ghost";
    button.textContent = "Retract";
    button.addEventListener("click", () => retract(o.id, button));
    li.append(meta, text, button);
    return li;
  }));
  const note = (text, cls) => {
    const li = document.createElement("li");
    li.className = "note " + cls;
    li.textContent = text;
    list.appendChild(li);
  };
  if (!items.length) note("Nothing fused yet.", "muted");
  if (!complete) note(`The first ${items.length} readings were read; the newest ${shown.length} of them are shown.`, "muted small");
  else if (items.length > shown.length) note(`The newest ${shown.length} of ${items.length} are shown.`, "muted small");
}

async function retract(id, button) {
  button.disabled = true;
  try {
    await api("DELETE", `/observations/${id}`);
    await refresh({ beliefs: true, history: true, replan: true });
  } catch (e) {
    button.disabled = false;
    fail(e);
  }
}

// ---- links -------------------------------------------------------------------

function link() {
  const q = new URLSearchParams();
  if (state.session) q.set("session", state.session);
  if (state.start && state.goal) {
    q.set("start", state.start.join(","));
    q.set("goal", state.goal.join(","));
  }
  const s = q.toString().replace(/%2C/g, ",");
  return s ? `/?${s}` : "/";
}

function writeUrl() { history.replaceState(null, "", link()); }

function readUrl() {
  const q = new URLSearchParams(location.search);
  const point = (v) => {
    const xy = (v || "").split(",").map(Number);
    return xy.length === 2 && xy.every(Number.isFinite) ? xy : null;
  };
  const start = point(q.get("start"));
  const goal = point(q.get("goal"));
  return { session: q.get("session"), ends: start && goal ? [start, goal] : null };
}

// ---- wiring -------------------------------------------------------------------

function wire() {
  const keyField = $("key");
  keyField.value = key.get();
  const useKey = () => {
    const value = keyField.value.trim();
    const wanted = keyField.closest(".key").classList.contains("wanted");
    if (value === key.get() && !wanted) return;
    key.set(value);
    keyField.closest(".key").classList.remove("wanted");
    say("");
    start().catch(fail);
  };
  keyField.addEventListener("change", useKey);
  $("key-form").addEventListener("submit", (e) => { e.preventDefault(); useKey(); });
  $("session").addEventListener("change", (e) => open(e.target.value).catch(fail));
  $("create").addEventListener("submit", (e) => {
    e.preventDefault();
    createSession($("new-name").value.trim()).then(() => { $("new-name").value = ""; }).catch(fail);
  });
  $("file").addEventListener("change", (e) => {
    const file = e.target.files[0];
    if (file) upload(file).catch(fail).finally(() => { e.target.value = ""; });
  });
  const drop = $("drop");
  for (const t of ["dragenter", "dragover"]) drop.addEventListener(t, (e) => { e.preventDefault(); drop.classList.add("over"); });
  for (const t of ["dragleave", "drop"]) drop.addEventListener(t, () => drop.classList.remove("over"));
  drop.addEventListener("drop", (e) => {
    e.preventDefault();
    const file = e.dataTransfer.files[0];
    if (file) upload(file).catch(fail);
  });
  $("storey").addEventListener("change", (e) => {
    if (state.lastUpload) upload(state.lastUpload.file, e.target.value).catch(fail);
  });
  $("prompt").addEventListener("submit", sendPrompt);
  $("layer-heat").addEventListener("change", (e) => {
    map.show("heat", e.target.checked);
    if (e.target.checked) refresh({ beliefs: true });
  });
  $("layer-cells").addEventListener("change", (e) => map.show("cells", e.target.checked));
  $("share").addEventListener("click", () => {
    const field = $("share-link");
    field.value = location.origin + link();
    field.hidden = false;
    field.select();
    if (navigator.clipboard) navigator.clipboard.writeText(field.value).then(() => say("Link copied.", "info"), () => {});
  });
}

async function start() {
  const { session, ends } = readUrl();
  await listSessions();
  await open(session || state.session, ends || (state.start && state.goal ? [state.start, state.goal] : null));
}

wire();
start().catch(fail);
