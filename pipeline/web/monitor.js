// The web monitor's page (served by pipeline/src/web_monitor.cpp). It reads /api/stream
// (Server-Sent Events) and draws what arrives: the graph once, then each second's status, the
// latest predictions and the loop's events. Text from the graph (log lines, guard reasons) is set
// as text, never as markup.
"use strict";

const KEEP = 300;  // seconds of history in the charts
const palette = ["#2765c2", "#c0392b", "#1f8a4c", "#c27c0e", "#7d3cb5", "#168a8a", "#b5476e", "#5b6b2d", "#555f6d", "#e06d10"];
const svgNS = "http://www.w3.org/2000/svg";

let graph = null;         // /api/graph
let lastStatus = null;
let predictions = [];     // the latest "prediction" event
const events = [];        // every "loop" event, oldest first
let tMax = 0;

const $ = (id) => document.getElementById(id);
function el(tag, attrs = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}
function sv(tag, attrs = {}, text) {
  const e = document.createElementNS(svgNS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  return e;
}
const fmt = (v, d = 1) => (v === null || v === undefined ? "–" : Number(v).toFixed(d));
const pct = (v) => (v === null || v === undefined || v < 0 ? "–" : (100 * v).toFixed(1) + " %");

// ---- the graph ------------------------------------------------------------------------------

function layout(g) {
  // Columns by the longest path from a source over data edges; model updates flow back.
  const depth = Object.fromEntries(g.nodes.map((n) => [n.id, 0]));
  const data = g.edges.filter((e) => e.type !== "ModelUpdate");
  for (let i = 0; i < g.nodes.length; i++)
    for (const e of data) if (depth[e.to] < depth[e.from] + 1) depth[e.to] = depth[e.from] + 1;
  const columns = {};
  for (const n of g.nodes) (columns[depth[n.id]] ||= []).push(n.id);
  const pos = {};
  for (const [c, ids] of Object.entries(columns)) ids.forEach((id, row) => (pos[id] = { x: 10 + Number(c) * 190, y: 14 + row * 78 }));
  return pos;
}

function drawGraph(g) {
  const svg = $("graph");
  svg.replaceChildren();
  const pos = layout(g);
  const W = 130, H = 46;
  const width = Math.max(...Object.values(pos).map((p) => p.x)) + W + 20;
  const height = Math.max(...Object.values(pos).map((p) => p.y)) + H + 60;  // room for the model edge's curve
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  svg.style.width = Math.min(width * 1.25, 1400) + "px";
  const defs = sv("defs");
  const marker = sv("marker", { id: "arrow", viewBox: "0 0 10 10", refX: "9", refY: "5", markerWidth: "7", markerHeight: "7", orient: "auto" });
  marker.append(sv("path", { d: "M0,0 L10,5 L0,10 z", fill: "#8895a7" }));
  defs.append(marker);
  svg.append(defs);
  for (const e of g.edges) {
    const a = pos[e.from], b = pos[e.to];
    if (!a || !b) continue;
    const model = e.type === "ModelUpdate";
    const x1 = a.x + W, y1 = a.y + H / 2, x2 = b.x, y2 = b.y + H / 2;
    const d = model
      ? `M${a.x + W / 2},${a.y + H} C${a.x + W / 2},${a.y + H + 40} ${b.x + W / 2},${b.y + H + 40} ${b.x + W / 2},${b.y + H}`
      : `M${x1},${y1} C${x1 + 30},${y1} ${x2 - 30},${y2} ${x2},${y2}`;
    const grp = sv("g", { class: "edge" + (model ? " model" : ""), "data-edge": `${e.topic}:${e.to}` });
    grp.append(sv("path", { d, "marker-end": "url(#arrow)" }));
    grp.append(sv("title", {}, `${e.topic} : ${e.type} (${e.transport}), ${e.from} → ${e.to}`));
    const lx = model ? (a.x + b.x + W) / 2 : (x1 + x2) / 2, ly = model ? Math.max(a.y, b.y) + H + 32 : (y1 + y2) / 2 - 4;
    grp.append(sv("text", { x: lx, y: ly, "text-anchor": "middle" }, e.topic));
    svg.append(grp);
  }
  for (const n of g.nodes) {
    const p = pos[n.id];
    const grp = sv("g", { class: "node", "data-node": n.id, "data-state": "waiting", transform: `translate(${p.x},${p.y})` });
    grp.append(sv("rect", { width: W, height: H }));
    grp.append(sv("text", { x: 8, y: 17 }, n.id));
    grp.append(sv("text", { x: 8, y: 34, class: "sub" }, n.stage));
    svg.append(grp);
  }
  const tbody = $("edges").tBodies[0];
  tbody.replaceChildren();
  for (const e of g.edges) {
    const tr = el("tr", { "data-edge": `${e.topic}:${e.to}` });
    for (const [k, v] of [["topic", e.topic], ["ends", `${e.from} → ${e.to}`], ["type", e.type], ["transport", e.transport],
                          ["shm", "–"], ["queue", `${e.overflow}, ${e.depth} deep`], ["messages", "–"], ["drops", "–"], ["gaps", "–"]])
      tr.append(el("td", { "data-k": k, class: ["messages", "drops", "gaps"].includes(k) ? "num" : "" }, v));
    tbody.append(tr);
  }
  const nodes = $("nodes").tBodies[0];
  nodes.replaceChildren();
  for (const n of g.nodes) {
    const tr = el("tr", { "data-node": n.id });
    for (const k of ["id", "stage", "state", "pid", "rate", "dropped", "gaps", "p50", "p99", "cpu", "restarts"])
      tr.append(el("td", { "data-k": k, class: ["id", "stage", "state"].includes(k) ? "" : "num" },
                   k === "id" ? n.id : k === "stage" ? n.stage : "–"));
    const log = el("tr", { class: "log", "data-log": n.id });
    log.append(el("td", { colspan: "11", "data-k": "log" }, ""));
    nodes.append(tr, log);
  }
}

function cell(tr, k, text, cls) {
  const td = tr.querySelector(`[data-k="${k}"]`);
  if (!td) return;
  td.textContent = text;
  if (cls !== undefined) td.className = cls;
}

function showStatus(s) {
  lastStatus = s;
  tMax = Math.max(tMax, s.t);
  $("uptime").textContent = `monitor up ${fmt(s.t, 0)} s`;
  const byId = Object.fromEntries(s.nodes.map((n) => [n.id, n]));
  for (const n of s.nodes) {
    const tr = document.querySelector(`#nodes tr[data-node="${CSS.escape(n.id)}"]`);
    if (tr) {
      cell(tr, "state", n.exit_code === null ? n.state : `${n.state} ${n.exit_code}`, "state-" + n.state);
      cell(tr, "pid", n.pid > 0 ? n.pid : "–");
      cell(tr, "rate", n.stats ? fmt(n.rate_hz) : "–");
      cell(tr, "dropped", n.dropped);
      cell(tr, "gaps", n.gaps);
      cell(tr, "p50", fmt(n.p50_us));
      cell(tr, "p99", fmt(n.p99_us));
      cell(tr, "cpu", n.cpu_share === null ? "–" : fmt(100 * n.cpu_share));
      cell(tr, "restarts", n.restarts);
      const log = document.querySelector(`#nodes tr[data-log="${CSS.escape(n.id)}"]`);
      if (log) cell(log, "log", n.last_log || "");
    }
    const box = document.querySelector(`#graph .node[data-node="${CSS.escape(n.id)}"]`);
    if (box) box.setAttribute("data-state", n.state);
  }
  if (graph) {
    for (const e of graph.edges) {
      const from = byId[e.from], to = byId[e.to];
      const out = from && from.ports.find((p) => !p.input && p.topic === e.topic);
      const inp = to && to.ports.find((p) => p.input && p.topic === e.topic);
      const tr = document.querySelector(`#edges tr[data-edge="${CSS.escape(e.topic + ":" + e.to)}"]`);
      if (!tr) continue;
      const shm = inp || out;
      const transport = e.transport === "dds" ? (shm ? (shm.shared_memory ? "dds-shm" : "dds-udp") : "dds") : e.transport;
      cell(tr, "transport", transport);
      cell(tr, "shm", shm ? (shm.shared_memory ? (shm.loaned ? "yes, loaned" : "yes, copied") : "no") : "–");
      cell(tr, "messages", inp ? inp.messages : out ? out.messages : "–");
      const drops = (out ? out.dropped : 0) + (inp ? inp.dropped : 0);
      cell(tr, "drops", out || inp ? drops : "–");
      cell(tr, "gaps", inp ? inp.gaps : "–");
      const g = document.querySelector(`#graph .edge[data-edge="${CSS.escape(e.topic + ":" + e.to)}"]`);
      if (g) g.classList.toggle("drops", drops > 0 || (inp && inp.gaps > 0));
    }
  }
  addPoints(s);
  showAccuracy(s.predictions);
}

// ---- charts ---------------------------------------------------------------------------------

// One chart: a time column and named series, rebuilt when a series appears.
function makeChart(id, title, unit) {
  return { id, title, unit, t: [], series: new Map(), plot: null, names: "" };
}
const charts = {
  rate: makeChart("chart-rate", "Rate per node", "messages/s"),
  compute: makeChart("chart-compute", "Stage compute latency, p50 (dashed) and p99", "µs"),
  hops: makeChart("chart-hops", "Hop and end-to-end latency, p50 (dashed) and p99", "µs"),
};

function push(chart, t, values) {
  chart.t.push(t);
  for (const [name, v] of Object.entries(values)) {
    if (!chart.series.has(name)) chart.series.set(name, new Array(chart.t.length - 1).fill(null));
  }
  for (const [name, col] of chart.series) col.push(name in values ? values[name] : null);
  while (chart.t.length > KEEP) {
    chart.t.shift();
    for (const col of chart.series.values()) col.shift();
  }
}

function render(chart) {
  const div = $(chart.id);
  const names = [...chart.series.keys()];
  const data = [chart.t, ...names.map((n) => chart.series.get(n))];
  const width = Math.max(300, div.clientWidth || 600);
  if (!chart.plot || chart.names !== names.join("\n")) {
    if (chart.plot) chart.plot.destroy();
    const bases = [...new Set(names.map((n) => n.replace(/ (p50|p99)$/, "")))];
    const series = [{ label: "t (s)" }, ...names.map((n) => {
      const base = n.replace(/ (p50|p99)$/, "");
      return { label: n, stroke: palette[bases.indexOf(base) % palette.length], width: 1.5, dash: / p50$/.test(n) ? [4, 4] : undefined,
               value: (u, v) => (v === null ? "–" : v.toFixed(1)) };
    })];
    chart.plot = new uPlot({
      title: chart.title, width, height: 220, series,
      scales: { x: { time: false } },
      axes: [{ label: "seconds since the monitor started" }, { label: chart.unit, size: 60 }],
      legend: { live: false },
    }, data, div);
    chart.names = names.join("\n");
  } else {
    chart.plot.setData(data);
  }
  div.setAttribute("data-points", String(chart.t.length));
  div.setAttribute("data-series", String(names.length));
}

function addPoints(s) {
  const rate = {}, compute = {}, hops = {};
  for (const n of s.nodes) {
    if (n.stats) rate[n.id] = n.rate_hz;
    if (n.p99_us !== null) {
      compute[n.id + " p50"] = n.p50_us;
      compute[n.id + " p99"] = n.p99_us;
    }
  }
  for (const h of s.hops) {
    hops[h.name + " p50"] = h.p50_us;
    hops[h.name + " p99"] = h.p99_us;
  }
  push(charts.rate, s.t, rate);
  push(charts.compute, s.t, compute);
  push(charts.hops, s.t, hops);
  if (!document.hidden) for (const c of Object.values(charts)) render(c);
}

// ---- what the user sees ---------------------------------------------------------------------

function showPredictions(list) {
  predictions = list;
  const box = $("predictions");
  for (const p of list) {
    let card = box.querySelector(`[data-topic="${CSS.escape(p.topic)}"]`);
    if (!card) {
      card = el("div", { class: "pred", "data-topic": p.topic });
      card.append(el("div", { class: "meta" }, `${p.served ? "served" : "static"}: ${p.node} on ${p.topic}`));
      card.append(el("div", { class: "gesture", "data-k": "gesture" }, "–"));
      const bar = el("div", { class: "bar" });
      bar.append(el("div", { "data-k": "bar" }));
      card.append(bar);
      card.append(el("div", { class: "meta", "data-k": "meta" }, ""));
      box.append(card);
    }
    card.querySelector('[data-k="gesture"]').textContent = p.gesture === null ? "–" : `gesture ${p.gesture}`;
    card.setAttribute("data-gesture", p.gesture === null ? "" : String(p.gesture));
    card.querySelector('[data-k="bar"]').style.width = (100 * p.confidence).toFixed(0) + "%";
    card.querySelector('[data-k="meta"]').textContent =
      `confidence ${(100 * p.confidence).toFixed(0)} % · model v${p.version} · session ${p.session} · window ${p.window}` +
      (p.label >= 0 ? ` · truth ${p.label}` : "");
  }
}

function showAccuracy(list) {
  const served = list.find((p) => p.served), fixed = list.find((p) => !p.served);
  const tbody = $("accuracy").tBodies[0];
  tbody.replaceChildren();
  if (!served) return;
  for (const s of served.sessions) {
    const f = fixed ? fixed.sessions.find((x) => x.session === s.session) : null;
    const a = s.labelled ? (100 * s.right) / s.labelled : null;
    const b = f && f.labelled ? (100 * f.right) / f.labelled : null;
    const tr = el("tr", { "data-session": s.session });
    tr.append(el("td", {}, s.session), el("td", { class: "num" }, s.labelled), el("td", { class: "num" }, fmt(a, 2)),
              el("td", { class: "num" }, fmt(b, 2)), el("td", { class: "num" }, a !== null && b !== null ? (a - b >= 0 ? "+" : "") + (a - b).toFixed(2) : "–"));
    tbody.append(tr);
  }
}

// ---- the loop -------------------------------------------------------------------------------

function describe(e) {
  switch (e.kind) {
    case "session": return `session ${e.session} begins; v${e.version} serves it`;
    case "started": return `${e.method} on ${e.windows} windows of session ${e.session} → candidate v${e.version}`;
    case "published":
    case "rejected":
      return `v${e.version} ${e.kind} after ${fmt(e.seconds)} s (${e.method}, ${e.windows} windows): held-out source ` +
             `${pct(e.served_accuracy)} served, ${pct(e.candidate_accuracy)} candidate, ${pct(e.start_accuracy)} calibration; ` +
             `agreement ${pct(e.agreement)}; classes ${e.served_classes} → ${e.candidate_classes}. ${e.text}`;
    case "failed": return `v${e.version} failed after ${fmt(e.seconds)} s: ${e.text}`;
    case "swap": return `${e.node} swapped v${e.from} → v${e.to} at window ${e.window} of session ${e.session}`;
    default: return e.text || "";
  }
}

function addEvent(e) {
  events.push(e);
  tMax = Math.max(tMax, e.t);
  const li = el("li", { class: "kind-" + e.kind, "data-kind": e.kind });
  li.append(el("span", { class: "kind" }, e.kind), document.createTextNode(` ${fmt(e.t)} s · ${describe(e)}`));
  $("events").prepend(li);
  drawTimeline();
}

function drawTimeline() {
  const svg = $("timeline");
  const width = Math.max(300, svg.clientWidth || 600), height = 70;
  svg.setAttribute("viewBox", `0 0 ${width} ${height}`);
  svg.replaceChildren();
  const span = Math.max(10, tMax);
  const x = (t) => 10 + ((width - 20) * t) / span;
  svg.append(sv("line", { class: "axis", x1: 10, x2: width - 10, y1: 40, y2: 40 }));
  for (let i = 0; i <= 5; i++) {
    const t = (span * i) / 5;
    svg.append(sv("text", { x: x(t), y: 62, "text-anchor": "middle" }, `${t.toFixed(0)} s`));
  }
  const row = { session: 40, started: 28, published: 16, rejected: 16, failed: 16, swap: 52 };
  const color = { session: "#66707c", started: "#8895a7", published: "#1f8a4c", rejected: "#c0392b", failed: "#1d232b", swap: "#2765c2" };
  for (const e of events) {
    const g = sv("g", { "data-kind": e.kind });
    if (e.kind === "session") g.append(sv("line", { x1: x(e.t), x2: x(e.t), y1: 4, y2: 48, stroke: color.session, "stroke-dasharray": "2 2" }));
    else g.append(sv("circle", { cx: x(e.t), cy: row[e.kind] ?? 40, r: e.kind === "started" ? 3 : 5, fill: color[e.kind] ?? "#000" }));
    g.append(sv("title", {}, `${fmt(e.t)} s: ${describe(e)}`));
    svg.append(g);
  }
}

// ---- the action -----------------------------------------------------------------------------

async function adaptNow() {
  const token = $("token").value.trim();
  const headers = token ? { Authorization: "Bearer " + token } : {};
  const out = $("action-result");
  try {
    const r = await fetch("/api/adapt-now", { method: "POST", headers });
    const body = await r.json().catch(() => ({}));
    out.textContent = r.ok ? `asked: ${body.requested.map((x) => x.node).join(", ")}` : `refused (${r.status}): ${body.error || ""}`;
    out.setAttribute("data-status", String(r.status));
  } catch (err) {
    out.textContent = "the monitor is not reachable: " + err;
  }
}

// ---- the stream -----------------------------------------------------------------------------

function connect() {
  const es = new EventSource("/api/stream");
  const conn = $("conn");
  es.onopen = () => { conn.textContent = "live"; conn.setAttribute("data-state", "live"); };
  es.onerror = () => { conn.textContent = "connection lost (the graph may have ended); retrying"; conn.setAttribute("data-state", "lost"); };
  es.addEventListener("graph", (m) => {
    const g = JSON.parse(m.data);
    const fresh = !graph || JSON.stringify(graph) !== m.data;
    graph = g;
    $("graph-name").textContent = g.graph;
    document.title = `myoflow · ${g.graph}`;
    $("adapt-now").disabled = !g.actions.includes("adapt-now");
    if (fresh) drawGraph(g);
    // A (re)connection sends the whole history again: start from nothing.
    events.length = 0;
    $("events").replaceChildren();
    for (const c of Object.values(charts)) { c.t = []; c.series = new Map(); }
  });
  es.addEventListener("status", (m) => showStatus(JSON.parse(m.data)));
  es.addEventListener("prediction", (m) => showPredictions(JSON.parse(m.data)));
  es.addEventListener("loop", (m) => addEvent(JSON.parse(m.data)));
  es.addEventListener("end", () => {
    es.close();  // no reconnection: what the page shows is the graph's last state
    conn.textContent = "the graph has ended; this is its last state";
    conn.setAttribute("data-state", "ended");
  });
}

const hash = new URLSearchParams(location.hash.slice(1));
if (hash.get("token")) $("token").value = hash.get("token");
$("adapt-now").addEventListener("click", adaptNow);
window.addEventListener("resize", () => { for (const c of Object.values(charts)) if (c.plot) c.plot.setSize({ width: $(c.id).clientWidth, height: 220 }); drawTimeline(); });
connect();
