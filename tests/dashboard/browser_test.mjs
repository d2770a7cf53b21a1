// Headless Chromium on the dashboard's page (tests/dashboard/dashboard_test.sh, cases browser,
// browser_late, browser_several, browser_slow).
//   node browser_test.mjs WEB_SOURCE_DIR URL RUN_IDS OUT_JSON SCREENSHOT_PNG [CASE]
// RUN_IDS: the runs the page must show, comma-separated, oldest first; the page must follow the
// last (the newest). URL "@FILE": the browser starts at once and opens the page when FILE holds
// the URL (the driver writes it once the late dashboard lists the run stepping).
// CASE:
//   browser  (default) the page open before the runs: prints "page loaded" once its event
//            stream is open (the driver then starts the runs)
//   late     the run steps when the page is opened: the page must list it stepping with its
//            three participants within kLateBoundMs of the navigation
//   several  as browser, with two runs: the page lists both and follows the newest
//   slow     as browser, the page on a 6x slower CPU and a slow network (64 KB/s, 200 ms)
// In every case the page must never show "No run seen yet" once it listed a run (late: never),
// must reach done for every run, and its rows are written to OUT_JSON for the driver to compare
// with each run's trajectory.csv. Debian's /usr/bin/chromium, driven by puppeteer-core from
// WEB_SOURCE_DIR/node_modules: no browser is downloaded. Every wait has a timeout; the browser
// is closed on every path.
import {createRequire} from "node:module";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";

const [webSource, urlArg, runIdList, outJson, screenshotPath, testCase = "browser"] =
    process.argv.slice(2);
if (!screenshotPath || !["browser", "late", "several", "slow"].includes(testCase)) {
  console.error("usage: browser_test.mjs WEB_SOURCE_DIR URL RUN_IDS OUT_JSON SCREENSHOT_PNG " +
                "[browser|late|several|slow]");
  process.exit(64);
}
const runIds = runIdList.split(",");
const newest = runIds[runIds.length - 1];
const slow = testCase === "slow";
// A late page lists the run stepping this soon after its navigation began (measured on the
// loaded 2-core VM: 0.4-1.2 s; before the page's files went uncompressed, 0.7-1.5 s).
const kLateBoundMs = 10000;
const scale = slow ? 4 : 1;  // the slow browser's waits

const require = createRequire(path.join(webSource, "package.json"));
const puppeteer = require("puppeteer-core");

// Waits up to `ms` for FILE to hold a URL.
async function urlFromFile(file, ms) {
  const deadline = Date.now() + ms;
  for (;;) {
    const text = fs.existsSync(file) ? fs.readFileSync(file, "utf8").trim() : "";
    if (text) return text;
    if (Date.now() > deadline) throw new Error(`no URL in ${file} after ${ms} ms`);
    await new Promise((resolve) => setTimeout(resolve, 20));
  }
}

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
  // From the document's start: every time "No run seen yet" is visible, whether a run had been
  // listed before (a MutationObserver misses no flash that a poll would).
  await page.evaluateOnNewDocument(() => {
    window.kneecosimMonitor = {noRunsShown: [], listed: false};
    const check = () => {
      const listed = document.querySelectorAll("#runs tbody tr").length > 0;
      const noRuns = document.getElementById("no-runs");
      const monitor = window.kneecosimMonitor;
      if (noRuns && !noRuns.hidden) {
        const connection = document.getElementById("connection");
        monitor.noRunsShown.push({after_a_run: monitor.listed, ms: Math.round(performance.now()),
                                  connection: connection ? connection.dataset.state : "?"});
      }
      monitor.listed = monitor.listed || listed;
    };
    new MutationObserver(check).observe(document, {subtree: true, childList: true,
                                                   attributes: true, attributeFilter: ["hidden"]});
  });
  if (slow) {
    await page.emulateCPUThrottling(6);
    await page.emulateNetworkConditions({download: 64 * 1024, upload: 32 * 1024, latency: 200});
  }
  const url = urlArg.startsWith("@") ? await urlFromFile(urlArg.slice(1), 120000) : urlArg;
  const navigation = Date.now();
  await page.goto(url, {waitUntil: "load", timeout: 30000 * scale});
  if (testCase !== "late") {
    await page.waitForFunction(
        () => document.getElementById("connection").dataset.state === "open",
        {timeout: 30000 * scale});
    console.log("page loaded");
  }
  if (!(await page.evaluate(() => typeof uPlot === "function"))) throw new Error("uPlot not loaded");

  // The newest run's three participants, stepping, in the participants table: the page follows
  // it, and lists every run.
  const stepping = await page.waitForFunction((id, ids) => {
    const last = document.getElementById("last");
    if (last.dataset.runId !== id || document.getElementById("run-id").textContent !== id) {
      return null;
    }
    const rows = [...document.querySelectorAll("#participants tbody tr")];
    if (rows.length !== 3 || !rows.every((r) => r.dataset.phase === "stepping")) return null;
    const listed = [...document.querySelectorAll("#runs tbody tr")].map((r) => r.dataset.runId);
    if (!ids.every((other) => listed.includes(other))) return null;
    return {
      participants: rows.map((r) => ({role: r.dataset.role, host: r.dataset.host,
                                      pid: Number(r.dataset.pid)})),
      status: document.getElementById("f-status").textContent,
      step: Number(last.dataset.step),
      listed,
    };
  }, {timeout: (testCase === "late" ? kLateBoundMs : 60000 * scale), polling: 50}, newest, runIds);
  const live = await stepping.jsonValue();
  const steppingMs = Date.now() - navigation;
  console.log(`stepping ${steppingMs} ms after the navigation: ${JSON.stringify(live)}`);
  if (live.status !== "stepping") throw new Error(`status ${live.status} while stepping`);
  if (live.listed.join(",") !== runIds.join(",")) {
    throw new Error(`runs listed ${live.listed.join(",")}, expected ${runIds.join(",")} (oldest first)`);
  }

  // Every run done, its last row (step_count) in, and the page still on the newest. The record
  // topics are read BEST_EFFORT: should a role's last batch be lost, a run's last row stays short
  // of step_count (checked by the driver: within one batch).
  await page.waitForFunction((ids) => ids.every((id) => {
    const run = window.kneecosimDashboard.runs.get(id);
    return run && run.snapshot && run.snapshot.status === "done";
  }), {timeout: 90000 * scale, polling: 100}, runIds);
  try {
    await page.waitForFunction((ids) => ids.every((id) => {
      const s = window.kneecosimDashboard.runs.get(id).snapshot;
      return s.step_count > 0 && s.last && s.last[0] === s.step_count;
    }), {timeout: 5000 * scale, polling: 100}, runIds);
  } catch (error) {
    console.log("a last row never came (a BEST_EFFORT record batch lost?)");
  }
  const shown = await page.evaluate((ids) => {
    const names = window.kneecosimDashboard.columns;
    const asRow = (values) => Object.fromEntries(names.map((name, i) => [name, String(values[i])]));
    const runs = ids.map((id) => {
      const {snapshot, rows} = window.kneecosimDashboard.runs.get(id);
      const n = rows.step.length;
      const samples = [];
      for (const i of [0, Math.floor(n / 4), Math.floor(n / 2), Math.floor((3 * n) / 4), n - 1]) {
        if (i >= 0 && i < n) samples.push(asRow(names.map((name) => rows[name][i])));
      }
      return {run_id: id, last: asRow(snapshot.last), samples, plotted_rows: n};
    });
    const last = document.getElementById("last").dataset;
    return {
      runs,
      selected: document.getElementById("run-id").textContent,
      selected_last_step: last.step,
      selected_status: last.status,
      rate: document.getElementById("f-rate").textContent,
      iterations: document.getElementById("f-iterations").textContent,
      no_runs_shown: window.kneecosimMonitor.noRunsShown,
    };
  }, runIds);
  for (const run of shown.runs) {
    console.log(`${run.run_id} done: ${run.plotted_rows} rows plotted, last ${JSON.stringify(run.last)}`);
    if (run.plotted_rows < 100) throw new Error(`${run.run_id}: only ${run.plotted_rows} rows plotted`);
  }
  if (shown.selected !== newest || shown.selected_status !== "done") {
    throw new Error(`the page shows ${shown.selected} (${shown.selected_status}), expected the ` +
                    `newest run ${newest} done`);
  }
  if (shown.selected_last_step !== shown.runs[shown.runs.length - 1].last.step) {
    throw new Error(`the page's last row is step ${shown.selected_last_step}, its data's ` +
                    `${shown.runs[shown.runs.length - 1].last.step}`);
  }
  // "No run seen yet" is true only while the page knows no run; a late page knew one at once.
  const wrong = shown.no_runs_shown.filter((s) => s.after_a_run || testCase === "late");
  if (wrong.length > 0) {
    throw new Error(`the page showed "No run seen yet" with a run on the domain: ${JSON.stringify(wrong)}`);
  }
  if (!(Number(shown.iterations) >= 1)) throw new Error(`iterations per window: ${shown.iterations}`);

  // Read-only: anything but GET is refused.
  const post = await fetch(new URL("events", url), {method: "POST"});
  if (post.status < 400) throw new Error(`POST /events answered ${post.status}`);

  await page.screenshot({path: screenshotPath, fullPage: true});
  fs.writeFileSync(outJson, JSON.stringify({participants: live.participants, stepping_ms: steppingMs,
                                            ...shown}, null, 1));
  status = 0;
} catch (error) {
  console.error(`browser test (${testCase}): ${error.message}`);
} finally {
  await browser.close();
  fs.rmSync(userDataDir, {recursive: true, force: true});
}
process.exit(status);
