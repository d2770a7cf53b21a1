// Headless Chromium on the dashboard's page (tests/dashboard/dashboard_test.sh, case browser).
//   node browser_test.mjs WEB_SOURCE_DIR URL RUN_ID OUT_JSON SCREENSHOT_PNG
// Loads the page, prints "page loaded" once its event stream is open (the driver then starts
// the run), waits until the page lists the run's three participants stepping, then until the
// run is done and its last row is in; writes what the page showed to OUT_JSON and a screenshot.
// Debian's /usr/bin/chromium, driven by puppeteer-core from WEB_SOURCE_DIR/node_modules: no
// browser is downloaded. Every wait has a timeout; the browser is closed on every path.
import {createRequire} from "node:module";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";

const [webSource, url, runId, outJson, screenshotPath] = process.argv.slice(2);
if (!screenshotPath) {
  console.error("usage: browser_test.mjs WEB_SOURCE_DIR URL RUN_ID OUT_JSON SCREENSHOT_PNG");
  process.exit(64);
}
const require = createRequire(path.join(webSource, "package.json"));
const puppeteer = require("puppeteer-core");

const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), "kneecosim-chromium-"));
const browser = await puppeteer.launch({
  executablePath: "/usr/bin/chromium",
  headless: true,
  userDataDir,
  timeout: 60000,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
let status = 1;
try {
  const page = await browser.newPage();
  await page.setViewport({width: 1280, height: 1100});
  page.on("pageerror", (error) => console.error("page error:", error.message));
  await page.goto(url, {waitUntil: "load", timeout: 30000});
  await page.waitForFunction(
      () => document.getElementById("connection").dataset.state === "open", {timeout: 30000});
  if (!(await page.evaluate(() => typeof uPlot === "function"))) throw new Error("uPlot not loaded");
  console.log("page loaded");

  // The run's three participants, stepping, in the participants table.
  const stepping = await page.waitForFunction((id) => {
    const last = document.getElementById("last");
    if (last.dataset.runId !== id) return null;
    const rows = [...document.querySelectorAll("#participants tbody tr")];
    if (rows.length !== 3 || !rows.every((r) => r.dataset.phase === "stepping")) return null;
    return {
      participants: rows.map((r) => ({role: r.dataset.role, host: r.dataset.host,
                                      pid: Number(r.dataset.pid)})),
      status: document.getElementById("f-status").textContent,
      step: Number(last.dataset.step),
    };
  }, {timeout: 60000, polling: 50}, runId);
  const live = await stepping.jsonValue();
  console.log(`stepping: ${JSON.stringify(live)}`);
  if (live.status !== "stepping") throw new Error(`status ${live.status} while stepping`);

  // Done, and the last row (step_count) in. The record topics are read BEST_EFFORT: should a
  // role's last batch be lost, the page's last row stays short of step_count (checked by the
  // driver: within one batch).
  await page.waitForFunction((id) => {
    const last = document.getElementById("last");
    return last.dataset.runId === id && last.dataset.status === "done";
  }, {timeout: 90000, polling: 100}, runId);
  try {
    await page.waitForFunction((id) => {
      const run = window.kneecosimDashboard.runs.get(id);
      return run && run.snapshot.step_count > 0 &&
             Number(document.getElementById("last").dataset.step) === run.snapshot.step_count;
    }, {timeout: 5000, polling: 100}, runId);
  } catch (error) {
    console.log("the last row never came (a BEST_EFFORT record batch lost?)");
  }
  const shown = await page.evaluate((id) => {
    const last = {...document.getElementById("last").dataset};
    const rows = window.kneecosimDashboard.runs.get(id).rows;
    const n = rows.step.length;
    const samples = [];
    for (const i of [0, Math.floor(n / 4), Math.floor(n / 2), Math.floor((3 * n) / 4), n - 1]) {
      if (i < 0 || i >= n) continue;
      const sample = {};
      for (const name of window.kneecosimDashboard.columns) sample[name] = String(rows[name][i]);
      samples.push(sample);
    }
    return {
      last: {step: last.step, t: last.t, left_q: last.leftQ, left_qdot: last.leftQdot,
             right_q: last.rightQ, right_qdot: last.rightQdot, crank_theta: last.crankTheta,
             crank_omega: last.crankOmega},
      samples,
      plotted_rows: n,
      rate: document.getElementById("f-rate").textContent,
      iterations: document.getElementById("f-iterations").textContent,
    };
  }, runId);
  console.log(`done: ${shown.plotted_rows} rows plotted, steps/s ${shown.rate}, last ` +
              JSON.stringify(shown.last));
  if (shown.plotted_rows < 100) throw new Error(`only ${shown.plotted_rows} rows plotted`);
  if (!(Number(shown.iterations) >= 1)) throw new Error(`iterations per window: ${shown.iterations}`);

  // Read-only: anything but GET is refused.
  const post = await fetch(new URL("events", url), {method: "POST"});
  if (post.status < 400) throw new Error(`POST /events answered ${post.status}`);

  await page.screenshot({path: screenshotPath, fullPage: true});
  fs.writeFileSync(outJson, JSON.stringify({participants: live.participants, ...shown}, null, 1));
  status = 0;
} catch (error) {
  console.error(`browser test: ${error.message}`);
} finally {
  await browser.close();
  fs.rmSync(userDataDir, {recursive: true, force: true});
}
process.exit(status);
