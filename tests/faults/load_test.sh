#!/bin/bash
# Load test of the participant restarts (ctest faults.load_eight_runs, label `faults`): eight
# `kneecosim run pedaling --transport dds` at once on one DDS domain, paced so that they all step
# together for several seconds, and while they run one participant of two of them (two different
# roles) is killed with kill -9. The launcher starts the killed process again and the orchestrator
# rolls back to the last restart point (docs/faults.md). Checks:
#   - all eight exit 0 and each trajectory.csv is byte-identical to the scenario run alone
#     in-process (computed here);
#   - exactly the two killed runs have one entry each in run.json "restarts" (the killed pid
#     before, the new one after), the six others none;
#   - no process of any of the eight runs is left at the end (the killed ones' replacements
#     included).
# Prints "measured: ..." lines: the wall time of the whole, how long the eight stepped together,
# seconds_lost of the two restarts.
#   load_test.sh BIN_DIR SCENARIO_DIR DOMAIN
# Every wait is bounded (the short sleeps below are polling slices of bounded waits); every child
# is killed and reaped by the EXIT trap.
set -uo pipefail
# shellcheck source=../lib/test_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../lib/test_lib.sh"

if [[ $# -ne 3 ]]; then
  echo "usage: $0 BIN_DIR SCENARIO_DIR DOMAIN" >&2
  exit 64
fi
bin=$(realpath "$1")
scenarios=$(realpath "$2")
domain=$3
case_name=load_eight_runs
start_work

runs=8
# Each run's topics are in a DDS partition of its own (docs/protocol.md, "One partition per
# run"), so a run's processes match only each other; the 32 DDS participants still discover and
# announce themselves to each other every 150 ms (idle, the eight keep about 5 % of the two
# cores busy: bench/shared_domain.py). Pace 0.125 (80 s for the 10 simulated seconds, 125
# steps/s a run) keeps the eight stepping together for a minute with room to spare on two
# cores; before the partitions, when every run matched every run's endpoints, paced less they
# saturated the cores, live participants missed their 750 ms lease and Fast DDS 2.9 aborted in
# PDP::check_remote_participant_liveliness (an assertion), so that runs nobody killed restarted
# or aborted (seen in CI even at 0.125).
pace=0.125
# The two victims: run 3's left leg and run 6's crank.
victim_runs=(3 6)
victim_roles=(left-leg crank)


# Lines in file $1 (0 if there is none yet).
rows() { if [[ -f $1 ]]; then wc -l <"$1"; else echo 0; fi; }

# Fills child[RUN,NAME] with the pid of executable NAME (kneecosim-orchestrator, -left-leg,
# -right-leg, -crank) started by run RUN's launcher: one `ps` a poll (32 pgrep calls take seconds
# on two loaded cores), up to 20 s.
declare -A child=()
find_children() {
  local deadline=$((SECONDS + 20)) list ppid pid exe i found
  list=$(IFS=,; echo "${launchers[*]}")
  while true; do
    found=0
    while read -r ppid pid exe _; do
      for ((i = 1; i <= runs; i++)); do
        if [[ $ppid == "${launchers[i]}" && $exe == "$bin"/kneecosim-* ]]; then
          child[$i,${exe#"$bin"/}]=$pid
          found=$((found + 1))
        fi
      done
    done < <(ps --ppid "$list" -o ppid=,pid=,args=)
    ((found == 4 * runs)) && return 0
    ((SECONDS >= deadline)) && fail "after 20 s, $found of the $((4 * runs)) processes were started"
    sleep 0.1
  done
}

# 1. The reference: the scenario alone, in-process.
"$bin/kneecosim" run "$scenarios/pedaling.toml" --transport inproc --no-plots \
  --out "$work/inproc" >"$work/inproc.out" 2>&1 || fail "the in-process reference run failed"
[[ -s $work/inproc/trajectory.csv ]] || fail "the in-process reference wrote no trajectory"

# 2. The eight runs at once, on one domain: each started once the one before has joined (all 32
# participants started at the same instant, the joins take 6 to 12 s against the 10 s join
# timeout, and Fast DDS may abort as above), so the eight step together for about a minute.
launchers=()
declare -A process_ids=()  # run -> the pids of its four processes (replacements added later)
started_at=$(now)
for ((i = 1; i <= runs; i++)); do
  "$bin/kneecosim" run "$scenarios/pedaling.toml" --transport dds --domain "$domain" --no-plots \
    --pace "$pace" --join-timeout 30 --rejoin-timeout 30 --out "$work/run-$i" \
    >"$work/run-$i.log" 2>&1 &
  launchers[i]=$!
  pids+=($!)
  wait_for_text "$work/run-$i.log" "all joined and matched" 30
done
find_children
for ((i = 1; i <= runs; i++)); do
  for name in kneecosim-orchestrator kneecosim-left-leg kneecosim-right-leg kneecosim-crank; do
    process_ids[$i]+=" ${child[$i,$name]}"
    pids+=("${child[$i,$name]}")
  done
done

# All eight step (the first window of each is on disk) before any kill.
deadline=$((SECONDS + 60))
for ((i = 1; i <= runs; i++)); do
  until (($(rows "$work/run-$i/trajectory.csv.partial") > 100)); do
    kill -0 "${launchers[i]}" 2>/dev/null || fail "run $i ended before all eight were stepping"
    ((SECONDS >= deadline)) && fail "waited 60 s for run $i to step"
    sleep 0.05
  done
done
all_stepping_at=$(now)

# 3. kill -9 the two victims, while all eight run.
killed_at=()
victim_pids=()
for k in "${!victim_runs[@]}"; do
  i=${victim_runs[k]}
  victim=${child[$i,kneecosim-${victim_roles[k]}]}
  for ((j = 1; j <= runs; j++)); do
    kill -0 "${launchers[j]}" 2>/dev/null || fail "run $j ended before the kill of run $i's ${victim_roles[k]}"
    [[ ! -e $work/run-$j/trajectory.csv ]] || fail "run $j was done before the kill of run $i's ${victim_roles[k]}"
  done
  kill -9 "$victim" || fail "run $i: kill -9 ${victim_roles[k]} (pid $victim) failed"
  killed_at[k]=$(now)
  victim_pids[k]=$victim
  echo "killed run $i's ${victim_roles[k]} (pid $victim) at row $(($(rows "$work/run-$i/trajectory.csv.partial") - 1))"
done

# The replacements: "ROLE replaced by HOST pid P" once each run steps again.
replacement_pids=()
for k in "${!victim_runs[@]}"; do
  i=${victim_runs[k]}
  role_name=${victim_roles[k]//-/_}
  wait_for_text "$work/run-$i.log" "$role_name replaced by " 30
  replacement=$(grep -o "$role_name replaced by [^ ]* pid [0-9]*" "$work/run-$i.log" | head -1 |
    grep -o '[0-9]*$')
  [[ -n $replacement && $replacement != "${victim_pids[k]}" ]] ||
    fail "run $i: no new pid for $role_name in '$(grep "replaced by" "$work/run-$i.log")'"
  replacement_pids[k]=$replacement
  process_ids[$i]+=" $replacement"
  pids+=("$replacement")
done

# 4. All eight end, each bounded; first_exit_at: when the first one ended.
declare -A status=()
first_exit_at=""
deadline=$((SECONDS + 150))
while ((${#status[@]} < runs)); do
  for ((i = 1; i <= runs; i++)); do
    [[ -n ${status[$i]:-} ]] && continue
    if ! kill -0 "${launchers[i]}" 2>/dev/null; then
      wait "${launchers[i]}"
      status[$i]=$?
      [[ -z $first_exit_at ]] && first_exit_at=$(now)
    fi
  done
  ((${#status[@]} < runs)) || break
  ((SECONDS >= deadline)) && fail "waited 150 s for the eight runs to end (${#status[@]} ended)"
  sleep 0.05
done
whole=$(elapsed "$started_at")
together=$(echo "$first_exit_at - $all_stepping_at" | bc)

# 5. The checks, counted: every failure is listed, then the summary fails the test.
reference=$work/inproc/trajectory.csv
is_victim() { for v in "${victim_runs[@]}"; do [[ $v == "$1" ]] && return 0; done; return 1; }
restart_entries() {
  python3 -c 'import json, sys; print(len(json.load(open(sys.argv[1])).get("restarts", [])))' \
    "$work/run-$1/run.json" 2>/dev/null
}
for ((i = 1; i <= runs; i++)); do
  check "run $i exits 0 (got ${status[$i]})" test "${status[$i]}" -eq 0
  check "run $i completed" json_is "$work/run-$i/run.json" status completed
  check "run $i is byte-identical to the run alone" cmp -s "$reference" "$work/run-$i/trajectory.csv"
  if is_victim "$i"; then
    check "run $i has one restart in run.json (got $(restart_entries "$i"))" \
      test "$(restart_entries "$i")" -eq 1
  else
    check "run $i has no restart in run.json (got $(restart_entries "$i"))" \
      test "$(restart_entries "$i")" -eq 0
  fi
  # Why a process of the run was lost (a restart nobody asked for, or an abort): the lines that say.
  grep -E "exited with|was killed by|Assertion|lost [a-z_]+ \(|replaced by|aborted" "$work/run-$i.log" |
    grep -v "^kneecosim-[a-z-]*: run .* aborted by orchestrator" | sed "s/^/run $i: /"
done
for k in "${!victim_runs[@]}"; do
  i=${victim_runs[k]}
  json=$work/run-$i/run.json
  check "run $i's restart is of ${victim_roles[k]}" json_is "$json" restarts.0.role "${victim_roles[k]//-/_}"
  check "run $i's restart: pid_before ${victim_pids[k]}" json_is "$json" restarts.0.pid_before "${victim_pids[k]}"
  check "run $i's restart: pid_after ${replacement_pids[k]}" json_is "$json" restarts.0.pid_after "${replacement_pids[k]}"
done

# No process of the eight runs is left: neither the ones seen (the replacements included) nor
# any other process given one of the eight run ids.
gone() {
  local deadline=$((SECONDS + 5)) pid
  for pid in "$@"; do
    while kill -0 "$pid" 2>/dev/null; do
      ((SECONDS >= deadline)) && { echo "process $pid is still running"; return 1; }
      sleep 0.05
    done
  done
}
for ((i = 1; i <= runs; i++)); do
  # shellcheck disable=SC2086
  check "run $i: no process left of${process_ids[$i]}" gone ${process_ids[$i]}
  run_id=$(json_get "$work/run-$i/run.json" run_id)
  if [[ -n $run_id ]]; then
    check "run $i: no process with --run-id $run_id" \
      test -z "$(pgrep -f -- "--run-id $run_id( |$)")"
  else
    check "run $i: run.json gives a run id" false
  fi
done

# Field $1 of the first restart in run.json $json (a number).
field() { json_get "$json" "restarts.0.$1"; }
echo "measured: load $runs runs pace $pace whole $whole s, all eight stepping together $together s"
for k in "${!victim_runs[@]}"; do
  i=${victim_runs[k]}
  json=$work/run-$i/run.json
  echo "measured: load restart ${victim_roles[k]} (run $i) seconds_lost $(field seconds_lost)" \
    "steps_lost $(field steps_lost) rolled_back_to_step $(field rolled_back_to_step)" \
    "kill_to_rolled_back $(echo "$(field rolled_back_unix_s) - ${killed_at[k]}" | bc)"
done
check_summary "load_eight_runs" || fail "$failed check(s) failed"
echo "ok: $runs runs at once on domain $domain, run ${victim_runs[0]}'s ${victim_roles[0]} and" \
  "run ${victim_runs[1]}'s ${victim_roles[1]} killed and replaced, each byte-identical to the run alone"
