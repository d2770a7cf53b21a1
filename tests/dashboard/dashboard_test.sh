#!/bin/bash
# `kneecosim dashboard` tests.
#   dashboard_test.sh BIN_DIR SCENARIO_DIR WEB_SOURCE_DIR WEB_BUILD_DIR DOMAIN CASE
# BIN_DIR holds kneecosim and the four kneecosim-* executables; WEB_SOURCE_DIR is web/ (its
# node_modules has puppeteer-core), WEB_BUILD_DIR the folder the dashboard serves; DOMAIN is a
# DDS domain id of this test alone. Cases:
#   browser    the dashboard on a free port, headless Chromium (puppeteer-core) on its page, then
#              a live `kneecosim run scenarios/pedaling.toml`: the page lists the run's three
#              participants stepping (host and pid as in run.json), reaches "done", and the rows
#              it received (its last one, step 10000 or within one BEST_EFFORT record batch of
#              it, and samples of its plot data) equal the
#              run's trajectory.csv rows of those steps; a POST is refused; a screenshot is saved
#              (to $KNEECOSIM_DASHBOARD_SCREENSHOT if set, else into the test's folder).
#              Skipped (exit 77) without /usr/bin/chromium, node or web/node_modules.
#   bad_input  a bad --port, a port in use, a bad --bind, an address not of this host, a bad
#              --plot-every: exit 2, one line naming the option; the running dashboard answers
#              GET, refuses POST, and exits 0 on SIGTERM
#   late       two paced runs, the second started while the first steps, and only then the
#              dashboard (issue 19 item 6): it lists both, oldest first (the newest is the one the
#              page follows), each with its participants; once both are done, each one's steps/s
#              is within 30 % of its run.json (or not measured: null, never 0), and so is the
#              real-time factor
# Every child is killed by the EXIT trap; every wait is bounded.
set -uo pipefail
here=$(dirname "$(realpath "${BASH_SOURCE[0]}")")
# shellcheck source=../lib/test_lib.sh
source "$here/../lib/test_lib.sh"

if [[ $# -lt 6 ]]; then
  echo "usage: $0 BIN_DIR SCENARIO_DIR WEB_SOURCE_DIR WEB_BUILD_DIR DOMAIN CASE" >&2
  exit 64
fi
bin=$(realpath "$1")
scenarios=$(realpath "$2")
web_source=$(realpath "$3")
web_build=$4
domain=$5
case_name=$6
run_id="dashboard-test-$domain-$$"

# Starts `kneecosim dashboard` in the background on a free port (--port 0) with extra options
# "$@"; sets dashboard_pid and url (from the line it prints once it listens).
start_dashboard() {
  "$bin/kneecosim" dashboard --domain "$domain" --port 0 "$@" >"$work/dashboard.out" \
    2>"$work/dashboard.log" &
  dashboard_pid=$!
  pids+=("$dashboard_pid")
  wait_for_text "$work/dashboard.out" "dashboard: serving http" 30
  url=$(sed -n 's|^dashboard: serving \(http://[^ ]*\) .*|\1|p' "$work/dashboard.out")
  [[ -n $url ]] || fail "no URL in: $(cat "$work/dashboard.out")"
}

# SIGTERM to the dashboard: it stops serving and exits 0 within 10 s.
stop_dashboard() {
  kill -TERM "$dashboard_pid"
  local status=0
  wait_for "$dashboard_pid" 10 || status=$?
  [[ $status -eq 0 ]] || fail "the dashboard exited $status on SIGTERM, expected 0"
  grep -q "dashboard: stopped" "$work/dashboard.log" || fail "the dashboard did not say it stopped"
}

# Runs `kneecosim dashboard ARGS...` expecting exit 2 and one line on stderr containing TEXT.
expect_bad_input() {
  local text=$1
  shift
  local status=0
  timeout 30 "$bin/kneecosim" dashboard --domain "$domain" "$@" >"$work/bad.out" 2>"$work/bad.err" ||
    status=$?
  [[ $status -eq 2 ]] || fail "dashboard $* exited $status, expected 2: $(cat "$work/bad.err")"
  [[ $(wc -l <"$work/bad.err") -eq 1 ]] ||
    fail "dashboard $*: expected one line on stderr, got: $(cat "$work/bad.err")"
  grep -q -- "$text" "$work/bad.err" ||
    fail "dashboard $*: '$text' not in: $(cat "$work/bad.err")"
  echo "ok: dashboard $* -> exit 2: $(cat "$work/bad.err")"
}

case $case_name in
  browser)
    chromium=/usr/bin/chromium
    if [[ ! -x $chromium ]]; then
      echo "SKIPPED: $chromium is missing (apt-get install chromium; scripts/install-deps.sh does)"
      exit 77
    fi
    if ! command -v node >/dev/null || [[ ! -d $web_source/node_modules/puppeteer-core ]]; then
      echo "SKIPPED: node or $web_source/node_modules/puppeteer-core is missing (npm ci in web/)"
      exit 77
    fi
    if [[ ! -f $web_build/uPlot.iife.min.js ]]; then
      echo "SKIPPED: $web_build/uPlot.iife.min.js is missing (npm ci in web/, then configure again)"
      exit 77
    fi
    start_work
    screenshot=${KNEECOSIM_DASHBOARD_SCREENSHOT:-$work/dashboard.png}
    start_dashboard
    echo "dashboard at $url"
    node "$here/browser_test.mjs" "$web_source" "$url" "$run_id" "$work/page.json" \
      "$screenshot" >"$work/browser.log" 2>&1 &
    browser_pid=$!
    pids+=("$browser_pid")
    wait_for_text "$work/browser.log" "page loaded" 60
    # Paced at 2x real time (5 s): unpaced, waveform iteration runs it in a fraction of a second.
    "$bin/kneecosim" run "$scenarios/pedaling.toml" --transport dds --domain "$domain" \
      --run-id "$run_id" --no-plots --out "$work/run" --pace 2 >"$work/run.log" 2>&1 &
    run_pid=$!
    pids+=("$run_pid")
    wait_for "$run_pid" 120 || fail "the run failed or timed out"
    wait_for "$browser_pid" 120 || fail "the browser test failed or timed out"
    cat "$work/browser.log"
    python3 - "$work/page.json" "$work/run/trajectory.csv" "$work/run/run.json" <<'EOF' ||
import csv, json, sys
page = json.load(open(sys.argv[1]))
rows = list(csv.DictReader(open(sys.argv[2])))
run = json.load(open(sys.argv[3]))
failures = []
# The participants the page listed while the run was stepping, against run.json.
listed = {p["role"]: p for p in page["participants"]}
recorded = run["participants"]
recorded = {p["role"]: p for p in recorded} if isinstance(recorded, list) else recorded
for role in ("left_leg", "right_leg", "crank"):
    if role not in listed:
        failures.append(f"{role} not listed by the page")
        continue
    for key in ("host", "pid"):
        if str(listed[role][key]) != str(recorded[role][key]):
            failures.append(f"{role} {key}: page {listed[role][key]}, run.json {recorded[role][key]}")
# Every row the page received that we sampled equals trajectory.csv's row of its step, exactly.
columns = ("left_q", "left_qdot", "right_q", "right_qdot", "crank_theta", "crank_omega")
samples = [page["last"]] + page["samples"]
for sample in samples:
    step = int(sample["step"])
    row = rows[step]
    if abs(float(row["t"]) - float(sample["t"])) > 1e-12:
        failures.append(f"step {step}: t page {sample['t']} csv {row['t']}")
    for column in columns:
        if float(sample[column]) != float(row[column]):
            failures.append(f"step {step} {column}: page {sample[column]} csv {row[column]}")
# The state topics are read BEST_EFFORT: a lost last window (100 steps) is tolerated.
if not len(rows) - 1 - 100 <= int(page["last"]["step"]) <= len(rows) - 1:
    failures.append(f"last row on the page is step {page['last']['step']}, the run has {len(rows) - 1}")
# Iterations per window as the page counted them from the waveform samples it saw, against the
# orchestrator's count (a lost BEST_EFFORT sample can lower the page's by a little).
mean = run["scheme"]["iterations_per_window_mean"]
if abs(float(page["iterations"]) - mean) > 0.5:
    failures.append(f"iterations per window: page {page['iterations']}, run.json {mean}")
if failures:
    print("\n".join(failures))
    sys.exit(1)
print(f"ok: {len(samples)} rows of the page equal trajectory.csv (last: step {page['last']['step']}, "
      f"left_q {page['last']['left_q']}); participants' host and pid equal run.json")
EOF
      fail "the page's values differ from the run's"
    echo "screenshot: $screenshot"
    stop_dashboard
    ;;
  late)
    start_work
    # Run A: pedaling, 10 s at pace 2 (5 s of wall time); run B: the paper scenario, started
    # once A steps; the dashboard once B steps too.
    "$bin/kneecosim" run "$scenarios/pedaling.toml" --domain "$domain" --no-plots --pace 2 \
      --out "$work/a" >"$work/a.log" 2>&1 &
    a_pid=$!
    pids+=("$a_pid")
    wait_for_text "$work/a.log" "all joined and matched" 30
    wait_for_rows "$work/a/trajectory.csv.partial" 1000 30
    "$bin/kneecosim" run "$scenarios/paper.toml" --domain "$domain" --no-plots --pace 2 \
      --out "$work/b" >"$work/b.log" 2>&1 &
    b_pid=$!
    pids+=("$b_pid")
    wait_for_text "$work/b.log" "all joined and matched" 30
    a_id=$(sed -n 's/^kneecosim-orchestrator: run \([^ ]*\) .*/\1/p' "$work/a.log")
    b_id=$(sed -n 's/^kneecosim-orchestrator: run \([^ ]*\) .*/\1/p' "$work/b.log")
    start_dashboard
    # Both listed and stepping, oldest first, each with its three participants.
    deadline=$((SECONDS + 20))
    until order=$(curl -s --max-time 5 "${url}api/runs" | python3 -c '
import json, sys
runs = json.load(sys.stdin)
print(" ".join(r["run_id"] for r in runs if r["status"] == "stepping" and len(r["participants"]) == 3))
') && [[ $order == "$a_id $b_id" ]]; do
      ((SECONDS >= deadline)) && fail "the late dashboard lists '$order', expected '$a_id $b_id' stepping"
      sleep 0.2
    done
    echo "ok: a late dashboard lists both runs stepping, oldest first: $order"
    wait_for "$a_pid" 30 || fail "run A failed: $(tail -3 "$work/a.log")"
    wait_for "$b_pid" 30 || fail "run B failed: $(tail -3 "$work/b.log")"
    cat >"$work/rates.py" <<'EOF'
import json, sys
runs = {r["run_id"]: r for r in json.load(open(sys.argv[1]))}
failures = []
for path in sys.argv[2:]:
    record = json.load(open(path))
    page = runs.get(record["run_id"])
    if page is None or page["status"] != "done":
        failures.append(f"{record['run_id']}: not done on the dashboard yet")
        continue
    rate, truth = page["steps_per_s"], record["steps_per_second"]
    if rate is not None and not abs(rate - truth) <= 0.3 * truth:
        failures.append(f"{record['run_id']}: {rate} steps/s on the dashboard, {truth} in run.json")
    factor = page["real_time_factor"]
    if (rate is None) != (factor is None) or (
            factor is not None and not abs(factor - truth / 1000) <= 0.3 * truth / 1000):
        failures.append(f"{record['run_id']}: real-time factor {factor}, run.json {truth / 1000}")
    print(f"{record['run_id']}: dashboard {rate} steps/s, run.json {truth:.0f}")
if failures:
    print("\n".join(failures))
    sys.exit(1)
EOF
    deadline=$((SECONDS + 20))
    until curl -s --max-time 5 "${url}api/runs" >"$work/runs.json" &&
      python3 "$work/rates.py" "$work/runs.json" "$work/a/run.json" "$work/b/run.json" \
        >"$work/rates.log" 2>&1; do
      ((SECONDS >= deadline)) && fail "after both runs: $(cat "$work/rates.log")"
      sleep 0.2
    done
    cat "$work/rates.log"
    stop_dashboard
    ;;
  bad_input)
    start_work
    expect_bad_input "--port 70000" --port 70000
    expect_bad_input "--port abc" --port abc
    expect_bad_input "--port -1" --port=-1
    expect_bad_input "--bind 300.1.2.3" --bind 300.1.2.3
    expect_bad_input "--bind localhost" --bind localhost
    # TEST-NET-1 (RFC 5737): an address of no host here; binding it sends nothing anywhere.
    expect_bad_input "not an address of this host" --port 0 --bind 192.0.2.1
    expect_bad_input "--plot-every 0" --plot-every 0
    start_dashboard
    port=${url##*:}
    port=${port%/}
    expect_bad_input "the port is in use" --port "$port"
    # The first dashboard still serves, GET only.
    [[ $(curl -s -o /dev/null -w '%{http_code}' --max-time 10 "${url}api/runs") == 200 ]] ||
      fail "GET /api/runs of the running dashboard failed"
    # Every other method: 405 at once, with or without a body (issue 19 item 6: a POST without
    # one got no answer at all).
    for request in "-X POST" "-d x=1" "-X PUT" "-X DELETE" "-X PATCH"; do
      # shellcheck disable=SC2086 # the method's curl arguments
      code=$(curl -s -o /dev/null -w '%{http_code}' --max-time 5 $request "${url}api/runs")
      [[ $code == 405 ]] || fail "curl $request /api/runs answered $code, expected 405"
    done
    allow=$(curl -s -D - -o /dev/null --max-time 5 -X POST "${url}events" | tr -d '\r' |
      sed -n 's/^Allow: //p')
    [[ $allow == "GET, HEAD" ]] || fail "405 without 'Allow: GET, HEAD' (got '$allow')"
    [[ $(curl -s -o /dev/null -w '%{http_code}' --max-time 10 "${url}api/runs") == 200 ]] ||
      fail "GET /api/runs after the refused requests failed"
    echo "ok: the running dashboard answers GET /api/runs 200, POST/PUT/DELETE/PATCH 405"
    stop_dashboard
    ;;
  *)
    echo "unknown case $case_name" >&2
    exit 64
    ;;
esac
echo "PASS: dashboard $case_name"
