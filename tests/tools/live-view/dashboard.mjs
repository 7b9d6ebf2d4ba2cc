// The dashboard of `swarm-gs serve` in a real browser: Debian's Chromium, headless, driven by
// playwright-core (pointed at /usr/bin/chromium: nothing is downloaded). Prints one JSON summary.
//
//   node dashboard.mjs DASHBOARD_URL --vehicles N --screenshot FILE.png
//   node dashboard.mjs DASHBOARD_URL --lag SECONDS
//
// With --lag, the page only listens: for SECONDS it measures, for every vehicle of every state
// message, how long after the vehicle stamped its latest telemetry (stamp_ns, the wall clock at
// speed 1) the page had it. The state is sampled at --scene-hz, so this includes up to one period.
//
// With the page opened on the URL that carries the token, it waits for the N vehicles, selects
// them all, arms them and takes them off (each confirmed in the page's dialog), waits until every
// row shows the vehicle in the air, and takes a screenshot. Then a second page without the token
// is checked to be read-only: its buttons are disabled and a command it sends anyway is refused.
import process from "node:process";

import { chromium } from "playwright-core";

const args = process.argv.slice(2);
const url = args[0];
const opt = (name, fallback) => (args.includes(name) ? args[args.indexOf(name) + 1] : fallback);
const vehicles = Number(opt("--vehicles", 3));
const screenshot = opt("--screenshot", "");
const lagSeconds = Number(opt("--lag", 0));
if (!url || !(vehicles > 0)) {
  console.error("usage: dashboard.mjs DASHBOARD_URL --vehicles N --screenshot FILE.png");
  process.exit(2);
}

const out = { steps: [], rows_before: [], rows_after: [], answers: [], canvas_changed: null,
  read_only: null, error: null };
const step = (name) => out.steps.push(name);

async function rows(page) {
  return page.$$eval("#vehicles tbody tr", (trs) => trs.map((tr) => ({
    id: Number(tr.dataset.id),
    mode: tr.dataset.mode,
    state: tr.dataset.state,
    position_m: tr.querySelector("td.position").textContent.trim().split(/\s+/).map(Number),
  })));
}

async function command(page, kind, expectAnswers) {
  await page.click(`#commands button[data-kind="${kind}"]`);
  await page.click("#confirm-ok");
  await page.waitForFunction((n) => document.querySelectorAll("#answers li").length >= n,
    expectAnswers, { timeout: 20000 });
  step(`${kind} answered`);
}

const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
async function measureLag(page) {
  return page.evaluate((seconds) => new Promise((resolve) => {
    const lags = [];
    let states = 0;
    const ws = new WebSocket(`ws://${location.host}/ws`);
    ws.onmessage = (e) => {
      const m = JSON.parse(e.data);
      if (m.op !== "state") return;
      const now = (performance.timeOrigin + performance.now()) * 1e6;
      ++states;
      for (const v of m.vehicles) if (v.stamp_ns) lags.push((now - Number(v.stamp_ns)) / 1e6);
    };
    setTimeout(() => {
      ws.close();
      lags.sort((a, b) => a - b);
      const at = (p) => (lags.length ? lags[Math.min(lags.length - 1, Math.floor(p * lags.length))] : null);
      resolve({ states, samples: lags.length, p50: at(0.5), p99: at(0.99), max: at(1) });
    }, seconds * 1000);
  }), lagSeconds);
}

try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 800 } });
  await page.goto(url);
  if (lagSeconds > 0) {
    out.lag_ms = await measureLag(page);
    throw null;  // nothing else to do: straight to the summary
  }
  await page.waitForFunction((n) => document.querySelectorAll("#vehicles tbody tr").length >= n &&
    [...document.querySelectorAll("#vehicles tbody tr")].every((tr) => tr.dataset.mode !== "unknown"),
  vehicles, { timeout: 30000 });
  step("vehicles shown");
  out.rows_before = await rows(page);
  out.access = await page.$eval("#access", (e) => e.dataset.access);
  const mapBefore = await page.$eval("#map", (c) => c.toDataURL());

  await page.check("#select-all");
  await command(page, "arm", vehicles);
  await command(page, "takeoff", 2 * vehicles);
  out.answers = await page.$$eval("#answers li", (lis) => lis.map((li) => ({
    vehicle: Number(li.dataset.vehicle), result: li.dataset.result, text: li.textContent,
  })));

  // In the air: every row says so, and the map has moved with them.
  await page.waitForFunction(() => [...document.querySelectorAll("#vehicles tbody tr")].every((tr) =>
    ["takeoff", "hold"].includes(tr.dataset.mode) &&
    Number(tr.querySelector("td.position").textContent.trim().split(/\s+/)[2]) > 0.5),
  null, { timeout: 30000 });
  step("vehicles airborne");
  out.rows_after = await rows(page);
  out.canvas_changed = (await page.$eval("#map", (c) => c.toDataURL())) !== mapBefore;
  if (screenshot) await page.screenshot({ path: screenshot });

  // Without the token: read-only.
  const plain = await browser.newPage();
  await page.waitForTimeout(0);
  await plain.goto(url.replace(/[?&]token=[^&]*/, ""));
  await plain.waitForSelector("#vehicles tbody tr");
  const disabled = await plain.$$eval("#commands button", (bs) => bs.every((b) => b.disabled));
  const refusal = await plain.evaluate(() => new Promise((resolve) => {
    const ws = new WebSocket(`ws://${location.host}/ws`);
    ws.onopen = () => ws.send(JSON.stringify({ op: "command", request: 1, kind: "land",
      vehicles: [1] }));
    ws.onmessage = (e) => {
      const m = JSON.parse(e.data);
      if (m.op === "refused") resolve(m);
    };
    setTimeout(() => resolve(null), 5000);
  }));
  out.read_only = { access: await plain.$eval("#access", (e) => e.dataset.access),
    buttons_disabled: disabled, refusal };
  step("read-only checked");
} catch (e) {
  if (e !== null) out.error = String(e.message ?? e);
} finally {
  await browser.close();
}
console.log(JSON.stringify(out));
