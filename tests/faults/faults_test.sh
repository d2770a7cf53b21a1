#!/bin/bash
# Fault-injection tests (ctest label `faults`): the real executables, killed, interrupted,
# duplicated, mismatched, fed NaN, run side by side. docs/faults.md lists the cases and the
# measured times.
#   faults_test.sh BIN_DIR SCENARIO_DIR DOMAIN CASE [ARGS...]
# Cases:
#   crash ROLE WHEN       kill -9 ROLE (left-leg, right-leg, crank, orchestrator) of a
#                         `kneecosim run` at WHEN (early: right after the join; late: once 3000
#                         rows are on disk): detection < 3 s naming role, host/pid and last row,
#                         run.json aborted, partial trajectory kept, no process left after 5 s
#   signal SIG [group]    SIGINT, SIGTERM or SIGHUP to `kneecosim run` mid-run (group: to its
#                         whole process group, as a closed terminal does): clean abort, same checks
#   sweep_signal SIG      SIG to a DDS sweep mid-point: the point and the sweep aborted, no
#                         further point, no participant left
#   join_missing          orchestrator + left leg only, --join-timeout 2: exit 1 naming the rest
#   duplicate             two cranks: exit 1 naming both (host and pid), nothing recorded
#   duplicate_before_start N  two left legs, right leg and crank up before the orchestrator:
#                         the run never goes ahead, N times in a row
#   identity build|protocol  a left leg of another build id / protocol version is refused with
#                         both versions in the message
#   numerical cvode|nan|inf  CVODE failure (--set model.c=1e300) or an injected NaN/Inf
#                         (KNEECOSIM_FAULT_INJECT): role, step, time, value in run.json's reason
#   isolation             two `kneecosim run` at once on one domain: each byte-identical to inproc
#   shm N                 N crash runs in a row (private /dev/shm): no more Fast DDS files after N
#                         than after one
#   no_overwrite          an existing --out folder is refused (exit 2) and left untouched
# Prints "measured: ..." lines (seconds) for docs/faults.md. Every child is killed by the EXIT
# trap; every wait is bounded (the short sleeps below are polling slices of bounded waits).
set -uo pipefail
# shellcheck source=../lib/test_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../lib/test_lib.sh"

if [[ $# -lt 4 ]]; then
  echo "usage: $0 BIN_DIR SCENARIO_DIR DOMAIN CASE [ARGS...]" >&2
  exit 64
fi
bin=$(realpath "$1")
scenarios=$(realpath "$2")
domain=$3
case_name=$4
shift 4
start_work


# Waits up to 10 s for `kneecosim run` ($launcher) to exit non-zero and leave no child; sets
# `exited` to the seconds since $1 (a `now` timestamp).
await_failed_run() {
  wait_for "$launcher" 10
  local status=$?
  exited=$(elapsed "$1")
  [[ $status -ne 0 && $status -ne 124 ]] || fail "kneecosim run exited with $status"
  assert_no_child_left
}

# Starts `kneecosim run` of the paper scenario (long) in the background: $launcher, $log. With
# own_group=1, in a process group of its own (as a terminal's job: pgid = $launcher). Paced at 5
# simulated seconds per second (5,000 steps/s, the speed per-step Jacobi had over DDS):
# unpaced, waveform iteration would run the 600 s in a few seconds.
start_run() {
  log=$work/run.log
  [[ ${own_group:-0} == 1 ]] && set -m
  # --restarts 0: these cases check the abort; tests/faults/restart_test.sh the restarts.
  "$bin/kneecosim" run "$scenarios/paper.toml" --set cosim.t_end=600 --pace 5 --no-plots \
    --out "$work/run" --domain "$domain" --restarts 0 "$@" >"$log" 2>&1 &
  launcher=$!
  set +m
  pids+=("$launcher")
  children=()
  for name in kneecosim-orchestrator kneecosim-left-leg kneecosim-right-leg kneecosim-crank; do
    children+=("$(child_pid "$launcher" "$name")") || fail "$name was not started"
  done
  pids+=("${children[@]}")
}

# Every child of the run is gone.
assert_no_child_left() {
  for pid in "${children[@]}"; do
    if kill -0 "$pid" 2>/dev/null; then fail "process $pid is still running"; fi
  done
}

assert_aborted_record() {
  local json=$work/run/run.json
  [[ -f $json ]] || fail "no run.json"
  json_is "$json" status aborted || fail "run.json does not say aborted"
  json_get "$json" reason >/dev/null || fail "run.json gives no reason"
  [[ -f $work/run/trajectory.csv.partial ]] || fail "the partial trajectory was not kept"
  [[ ! -e $work/run/trajectory.csv ]] || fail "a trajectory.csv looks complete"
  for pattern in "$@"; do
    json_matches "$json" reason "$pattern" || fail "run.json's reason lacks '$pattern'"
  done
}

reference() {
  "$bin/kneecosim" run "$scenarios/paper.toml" --transport inproc --no-plots \
    --out "$work/inproc" "$@" >"$work/inproc.log" 2>&1 || fail "inproc run failed"
}

case $case_name in
  crash)
    role=$1 when=$2
    start_run
    wait_for_text "$log" "crank joined" 20
    if [[ $when == late ]]; then
      wait_for_rows "$work/run/trajectory.csv.partial" 3000 60
    fi
    victim=$(child_pid "$launcher" "kneecosim-$role")
    kill -9 "$victim"
    killed_at=$(now)
    role_name=${role//-/_}
    if [[ $role == orchestrator ]]; then
      wait_for_text "$log" "orchestrator lost" 10
      detected=$(elapsed "$killed_at")
    else
      wait_for_text "$log" "lost $role_name (" 10
      detected=$(elapsed "$killed_at")
    fi
    await_failed_run "$killed_at"
    less_than "$detected" 3 || fail "detection took $detected s"
    less_than "$exited" 5 || fail "the processes took $exited s to exit"
    if [[ $role == orchestrator ]]; then
      assert_aborted_record "kneecosim-orchestrator (pid $victim) was killed by SIGKILL"
      json_matches "$work/run/run.json" reason "last complete trajectory row written: " ||
        fail "the record does not give the last row"
    else
      grep -q "lost $role_name ([^ ]* pid $victim)" "$log" || fail "the message lacks host/pid"
      grep -q "lost $role_name.*last complete trajectory row: " "$log" ||
        fail "the message lacks the last row"
      assert_aborted_record "lost $role_name"
    fi
    echo "measured: crash $role $when detection $detected all_exited $exited"
    echo "ok: kill -9 $role ($when): $(grep -o "lost $role_name (.*\|orchestrator lost.*" "$log" | head -1)"
    ;;

  signal)
    signal=$1
    # `group`: to the whole process group (a closed terminal sends SIGHUP to every process).
    target=launcher
    [[ ${2:-} == group ]] && { target=group; own_group=1; }
    start_run
    wait_for_rows "$work/run/trajectory.csv.partial" 1000 60
    if [[ $target == group ]]; then kill -"$signal" -- -"$launcher"; else kill -"$signal" "$launcher"; fi
    sent_at=$(now)
    await_failed_run "$sent_at"
    less_than "$exited" 3 || fail "took $exited s to stop"
    assert_aborted_record "interrupted by"
    echo "measured: signal $signal all_exited $exited"
    echo "ok: SIG$signal: clean abort in $exited s"
    ;;

  sweep_signal)
    # A DDS sweep: this kneecosim is each point's orchestrator and spawns its participants
    # (--jobs 1: one point at a time, so exactly one process per role to find).
    signal=$1
    log=$work/run.log
    "$bin/kneecosim" run "$scenarios/sweep_fig8_a.toml" --set cosim.t_end=600 --no-plots --jobs 1 \
      --out "$work/run" --domain "$domain" >"$log" 2>&1 &
    launcher=$!
    pids+=("$launcher")
    children=()
    for name in kneecosim-left-leg kneecosim-right-leg kneecosim-crank; do
      children+=("$(child_pid "$launcher" "$name")") || fail "$name was not started"
    done
    pids+=("${children[@]}")
    wait_for_rows "$work/run/a_1/trajectory.csv.partial" 1000 60
    kill -"$signal" "$launcher"
    sent_at=$(now)
    await_failed_run "$sent_at"
    less_than "$exited" 3 || fail "took $exited s to stop"
    json_is "$work/run/run.json" status aborted || fail "the sweep's run.json does not say aborted"
    json_matches "$work/run/run.json" reason "^interrupted by SIG$signal" || fail "the sweep's run.json gives no reason"
    json_true "$work/run/run.json" 'sum(p["status"] == "not run" for p in d["points"]) == 3' ||
      fail "the other points are not listed as not run"
    [[ ! -e $work/run/a_2 ]] || fail "a further point ran"
    json_is "$work/run/a_1/run.json" status aborted || fail "the point's run.json does not say aborted"
    echo "ok: DDS sweep SIG$signal: clean abort in $exited s"
    ;;

  join_missing)
    "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" --join-timeout 2 --no-plots \
      --out "$work/run" --domain "$domain" >"$work/orchestrator.log" 2>&1 &
    orchestrator=$!
    pids+=("$orchestrator")
    "$bin/kneecosim-left-leg" --domain "$domain" --join-timeout 5 >"$work/left.log" 2>&1 &
    pids+=($!)
    wait_for "$orchestrator" 15
    status=$?
    [[ $status -eq 1 ]] || fail "orchestrator exited with $status, expected 1"
    grep -q "missing right_leg, crank" "$work/orchestrator.log" || fail "missing roles not named"
    [[ ! -e $work/run ]] || fail "an output folder was created"
    wait_for "${pids[1]}" 5
    status=$?
    [[ $status -eq 1 ]] || fail "left leg exited with $status, expected 1"
    echo "ok: $(grep -o 'join timeout.*' "$work/orchestrator.log")"
    ;;

  duplicate)
    "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" --set cosim.t_end=1 --no-plots \
      --out "$work/run" --domain "$domain" >"$work/orchestrator.log" 2>&1 &
    orchestrator=$!
    pids+=("$orchestrator")
    # No right leg: the roster cannot be complete before both cranks have announced, so the
    # duplicate is seen while joining whatever the timing (a duplicate that comes after the
    # run started is refused and the run goes on: the roster was fixed before it came).
    for name in crank crank; do
      "$bin/kneecosim-$name" --domain "$domain" >>"$work/$name.log" 2>&1 &
      pids+=($!)
    done
    # The left leg's timing is not the point: it may join before the second crank (then it is
    # told the run was aborted), announce while the orchestrator aborts (then it is refused), or
    # come after the orchestrator left (then it waits for one until its join timeout).
    "$bin/kneecosim-left-leg" --domain "$domain" --join-timeout 5 >"$work/left-leg.log" 2>&1 &
    pids+=($!)
    wait_for "$orchestrator" 20
    status=$?
    [[ $status -eq 1 ]] || fail "orchestrator exited with $status, expected 1"
    grep -Eq "two crank participants for run [^:]*: [^ ]+ pid ${pids[1]} and [^ ]+ pid ${pids[2]}|two crank participants for run [^:]*: [^ ]+ pid ${pids[2]} and [^ ]+ pid ${pids[1]}" \
      "$work/orchestrator.log" || fail "the message does not name both (host and pid)"
    [[ ! -e $work/run ]] || fail "an output folder was created"
    for pid in "${pids[@]:1}"; do
      wait_for "$pid" 10
      status=$?
      [[ $status -eq 1 ]] || fail "participant $pid exited with $status, expected 1"
    done
    [[ $(grep -c "two crank participants" "$work/crank.log") -ge 2 ]] ||
      fail "the cranks were not both told why"
    grep -Eq "aborted by orchestrator: two crank|refused it: (two crank|run .* was aborted: two crank)|no orchestrator acknowledged it" \
      "$work/left-leg.log" || fail "the left leg was not told: $(cat "$work/left-leg.log")"
    echo "ok: $(grep -o 'two crank participants.*' "$work/orchestrator.log" | head -1)"
    echo "left leg: $(tail -1 "$work/left-leg.log")"
    ;;

  duplicate_before_start)
    # Two left legs, the right leg and the crank all there before the orchestrator: the roster
    # is fixed only once every process on the domain has been heard, so the run never goes
    # ahead with one of the two (it did in 3 runs of 8 before). N times in a row.
    count=$1
    for ((i = 1; i <= count; i++)); do
      round=$work/round-$i
      mkdir -p "$round"
      round_pids=()
      for name in left-leg left-leg right-leg crank; do
        # Whichever announce the orchestrator had not answered when it aborted waits out its
        # join timeout ("no orchestrator acknowledged it"): keep that short.
        "$bin/kneecosim-$name" --domain "$domain" --join-timeout 5 >>"$round/$name.log" 2>&1 &
        round_pids+=($!)
        pids+=($!)
      done
      # All four are on the domain (discovered by an observer) before the orchestrator starts.
      deadline=$((SECONDS + 15))
      until "$bin/kneecosim" topics --domain "$domain" --wait 0.3 2>/dev/null |
        grep -Eq "^participants on domain $domain \(([4-9]|[1-9][0-9])\)"; do
        ((SECONDS >= deadline)) && fail "round $i: the four participants were not discovered"
      done
      "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" --set cosim.t_end=1 --no-plots \
        --out "$round/run" --domain "$domain" >"$round/orchestrator.log" 2>&1 &
      orchestrator=$!
      pids+=("$orchestrator")
      wait_for "$orchestrator" 20
      status=$?
      [[ $status -eq 1 ]] ||
        fail "round $i: the orchestrator exited with $status: the run went ahead with one of two left legs"
      grep -q "two left_leg participants for run" "$round/orchestrator.log" ||
        fail "round $i: the message does not name the duplicate: $(cat "$round/orchestrator.log")"
      for pid in "${round_pids[@]}"; do
        wait_for "$pid" 20
        status=$?
        [[ $status -eq 1 ]] || fail "round $i: participant $pid exited with $status, expected 1"
      done
    done
    echo "ok: $count rounds, every one refused: $(grep -ho 'two left_leg participants.*' "$work"/round-1/orchestrator.log | head -1)"
    ;;

  identity)
    kind=$1
    if [[ $kind == build ]]; then
      hook=(env KNEECOSIM_TEST_BUILD_ID=0.0.0+other-build)
      expected="(build 0.0.0+other-build)"
    else
      hook=(env KNEECOSIM_TEST_PROTOCOL_VERSION=99)
      expected="speaks protocol 99"
    fi
    "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" --set cosim.t_end=1 --no-plots \
      --out "$work/run" --domain "$domain" >"$work/orchestrator.log" 2>&1 &
    orchestrator=$!
    pids+=("$orchestrator")
    "${hook[@]}" "$bin/kneecosim-left-leg" --domain "$domain" >"$work/left-leg.log" 2>&1 &
    left=$!
    pids+=("$left")
    for name in right-leg crank; do
      "$bin/kneecosim-$name" --domain "$domain" >"$work/$name.log" 2>&1 &
      pids+=($!)
    done
    wait_for "$orchestrator" 20
    status=$?
    [[ $status -eq 1 ]] || fail "orchestrator exited with $status, expected 1"
    grep -F -q "$expected" "$work/orchestrator.log" || fail "no '$expected' in the message"
    grep -Eq "the orchestrator of run .* protocol [0-9]+ \(build [^)]*\)" "$work/orchestrator.log" ||
      fail "the orchestrator's own version is not in the message"
    wait_for "$left" 10
    status=$?
    [[ $status -eq 1 ]] || fail "the left leg exited with $status, expected 1"
    grep -q "refused it" "$work/left-leg.log" || fail "the left leg does not say it was refused"
    echo "ok: $(grep -o 'left_leg (.*speaks.*' "$work/orchestrator.log" | head -1)"
    ;;

  numerical)
    kind=$1
    case $kind in
      cvode) extra=(--set model.c=1e300) env_hook=() patterns=(left_leg "iteration 1 of window 0") ;;
      nan) extra=() env_hook=(KNEECOSIM_FAULT_INJECT=crank:500:nan) patterns=("crank: state\\[0\\] = nan at step 501 (t = 0.501 s)") ;;
      inf) extra=() env_hook=(KNEECOSIM_FAULT_INJECT=right_leg:1200:inf) patterns=("right_leg: state\\[0\\] = inf at step 1201 (t = 1.201 s)") ;;
    esac
    env "${env_hook[@]}" "$bin/kneecosim" run "$scenarios/paper.toml" --set cosim.t_end=3 \
      "${extra[@]}" --no-plots --out "$work/run" --domain "$domain" >"$work/run.log" 2>&1 &
    launcher=$!
    pids+=("$launcher")
    wait_for "$launcher" 30
    status=$?
    [[ $status -eq 1 ]] || fail "kneecosim run exited with $status, expected 1"
    assert_aborted_record "${patterns[@]}"
    echo "ok: reason: $(json_get "$work/run/run.json" reason | head -c 300)"
    ;;

  isolation)
    reference --set cosim.t_end=2
    for i in 1 2; do
      "$bin/kneecosim" run "$scenarios/paper.toml" --set cosim.t_end=2 --no-plots \
        --out "$work/run-$i" --domain "$domain" >"$work/run-$i.log" 2>&1 &
      pids+=($!)
    done
    for i in 1 2; do
      wait_for "${pids[$((i - 1))]}" 60 || fail "run $i exited with $?"
      cmp "$work/inproc/trajectory.csv" "$work/run-$i/trajectory.csv" ||
        fail "run $i differs from the run alone"
    done
    id1=$(json_get "$work/run-1/run.json" run_id) || fail "run 1 has no run id"
    id2=$(json_get "$work/run-2/run.json" run_id) || fail "run 2 has no run id"
    [[ $id1 != "$id2" ]] || fail "both runs have $id1"
    foreign=$(($(json_get "$work/run-1/run.json" foreign_samples_ignored) +
      $(json_get "$work/run-2/run.json" foreign_samples_ignored)))
    ((foreign > 0)) || fail "neither run counted the other's samples"
    echo "ok: two runs at once on domain $domain, each byte-identical alone ($foreign foreign samples ignored)"
    ;;

  shm)
    count=$1
    if [[ ${KNEECOSIM_PRIVATE_SHM:-} != 1 ]]; then
      # A private /dev/shm for this test only, so that other processes' files do not count.
      exec env KNEECOSIM_PRIVATE_SHM=1 unshare -m bash -c \
        'mount -t tmpfs -o size=512m tmpfs /dev/shm && exec bash "$0" "$@"' "$0" "$bin" \
        "$scenarios" "$domain" shm "$count"
    fi
    files() { find /dev/shm -maxdepth 1 \( -name 'fastrtps_*' -o -name 'fast_datasharing_*' -o -name 'sem.fastrtps_*' \) | wc -l; }
    # Counted after one short normal run that follows the crashes: its processes clean at
    # start-up and shutdown what the killed ones left. (Counting right after a crash would count
    # the last crash's files, younger than the 1 s the cleanup leaves alone: 1 or 2 runs' worth.)
    count_after_clean_run() {
      # The cleanup leaves files younger than 1 s alone (a live process may be about to lock or
      # map them): let the killed run's files pass that age first (bounded wait).
      local deadline=$((SECONDS + 10))
      while [[ -n $(find /dev/shm -maxdepth 1 -name 'fast*' -newermt '-1.5 seconds' -print -quit) ]]; do
        ((SECONDS < deadline)) || fail "Fast DDS files in /dev/shm keep changing"
        sleep 0.1
      done
      "$bin/kneecosim" run "$scenarios/paper.toml" --set cosim.t_end=0.2 --no-plots \
        --out "$work/clean-$1" --domain "$domain" --dds-transport default \
        >"$work/clean-$1.out" 2>&1 ||
        fail "the normal run after $1 crash runs failed"
      files
    }
    # Fast DDS's default transports (shared memory, data-sharing): the ones that leave files.
    after_one=0
    for ((i = 1; i <= count; i++)); do
      rm -rf "$work/run"
      start_run --dds-transport default
      wait_for_text "$log" "crank joined" 20
      wait_for_rows "$work/run/trajectory.csv.partial" 2 20
      for pid in "${children[@]}"; do kill -9 "$pid"; done
      wait_for "$launcher" 10
      if ((i == 1)); then
        left_behind=$(files)
        ((left_behind > 0)) || fail "the first crash run left no Fast DDS file: nothing to clean"
        after_one=$(count_after_clean_run 1)
      fi
    done
    after_all=$(count_after_clean_run "$count")
    echo "measured: shm files right after 1 crash run $left_behind, after a clean run $after_one, after $count $after_all"
    ((after_all <= after_one)) || { ls -la /dev/shm >&2; fail "$after_all files after $count runs, $after_one after one"; }
    echo "ok: $after_all Fast DDS files in /dev/shm after $count crash runs ($after_one after one)"
    ;;

  no_overwrite)
    mkdir -p "$work/run" && echo "earlier" >"$work/run/trajectory.csv"
    "$bin/kneecosim" run "$scenarios/paper.toml" --set cosim.t_end=1 --no-plots \
      --out "$work/run" --domain "$domain" >"$work/run.log" 2>&1
    status=$?
    [[ $status -eq 2 ]] || fail "exit status $status, expected 2"
    [[ $(cat "$work/run/trajectory.csv") == earlier && $(ls "$work/run" | wc -l) -eq 1 ]] ||
      fail "the existing folder was changed"
    echo "ok: $(cat "$work/run.log")"
    ;;

  *)
    echo "unknown case $case_name" >&2
    exit 64
    ;;
esac
