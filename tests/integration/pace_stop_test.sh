#!/usr/bin/env bash
# A stop signal ends a paced run within a second at any pace (issue 19 item 1): the wait for
# the next paced grant is a wait on the stop signal too, in process and over DDS.
#   pace_stop_test.sh BIN_DIR SOURCE_DIR inproc|dds DOMAIN
# For each pace (0.01: the next grant 10 s away; 1e-300: never) and signal (TERM, INT), the run
# is started, the signal sent once it is stepping, and the run must end within 1 s: exit 1,
# run.json "aborted" naming the signal, the partial trajectory kept. Every wait is bounded; the
# EXIT trap kills and reaps every child.
set -uo pipefail
bin=$(realpath "$1")
src=$(realpath "$2")
transport=$3
domain=$4
source "$src/tests/lib/test_lib.sh"
case_name="pace_stop_$transport"
start_work
cd "$work"

for pace in 0.01 1e-300; do
  for signal in TERM INT; do
    folder="run-$pace-$signal"
    args=(--transport "$transport" --pace "$pace" --no-plots --out "$folder")
    [[ $transport == dds ]] && args+=(--domain "$domain")
    "$bin/kneecosim" run "$src/scenarios/paper.toml" "${args[@]}" >"$folder.log" 2>"$folder.err" &
    pid=$!
    pids+=("$pid")
    # Stepping: in process the folder's partial trajectory exists once the loop starts; over
    # DDS the orchestrator says when every participant has joined.
    if [[ $transport == dds ]]; then
      wait_for_text "$folder.log" "all joined and matched" 30
    else
      deadline=$((SECONDS + 30))
      until [[ -e $folder/trajectory.csv.partial ]]; do
        ((SECONDS >= deadline)) && fail "pace $pace: no trajectory.csv.partial after 30 s"
        sleep 0.02
      done
    fi
    kill -0 "$pid" || fail "pace $pace: the run ended before SIG$signal"
    sent=$(now)
    kill -"$signal" "$pid"
    wait_for "$pid" 10
    status=$?
    took=$(elapsed "$sent")
    echo "measured: pace $pace, SIG$signal ($transport): exit $status after $took s"
    [[ $status -ne 124 ]] || fail "pace $pace: still running 10 s after SIG$signal"
    less_than "$took" 1.0 || fail "pace $pace: SIG$signal took $took s to end the run (limit 1 s)"
    [[ $status -eq 1 ]] || fail "pace $pace: exit $status after SIG$signal, expected 1"
    json_is "$folder/run.json" status aborted || fail "pace $pace: run.json not aborted"
    json_matches "$folder/run.json" reason "interrupted by SIG$signal" ||
      fail "pace $pace: run.json's reason does not name SIG$signal"
    [[ -e $folder/trajectory.csv.partial && ! -e $folder/trajectory.csv ]] ||
      fail "pace $pace: expected the partial trajectory only"
  done
done
echo "ok: every paced run ($transport) ended within 1 s of its stop signal"
