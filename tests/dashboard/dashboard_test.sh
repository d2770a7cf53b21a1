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
#   browser_late     the run steps, then the dashboard starts, then the page opens: it lists the
#              run stepping with its participants within 10 s, never says "No run seen yet", and
#              ends as browser does (host and pid not checked: the handshakes were missed)
#   browser_several  two paced runs (pedaling, then paper while pedaling steps), the page open
#              before both: it lists both, follows the newest, and every run's rows are checked
#   browser_slow     as browser, the page on a 6x throttled CPU and a 64 KB/s, 200 ms network
#              (issue 19 item 6: a late dashboard, several runs and a slow browser)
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

# Skips the test (exit 77) without Chromium, node, puppeteer-core or uPlot.
require_browser() {
  if [[ ! -x /usr/bin/chromium ]]; then
    echo "SKIPPED: /usr/bin/chromium is missing (apt-get install chromium; scripts/install-deps.sh does)"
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
}

# start_run NAME PACE [SCENARIO]: `kneecosim run` of SCENARIO (default pedaling, from
# SCENARIO_DIR) over DDS in the background as run NAME (folder $work/NAME, run id
# $run_id-NAME), paced at PACE x real time (unpaced, waveform iteration runs it in a fraction of
# a second); adds its pid to `pids` and `run_pids`.
start_run() {
  local name=$1 pace=$2 scenario=${3:-pedaling}
  "$bin/kneecosim" run "$scenarios/$scenario.toml" --transport dds --domain "$domain" \
    --run-id "$run_id-$name" --no-plots --out "$work/$name" --pace "$pace" >"$work/$name.log" 2>&1 &
  pids+=($!)
  run_pids+=($!)
}

# browser_case browser|late|several|slow: the page in headless Chromium (browser_test.mjs says
# what each case checks) against live runs, then every row the page received that it sampled
# against its run's trajectory.csv.
browser_case() {
  local kind=$1
  [[ $kind == browser ]] || fail_label="browser_$kind"
  require_browser
  start_work
  run_pids=()
  local screenshot=$work/dashboard.png
  [[ $kind == browser ]] && screenshot=${KNEECOSIM_DASHBOARD_SCREENSHOT:-$screenshot}
  local names=(run) page_url ids load_s=60 browser_s=120
  [[ $kind == slow ]] && load_s=120 browser_s=300
  [[ $kind == several ]] && names=(a b)
  ids=$(printf "%s," "${names[@]/#/$run_id-}")
  ids=${ids%,}
  if [[ $kind == late ]]; then
    # The browser starts first (it takes seconds on a loaded machine) and opens the page once
    # the dashboard, started while the run steps, lists it stepping.
    page_url="@$work/url"
  else
    start_dashboard
    echo "dashboard at $url"
    page_url=$url
  fi
  node "$here/browser_test.mjs" "$web_source" "$page_url" "$ids" "$work/page.json" \
    "$screenshot" "$kind" >"$work/browser.log" 2>&1 &
  local browser_pid=$!
  pids+=("$browser_pid")
  case $kind in
    late)
      start_run run 1 # 10 s
      wait_for_rows "$work/run/trajectory.csv.partial" 1000 60
      start_dashboard
      echo "dashboard at $url, started while the run steps"
      local deadline=$((SECONDS + 20)) listed
      until listed=$(curl -s --max-time 5 "${url}api/runs" | python3 -c '
import json, sys
print(" ".join(r["run_id"] for r in json.load(sys.stdin)
               if r["status"] == "stepping" and len(r["participants"]) == 3))
') && [[ $listed == "$run_id-run" ]]; do
        ((SECONDS >= deadline)) && fail "the late dashboard lists '$listed' stepping, expected $run_id-run"
        sleep 0.2
      done
      echo "$url" >"$work/url"
      ;;
    several)
      wait_for_text "$work/browser.log" "page loaded" 60
      # 5 s each, b started once a steps; two scenarios, so that a row of one run shown as the
      # other's fails the comparison.
      start_run a 2
      wait_for_rows "$work/a/trajectory.csv.partial" 1000 60
      start_run b 2 paper
      ;;
    *)
      wait_for_text "$work/browser.log" "page loaded" "$load_s"
      start_run run 2 # 5 s
      ;;
  esac
  local i
  for i in "${!names[@]}"; do
    wait_for "${run_pids[i]}" 120 || fail "run ${names[i]} failed or timed out"
  done
  wait_for "$browser_pid" "$browser_s" || fail "the browser test failed or timed out"
  cat "$work/browser.log"
  local folders=()
  for i in "${!names[@]}"; do folders+=("$work/${names[i]}"); done
  python3 - "$work/page.json" "$kind" "${folders[@]}" <<'EOF' ||
import csv, json, sys
page = json.load(open(sys.argv[1]))
kind = sys.argv[2]
failures = []
shown = {run["run_id"]: run for run in page["runs"]}
for folder in sys.argv[3:]:
    rows = list(csv.DictReader(open(folder + "/trajectory.csv")))
    run = json.load(open(folder + "/run.json"))
    name = run["run_id"]
    if name not in shown:
        failures.append(f"{name} not on the page")
        continue
    # The followed run's participants while it stepped, against run.json (a late dashboard
    # missed the handshakes: it shows them, with host and pid unknown).
    if name == page["selected"] and kind != "late":
        listed = {p["role"]: p for p in page["participants"]}
        recorded = run["participants"]
        recorded = {p["role"]: p for p in recorded} if isinstance(recorded, list) else recorded
        for role in ("left_leg", "right_leg", "crank"):
            if role not in listed:
                failures.append(f"{name}: {role} not listed by the page")
                continue
            for key in ("host", "pid"):
                if str(listed[role][key]) != str(recorded[role][key]):
                    failures.append(f"{name} {role} {key}: page {listed[role][key]}, "
                                    f"run.json {recorded[role][key]}")
    # Every row the page received that it sampled equals trajectory.csv's row of its step, exactly.
    columns = ("left_q", "left_qdot", "right_q", "right_qdot", "crank_theta", "crank_omega")
    samples = [shown[name]["last"]] + shown[name]["samples"]
    for sample in samples:
        step = int(sample["step"])
        row = rows[step]
        if abs(float(row["t"]) - float(sample["t"])) > 1e-12:
            failures.append(f"{name} step {step}: t page {sample['t']} csv {row['t']}")
        for column in columns:
            if float(sample[column]) != float(row[column]):
                failures.append(f"{name} step {step} {column}: page {sample[column]} csv {row[column]}")
    # The state topics are read BEST_EFFORT: a lost last window (100 steps) is tolerated.
    last = int(shown[name]["last"]["step"])
    if not len(rows) - 1 - 100 <= last <= len(rows) - 1:
        failures.append(f"{name}: last row on the page is step {last}, the run has {len(rows) - 1}")
    # Iterations per window as the page counted them from the waveform samples it saw, against
    # the orchestrator's count (a lost BEST_EFFORT sample can lower the page's by a little; a
    # late page saw only the windows after it came).
    mean = run["scheme"]["iterations_per_window_mean"]
    if name == page["selected"] and kind != "late" and abs(float(page["iterations"]) - mean) > 0.5:
        failures.append(f"{name}: iterations per window: page {page['iterations']}, run.json {mean}")
    print(f"ok: {name}: {len(samples)} rows of the page equal trajectory.csv (last: step {last})")
if failures:
    print("\n".join(failures))
    sys.exit(1)
print(f"ok ({kind}): the page followed {page['selected']}, stepping {page['stepping_ms']} ms after "
      "its navigation; 'No run seen yet' shown: " + json.dumps(page["no_runs_shown"]))
EOF
    fail "the page's values differ from the runs'"
  echo "screenshot: $screenshot"
  stop_dashboard
}

case $case_name in
  browser | browser_late | browser_several | browser_slow)
    browser_case "${case_name#browser_}"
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
