// The web monitor in a real browser (Debian's chromium, driven by puppeteer-core): `myoflow demo
// --web` on the bundled recording, the page opened while the graph runs, and what a user must
// see there checked in the page itself. Run by CTest through tests/isolate.sh, so the browser and
// the graph have a network namespace of their own, with loopback only.
//
//   node tests/browser/monitor_test.mjs <myoflow> <chromium> <output folder>
//
// Exits 0 when every check holds; otherwise prints what failed. Leaves monitor.png (a screenshot
// of the page) and the demo's logs in the output folder.
import { spawn } from "node:child_process";
import { mkdirSync, rmSync, writeFileSync } from "node:fs";
import path from "node:path";
import puppeteer from "puppeteer-core";

const [myoflow, chromium, out] = process.argv.slice(2);
if (!myoflow || !chromium || !out) {
  console.error("usage: node monitor_test.mjs <myoflow> <chromium> <output folder>");
  process.exit(2);
}
// A fresh run each time: the adapt stage resumes from a store it finds in its work folder.
rmSync(out, { recursive: true, force: true });
mkdirSync(out, { recursive: true });

const failures = [];
function check(ok, what) {
  console.log(`${ok ? "ok  " : "FAIL"} ${what}`);
  if (!ok) failures.push(what);
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

// A minute of data (cycle 0 of the test block) at twice real time, an adaptation every 20 s of
// it: first responses within seconds, then SCADANN candidates, each judged by the guard.
const demo = spawn(myoflow, ["demo", "--web", "127.0.0.1:0", "--train-source", "bundled:?split=train&cycles=0,1",
  "--source", "bundled:?split=test&cycles=0", "--policy", "every:20", "--epochs", "2", "--pace", "x2",
  "--work-dir", path.join(out, "demo")], { stdio: ["ignore", "pipe", "pipe"] });
let stderr = "", stdout = "";
let ended = null;
demo.stdout.on("data", (d) => (stdout += d));
demo.stderr.on("data", (d) => (stderr += d));
demo.on("exit", (code) => (ended = code));

async function until(what, ms, test) {
  const deadline = Date.now() + ms;
  for (;;) {
    const v = await test();
    if (v) return v;
    if (Date.now() > deadline) return null;
    await sleep(250);
  }
}

let browser = null;
try {
  const found = await until("the monitor's address", 180000, () => {
    if (ended !== null) return "ended";
    return stderr.match(/web monitor: (http:\/\/[0-9.:]+\/)#token=([0-9a-f]+)/);
  });
  if (!found || found === "ended") throw new Error("the demo printed no web monitor address; its stderr:\n" + stderr);
  const [, url, token] = found;
  console.log(`page ${url}`);

  browser = await puppeteer.launch({
    executablePath: chromium,
    headless: true,
    userDataDir: path.join(out, "chromium-profile"),
    // Root in a container: no sandbox. Nothing of the browser's own reaches any network.
    args: ["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking", "--disable-component-update",
      "--disable-sync", "--disable-default-apps", "--disable-extensions", "--no-pings", "--disable-domain-reliability"],
  });
  const page = await browser.newPage();
  await page.setViewport({ width: 1500, height: 1900 });
  const pageErrors = [];
  page.on("pageerror", (e) => pageErrors.push(String(e)));
  await page.goto(url, { waitUntil: "load" });

  // Every node and every edge of the graph, as /api/graph defines them.
  const graph = await page.evaluate(async () => (await fetch("/api/graph")).json());
  await page.waitForSelector("#nodes tbody tr[data-node]", { timeout: 20000 });
  const logs = await until("a last log line", 20000, () => page.evaluate(() =>
    [...document.querySelectorAll("#nodes tr[data-log]")].filter((r) => r.textContent.length > 0).length));
  const shown = await page.evaluate(() => ({
    rows: [...document.querySelectorAll("#nodes tbody tr[data-node]")].map((r) => r.dataset.node),
    boxes: [...document.querySelectorAll("#graph .node")].map((g) => g.dataset.node),
    edges: [...document.querySelectorAll("#edges tbody tr")].map((r) => r.dataset.edge),
    lines: [...document.querySelectorAll("#graph .edge")].map((g) => g.dataset.edge),
  }));
  const ids = graph.nodes.map((n) => n.id).sort();
  const edgeIds = graph.edges.map((e) => `${e.topic}:${e.to}`).sort();
  check(ids.length >= 8 && JSON.stringify(shown.rows.sort()) === JSON.stringify(ids), `every node is in the table (${ids.join(", ")})`);
  check(JSON.stringify(shown.boxes.sort()) === JSON.stringify(ids), "every node is drawn in the graph");
  check(edgeIds.length >= 8 && JSON.stringify(shown.edges.sort()) === JSON.stringify(edgeIds), `every edge is in the table (${edgeIds.length})`);
  check(JSON.stringify(shown.lines.sort()) === JSON.stringify(edgeIds), "every edge is drawn in the graph");
  check(graph.edges.some((e) => e.type === "ModelUpdate"), "the model edge back to infer is part of the graph");
  check(logs === ids.length, `each node shows its last log line (${logs} of ${ids.length})`);
  const edgeCells = await page.evaluate(() => [...document.querySelectorAll("#edges tbody tr")].map((r) =>
    [r.querySelector('[data-k="transport"]').textContent, r.querySelector('[data-k="shm"]').textContent,
     r.querySelector('[data-k="queue"]').textContent]));
  check(edgeCells.every(([t, shm, q]) => t === "iox" && shm === "yes, loaned" && /^(drop-oldest|block), \d+ deep$/.test(q)),
        `each edge shows its transport, shared memory and loans, and its queue (${edgeCells[0].join(" / ")})`);

  // Actions need the token: without it, and with a wrong one, they are refused. First, while the
  // graph surely runs (an action on a graph that has ended has nothing to ask).
  const refused = await page.evaluate(async () => {
    const a = await fetch("/api/adapt-now", { method: "POST" });
    const b = await fetch("/api/adapt-now", { method: "POST", headers: { Authorization: "Bearer 0000" } });
    return [a.status, b.status, (await a.json()).error];
  });
  check(refused[0] === 401 && refused[1] === 403, `an action without the token is refused (${refused[0]}, ${refused[1]}: ${refused[2]})`);
  await page.$eval("#token", (e) => (e.value = ""));
  await page.click("#adapt-now");
  const button = await until("the button's answer", 15000, () => page.evaluate(() => document.getElementById("action-result").dataset.status));
  check(button === "401", `the page's own button without the token is refused (${button})`);
  await page.$eval("#token", (e, t) => (e.value = t), token);
  await page.click("#adapt-now");
  const granted = await until("the button's answer", 15000, async () => {
    const s = await page.evaluate(() => document.getElementById("action-result").dataset.status);
    return s === "202" ? s : null;
  });
  check(granted === "202", "with the token, adapt now is accepted");
  const other = await page.evaluate(async () => [(await fetch("/nowhere")).status, (await fetch("/api/graph", { method: "DELETE" })).status]);
  check(other[0] === 404 && other[1] === 405, `a bad request gets a 4xx (${other.join(", ")})`);
  // The rates and the latency charts move: points are added as the seconds pass, with values.
  const points = () => page.evaluate(() => Object.fromEntries(["chart-rate", "chart-compute", "chart-hops"].map((id) => {
    const d = document.getElementById(id);
    return [id, { points: Number(d.dataset.points || 0), series: Number(d.dataset.series || 0) }];
  })));
  const before = await until("chart points", 20000, async () => {
    const p = await points();
    return p["chart-hops"].series > 0 && p["chart-rate"].series > 0 ? p : null;
  });
  check(before !== null, "the rate and latency charts have series");
  const rates = await page.evaluate(() =>
    [...document.querySelectorAll("#nodes tbody tr[data-node]")].map((r) => Number(r.querySelector('[data-k="rate"]').textContent)));
  check(rates.some((r) => r > 10), `a node's rate is shown (${rates.join(", ")})`);
  const cpus = await page.evaluate(() =>
    [...document.querySelectorAll("#nodes tbody tr[data-node]")].map((r) => r.querySelector('[data-k="cpu"]').textContent));
  check(cpus.some((c) => Number(c) > 0), `a node's CPU share is shown (${cpus.join(", ")})`);

  // The predicted gesture changes as the user moves (the recording's gestures follow each other).
  const seen = new Set();
  const versions = new Set();
  const changed = await until("gesture changes", 30000, async () => {
    const g = await page.evaluate(() => {
      const card = document.querySelector('#predictions .pred[data-gesture]');
      return card ? { gesture: card.dataset.gesture, meta: card.querySelector('[data-k="meta"]').textContent } : null;
    });
    if (g && g.gesture !== "") seen.add(g.gesture);
    if (g) versions.add((g.meta.match(/model v(\d+)/) || [])[1]);
    return seen.size >= 3;
  });
  check(changed !== null, `the predicted gesture changes (seen: ${[...seen].join(", ")})`);
  const after = await until("more chart points", 15000, async () => {
    const p = await points();
    return before && p["chart-rate"].points > before["chart-rate"].points && p["chart-hops"].points > before["chart-hops"].points
      ? p : null;
  });
  check(after !== null, "the charts gain points as the graph runs");

  // An adaptation, the guard's verdict and a swap appear on the loop's timeline.
  const loop = await until("an adaptation and a swap", 120000, () => page.evaluate(() => {
    const kinds = new Set([...document.querySelectorAll("#events li")].map((li) => li.dataset.kind));
    const marks = new Set([...document.querySelectorAll("#timeline g")].map((g) => g.dataset.kind));
    return kinds.has("published") && kinds.has("swap") && marks.has("published") && marks.has("swap") ? [...kinds] : null;
  }));
  check(loop !== null, `an adaptation and a swap are on the timeline (${loop ? loop.join(", ") : "none"})`);
  const published = await page.evaluate(() => document.querySelector('#events li[data-kind="published"]')?.textContent || "");
  check(/held-out source .*%/.test(published) && /after [0-9.]+ s/.test(published), `the verdict has its numbers: ${published.slice(0, 160)}`);
  const accuracy = await page.evaluate(() => document.querySelectorAll("#accuracy tbody tr").length);
  check(accuracy >= 1, "served against static accuracy per session is shown");

  check(pageErrors.length === 0, `the page raised no error${pageErrors.length ? ": " + pageErrors.join("; ") : ""}`);

  // The screenshot (docs/operating.md shows it): once the charts hold 20 s, or at the stream's end.
  await until("20 s of charts", 40000, async () => ended !== null || (await points())["chart-rate"].points >= 20);
  await page.screenshot({ path: path.join(out, "monitor.png"), fullPage: true });
  console.log(`screenshot ${path.join(out, "monitor.png")}`);

  // When the graph ends, the page says so and keeps its last state.
  await until("the demo's end", 240000, () => ended !== null);
  const conn = await until("the page's end", 10000, () =>
    page.evaluate(() => (document.getElementById("conn").dataset.state === "ended" ? document.getElementById("conn").textContent : null)));
  check(conn !== null, `the page says the graph has ended (${conn})`);
  const kept = await page.evaluate(() => document.querySelectorAll("#nodes tbody tr[data-node]").length);
  check(kept === ids.length, "and still shows every node");
} catch (e) {
  failures.push(String(e && e.stack ? e.stack : e));
  console.error(e);
} finally {
  if (browser) await browser.close();
  if (ended === null) {
    // The graph ends by itself; wait for it, so that what it printed is there to read.
    await until("the demo's end", 240000, () => ended !== null);
    if (ended === null) demo.kill("SIGTERM");
  }
  writeFileSync(path.join(out, "demo.out"), stdout);
  writeFileSync(path.join(out, "demo.log"), stderr);
}
check(ended === 0, `the demo ended cleanly (exit ${ended})`);
if (failures.length) {
  console.error(`${failures.length} check(s) failed; the demo's log: ${path.join(out, "demo.log")}`);
  process.exit(1);
}
