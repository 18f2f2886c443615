// akg dashboard: every view reads the public REST API and the event stream only.
"use strict";

const view = document.getElementById("view");
const statusLine = document.getElementById("status");
const NS = "http://www.w3.org/2000/svg";
const COLOURS = { Object: "#1f6feb", PropertyValue: "#2da44e", PropertyCategory: "#57ab5a",
  Affordance: "#bf3989", Model: "#8250df", Experiment: "#d4a72c", Action: "#e16f24",
  Environment: "#6e7781", Actor: "#0a7ea4" };

// --- small helpers -------------------------------------------------------------------
function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on")) el.addEventListener(k.slice(2), v);
    else if (k === "text") el.textContent = v;
    else el.setAttribute(k, v === true ? "" : v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined)
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return el;
}
function s(tag, attrs = {}, ...children) {
  const el = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k.startsWith("on")) el.addEventListener(k.slice(2), v); else el.setAttribute(k, v);
  }
  for (const c of children.flat()) if (c !== null && c !== undefined)
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return el;
}
// The API key lives in this tab's sessionStorage only: never in a URL, gone with the tab.
const KEY = "akg.key";
function apiKey() { return sessionStorage.getItem(KEY); }
function withKey(headers = {}, key = apiKey()) {
  return key ? { ...headers, authorization: `Bearer ${key}` } : headers;
}
class ApiError extends Error {
  constructor(status, message) { super(message); this.status = status; }
}
async function api(path, options = {}) {
  const { key, ...rest } = options;
  const init = { ...rest, headers: withKey({ accept: "application/json" }, key === undefined ? apiKey() : key) };
  if (options.json !== undefined) {
    init.method = init.method || "POST";
    init.headers = { ...init.headers, "content-type": "application/json" };
    init.body = JSON.stringify(options.json);
  }
  const response = await fetch(path, init);
  const type = response.headers.get("content-type") || "";
  const body = type.includes("json") ? await response.json() : await response.text();
  if (!response.ok) {
    const detail = body && body.detail ? body.detail : String(body);
    const field = body && body.field ? ` (${body.field})` : "";
    const hint = response.status === 401 || response.status === 403 ? " Log in with a key that may do this." : "";
    throw new ApiError(response.status, `${response.status}: ${detail}${field}${hint}`);
  }
  return body;
}
// Pictures are fetched with the key (an <img src> could not send it) and shown from memory.
function picture(path, alt, attrs = {}, onMissing = (img) => { img.alt = `${alt} (not available)`; }) {
  const img = h("img", { alt, ...attrs });
  fetch(path, { headers: withKey() }).then((r) => (r.ok ? r.blob() : Promise.reject(r.status)))
    .then((blob) => { img.src = URL.createObjectURL(blob); }).catch(() => onMissing(img));
  return img;
}
// The event stream: EventSource without a key; with one, the same stream read through
// fetch (EventSource cannot send a header), resumed with Last-Event-ID after a drop.
// Calls onEvent(kind) per event; returns a function that closes the stream.
const EVENT_KINDS = ["pool.changed", "run.progress", "run.finished", "experiment.proposed",
  "experiment.claimed", "experiment.outcome"];
function subscribe(onEvent) {
  const key = apiKey();
  if (!key) {
    const source = new EventSource("/events");
    source.onmessage = () => onEvent("message");
    EVENT_KINDS.forEach((kind) => source.addEventListener(kind, () => onEvent(kind)));
    return () => source.close();
  }
  let stopped = false; let last = null; let controller = null;
  (async () => {
    while (!stopped) {
      controller = new AbortController();
      try {
        const headers = withKey({ accept: "text/event-stream" }, key);
        if (last) headers["last-event-id"] = last;
        const response = await fetch("/events", { headers, signal: controller.signal });
        const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
        let buffer = "";
        for (;;) {
          const { value, done } = await reader.read();
          if (done) break;
          buffer = (buffer + value).replace(/\r\n?/g, "\n");
          let end;
          while ((end = buffer.indexOf("\n\n")) >= 0) {
            const lines = buffer.slice(0, end).split("\n"); buffer = buffer.slice(end + 2);
            let kind = "message"; let data = false;
            for (const line of lines) {
              if (line.startsWith("event:")) kind = line.slice(6).trim();
              else if (line.startsWith("id:")) last = line.slice(3).trim();
              else if (line.startsWith("data:")) data = true;
            }
            if (data) onEvent(kind);
          }
        }
      } catch (error) { if (stopped) return; }
      await new Promise((resolve) => setTimeout(resolve, 1000));
    }
  })();
  return () => { stopped = true; if (controller) controller.abort(); };
}

// --- log in --------------------------------------------------------------------------
const who = document.getElementById("who");
async function showWho() {
  const me = await api("/auth/me").catch(() => null);
  const out = h("button", { type: "button", class: "secondary", id: "logout",
    onclick: () => { sessionStorage.removeItem(KEY); showWho(); route(); } }, "Log out");
  const into = h("button", { type: "button", class: "secondary", id: "login",
    onclick: () => { location.hash = "#login"; } }, "Log in");
  fill(who, me && me.authenticated
    ? [h("span", { id: "who-name" }, `${me.name} (${me.scopes.join(", ")})`), out]
    : [h("span", { class: "muted" }, "not logged in"), into]);
}
function loginForm(reason) {
  const key = h("input", { id: "api-key", type: "password", autocomplete: "off", size: 50,
    placeholder: "akg_…", required: true });
  const message = h("p", { id: "login-message", class: "muted" }, reason ||
    "An API key from `akg keys create` (make run prints the local admin key). It is kept in this tab only.");
  const form = h("form", { id: "login-form", onsubmit: async (ev) => {
    ev.preventDefault();
    try {
      const me = await api("/auth/me", { key: key.value.trim() });
      if (!me.authenticated) throw new Error("not a key");
      sessionStorage.setItem(KEY, key.value.trim());
      await showWho();
      location.hash = "#overview";
    } catch (e) { fill(message, errorBox(e)); }
  } }, h("label", {}, "API key", key), h("button", { type: "submit" }, "Log in"));
  return [h("h2", {}, "Log in"), message, form];
}
function table(columns, rows, cell = (row, column) => row[column]) {
  return h("div", { class: "scroll" }, h("table", {},
    h("thead", {}, h("tr", {}, columns.map((c) => h("th", { scope: "col" }, c)))),
    h("tbody", {}, rows.map((r) => h("tr", {}, columns.map((c) => {
      const v = cell(r, c);
      return v instanceof Node ? h("td", {}, v)
        : h("td", { class: typeof v === "number" ? "num" : null }, fmt(v));
    }))))));
}
function fmt(v) {
  if (v === null || v === undefined) return "";
  if (typeof v === "number") return Number.isInteger(v) ? String(v) : v.toFixed(3);
  if (typeof v === "object") return JSON.stringify(v);
  return String(v);
}
function fill(el, ...children) { // replaceChildren, with arrays flattened and nulls dropped
  el.replaceChildren(...children.flat(Infinity).filter((c) => c !== null && c !== undefined && c !== false));
}
function errorBox(error) { return h("p", { class: "error", role: "alert" }, String(error.message || error)); }
function heat(c) { // certainty 0..1 -> white to blue
  const t = Math.max(0, Math.min(1, c));
  return `rgb(${Math.round(255 - 200 * t)}, ${Math.round(255 - 140 * t)}, 255)`;
}
async function environments() { return (await api("/environments?limit=1000")).items; }
function envSelect(envs, id = "environment", selected = "breakfast") {
  return h("label", {}, "Environment", h("select", { id, name: id },
    envs.map((e) => h("option", { value: e.name, selected: e.name === selected }, e.name))));
}
function say(text) { statusLine.textContent = text; }

// --- router --------------------------------------------------------------------------
const views = {};
let cleanup = [];
let routed = 0;   // the latest route(): a slower render it replaced must not overwrite it
async function route() {
  const mine = ++routed;
  cleanup.forEach((f) => f()); cleanup = []; say("");
  const name = (location.hash || "#overview").slice(1).split("?")[0];
  const render = views[name] || views.overview;
  document.querySelectorAll("nav a").forEach((a) =>
    a.toggleAttribute("aria-current", a.getAttribute("href") === `#${name}`));
  if (document.querySelector("nav a[aria-current]"))
    document.querySelector("nav a[aria-current]").setAttribute("aria-current", "page");
  fill(view, h("p", { class: "muted" }, "Loading…"));
  try {
    const content = await render();
    if (mine !== routed) return;
    fill(view, ...[content].flat());
    view.dataset.view = name;
    view.dataset.ready = "true";
  } catch (error) {
    if (mine !== routed) return;
    // Reads need a key on this server (read_access = key): ask for one.
    if (error.status === 401 && !apiKey()) fill(view, ...loginForm("This server needs a key to read."));
    else fill(view, errorBox(error));
  }
}
window.addEventListener("hashchange", () => { view.dataset.ready = "false"; route(); });
views.login = async () => loginForm();

// --- overview ------------------------------------------------------------------------
views.overview = async () => {
  const [ready, envs, actors, pools, runs, plans] = await Promise.all([
    api("/ready").catch((e) => ({ status: String(e.message) })), environments(),
    api("/actors?limit=1000"), api("/pools"), api("/runs?limit=10"), api("/plans?limit=10")]);
  const counts = await Promise.all(envs.map((e) =>
    api(`/objects?environment=${encodeURIComponent(e.name)}&limit=1`).then((p) => p.total)));
  const objects = h("div", { id: "objects" });
  const pick = envSelect(envs, "overview-environment", envs.length ? envs[0].name : "");
  async function showObjects() {
    const env = pick.querySelector("select").value;
    const page = await api(`/objects?environment=${encodeURIComponent(env)}&limit=1000`);
    const categories = page.items.length ? Object.keys(page.items[0].properties) : [];
    fill(objects, table(["name", ...categories], page.items,
      (o, c) => (c === "name" ? o.name : o.properties[c])));
  }
  pick.querySelector("select").addEventListener("change", showObjects);
  await showObjects();
  return [
    h("h2", {}, "Overview"),
    h("div", { class: "cards" },
      h("div", { class: "card" }, "store", h("b", { id: "health" }, ready.status), ready.database || ""),
      h("div", { class: "card" }, "environments", h("b", {}, envs.length)),
      h("div", { class: "card" }, "objects", h("b", {}, counts.reduce((a, b) => a + b, 0))),
      h("div", { class: "card" }, "actors", h("b", {}, actors.total)),
      h("div", { class: "card" }, "pools", h("b", {}, pools.length))),
    h("h3", {}, "Environments"),
    table(["name", "objects", "description"], envs.map((e, i) => ({ ...e, objects: counts[i] }))),
    h("h3", {}, "Objects and their property values"), h("div", { class: "row" }, pick), objects,
    h("h3", {}, "Actors"), table(["name", "kind", "embodiment"], actors.items),
    h("h3", {}, "Learning runs"),
    runs.items.length ? table(["id", "environment", "strategy", "executor", "status", "experiments_done", "max_experiments"], runs.items)
      : h("p", { class: "muted" }, "No runs yet (start one under Experiments)."),
    h("h3", {}, "Plans and their executions"),
    plans.items.length ? table(["id", "environment", "status", "execution_status", "steps"], plans.items,
      (p, c) => (c === "steps" ? p.steps.length : p[c]))
      : h("p", { class: "muted" }, "No plans yet (make one under Plans)."),
  ];
};

// --- graphs (the explorer, Cypher answers) ---------------------------------------------
function nodeTitle(n) { const p = n.properties || {}; return p.name || p.logic || p.external_id || n.id; }
function drawGraph(svg, nodes, edges, onNode) {
  fill(svg);
  for (const e of edges.values()) {
    const a = nodes.get(e.start); const b = nodes.get(e.end);
    if (a && b) svg.append(s("line", { x1: a.x, y1: a.y, x2: b.x, y2: b.y, stroke: "#b6bec6" }),
      s("text", { x: (a.x + b.x) / 2, y: (a.y + b.y) / 2, style: "fill: #6e7781" }, e.type));
  }
  for (const n of nodes.values()) {
    const lab = n.labels[0];
    const g = s("g", { tabindex: 0, role: "button", class: "node", "data-id": n.id,
      "aria-label": `${lab} ${nodeTitle(n)}` });
    g.append(s("circle", { cx: n.x, cy: n.y, r: n.depth ? 9 : 13, fill: COLOURS[lab] || "#999" }),
      s("text", { x: n.x + 12, y: n.y + 4 }, String(nodeTitle(n)).slice(0, 40)));
    g.addEventListener("click", () => onNode(n));
    g.addEventListener("keydown", (ev) => { if (ev.key === "Enter" || ev.key === " ") { ev.preventDefault(); onNode(n); } });
    svg.append(g);
  }
}
function graphOf(rows) { // the nodes and relationships in a Cypher answer, placed on a circle
  const nodes = new Map(); const edges = new Map();
  const visit = (v) => {
    if (!v || typeof v !== "object") return;
    if (Array.isArray(v)) { v.forEach(visit); return; }
    if (v.labels && v.id) nodes.set(v.id, v);
    else if (v.type && v.start && v.end) edges.set(v.id, v);
    else if (v.nodes || v.relationships) { visit(v.nodes); visit(v.relationships); }
  };
  rows.forEach(visit);
  const list = [...nodes.values()].slice(0, 200);
  list.forEach((n, i) => { const a = (2 * Math.PI * i) / list.length;
    n.x = 450 + 260 * Math.cos(a); n.y = 300 + 260 * Math.sin(a); n.depth = 1; });
  return { nodes: new Map(list.map((n) => [n.id, n])), edges };
}

// --- knowledge-graph explorer ----------------------------------------------------------
const LABELS = ["Object", "PropertyValue", "Affordance", "Model", "Experiment", "Environment", "Actor", "Action"];
const NEIGHBOURS_CAP = 40;
views.explorer = async () => {
  const nodes = new Map(); const edges = new Map();
  const svg = s("svg", { viewBox: "0 0 900 600", width: 900, height: 600, role: "img",
    "aria-label": "Neighbourhood graph", id: "graph" });
  const details = h("div", { id: "node-details" }, h("p", { class: "muted" }, "Click a node to see its properties; click again to expand its neighbours."));
  const label = h("select", { id: "explore-label" }, LABELS.map((l) => h("option", { value: l }, l)));
  const name = h("input", { id: "explore-name", value: "Red Cube", size: 24 });
  async function neighbours(node) {
    const [lab, id] = node.id.split(":");
    const answer = await api("/cypher", { json: {
      query: `MATCH (n:${lab}) WHERE n.id = $id MATCH (n)-[r]-(m) RETURN r, m LIMIT ${NEIGHBOURS_CAP + 1}`,
      parameters: { id: Number(id) } } });
    const rows = answer.rows.slice(0, NEIGHBOURS_CAP);
    const fresh = rows.filter(([, m]) => !nodes.has(m.id)).map(([, m]) => m);
    fresh.forEach((m, i) => {
      const angle = (2 * Math.PI * i) / Math.max(fresh.length, 1) + (node.depth || 0);
      const radius = node.depth ? 120 : 220;
      m.x = node.x + radius * Math.cos(angle); m.y = node.y + radius * Math.sin(angle);
      m.depth = (node.depth || 0) + 1; nodes.set(m.id, m);
    });
    rows.forEach(([r]) => edges.set(r.id, r));
    node.expanded = true;
    say(answer.rows.length > NEIGHBOURS_CAP ? `${node.id}: first ${NEIGHBOURS_CAP} neighbours shown (cap)` : `${node.id}: ${rows.length} neighbours`);
    draw();
  }
  const draw = () => drawGraph(svg, nodes, edges, (n) => {
    fill(details, h("h3", {}, `${n.labels[0]} ${nodeTitle(n)}`),
      table(["property", "value"], Object.entries(n.properties || {}).map(([k, v]) => ({ property: k, value: v }))));
    if (!n.expanded) neighbours(n).catch((e) => details.append(errorBox(e)));
  });
  async function start(ev) {
    if (ev) ev.preventDefault();
    nodes.clear(); edges.clear();
    const byId = /^\d+$/.test(name.value.trim());
    const key = byId ? "id" : (label.value === "Model" ? "logic" : "name");
    const answer = await api("/cypher", { json: {
      query: `MATCH (n:${label.value}) WHERE n.${key} = $value RETURN n LIMIT 1`,
      parameters: { value: byId ? Number(name.value) : name.value } } });
    if (!answer.rows.length) { fill(details, h("p", { class: "error" }, `No ${label.value} named ${name.value}.`)); draw(); return; }
    const root = answer.rows[0][0]; root.x = 450; root.y = 300; root.depth = 0;
    nodes.set(root.id, root); await neighbours(root);
  }
  await start();
  return [h("h2", {}, "Knowledge-graph explorer"),
    h("form", { onsubmit: (e) => start(e).catch((x) => fill(details, errorBox(x))) },
      h("label", {}, "Label", label), h("label", {}, "Name or id", name), h("button", { type: "submit" }, "Show")),
    h("p", { class: "legend" }, LABELS.map((l) => h("span", {}, h("i", { style: `background:${COLOURS[l]}` }), l))),
    h("div", { class: "split" }, h("div", { class: "scroll" }, svg), details)];
};

// --- learning ------------------------------------------------------------------------
function lineChart(series, { width = 880, height = 320, logY = true, yLabel = "" } = {}) {
  const pad = { l: 56, r: 150, t: 12, b: 30 };
  const xs = series.flatMap((x) => x.points.map((p) => p[0]));
  const ys = series.flatMap((x) => x.points.map((p) => p[1])).filter((y) => !logY || y > 0);
  const xMax = Math.max(1, ...xs); const yMin = logY ? Math.max(1e-3, Math.min(...ys, 1)) : 0;
  const yMax = Math.max(...ys, logY ? 10 : 1);
  const fy = (y) => { const v = logY ? Math.log10(Math.max(y, yMin)) : y;
    const lo = logY ? Math.log10(yMin) : 0; const hi = logY ? Math.log10(yMax) : yMax;
    return pad.t + (height - pad.t - pad.b) * (1 - (v - lo) / Math.max(hi - lo, 1e-9)); };
  const fx = (x) => pad.l + (width - pad.l - pad.r) * (x / xMax);
  const svg = s("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img", "aria-label": yLabel, class: "chart" });
  svg.append(s("line", { x1: pad.l, y1: height - pad.b, x2: width - pad.r, y2: height - pad.b, stroke: "#999" }),
    s("line", { x1: pad.l, y1: pad.t, x2: pad.l, y2: height - pad.b, stroke: "#999" }),
    s("text", { x: 4, y: pad.t + 8 }, yLabel), s("text", { x: width - pad.r - 60, y: height - 6 }, "step"));
  if (logY) for (let e = Math.ceil(Math.log10(yMin)); e <= Math.log10(yMax); e++)
    svg.append(s("text", { x: pad.l - 40, y: fy(10 ** e) + 3 }, `1e${e}`),
      s("line", { x1: pad.l - 3, y1: fy(10 ** e), x2: width - pad.r, y2: fy(10 ** e), stroke: "#eee" }));
  const palette = ["#1f6feb", "#bf3989", "#2da44e", "#d4a72c", "#8250df", "#e16f24", "#0a7ea4", "#6e7781"];
  series.forEach((x, i) => {
    const colour = palette[i % palette.length];
    svg.append(s("polyline", { fill: "none", stroke: colour, "stroke-width": 2, "data-series": x.name,
      points: x.points.map(([a, b]) => `${fx(a).toFixed(1)},${fy(b).toFixed(1)}`).join(" ") }),
    ...x.points.map(([a, b]) => s("circle", { cx: fx(a), cy: fy(b), r: 2.5, fill: colour })),
    s("text", { x: width - pad.r + 8, y: pad.t + 14 * (i + 1), style: `fill: ${colour}` }, x.name));
  });
  return svg;
}
views.learning = async () => {
  const pools = await api("/pools");
  if (!pools.length) return [h("h2", {}, "Learning"), h("p", { class: "muted" }, "No pools yet: POST /hypotheses/generate.")];
  const chartBox = h("div", { id: "pool-chart" });
  const poolTable = h("div", { id: "pool-table" });
  async function drawPools() {
    const now = await api("/pools");
    const histories = await Promise.all(now.map((p) => api(`/pools/${p.affordance}/${p.role}/history`)));
    fill(chartBox, lineChart(now.map((p, i) => ({ name: `${p.affordance}/${p.role}`,
      points: histories[i].map((pt, k) => [k, 2 ** pt.entropy_bits]) })), { yLabel: "effective models (log)" }));
    fill(poolTable, table(["affordance", "role", "size", "effective", "entropy_bits", "evidence", "consistent", "power_set"],
      now.map((p) => ({ ...p, effective: 2 ** p.entropy_bits }))));
  }
  await drawPools();
  let pending = null;
  const close = subscribe((kind) => {
    if (!["pool.changed", "run.progress", "experiment.outcome"].includes(kind)) return;
    if (!pending) pending = setTimeout(() => { pending = null; drawPools().catch(() => {}); }, 400); });
  cleanup.push(() => { close(); if (pending) clearTimeout(pending); });
  const models = h("div", { id: "models" });
  const pick = h("select", { id: "pool" }, pools.map((p) => h("option", { value: `${p.affordance}/${p.role}` }, `${p.affordance}/${p.role}`)));
  async function showModels() {
    const page = await api(`/pools/${pick.value}/models?limit=10`);
    fill(models, h("p", { class: "muted" }, `${page.total} models listed; the 10 heaviest:`),
      table(["weight", "logic"], page.items));
  }
  pick.addEventListener("change", () => showModels().catch((e) => fill(models, errorBox(e))));
  await showModels();
  return [h("h2", {}, "Learning"), h("p", { class: "muted" }, "Redrawn as outcomes arrive over /events."), poolTable,
    h("h3", {}, "Effective number of models across the learning curve (paper 001, Fig. 7)"), chartBox,
    h("h3", {}, "Top models"), h("div", { class: "row" }, h("label", {}, "Pool", pick)), models];
};

// --- experiments, live -----------------------------------------------------------------
views.experiments = async () => {
  const envs = await environments();
  const list = h("div", { id: "experiment-list" });
  const progress = h("progress", { id: "run-progress", max: 50, value: 0, "aria-label": "Run progress" });
  const runInfo = h("p", { id: "run-info", class: "muted" }, "No run started from here.");
  const snapshots = h("div", { class: "snapshots", id: "snapshots" });
  let current = null; let timer = null;
  async function refresh() {
    const page = await api("/experiments?limit=30");
    fill(list, h("p", { class: "muted" }, `${page.total} experiments; the newest 30:`),
      table(["id", "affordance", "tool", "affected", "gain", "p_success", "status", "claimed_by", "success", "pictures"], page.items,
        (e, c) => (c === "pictures" ? (e.status === "done" ? h("button", { class: "secondary", type: "button",
          onclick: () => showSnapshots(e.id) }, "show") : "") : e[c])));
  }
  async function showSnapshots(id) {
    const kinds = await api(`/experiments/${id}/snapshots`);
    fill(snapshots, h("h3", {}, `Experiment ${id}`), kinds.length ? kinds.map((k) =>
      picture(`/experiments/${id}/snapshots/${k}`, `${k} experiment ${id}`))
      : h("p", { class: "muted" }, "No pictures (the table executor takes none)."));
  }
  function schedule() {
    if (!timer) timer = setTimeout(() => { timer = null; refresh().catch(() => {}); refreshRequests().catch(() => {}); }, 300);
  }
  async function follow() {
    if (!current) return;
    const run = await api(`/runs/${current}`);
    progress.max = run.max_experiments; progress.value = run.experiments_done;
    runInfo.textContent = `run ${run.id}: ${run.status}, ${run.experiments_done} of ${run.max_experiments} experiments${run.result && run.result.reason ? ` (${run.result.reason})` : ""}`;
  }
  cleanup.push(subscribe((kind) => { schedule(); if (kind !== "message") follow().catch(() => {}); }));
  const strategy = h("select", { id: "run-strategy" }, ["info_gain", "random", "linear", "learning_progress"].map((x) => h("option", {}, x)));
  const executor = h("select", { id: "run-executor" }, ["table", "sim", "sim-scene"].map((x) => h("option", {}, x)));
  const budget = h("input", { id: "run-max", type: "number", min: 1, max: 1000, value: 30 });
  const pace = h("input", { id: "run-pace", type: "number", min: 0, max: 5, step: 0.1, value: 0.2 });
  const cancel = h("button", { type: "button", class: "secondary", id: "run-cancel", disabled: true,
    onclick: async () => { if (current) await api(`/runs/${current}/cancel`, { method: "POST" }); await follow(); } }, "Cancel run");
  const form = h("form", { id: "run-form", onsubmit: async (ev) => {
    ev.preventDefault();
    try {
      const run = await api("/runs", { json: { environment: form.querySelector("select").value, strategy: strategy.value,
        executor: executor.value, max_experiments: Number(budget.value), pace_seconds: Number(pace.value) } });
      current = run.id; cancel.disabled = false; await follow();
    } catch (e) { fill(runInfo, errorBox(e)); }
  } }, envSelect(envs, "run-environment", "toy"), h("label", {}, "Strategy", strategy),
  h("label", {}, "Executor", executor), h("label", {}, "Experiments at most", budget),
  h("label", {}, "Pause between experiments (s)", pace), h("button", { type: "submit" }, "Start run"), cancel);
  const requests = h("div", { id: "object-requests" });
  const schema = await api("/property-categories");
  const sizes = Object.fromEntries(schema.map((c) => [c.name, c.values.length]));
  // Any event redraws the requests; a redraw that changes nothing is skipped, and a row's
  // form is kept across redraws, so an id being typed is not wiped by someone else's event.
  const forms = new Map(); let shown = null;
  async function refreshRequests() {
    const page = await api("/object-requests?status=open&limit=20");
    const signature = JSON.stringify([page.total, page.items]);
    if (signature === shown) return;
    shown = signature;
    for (const id of [...forms.keys()]) if (!page.items.some((r) => r.id === id)) forms.delete(id);
    if (!page.items.length) {
      fill(requests, h("p", { class: "muted" }, "No open object requests (POST /experiments/select with mode \"ideal\" asks for one)."));
      return;
    }
    // What to bring: per role, only the categories the request constrains.
    const asks = (r) => Object.entries(r.roles).map(([role, want]) => `${role}: ` + Object.entries(want.alternatives)
      .filter(([c, allowed]) => allowed.length < sizes[c]).map(([c, allowed]) => `${c} ${allowed.join(" or ")}`).join(", ")).join("; ");
    fill(requests, h("p", { class: "muted" }, `${page.total} open: add an object with these values, then give its id.`),
      table(["id", "affordance", "bring", "gain", "fulfil"], page.items, (r, c) => {
        if (c === "bring") return asks(r);
        if (c !== "fulfil") return r[c];
        if (!forms.has(r.id)) forms.set(r.id, fulfilForm(r));
        return forms.get(r.id);
      }));
  }
  function fulfilForm(r) {
    const ids = Object.keys(r.roles).map((role) => h("input", { type: "number", min: 1, "aria-label": `${role} object id for request ${r.id}`, placeholder: `${role} id` }));
    const said = h("span", { role: "status" });
    return h("form", { class: "row", onsubmit: async (ev) => {
      ev.preventDefault();
      const [tool, affected] = ids.map((i) => (i.value ? Number(i.value) : null));
      try {
        await api(`/object-requests/${r.id}/fulfil`, { json: affected === null ? { tool_id: tool } : { tool_id: tool, affected_id: affected } });
        await refreshRequests();
      } catch (e) { fill(said, errorBox(e)); }
    } }, ...ids, h("button", { type: "submit" }, "Fulfil"), said);
  }
  await Promise.all([refresh(), refreshRequests()]);
  return [h("h2", {}, "Experiments, live"), h("p", { class: "muted" }, "Updates arrive over /events (resumed with Last-Event-ID after a dropped connection)."),
    form, h("div", { class: "row" }, progress, runInfo), list, snapshots,
    h("h3", {}, "Object requests"), requests];
};

// --- predictions ---------------------------------------------------------------------
views.predictions = async () => {
  const [envs, schema] = await Promise.all([environments(), api("/property-categories")]);
  const out = h("div", { id: "prediction-matrix" });
  const explain = h("div", { class: "explain", id: "explanation", hidden: true });
  const threshold = h("input", { id: "threshold", type: "range", min: 0.05, max: 0.95, step: 0.01, value: 0.33 });
  const thresholdText = h("span", {}, "0.33");
  const pick = envSelect(envs, "prediction-environment");
  let last = null;
  function render() {
    const t = Number(threshold.value); thresholdText.textContent = t.toFixed(2);
    if (!last) return;
    const single = last.affordances;
    const names = single.length ? single[0].objects.map((o) => o.name) : [];
    const rows = names.map((n, i) => ({ name: n, i }));
    const matrix = table(["object", ...single.map((a) => a.affordance)], rows, (r, c) => {
      if (c === "object") return r.name;
      const a = single.find((x) => x.affordance === c); const o = a.objects[r.i];
      const cellText = `${o.certainty.toFixed(2)} ${o.certainty >= t ? "✓" : "✗"}`;
      return h("span", { class: "cellwrap" }, cellText);
    });
    matrix.querySelectorAll("tbody tr").forEach((tr, ri) => [...tr.children].slice(1).forEach((td, ci) => {
      const a = single[ci]; const o = a.objects[ri];
      td.classList.add("cell"); td.tabIndex = 0; td.style.background = heat(o.certainty);
      td.setAttribute("aria-label", `${a.affordance} ${o.name}: certainty ${o.certainty.toFixed(2)}`);
      const show = () => { explain.hidden = false; explain.textContent = `${a.affordance}(${o.name}) — certainty ${o.certainty.toFixed(3)}${a.roles.length > 1 ? " as a tool" : ""}\n${o.explanation}`; };
      td.addEventListener("click", show); td.addEventListener("keydown", (e) => { if (e.key === "Enter") show(); });
    }));
    const pairs = single.filter((a) => a.pairs.length).map((a) => [h("h3", {}, `${a.affordance}: ranked pairs`),
      table(["tool", "affected", "certainty", "label", "explanation"], a.pairs, (p, c) => (c === "label" ? (p.certainty >= t ? "yes" : "no") : p[c]))]);
    fill(out, h("p", { class: "muted" }, "Certainty: the posterior weight of the models that accept the object (the paper's vote). Click a cell for its explanation."), matrix, ...pairs.flat());
  }
  async function load() {
    last = await api("/predictions", { json: { environment: pick.querySelector("select").value, top_pairs: 10 } });
    render();
  }
  threshold.addEventListener("input", render);
  pick.querySelector("select").addEventListener("change", () => load().catch((e) => fill(out, errorBox(e))));
  // ask about a new object
  const answer = h("div", { id: "ask-answer" });
  const fields = schema.map((c) => h("label", {}, c.name, h("select", { name: c.name, "data-category": c.name },
    h("option", { value: "" }, c.name === "base" || c.name === "top" ? "(from shape)" : "—"), c.values.map((v) => h("option", { value: v.name }, v.name)))));
  const ask = h("form", { id: "ask-form", onsubmit: async (ev) => {
    ev.preventDefault();
    const properties = {};
    ask.querySelectorAll("select[data-category]").forEach((sel) => { if (sel.value) properties[sel.dataset.category] = sel.value; });
    try {
      const r = await api("/predictions", { json: { objects: [{ name: "new object", properties }], threshold: Number(threshold.value) } });
      fill(answer, table(["affordance", "certainty", "affords", "explanation"], r.affordances.map((a) => ({ affordance: a.affordance, ...a.objects[0] }))));
    } catch (e) { fill(answer, errorBox(e)); }
  } }, fields, h("button", { type: "submit" }, "Ask"));
  await load();
  return [h("h2", {}, "Predictions"), h("div", { class: "row" }, pick,
    h("label", {}, "Decision threshold", threshold), thresholdText), explain, out,
  h("h3", {}, "Ask about a new object"), ask, answer];
};

// --- plans ---------------------------------------------------------------------------
views.plans = async () => {
  const envs = await environments();
  const out = h("div", { id: "plan-view" });
  const trust = h("input", { id: "trust", type: "number", min: 0.01, max: 1, step: 0.01, value: 0.33 });
  const pick = envSelect(envs, "plan-environment");
  async function show(plan) {
    const pddl = await api(`/plans/${plan.id}/pddl`).catch(() => null);
    const execute = h("button", { type: "button", id: "plan-execute", onclick: async () => {
      try { await api(`/plans/${plan.id}/execute`, { json: {} }); } catch (e) { out.prepend(errorBox(e)); return; }
      const poll = setInterval(async () => { const p = await api(`/plans/${plan.id}`).catch(() => null);
        if (!p) return; fill(trace, ...traceTable(p));
        if (!["queued", "running"].includes(p.execution_status)) clearInterval(poll); }, 1000);
      cleanup.push(() => clearInterval(poll));
    } }, "Execute on the simulated PR2");
    const trace = h("div", { id: "plan-trace" }, ...traceTable(plan));
    fill(out, h("h3", {}, `Plan ${plan.id}: ${plan.status} (${plan.planner}, ${plan.seconds.toFixed(2)} s)`),
      table(["#", "action", "tool", "affected", "relies on"], plan.steps.map((st, i) => ({ ...st, "#": i + 1 })),
        (st, c) => (c === "relies on" ? (st.relies_on || []).map((r) => `${r.affordance} ${r.certainty.toFixed(2)}${r.forced ? " (override)" : ""}`).join("; ") : st[c])),
      h("h3", {}, "Left out"), plan.left_out.length ? table(["object", "reason"], plan.left_out)
        : h("p", { class: "muted" }, "Nothing."),
      plan.reasons && plan.reasons.length ? h("p", {}, plan.reasons.join(" ")) : null,
      h("div", { class: "row" }, execute), trace,
      pddl ? [h("h3", {}, "PDDL domain"), h("pre", {}, pddl.domain), h("h3", {}, "PDDL problem"), h("pre", {}, pddl.problem)] : null);
  }
  // The trace is redrawn every second while the PR2 runs; a picture fetched once is kept and
  // moved into the new table, so it is neither fetched again nor blank while it reloads.
  const shown = new Map();
  const snapshot = (path, alt) => {
    if (!shown.has(path)) {
      shown.set(path, picture(path, alt, { width: 160 }, (img) => { shown.delete(path); img.remove(); }));
    }
    return shown.get(path);
  };
  function traceTable(plan) {
    const entries = plan.trace && plan.trace.steps ? plan.trace.steps : [];
    const pictures = (t) => (t.evidence && t.evidence.experiment ? h("span", { class: "snapshots" },
      ["before", "after"].map((k) => snapshot(`/experiments/${t.evidence.experiment}/snapshots/${k}`,
        `${k} attempt ${t.n}`))) : "");
    return [h("p", { class: "muted" }, `Execution: ${plan.execution_status || "not started"}${plan.trace && plan.trace.replans ? `, ${plan.trace.replans.length} replans` : ""}.`),
      entries.length ? table(["n", "action", "tool", "affected", "success", "failure", "pictures"], entries,
        (t, c) => (c === "pictures" ? pictures(t) : t[c])) : null];
  }
  const form = h("form", { id: "plan-form", onsubmit: async (ev) => {
    ev.preventDefault();
    try { await show(await api("/plans", { json: { environment: pick.querySelector("select").value, trust: Number(trust.value) } })); }
    catch (e) { fill(out, errorBox(e)); }
  } }, pick, h("label", {}, "Trust (certainty required)", trust), h("button", { type: "submit" }, "Plan the tray task"));
  const recent = await api("/plans?limit=1");
  if (recent.items.length) await show(recent.items[0]);
  return [h("h2", {}, "Plans: the tray task"), form, out];
};

// --- Bayesian networks (paper 000) ----------------------------------------------------
const KIND_COLOURS = { actor: "#0a7ea4", action: "#e16f24", feature: "#2da44e", effect: "#bf3989" };
function networkLayout(network) { // layers by the longest path from a root, left to right
  const names = network.variables.map((v) => v.name);
  const parents = new Map(names.map((n) => [n, []]));
  network.edges.forEach(([a, b]) => parents.get(b).push(a));
  const level = new Map();
  const depth = (n, seen = new Set()) => {
    if (level.has(n)) return level.get(n);
    if (seen.has(n)) return 0;
    seen.add(n);
    const d = parents.get(n).length ? 1 + Math.max(...parents.get(n).map((p) => depth(p, seen))) : 0;
    level.set(n, d); return d;
  };
  names.forEach((n) => depth(n));
  const columns = new Map();
  names.forEach((n) => { const d = level.get(n); columns.set(d, [...(columns.get(d) || []), n]); });
  const at = new Map();
  for (const [d, col] of columns) col.forEach((n, i) => at.set(n, { x: 90 + 190 * d, y: 50 + 70 * i }));
  return at;
}
function drawNetwork(network) {
  const at = networkLayout(network);
  const width = Math.max(...[...at.values()].map((p) => p.x)) + 170;
  const height = Math.max(...[...at.values()].map((p) => p.y)) + 50;
  const svg = s("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img", id: "network-graph",
    "aria-label": `The structure of network ${network.name}` },
    s("defs", {}, s("marker", { id: "arrow", viewBox: "0 0 10 10", refX: 22, refY: 5, markerWidth: 8,
      markerHeight: 8, orient: "auto-start-reverse" }, s("path", { d: "M 0 0 L 10 5 L 0 10 z", fill: "#6e7781" }))));
  network.edges.forEach(([a, b]) => { const p = at.get(a); const q = at.get(b);
    svg.append(s("line", { x1: p.x, y1: p.y, x2: q.x, y2: q.y, stroke: "#6e7781", "marker-end": "url(#arrow)",
      class: "edge", "data-parent": a, "data-child": b })); });
  network.variables.forEach((v) => { const p = at.get(v.name);
    svg.append(s("g", { class: "node", "data-name": v.name, "aria-label": `${v.kind} ${v.name}` },
      s("circle", { cx: p.x, cy: p.y, r: 12, fill: KIND_COLOURS[v.kind] || "#999" }),
      s("text", { x: p.x - 30, y: p.y + 28 }, v.name))); });
  return svg;
}
views.networks = async () => {
  const networks = await api("/networks?limit=100");
  const shown = h("div", { id: "network" });
  function show(n) {
    fill(shown, h("h3", {}, `${n.name}: ${n.records} records, MDL score ${n.score.toFixed(1)}`),
      h("p", { class: "muted" }, "Arrows run from parent to child. Colours: actor, action, object feature, effect."),
      h("div", { class: "scroll" }, drawNetwork(n)),
      table(["name", "kind", "states"], n.variables, (v, c) => (c === "states" ? v.states.join(", ") : v[c])));
  }
  if (networks.items.length) show(networks.items[0]);
  return [h("h2", {}, "Bayesian networks over interaction records"),
    networks.items.length ? table(["name", "records", "score", "created_at", "open"], networks.items, (n, c) => (c === "open"
      ? h("button", { type: "button", class: "secondary", onclick: () => show(n) }, "show") : n[c]))
      : h("p", { class: "muted" }, "No networks: POST /networks learns and stores one."), shown];
};

// --- placement maps and grasp densities (paper 004) -------------------------------------
function ramp(t) { // 0..1 -> pale yellow to deep purple (perceptually ordered)
  const x = Math.max(0, Math.min(1, t));
  const stops = [[255, 247, 188], [254, 178, 76], [240, 59, 32], [122, 1, 119]];
  const k = Math.min(stops.length - 2, Math.floor(x * (stops.length - 1)));
  const f = x * (stops.length - 1) - k;
  const c = stops[k].map((v, i) => Math.round(v + (stops[k + 1][i] - v) * f));
  return `rgb(${c[0]}, ${c[1]}, ${c[2]})`;
}
function drawSurface(d) { // the surface seen from the top, its x to the right
  const cell = Math.max(3, Math.min(14, Math.floor(640 / d.columns)));
  const width = d.columns * cell; const height = d.rows * cell;
  const svg = s("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img", id: "place-map",
    "aria-label": `${d.id}: ${d.density ? "place density" : "clearance"} over ${d.rows} × ${d.columns} cells` });
  const peak = d.density ? Math.max(...d.density.flat().filter((v) => v !== null)) || 1 : 0;
  const deepest = Math.max(...d.sdf.flat().filter((v) => v !== null).map((v) => -v), 1e-9);
  for (let j = 0; j < d.rows; j++) {
    const y = (d.rows - 1 - j) * cell;   // the frame's y grows upwards
    for (let i = 0; i < d.columns; i++) {
      let fill;
      if (!d.occupancy[j][i]) fill = "#8c959f";
      else if (d.density) fill = d.fits[j][i] ? ramp((d.density[j][i] || 0) / peak) : "#e6e9ec";
      else if (d.fits && !d.fits[j][i]) fill = "#e6e9ec";
      else fill = heat(-(d.sdf[j][i] || 0) / deepest);
      svg.append(s("rect", { x: i * cell, y, width: cell, height: cell, fill,
        class: d.occupancy[j][i] ? "cell valid" : "cell invalid" }));
    }
  }
  if (d.point) {
    const cx = (d.point[0] / d.resolution_m + d.columns / 2) * cell;
    const cy = (d.rows / 2 - d.point[1] / d.resolution_m) * cell;
    svg.append(s("circle", { cx, cy, r: Math.max(5, cell), fill: "none", stroke: "#1f6feb",
      "stroke-width": 3, id: "place-point", "aria-label": `chosen point ${d.point.join(", ")}` }));
  }
  return svg;
}
function drawDirections(g) { // the sphere of approach directions: from the side and from above
  const r = 90; const gap = 40; const width = 4 * r + gap + 20; const height = 2 * r + 40;
  const svg = s("svg", { viewBox: `0 0 ${width} ${height}`, width, height, role: "img", id: "grasp-sphere",
    "aria-label": `approach directions of ${g.shape} grasps: ${g.samples.length} samples` });
  // each view: screen (right, down) and the depth towards the viewer (who stands at −y,
  // and above)
  const panels = [["from the side (x right, z up)", 10 + r, (v) => [v[0], -v[2], -v[1]]],
    ["from above (x right, y up)", 10 + 3 * r + gap, (v) => [v[0], -v[1], v[2]]]];
  for (const [title, cx, project] of panels) {
    const cy = r + 20;
    svg.append(s("circle", { cx, cy, r, fill: "#f6f8fa", stroke: "#6e7781" }),
      s("text", { x: cx - r, y: 14 }, title));
    // the hand comes along the direction, towards the object at the centre: draw where it
    // comes from (minus the direction)
    for (const v of g.samples) {
      const [a, b, depth] = project(v.map((x) => -x));
      svg.append(s("circle", { cx: cx + r * a, cy: cy + r * b, r: 2.5, class: "sample",
        fill: depth > 0 ? "#bf3989" : "#d8b4cf" }));
    }
    if (g.mean_direction) {
      const [a, b] = project(g.mean_direction.map((x) => -x));
      svg.append(s("line", { x1: cx, y1: cy, x2: cx + r * a, y2: cy + r * b, stroke: "#1f6feb",
        "stroke-width": 3, class: "mean" }));
    }
    svg.append(s("rect", { x: cx - 6, y: cy - 6, width: 12, height: 12, fill: "#2da44e" }));
  }
  return svg;
}
views.placement = async () => {
  const envs = await environments();
  const pick = envSelect(envs, "placement-environment");
  const surfaceSelect = h("select", { id: "placement-surface", name: "surface" });
  const objectSelect = h("select", { id: "placement-object", name: "object" });
  const out = h("div", { id: "placement" });
  async function loadLists() {
    const env = envs.find((e) => e.name === pick.querySelector("select").value);
    const [surfaces, objects] = await Promise.all([api(`/environments/${env.id}/surfaces`),
      api(`/objects?environment=${encodeURIComponent(env.name)}&limit=1000`)]);
    fill(surfaceSelect, surfaces.map((x) => h("option", { value: x.id, selected: x.surface === "tray" }, x.id)));
    fill(objectSelect, h("option", { value: "" }, "(none: the map only)"),
      objects.items.map((o) => h("option", { value: o.id, selected: o.name === "Apple" }, o.name)));
  }
  async function show() {
    fill(out, h("p", { class: "muted" }, "simulating the scene…"));
    const id = surfaceSelect.value; const object = objectSelect.value;
    const resolution = id.endsWith(".table") ? 0.02 : 0.01;
    try {
      const d = await api(`/surfaces/${encodeURIComponent(id)}/place-density?resolution=${resolution}` +
        (object ? `&object=${object}` : ""));
      const g = object ? await api(`/objects/${object}/grasp-density?samples=200`) : null;
      fill(out,
        h("h3", {}, `${d.id} from above: ${d.rows} × ${d.columns} cells of ${d.resolution_m * 100} cm`),
        h("p", { class: "muted" }, `Layout: ${d.source === "execution" ? `the final poses of plan ${d.plan}` : "as the scene is laid out"}. ` +
          "Grey: occupied or off the surface. " + (d.density ? "Colour: the learned place density where the object fits (pale: where it does not)."
            : d.fits ? "Blue: clearance (−SDF) where the object fits; pale: where it does not." : "Blue: clearance (−SDF).") +
          (d.point ? " Circle: the point the executor takes." : "")),
        h("div", { class: "scroll" }, drawSurface(d)),
        table(["quantity", "value"], [
          { quantity: "object", value: d.object || "none" }, { quantity: "shape", value: d.shape || "" },
          { quantity: "method", value: d.method || "" },
          { quantity: "past placements", value: d.placements },
          { quantity: "mixture components", value: d.model ? d.model.components : "" },
          { quantity: "point (surface frame, m)", value: d.point ? d.point.join(", ") : "" },
          { quantity: "objects on the surface", value: d.objects.map((o) => o.name).join(", ") || "none" }]),
        g ? [h("h3", {}, `Grasp approaches of ${g.shape}s: ${g.grasps} successful grasps`),
          g.grasps ? [h("p", { class: "muted" }, `von Mises–Fisher: mean direction (${g.mean_direction.map((v) => v.toFixed(2)).join(", ")}), ` +
            `κ = ${g.concentration.toFixed(1)}, 95 % within ${g.spread_deg_95.toFixed(0)}°. Dots: where the hand comes from (dark: the near side).`),
            h("div", { class: "scroll" }, drawDirections(g))]
            : h("p", { class: "muted" }, "No stored grasp of this shape says its approach yet.")] : null);
    } catch (e) { fill(out, errorBox(e)); }
  }
  pick.querySelector("select").addEventListener("change", async () => { await loadLists(); await show(); });
  surfaceSelect.addEventListener("change", show);
  objectSelect.addEventListener("change", show);
  await loadLists();
  await show();
  return [h("h2", {}, "Placement maps and grasp densities"),
    h("div", { class: "row" }, pick, h("label", {}, "Surface", surfaceSelect), h("label", {}, "Object", objectSelect)), out];
};

// --- Cypher console ------------------------------------------------------------------
const EXAMPLES = {
  "Objects that carry": "MATCH (a:Action)-[:INSTANCE_OF]->(:Affordance {name: 'carry'}), (a)-[:TOOL]->(o:Object) WHERE a.success RETURN o.name, count(a) AS times ORDER BY times DESC",
  "Values of an object": "MATCH (o:Object {name: $name})-[:HAS_VALUE]->(v:PropertyValue) RETURN v.category, v.name",
  "Heaviest models": "MATCH (m:Model)-[r:MODEL_OF]->(a:Affordance) RETURN a.name, r.role, m.logic, r.weight ORDER BY r.weight DESC LIMIT 10",
  "Experiments by gain": "MATCH (e:Experiment)-[:TESTS]->(a:Affordance) RETURN e.id, a.name, e.status, e.gain ORDER BY e.gain DESC LIMIT 20",
  "Network structure": "MATCH (n:Network)-[:HAS_VARIABLE]->(a:Variable)-[:PARENT_OF]->(b:Variable) RETURN n.name, a.name AS parent, b.name AS child",
};
views.cypher = async () => {
  const info = await api("/cypher");
  const query = h("textarea", { id: "cypher-query", rows: 5, "aria-label": "Cypher query" }, Object.values(EXAMPLES)[0]);
  const params = h("textarea", { id: "cypher-params", rows: 2, "aria-label": "Parameters (JSON)" }, '{"name": "Red Cube"}');
  const limit = h("input", { id: "cypher-limit", type: "number", min: 1, value: 200 });
  const timeout = h("input", { id: "cypher-timeout", type: "number", min: 10, value: 2000 });
  const out = h("div", { id: "cypher-result" });
  async function run(ev) {
    if (ev) ev.preventDefault();
    let parameters = {};
    try { parameters = params.value.trim() ? JSON.parse(params.value) : {}; } catch (e) { fill(out, errorBox(new Error(`parameters: ${e.message}`))); return; }
    try {
      const r = await api("/cypher", { json: { query: query.value, parameters, limit: Number(limit.value), timeout_ms: Number(timeout.value) } });
      const graph = graphOf(r.rows);
      let drawn = null;
      if (graph.nodes.size) {
        drawn = s("svg", { viewBox: "0 0 900 600", width: 900, height: 600, role: "img", "aria-label": "The answer as a graph", id: "cypher-graph" });
        const props = h("div", {});
        drawGraph(drawn, graph.nodes, graph.edges, (n) => fill(props, h("h3", {}, `${n.labels[0]} ${nodeTitle(n)}`),
          table(["property", "value"], Object.entries(n.properties || {}).map(([k, v]) => ({ property: k, value: v })))));
        drawn = [h("h3", {}, `As a graph (${graph.nodes.size} nodes${graph.nodes.size >= 200 ? ", the first 200" : ""})`), h("div", { class: "split" }, h("div", { class: "scroll" }, drawn), props)];
      }
      fill(out, h("p", { class: "muted" }, `${r.rows.length} rows${r.truncated ? " (truncated at the row cap)" : ""}, ${r.elapsed_ms.toFixed(1)} ms, snapshot ${r.as_of.version}`),
        table(r.columns, r.rows, (row, c) => { const v = row[r.columns.indexOf(c)];
          return v && typeof v === "object" && v.labels ? `(${v.labels[0]} ${nodeTitle(v)})` : v; }), drawn);
    } catch (e) { fill(out, errorBox(e)); }
  }
  await run();   // the first example, so the console opens with an answer
  return [h("h2", {}, "Cypher console"),
    h("p", { class: "muted", id: "projection" }, `Read-only, over the projection's snapshot ${info.as_of.version} (${Object.entries(info.counts).filter(([k]) => /^[A-Z][a-z]/.test(k)).map(([k, v]) => `${v} ${k}`).join(", ")}). The row cap and the timeout below bound every query.`),
    h("div", { class: "row" }, Object.entries(EXAMPLES).map(([name, q]) => h("button", { type: "button", class: "secondary",
      onclick: () => { query.value = q; run(); } }, name))),
    h("form", { id: "cypher-form", onsubmit: run }, h("label", {}, "Query", query), h("label", {}, "Parameters (JSON)", params),
      h("label", {}, "Row cap", limit), h("label", {}, "Timeout (ms)", timeout), h("button", { type: "submit" }, "Run")), out];
};

// --- evaluation reports ----------------------------------------------------------------
views.reports = async () => {
  const reports = await api("/reports");
  const shown = h("div", { class: "report", id: "report" });
  async function show(r) {
    const text = await api(`/reports/${encodeURIComponent(r.name)}/report.md`);
    fill(shown, h("h3", {}, r.title), r.figures.filter((f) => f.endsWith(".png")).map((f) =>
      picture(`/reports/${encodeURIComponent(r.name)}/${encodeURIComponent(f)}`, f)), h("pre", {}, text));
  }
  if (reports.length) await show(reports[0]);
  return [h("h2", {}, "Evaluation reports"),
    reports.length ? table(["name", "title", "written_at", "open"], reports, (r, c) => (c === "open"
      ? h("button", { type: "button", class: "secondary", onclick: () => show(r) }, "show") : r[c]))
      : h("p", { class: "muted" }, "No reports: run akg evaluate."), shown];
};

showWho(); route();
