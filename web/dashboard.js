// kneecosim dashboard page: follows the server's event stream (GET /events, Server-Sent
// Events) and draws what it carries. Read-only: the page never sends anything but GETs.
//
// Every stream (the first, and each after a reconnect) begins with every run's snapshot and
// history; until the first one arrives the page says it is waiting, never "No run seen yet".
//
// Events:
//   runs    [run, ...]: every run's snapshot (status, participants, step, rates, geometry, and
//           `last`, the newest complete row)
//   points  {run_id, points: [[step, t, left_q, left_qdot, right_q, right_qdot, crank_theta,
//           crank_omega], ...]}: new rows of a run, in step order
"use strict";

const runs = new Map();  // run_id -> {snapshot, rows: {t, left_q, ...} column arrays}
let selected = null;     // run id shown
let dirty = false;       // plots need new data
let updated = false;     // a `runs` event has come: the page knows which runs there are
const columns = ["step", "t", "left_q", "left_qdot", "right_q", "right_qdot", "crank_theta",
                 "crank_omega"];

function emptyRows() {
  const rows = {};
  for (const name of columns) rows[name] = [];
  return rows;
}

function runEntry(runId) {
  if (!runs.has(runId)) runs.set(runId, {snapshot: null, rows: emptyRows()});
  return runs.get(runId);
}

// ---- formatting

function fixed(x, digits) {
  return Number.isFinite(x) ? x.toFixed(digits) : "–";
}
function grouped(x) {
  return Number.isFinite(x) ? Math.round(x).toLocaleString("en-US") : "–";
}
function cell(row, text, className) {
  const td = document.createElement("td");
  td.textContent = text;
  if (className) td.className = className;
  row.appendChild(td);
  return td;
}

// ---- the runs table and the selected run's status

function renderRuns() {
  const body = document.querySelector("#runs tbody");
  body.replaceChildren();
  const all = [...runs.values()].filter((r) => r.snapshot);
  document.getElementById("waiting").hidden = updated;
  document.getElementById("no-runs").hidden = !updated || all.length > 0;
  if (document.getElementById("follow").checked && all.length > 0) {
    // The newest run still going on (the server lists runs in the order it first saw them),
    // else the newest: a dashboard started late sees every run at once.
    const going = ["stepping", "joining", "configured"];
    const active = all.filter((r) => going.includes(r.snapshot.status));
    const pool = active.length > 0 ? active : all;
    selected = pool[pool.length - 1].snapshot.run_id;
  }
  for (const {snapshot: s} of all) {
    const tr = document.createElement("tr");
    tr.dataset.runId = s.run_id;
    if (s.run_id === selected) tr.className = "selected";
    cell(tr, s.run_id);
    cell(tr, s.scenario || "?");
    cell(tr, s.status, "status-" + s.status);
    cell(tr, s.step_count > 0 ? `${s.step} / ${s.step_count}` : String(s.step));
    cell(tr, fixed(s.t_s, 3));
    cell(tr, grouped(s.steps_per_s));
    cell(tr, fixed(s.real_time_factor, 2));
    tr.addEventListener("click", () => {
      document.getElementById("follow").checked = false;
      select(s.run_id);
    });
    body.appendChild(tr);
  }
  renderSelected();
}

function select(runId) {
  if (selected !== runId) {
    selected = runId;
    dirty = true;
  }
  renderRuns();
}

function renderSelected() {
  const entry = selected && runs.get(selected);
  const main = document.getElementById("run");
  if (!entry || !entry.snapshot) {
    main.hidden = true;
    return;
  }
  main.hidden = false;
  const s = entry.snapshot;
  document.getElementById("run-id").textContent = s.run_id;
  document.getElementById("f-scenario").textContent =
      `${s.scenario || "?"} (${s.geometry.kinematics} pedal map, h = ${s.step_s} s)`;
  const status = document.getElementById("f-status");
  status.textContent = s.status;
  status.className = "status-" + s.status;
  document.getElementById("f-step").textContent =
      s.step_count > 0 ? `${s.step} of ${s.step_count}` : String(s.step);
  document.getElementById("f-t").textContent =
      `${fixed(s.t_s, 3)} s` + (s.t_end_s > 0 ? ` of ${s.t_end_s} s` : "");
  document.getElementById("f-rate").textContent = grouped(s.steps_per_s);
  document.getElementById("f-rtf").textContent = fixed(s.real_time_factor, 2) + " ×";
  // Filled by the waveform-iteration scheme once the wire carries it.
  document.getElementById("f-iterations").textContent =
      s.iterations_per_window == null ? "n/a" : fixed(s.iterations_per_window, 2);
  document.getElementById("f-reason").textContent = s.reason;

  const body = document.querySelector("#participants tbody");
  body.replaceChildren();
  for (const p of s.participants) {
    const tr = document.createElement("tr");
    tr.dataset.role = p.role;
    tr.dataset.phase = p.phase;
    tr.dataset.host = p.host;
    tr.dataset.pid = String(p.pid);
    cell(tr, p.role);
    cell(tr, p.host || "?");
    cell(tr, p.pid > 0 ? String(p.pid) : "?");
    cell(tr, p.addresses.length > 0 ? p.addresses.join(", ") : "–");
    cell(tr, p.phase, "phase-" + p.phase);
    cell(tr, String(p.last_step));
    body.appendChild(tr);
  }

  const last = document.getElementById("last");
  last.dataset.runId = s.run_id;
  last.dataset.status = s.status;
  if (s.last) {
    columns.forEach((name, i) => { last.dataset[camel(name)] = String(s.last[i]); });
  }
  drawFigure(s);
}

function camel(name) {
  return name.replace(/_([a-z])/g, (_, c) => c.toUpperCase());
}

// ---- the stick figure: both legs and the crank, seen from the side (x forward, y up)

// The leg of knee flexion q (rad; 0 = straight) with its hip at `hip`, reaching toward `pedal`:
// the hip-foot distance follows from the law of cosines, the foot lies on the line from the hip
// to the pedal, the knee in front. The gap foot-pedal (dashed) is the stretch of the cleat.
function legPoints(g, hip, pedal, q) {
  const l1 = g.thigh_length_m, l2 = g.shank_length_m;
  const gamma = Math.PI - q;  // interior knee angle
  const d = Math.sqrt(Math.max(1e-9, l1 * l1 + l2 * l2 - 2 * l1 * l2 * Math.cos(gamma)));
  const dx = pedal[0] - hip[0], dy = pedal[1] - hip[1];
  const n = Math.hypot(dx, dy) || 1;
  const u = [dx / n, dy / n];
  const foot = [hip[0] + d * u[0], hip[1] + d * u[1]];
  const cosAlpha = Math.min(1, Math.max(-1, (l1 * l1 + d * d - l2 * l2) / (2 * l1 * d)));
  const alpha = Math.acos(cosAlpha);
  const rotate = (a) => [u[0] * Math.cos(a) - u[1] * Math.sin(a),
                         u[0] * Math.sin(a) + u[1] * Math.cos(a)];
  const k1 = rotate(alpha), k2 = rotate(-alpha);
  const k = k1[0] >= k2[0] ? k1 : k2;  // the knee points forward
  return {knee: [hip[0] + l1 * k[0], hip[1] + l1 * k[1]], foot};
}

function drawFigure(s) {
  const canvas = document.getElementById("figure");
  const ctx = canvas.getContext("2d");
  ctx.clearRect(0, 0, canvas.width, canvas.height);
  const g = s.geometry;
  const caption = document.getElementById("figure-caption");
  caption.textContent = g.kinematics === "planar"
      ? "Planar leg map: hip, thigh, shank; the foot where the knee angle q puts it on the line " +
        "from the hip to its pedal; dashed: to the pedal (the cleat's stretch)."
      : "Schematic (cosine pedal map): each knee's angle drawn on the planar leg geometry; " +
        "dashed: the line to its pedal.";
  if (!s.last) return;
  const [, t, lq, , rq, , theta] = s.last;
  // World window (m) around the crank and hip.
  const xs = [-g.crank_radius_m, g.crank_radius_m, g.hip_x_m - 0.15, g.hip_x_m + g.thigh_length_m];
  const ys = [-g.crank_radius_m, g.crank_radius_m, g.hip_y_m + 0.1];
  const x0 = Math.min(...xs) - 0.1, x1 = Math.max(...xs) + 0.1;
  const y0 = Math.min(...ys) - 0.1, y1 = Math.max(...ys) + 0.05;
  const scale = Math.min(canvas.width / (x1 - x0), canvas.height / (y1 - y0));
  const px = (p) => [(p[0] - x0) * scale, canvas.height - (p[1] - y0) * scale];
  const line = (a, b, color, width, dash) => {
    ctx.beginPath();
    ctx.setLineDash(dash || []);
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.moveTo(...px(a));
    ctx.lineTo(...px(b));
    ctx.stroke();
    ctx.setLineDash([]);
  };
  const dot = (p, color, radius) => {
    ctx.beginPath();
    ctx.fillStyle = color;
    ctx.arc(...px(p), radius, 0, 2 * Math.PI);
    ctx.fill();
  };
  const label = (p, text, dx, dy) => {
    ctx.fillStyle = "#444";
    ctx.font = "12px system-ui, sans-serif";
    const [x, y] = px(p);
    ctx.fillText(text, x + dx, y + dy);
  };

  const centre = [0, 0];
  const hip = [g.hip_x_m, g.hip_y_m];
  const pedalLeft = [g.crank_radius_m * Math.cos(theta), g.crank_radius_m * Math.sin(theta)];
  const pedalRight = [-pedalLeft[0], -pedalLeft[1]];
  // Crank circle and arms.
  ctx.beginPath();
  ctx.strokeStyle = "#bbb";
  ctx.lineWidth = 1;
  ctx.arc(...px(centre), g.crank_radius_m * scale, 0, 2 * Math.PI);
  ctx.stroke();
  line(centre, pedalRight, "#999", 5);
  line(centre, pedalLeft, "#555", 5);
  dot(centre, "#333", 5);

  const legs = [
    {q: rq, pedal: pedalRight, color: "#f5a65b", name: "right"},  // far side first
    {q: lq, pedal: pedalLeft, color: "#1a5fb4", name: "left"},
  ];
  for (const leg of legs) {
    if (!Number.isFinite(leg.q)) continue;
    const {knee, foot} = legPoints(g, hip, leg.pedal, leg.q);
    line(hip, knee, leg.color, 7);
    line(knee, foot, leg.color, 6);
    line(foot, leg.pedal, leg.color, 1.5, [4, 3]);
    dot(knee, leg.color, 5);
    dot(foot, leg.color, 4);
    dot(leg.pedal, "#333", 4);
  }
  dot(hip, "#333", 6);
  label(hip, "hip", -30, -6);
  label(pedalLeft, "pedal", 8, 14);
  // The numbers in a block of their own, top left: beside the knees they overlap whenever the
  // two knees come close (the planar map, every half turn).
  const block = [
    `t = ${t.toFixed(3)} s`,
    `left knee q = ${Number.isFinite(lq) ? lq.toFixed(3) : "–"} rad`,
    `right knee q = ${Number.isFinite(rq) ? rq.toFixed(3) : "–"} rad`,
    `crank θ = ${(((theta % (2 * Math.PI)) + 2 * Math.PI) % (2 * Math.PI)).toFixed(2)} rad`,
  ];
  block.forEach((text, i) => label([x0 + 0.02, y1 - 0.03], text, 0, 15 * i));
}

// ---- plots (uPlot)

const plots = {};

function makePlots() {
  if (typeof uPlot === "undefined") {
    document.getElementById("plots-section").append(
        "uPlot is not installed (npm ci in web/, then rebuild): no plots.");
    return;
  }
  const width = Math.max(600, document.body.clientWidth - 60);
  const common = (title, yLabel, series) => ({
    title, width, height: 200,
    scales: {x: {time: false}},
    axes: [{label: "t (s)"}, {label: yLabel}],
    series: [{label: "t (s)"}, ...series],
    legend: {live: true},
  });
  plots.q = new uPlot(common("knee angles q", "rad", [
    {label: "left q", stroke: "#1a5fb4", width: 1.5},
    {label: "right q", stroke: "#e66100", width: 1.5},
  ]), [[], [], []], document.getElementById("plot-q"));
  plots.qdot = new uPlot(common("knee angular velocities q'", "rad/s", [
    {label: "left q'", stroke: "#1a5fb4", width: 1.5},
    {label: "right q'", stroke: "#e66100", width: 1.5},
  ]), [[], [], []], document.getElementById("plot-qdot"));
  plots.omega = new uPlot(common("crank angular velocity ω", "rad/s", [
    {label: "crank ω (rad/s)", stroke: "#26a269", width: 1.5},
  ]), [[], []], document.getElementById("plot-omega"));
}

function updatePlots() {
  requestAnimationFrame(updatePlots);
  if (!dirty || !plots.q) return;
  dirty = false;
  const entry = selected && runs.get(selected);
  const r = entry ? entry.rows : emptyRows();
  plots.q.setData([r.t, r.left_q, r.right_q]);
  plots.qdot.setData([r.t, r.left_qdot, r.right_qdot]);
  plots.omega.setData([r.t, r.crank_omega]);
}

// ---- the event stream

// The browser reconnects a broken stream by itself (after the `retry` the server sends, 1 s),
// but gives up for good when an answer is not an event stream (a dashboard restarting, a proxy):
// then a new one is opened, each second until one opens.
const kReconnectMs = 1000;

function connect() {
  const connection = document.getElementById("connection");
  const source = new EventSource("events");
  let fresh = true;  // the next `runs` event is this stream's first
  source.addEventListener("open", () => {
    fresh = true;
    connection.textContent = "live";
    connection.dataset.state = "open";
  });
  source.addEventListener("error", () => {
    connection.textContent = "disconnected, retrying…";
    connection.dataset.state = "error";
    if (source.readyState === EventSource.CLOSED) setTimeout(connect, kReconnectMs);
  });
  source.addEventListener("runs", (event) => {
    if (fresh) {
      // A (re)connected stream starts with each run's whole history again: the rows go only
      // now, with the new ones on their way, so that the plots never show an empty run.
      for (const entry of runs.values()) entry.rows = emptyRows();
      dirty = true;
      fresh = false;
    }
    for (const snapshot of JSON.parse(event.data)) runEntry(snapshot.run_id).snapshot = snapshot;
    updated = true;
    renderRuns();
  });
  source.addEventListener("points", (event) => {
    const {run_id: runId, points} = JSON.parse(event.data);
    const rows = runEntry(runId).rows;
    for (const point of points) columns.forEach((name, i) => rows[name].push(point[i]));
    if (runId === selected) dirty = true;
  });
}

document.getElementById("follow").addEventListener("change", renderRuns);
makePlots();
connect();
requestAnimationFrame(updatePlots);
// For tests and scripts: the rows received so far, by run.
window.kneecosimDashboard = {runs, columns};
