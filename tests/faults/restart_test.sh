#!/bin/bash
# Restart, checkpoint and resume tests (ctest label `faults`): participants killed and replaced
# (by `kneecosim run`'s launcher or by hand), the orchestrator killed and the run resumed,
# crashes in the middle of a checkpoint write, refused resumes and replacements. Every case that
# finishes a run compares its trajectory.csv with an uninterrupted in-process run of the same
# scenario (computed here, never hard-coded): the bytes must be the same.
#   restart_test.sh BIN_DIR SCENARIO_DIR DOMAIN CASE [ARGS...]
# Cases:
#   kill ROLE SEED         kill -9 ROLE (left-leg, right-leg, crank) of a paced DDS pedaling run
#                          once the partial trajectory has a random number of rows (SEED):
#                          exit 0, same bytes, one restart in run.json naming the role and pid
#   two_kills ROLE1 ROLE2 SEED  ROLE1, then ROLE2 once ROLE1's replacement is in: 2 restarts
#   keeps_dying ROLE       --restarts 2 and ROLE killed 3 times: exit 1, aborted, "restarts used"
#   orchestrator_resume    kill -9 of the orchestrator, participants gone, `kneecosim resume`
#   kill_in_checkpoint     KNEECOSIM_TEST_KILL_IN_CHECKPOINT=3 over DDS and in-process: the
#                          previous checkpoint is intact, resume gives the same bytes
#   inproc_resume SEED     an in-process run killed with kill -9, then resumed
#   resume_refusals        a completed run, no checkpoint, another build_id, a changed scenario:
#                          exit 2, one line on stderr naming the file/key, the folder unchanged
#   hand_replacement ROLE  standalone orchestrator, participants started by hand; ROLE killed
#                          and started again by hand
#   other_build ROLE       as above, but first a replacement of another build id (refused)
#   rejoin_timeout ROLE    standalone, --rejoin-timeout 3, no replacement: exit 1 within
#                          3 to 5.5 s of the kill naming ROLE and --rejoin-timeout
#   late_duplicate         a second left leg during the run: refused and named (stderr, run.json),
#                          the run goes on to the same bytes
#   shm                    two runs with a restart each (--dds-transport default) in a private
#                          /dev/shm: no segment or data-sharing file left, port files bounded
# Prints "measured: ..." lines (seconds). Every child is reaped, every wait is bounded (the
# short sleeps are polling slices of bounded waits), and each case ends by asserting that no
# process of its domain is left.
set -uo pipefail

if [[ $# -lt 4 ]]; then
  echo "usage: $0 BIN_DIR SCENARIO_DIR DOMAIN CASE [ARGS...]" >&2
  exit 64
fi

# The shm case runs in a mount namespace of its own with a private /dev/shm (so that other
# processes' files do not count): re-executed before anything is created.
# Without one (no `unshare -m`, or no right to mount there) the case is skipped: exit 77
# (SKIP_RETURN_CODE in CMakeLists.txt).
if [[ $4 == shm && ${KNEECOSIM_PRIVATE_SHM:-} != 1 ]]; then
  if ! unshare -m sh -c 'mount -t tmpfs -o size=1m tmpfs /dev/shm' 2>/dev/null; then
    echo "skipped: no private /dev/shm here (unshare -m and mount need root or a user namespace)"
    exit 77
  fi
  exec env KNEECOSIM_PRIVATE_SHM=1 unshare -m bash -c \
    'mount -t tmpfs -o size=512m tmpfs /dev/shm && exec bash "$0" "$@"' "$0" "$@"
fi

# shellcheck source=../lib/test_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../lib/test_lib.sh"

bin=$(realpath "$1")
scenarios=$(realpath "$2")
domain=$3
case_name=$4
shift 4
start_work
python=/usr/bin/python3
scenario=$scenarios/pedaling.toml


# Complete data rows of a trajectory file (lines ending in a newline, the header not counted).
rows_of() {
  local lines
  lines=$(wc -l <"$1" 2>/dev/null) || lines=0
  echo $((lines > 0 ? lines - 1 : 0))
}

# Waits up to $3 s until trajectory file $1 has at least $2 data rows; fails at once if process
# $4 (default: $watch, if set) ends meanwhile. (Replaces test_lib.sh's line count.)
wait_for_rows() {
  local file=$1 rows=$2 seconds=$3 watched=${4:-${watch:-}}
  local deadline=$((SECONDS + seconds))
  until [[ -f $file ]] && (($(rows_of "$file") >= rows)); do
    ((SECONDS >= deadline)) && fail "waited $seconds s for $rows rows in $(basename "$file") (has $(rows_of "$file"))"
    if [[ -n $watched ]] && ! kill -0 "$watched" 2>/dev/null; then
      (($(rows_of "$file") >= rows)) && return  # written just before it ended
      fail "process $watched ended while waiting for $rows rows in $(basename "$file") (has $(rows_of "$file"))"
    fi
    sleep 0.02
  done
}

# Waits up to $4 s until file $1 has at least $3 lines matching the extended regex $2; fails at
# once if process $watch (if set) ends meanwhile.
wait_for_count() {
  local file=$1 pattern=$2 count=$3 seconds=$4
  local deadline=$((SECONDS + seconds))
  until (($(grep -Ec -- "$pattern" "$file" 2>/dev/null) >= count)); do
    ((SECONDS >= deadline)) && fail "waited $seconds s for $count lines like '$pattern' in $(basename "$file")"
    if [[ -n ${watch:-} ]] && ! kill -0 "$watch" 2>/dev/null; then
      (($(grep -Ec -- "$pattern" "$file" 2>/dev/null) >= count)) && return  # just before it ended
      fail "process $watch ended while waiting for '$pattern' in $(basename "$file")"
    fi
    sleep 0.02
  done
}

# Waits up to $2 s until file $1 exists.
wait_for_file() {
  local file=$1 seconds=$2
  local deadline=$((SECONDS + seconds))
  until [[ -f $file ]]; do
    ((SECONDS >= deadline)) && fail "waited $seconds s for $(basename "$file")"
    sleep 0.02
  done
}

# (A `fail` inside $(...) ends only that subshell, after saying why: such calls are followed by
# `|| exit 1`.)

# Runs Python code $2 on the JSON file $1 (parsed as `d`; further arguments in `args`). An
# AssertionError fails the test with its message; what the code prints is echoed.
jcheck() {
  local file=$1 code=$2 out
  shift 2
  [[ -f $file ]] || fail "no $(basename "$file")"
  out=$("$python" - "$file" "$code" "$@" 2>&1 <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
args = sys.argv[3:]
try:
    exec(sys.argv[2])
except AssertionError as error:
    print(f"assertion failed: {error}")
    sys.exit(1)
EOF
  ) || fail "$(basename "$file"): $out"
  [[ -z $out ]] || echo "$out"
}

# The inproc run of the scenario ($1, default pedaling) that never stopped: $ref_sha.
reference() {
  local file=${1:-$scenario}
  "$bin/kneecosim" run "$file" --transport inproc --no-plots --out "$work/ref" \
    >"$work/ref.log" 2>&1 || fail "the reference inproc run failed"
  ref_sha=$(sha256sum <"$work/ref/trajectory.csv" | cut -d' ' -f1)
}

# The run folder $1 completed with the reference's bytes.
assert_same_bytes() {
  local folder=$1 sha
  [[ -f $folder/trajectory.csv ]] || fail "$(basename "$folder") has no trajectory.csv"
  [[ ! -e $folder/trajectory.csv.partial ]] || fail "$(basename "$folder") still has trajectory.csv.partial"
  sha=$(sha256sum <"$folder/trajectory.csv" | cut -d' ' -f1)
  [[ $sha == "$ref_sha" ]] ||
    fail "$(basename "$folder")/trajectory.csv differs from the uninterrupted run ($sha, expected $ref_sha)"
  jcheck "$folder/run.json" 'assert d["status"] == "completed", d["status"]
assert d["trajectory_sha256"] == args[0], d["trajectory_sha256"]' "$ref_sha"
}

# Starts `kneecosim run` of $scenario over DDS in the background, paced (2.5 s unbroken):
# $launcher, $log, $out, $children (orchestrator, left leg, right leg, crank). Extra arguments
# are appended.
start_run() {
  out=$work/run
  log=$work/run.log
  "$bin/kneecosim" run "$scenario" --pace 4 --checkpoint-interval 0 --no-plots \
    --out "$out" --domain "$domain" "$@" >"$log" 2>&1 &
  launcher=$!
  watch=$launcher
  pids+=("$launcher")
  children=()
  for name in kneecosim-orchestrator kneecosim-left-leg kneecosim-right-leg kneecosim-crank; do
    children+=("$(child_pid "$launcher" "$name")") || fail "$name was not started"
  done
  pids+=("${children[@]}")
}

# Starts the standalone orchestrator of $scenario in the background (extra arguments appended):
# $orchestrator, $log, $out.
start_orchestrator() {
  out=$work/run
  log=$work/orchestrator.log
  "$bin/kneecosim-orchestrator" "$scenario" --out "$out" --domain "$domain" --pace 4 \
    --checkpoint-interval 0 --no-plots "$@" >"$log" 2>&1 &
  orchestrator=$!
  watch=$orchestrator
  pids+=("$orchestrator")
}

# Starts participant ROLE ($1, e.g. left-leg) by hand in the background, logging to
# $work/$2.log; further arguments are environment settings. Sets $started.
start_participant() {
  local role=$1 name=$2
  shift 2
  env "$@" "$bin/kneecosim-$role" --domain "$domain" >"$work/$name.log" 2>&1 &
  started=$!
  pids+=("$started")
}

# The pid in the n-th ($2) line "ROLE replaced by HOST pid N" of log $1 (role $3, e.g. crank).
replacement_pid() {
  grep -Eo "$3 replaced by [^ ]+ pid [0-9]+" "$1" | sed -n "$2p" | grep -Eo '[0-9]+$'
}

# Every kneecosim process of this domain (and every process this script started) is gone
# within $1 s (default 5), and no background job of this shell is still running.
assert_nothing_left() {
  local seconds=${1:-5} left
  local deadline=$((SECONDS + seconds))
  while true; do
    left=$(pgrep -a -f -- "^$bin/kneecosim[-a-z]* .*--domain $domain( |$)")
    for pid in "${pids[@]}"; do
      # Still one of ours, running (a zombie, exited but not yet reaped, does not count).
      local state
      state=$(ps -o stat=,args= -p "$pid" 2>/dev/null)
      if [[ $state =~ ^[^Z][^\ ]*\ +(.*)$ && ${BASH_REMATCH[1]} == "$bin"/kneecosim* ]]; then
        left+=$'\n'"$pid $state"
      fi
    done
    left=$(sort -u <<<"$left" | sed '/^$/d')
    [[ -z $left ]] && break
    ((SECONDS >= deadline)) && fail "processes left $seconds s on: $left"
    sleep 0.05
  done
  # Reap what is left of ours (every one has exited: immediate).
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null; done
  [[ -z $(jobs -rp) ]] || fail "background jobs still running: $(jobs -r)"
}

# Sha256 of every file of folder $1, by name.
folder_digest() {
  (cd "$1" && find . -type f -print0 | sort -z | xargs -0 -r sha256sum)
}

# Checks one restart entry of run.json $1 at index $2: role $3 (underscores), pid_before $4,
# optional pid_after $5.
assert_restart_entry() {
  jcheck "$1" '
r = d["restarts"][int(args[0])]
assert r["role"] == args[1], ("role", r["role"], "expected", args[1])
assert r["pid_before"] == int(args[2]), ("pid_before", r["pid_before"], "expected", args[2])
if args[3]:
    assert r["pid_after"] == int(args[3]), ("pid_after", r["pid_after"], "expected", args[3])
assert r["pid_after"] != r["pid_before"], r
assert r["rolled_back_to_step"] <= r["last_row_before"], r
assert r["rolled_back_to_step"] % 100 == 0, ("not a restart point (every 100 steps)", r)
assert r["steps_lost"] == r["last_row_before"] - r["rolled_back_to_step"], r
assert 0 <= r["steps_lost"] <= 100, ("more than a window lost", r)
assert r["detected_unix_s"] <= r["rolled_back_unix_s"], r
assert r["epoch"] == int(args[0]) + 1, ("epoch", r["epoch"], "expected", int(args[0]) + 1)
for key in ("host_before", "host_after", "seconds_lost"):
    assert key in r, ("no " + key, r)' "$2" "$3" "$4" "${5:-}"
}

# Prints "measured: kill->rolled back S s" for restart entry $2 of run.json $1, killed at $3.
measure_rollback() {
  local rolled
  rolled=$(jcheck "$1" 'print("%.6f" % d["restarts"][int(args[0])]["rolled_back_unix_s"])' "$2") || exit 1
  echo "measured: kill->rolled back $(echo "$rolled - $3" | bc) s (restart $(($2 + 1)), $4)"
}

# `kneecosim resume` of folder $1 (further arguments passed on), up to 40 s: $resume_status.
resume() {
  local folder=$1 name
  shift
  name=$(basename "$folder")
  "$bin/kneecosim" resume "$folder" --no-plots "$@" >"$work/resume-$name.out" 2>"$work/resume-$name.log" &
  local pid=$!
  pids+=("$pid")
  local started_at
  started_at=$(now)
  wait_for "$pid" 40
  resume_status=$?
  resume_seconds=$(elapsed "$started_at")
  [[ $resume_status -ne 124 ]] || fail "kneecosim resume $name did not finish in 40 s"
}

# The run folder $1 was resumed (completed, same bytes, a resume in run.json).
assert_resumed() {
  local folder=$1
  [[ $resume_status -eq 0 ]] ||
    fail "kneecosim resume $(basename "$folder") exited with $resume_status: $(tail -5 "$work/resume-$(basename "$folder").log")"
  grep -q "kneecosim: resuming $folder from step " "$work/resume-$(basename "$folder").log" ||
    fail "resume did not say where it went on from"
  assert_same_bytes "$folder"
  jcheck "$folder/run.json" 'assert len(d.get("resumes", [])) >= 1, "no resumes in run.json"'
}

# A run folder's checkpoint file is valid JSON of this run: prints its step.
checkpoint_step() {
  jcheck "$1/checkpoint" 'assert d["format"] >= 1 and d["build_id"] and d["scenario_hash"], d.keys()
assert d["rows"] == d["step"] + 1, (d["rows"], d["step"])
print(d["step"])'
}

case $case_name in
  kill)
    role=$1 seed=$2
    role_name=${role//-/_}
    RANDOM=$seed
    target=$((500 + RANDOM % 7500))  # rows; the run has 10,001
    reference
    start_run
    wait_for_rows "$out/trajectory.csv.partial" "$target" 30
    victim=$(child_pid "$launcher" "kneecosim-$role") || fail "no $role"
    kill -9 "$victim" || fail "could not kill $role (pid $victim)"
    killed_at=$(now)
    echo "killed $role (pid $victim) at $(rows_of "$out/trajectory.csv.partial") rows (target $target, seed $seed)"
    wait_for "$launcher" 30
    status=$?
    [[ $status -eq 0 ]] || fail "kneecosim run exited with $status"
    replacement=$(grep -Eo "restarted kneecosim-$role \(pid $victim -> [0-9]+" "$log" | grep -Eo '[0-9]+$')
    [[ -n $replacement ]] || fail "the launcher did not say it restarted $role (pid $victim)"
    assert_same_bytes "$out"
    jcheck "$out/run.json" 'assert len(d.get("restarts", [])) == 1, d.get("restarts")'
    assert_restart_entry "$out/run.json" 0 "$role_name" "$victim" "$replacement"
    jcheck "$out/run.json" 'r = d["restarts"][0]
assert r["last_row_before"] >= int(args[0]) - 1, ("last_row_before", r["last_row_before"], "target", args[0])' "$target"
    measure_rollback "$out/run.json" 0 "$killed_at" "$role at row $target"
    assert_nothing_left
    echo "ok: $(grep -o "$role_name replaced by.*" "$log")"
    ;;

  two_kills)
    first=$1 second=$2 seed=$3
    RANDOM=$seed
    target=$((1000 + RANDOM % 3000))
    reference
    start_run
    wait_for_rows "$out/trajectory.csv.partial" "$target" 30
    victim1=$(child_pid "$launcher" "kneecosim-$first") || fail "no $first"
    victim2=$(child_pid "$launcher" "kneecosim-$second") || fail "no $second"
    kill -9 "$victim1" || fail "could not kill $first"
    killed1=$(now)
    wait_for_count "$log" "${first//-/_} replaced by " 1 15
    # The first restart is in: let the run go on a little from its rollback, then the second.
    back=$(grep -Eo "${first//-/_} replaced by .* rolled back to step [0-9]+" "$log" | grep -Eo '[0-9]+$')
    wait_for_rows "$out/trajectory.csv.partial" $((back + 300)) 15
    kill -9 "$victim2" || fail "could not kill $second (pid $victim2)"
    killed2=$(now)
    echo "killed $first (pid $victim1) at row >= $target, then $second (pid $victim2) after step $((back + 300))"
    wait_for "$launcher" 30
    status=$?
    [[ $status -eq 0 ]] || fail "kneecosim run exited with $status"
    assert_same_bytes "$out"
    jcheck "$out/run.json" 'assert len(d.get("restarts", [])) == 2, d.get("restarts")'
    assert_restart_entry "$out/run.json" 0 "${first//-/_}" "$victim1"
    assert_restart_entry "$out/run.json" 1 "${second//-/_}" "$victim2"
    measure_rollback "$out/run.json" 0 "$killed1" "$first"
    measure_rollback "$out/run.json" 1 "$killed2" "$second"
    [[ $(grep -c "kneecosim: restarted " "$log") -eq 2 ]] || fail "the launcher did not restart exactly 2 processes"
    assert_nothing_left
    echo "ok: two restarts, same bytes: $(grep -o "[a-z_]* replaced by.*" "$log" | paste -sd';')"
    ;;

  keeps_dying)
    role=$1
    role_name=${role//-/_}
    start_run --restarts 2
    wait_for_rows "$out/trajectory.csv.partial" 1500 30
    victim=$(child_pid "$launcher" "kneecosim-$role") || fail "no $role"
    victims=("$victim")
    for n in 1 2 3; do
      kill -9 "$victim" || fail "could not kill $role (pid $victim), kill $n"
      killed_at=$(now)
      ((n == 3)) && break
      wait_for_count "$log" "$role_name replaced by " "$n" 15
      victim=$(replacement_pid "$log" "$n" "$role_name")
      [[ -n $victim ]] || fail "no pid in the replacement line"
      victims+=("$victim")
      pids+=("$victim")
    done
    echo "killed $role 3 times: pids ${victims[*]}"
    wait_for "$launcher" 20
    status=$?
    exited=$(elapsed "$killed_at")
    [[ $status -eq 1 ]] || fail "kneecosim run exited with $status, expected 1"
    jcheck "$out/run.json" 'assert d["status"] == "aborted", d["status"]
reason = d.get("reason", "")
assert "restarts used (--restarts)" in reason, reason
assert args[0] in reason, ("the reason does not name", args[0], reason)
assert "2 of 2 restarts used" in reason, reason
assert len(d.get("restarts", [])) == 2, d.get("restarts")' "$role_name"
    assert_restart_entry "$out/run.json" 0 "$role_name" "${victims[0]}" "${victims[1]}"
    assert_restart_entry "$out/run.json" 1 "$role_name" "${victims[1]}" "${victims[2]}"
    [[ -f $out/trajectory.csv.partial && ! -e $out/trajectory.csv ]] || fail "the partial trajectory was not kept"
    [[ $(grep -c "kneecosim: restarted kneecosim-$role" "$log") -eq 2 ]] ||
      fail "the launcher did not restart $role exactly twice"
    grep -q "restarts used (--restarts)" "$log" || fail "the reason is not on stderr"
    assert_nothing_left
    echo "measured: third kill->all exited $exited s"
    echo "ok: reason: $(json_get "$out/run.json" reason | head -c 300)"
    ;;

  orchestrator_resume)
    reference
    start_run
    wait_for_rows "$out/trajectory.csv.partial" 4000 30
    kill -9 "${children[0]}" || fail "could not kill the orchestrator"
    killed_at=$(now)
    wait_for "$launcher" 15
    status=$?
    [[ $status -ne 0 && $status -ne 124 ]] || fail "kneecosim run exited with $status"
    # The participants of the killed run are gone before anything is resumed.
    assert_nothing_left 5
    gone=$(elapsed "$killed_at")
    jcheck "$out/run.json" 'assert d["status"] == "aborted", d["status"]'
    [[ ! -e $out/trajectory.csv ]] || fail "a trajectory.csv looks complete"
    step=$(checkpoint_step "$out") || exit 1
    rows=$(rows_of "$out/trajectory.csv.partial")
    ((step <= rows)) || fail "the checkpoint (step $step) is ahead of the trajectory ($rows rows)"
    resume "$out"
    assert_resumed "$out"
    jcheck "$out/run.json" 'assert d["transport"] == "dds", d["transport"]'
    assert_nothing_left
    echo "measured: orchestrator kill->every process gone $gone s; resume from step $step took $resume_seconds s"
    echo "ok: $(head -1 "$work/resume-run.log")"
    ;;

  kill_in_checkpoint)
    reference
    for transport in dds inproc; do
      folder=$work/$transport
      args=(--transport "$transport" --pace 4 --checkpoint-interval 0 --no-plots --out "$folder")
      [[ $transport == dds ]] && args+=(--domain "$domain")
      KNEECOSIM_TEST_KILL_IN_CHECKPOINT=3 "$bin/kneecosim" run "$scenario" "${args[@]}" \
        >"$work/$transport.log" 2>&1 &
      run_pid=$!
      pids+=("$run_pid")
      wait_for "$run_pid" 20
      status=$?
      [[ $status -ne 0 && $status -ne 124 ]] || fail "$transport: kneecosim run exited with $status"
      if [[ $transport == inproc ]]; then
        [[ $status -eq 137 ]] || fail "inproc: exit $status, expected 137 (SIGKILL)"
      else
        grep -q "kneecosim-orchestrator (pid [0-9]*) was killed by SIGKILL" "$work/dds.log" ||
          fail "dds: the orchestrator was not killed in its checkpoint"
      fi
      assert_nothing_left 5
      [[ -f $folder/checkpoint.partial ]] || fail "$transport: no checkpoint.partial"
      partial_bytes=$(stat -c %s "$folder/checkpoint.partial")
      if "$python" -c 'import json,sys; json.load(open(sys.argv[1]))' "$folder/checkpoint.partial" 2>/dev/null; then
        fail "$transport: checkpoint.partial is complete JSON: the write was not cut"
      fi
      step=$(checkpoint_step "$folder") || exit 1
      rows=$(rows_of "$folder/trajectory.csv.partial")
      ((step <= rows)) || fail "$transport: the checkpoint (step $step) is ahead of the trajectory ($rows rows)"
      [[ ! -e $folder/trajectory.csv ]] || fail "$transport: a trajectory.csv looks complete"
      resume "$folder"
      assert_resumed "$folder"
      assert_nothing_left
      echo "ok: $transport: killed writing checkpoint 3 ($partial_bytes bytes of checkpoint.partial left, checkpoint at step $step intact), resumed in $resume_seconds s, same bytes"
    done
    ;;

  inproc_resume)
    seed=$1
    RANDOM=$seed
    target=$((1500 + RANDOM % 6000))
    reference
    folder=$work/inproc
    # --pace 2: 5 s; the checkpoint file every second (the default).
    "$bin/kneecosim" run "$scenario" --transport inproc --pace 2 --no-plots --out "$folder" \
      >"$work/inproc.log" 2>&1 &
    run_pid=$!
    pids+=("$run_pid")
    wait_for_rows "$folder/trajectory.csv.partial" "$target" 20 "$run_pid"
    wait_for_file "$folder/checkpoint" 10
    kill -9 "$run_pid" || fail "could not kill the inproc run"
    wait_for "$run_pid" 5
    status=$?
    [[ $status -eq 137 ]] || fail "the killed run exited with $status"
    rows=$(rows_of "$folder/trajectory.csv.partial")
    step=$(checkpoint_step "$folder") || exit 1
    ((step <= rows)) || fail "the checkpoint (step $step) is ahead of the trajectory ($rows rows)"
    resume "$folder"
    assert_resumed "$folder"
    jcheck "$folder/run.json" 'assert d["transport"] == "inproc", d["transport"]'
    assert_nothing_left
    echo "measured: inproc killed at $rows rows (target $target), resumed from step $step in $resume_seconds s"
    echo "ok: $(head -1 "$work/resume-inproc.log")"
    ;;

  resume_refusals)
    # The run being refused comes from a copy of the scenario, which is then changed.
    copy=$work/pedaling.toml
    cp "$scenario" "$copy"
    reference "$copy"
    # 1. A run killed mid-run (in-process; the checkpoint at every restart point).
    killed=$work/killed
    "$bin/kneecosim" run "$copy" --transport inproc --pace 4 --checkpoint-interval 0 --no-plots \
      --out "$killed" >"$work/killed.log" 2>&1 &
    run_pid=$!
    pids+=("$run_pid")
    wait_for_rows "$killed/trajectory.csv.partial" 2000 20 "$run_pid"
    wait_for_file "$killed/checkpoint" 10
    kill -9 "$run_pid"
    wait_for "$run_pid" 5
    [[ $? -eq 137 ]] || fail "the run to kill ended on its own"
    # 2. A run killed in its first checkpoint write: no checkpoint file, only checkpoint.partial.
    first=$work/no-checkpoint
    KNEECOSIM_TEST_KILL_IN_CHECKPOINT=1 "$bin/kneecosim" run "$copy" --transport inproc \
      --checkpoint-interval 0 --no-plots --out "$first" >"$work/no-checkpoint.log" 2>&1 &
    run_pid=$!
    pids+=("$run_pid")
    wait_for "$run_pid" 20
    [[ $? -eq 137 ]] || fail "the run killed in its first checkpoint was not killed"
    [[ -f $first/checkpoint.partial && ! -e $first/checkpoint ]] ||
      fail "expected checkpoint.partial and no checkpoint in $(ls "$first")"
    # 3. A completed run whose trajectory.csv is gone (run.json still says completed).
    cp -a "$work/ref" "$work/completed-json"
    rm "$work/completed-json/trajectory.csv"
    # 4. The killed run's copy with another build_id in its checkpoint.
    cp -a "$killed" "$work/other-build"
    "$python" - "$work/other-build/checkpoint" <<'EOF' || fail "could not edit the checkpoint"
import json, sys
d = json.load(open(sys.argv[1]))
d["build_id"] = "0.0.0+edited-build"
open(sys.argv[1], "w").write(json.dumps(d, indent=1) + "\n")
EOF
    # refuse NAME FOLDER PATTERN...: exit 2, one line on stderr with every PATTERN (fixed
    # strings), the folder's files unchanged.
    refuse() {
      local name=$1 folder=$2 before after
      shift 2
      before=$(folder_digest "$folder")
      fail_label="$case_name: $name"
      resume "$folder"
      [[ $resume_status -eq 2 ]] || fail "exit status $resume_status, expected 2"
      local err
      err=$work/resume-$(basename "$folder").log
      [[ $(wc -l <"$err") -eq 1 ]] || fail "expected one line on stderr, got: $(cat "$err")"
      for pattern in "$@"; do
        grep -Fq -- "$pattern" "$err" || fail "stderr lacks '$pattern': $(cat "$err")"
      done
      after=$(folder_digest "$folder")
      [[ $before == "$after" ]] || fail "the folder changed: $(diff <(echo "$before") <(echo "$after"))"
      echo "ok: $name: $(cat "$err")"
      unset fail_label
    }
    refuse "completed run" "$work/ref" "$work/ref" "trajectory.csv"
    refuse "run.json completed" "$work/completed-json" "$work/completed-json/run.json" "completed"
    refuse "no checkpoint" "$first" "$first" "no checkpoint"
    refuse "other build_id" "$work/other-build" "$work/other-build/checkpoint" "build_id" \
      "0.0.0+edited-build"
    # 5. The scenario changed after the start: the copy's t_end.
    sed -i 's/^t_end = 10.0$/t_end = 9.0/' "$copy"
    grep -q '^t_end = 9.0$' "$copy" || fail "could not edit the scenario copy"
    refuse "scenario changed" "$killed" "$killed/checkpoint" "scenario_hash" "$copy"
    # The same folder resumes once the scenario is back as it was: it was refused for that only.
    cp "$scenario" "$copy"
    resume "$killed"
    assert_resumed "$killed"
    assert_nothing_left
    echo "ok: the refused run resumed to the same bytes once its scenario was restored"
    ;;

  hand_replacement | other_build)
    role=$1
    role_name=${role//-/_}
    reference
    start_orchestrator
    for r in left-leg right-leg crank; do
      start_participant "$r" "$r"
      eval "pid_${r//-/_}=$started"
    done
    wait_for_rows "$out/trajectory.csv.partial" 3000 30
    victim_var=pid_$role_name
    victim=${!victim_var}
    kill -9 "$victim" || fail "could not kill $role (pid $victim)"
    killed_at=$(now)
    wait_for "$victim" 5
    [[ $? -eq 137 ]] || fail "the killed $role did not end with SIGKILL"
    if [[ $case_name == other_build ]]; then
      start_participant "$role" bad KNEECOSIM_TEST_BUILD_ID=0.0.0+other-build
      bad=$started
      wait_for "$bad" 10
      status=$?
      [[ $status -ne 0 && $status -ne 124 ]] || fail "the replacement of another build exited with $status"
      own_build=$("$bin/kneecosim-orchestrator" --version | awk '{print $2}')
      [[ -n $own_build ]] || fail "no build id from kneecosim-orchestrator --version"
      if ! grep -Fq "0.0.0+other-build" "$work/bad.log" || ! grep -Fq "$own_build" "$work/bad.log"; then
        fail "the refused participant's message does not name both builds: $(cat "$work/bad.log")"
      fi
      grep -Fq "refused $role_name (" "$log" || fail "the orchestrator did not say it refused it"
    fi
    start_participant "$role" replacement
    replacement=$started
    wait_for "$orchestrator" 30
    status=$?
    [[ $status -eq 0 ]] || fail "the orchestrator exited with $status"
    for r in left_leg right_leg crank; do
      var=pid_$r
      [[ $r == "$role_name" ]] && var=replacement
      wait_for "${!var}" 10
      status=$?
      [[ $status -eq 0 ]] || fail "$r (pid ${!var}) exited with $status"
    done
    assert_same_bytes "$out"
    jcheck "$out/run.json" 'assert len(d.get("restarts", [])) == 1, d.get("restarts")'
    assert_restart_entry "$out/run.json" 0 "$role_name" "$victim" "$replacement"
    if [[ $case_name == other_build ]]; then
      jcheck "$out/run.json" 'refused = d.get("refused_participants", [])
assert refused, "no refused_participants"
assert any(r["pid"] == int(args[0]) and r["role"] == args[1] for r in refused), refused' "$bad" "$role_name"
      echo "ok: refused: $(cat "$work/bad.log")"
    fi
    measure_rollback "$out/run.json" 0 "$killed_at" "$role by hand"
    assert_nothing_left
    echo "ok: $(grep -o "$role_name replaced by.*" "$log")"
    ;;

  rejoin_timeout)
    role=$1
    role_name=${role//-/_}
    start_orchestrator --rejoin-timeout 3
    survivors=()
    for r in left-leg right-leg crank; do
      start_participant "$r" "$r"
      if [[ $r == "$role" ]]; then victim=$started; else survivors+=("$started"); fi
    done
    wait_for_rows "$out/trajectory.csv.partial" 3000 30
    kill -9 "$victim" || fail "could not kill $role"
    killed_at=$(now)
    wait_for "$orchestrator" 15
    status=$?
    exited=$(elapsed "$killed_at")
    [[ $status -eq 1 ]] || fail "the orchestrator exited with $status, expected 1"
    # The 750 ms lease, then the 3 s wait, then the abort.
    less_than 3 "$exited" || fail "the orchestrator gave up after $exited s: it did not wait 3 s"
    less_than "$exited" 5.5 || fail "the orchestrator took $exited s to give up (lease + 3 s)"
    grep -q "$role_name.*--rejoin-timeout" "$log" || fail "stderr does not name $role_name and --rejoin-timeout"
    jcheck "$out/run.json" 'assert d["status"] == "aborted", d["status"]
reason = d.get("reason", "")
assert "--rejoin-timeout" in reason and args[0] in reason, reason' "$role_name"
    for pid in "${survivors[@]}"; do
      wait_for "$pid" 10
      status=$?
      [[ $status -ne 0 && $status -ne 124 ]] || fail "survivor $pid exited with $status"
    done
    survivors_gone=$(elapsed "$killed_at")
    wait_for "$victim" 1
    assert_nothing_left
    echo "measured: rejoin timeout: kill->orchestrator exit $exited s, ->survivors exited $survivors_gone s"
    echo "ok: $(grep -o "lost $role_name.*--rejoin-timeout.*" "$log" | tail -1 | head -c 300)"
    ;;

  late_duplicate)
    # A second left leg for the run while its first is alive and stepping: refused once its
    # grace period (2.5 s: it could be a replacement) is over, named on the orchestrator's
    # output and in run.json; the run goes on with the first, to the same bytes.
    # 30 s simulated at pace 4: 7.5 s, time enough for the second one's join and grace period.
    scenario=$work/pedaling-30s.toml
    sed 's/^t_end = 10.0$/t_end = 30.0/' "$scenarios/pedaling.toml" >"$scenario"
    grep -q '^t_end = 30.0$' "$scenario" || fail "could not make the 30 s scenario"
    reference
    start_run --run-id "late-dup-$$"
    wait_for_rows "$out/trajectory.csv.partial" 500 30
    "$bin/kneecosim-left-leg" --domain "$domain" --run-id "late-dup-$$" --join-timeout 15 \
      >"$work/second.log" 2>&1 &
    second=$!
    pids+=("$second")
    wait_for "$second" 20
    status=$?
    [[ $status -eq 1 ]] || fail "the second left leg exited with $status, not 1"
    grep -q "refused it: two left_leg participants for run late-dup-$$: .*the run goes on with the first" \
      "$work/second.log" || fail "the second left leg was not told why: $(cat "$work/second.log")"
    grep -q "refused left_leg (.* pid $second)" "$log" ||
      fail "the orchestrator did not name the refused left leg (pid $second)"
    wait_for "$launcher" 30
    status=$?
    [[ $status -eq 0 ]] || fail "kneecosim run exited with $status"
    assert_same_bytes "$out"
    jcheck "$out/run.json" 'refused = d.get("refused_participants", [])
assert [r["pid"] for r in refused] == [int(args[0])], refused
assert refused[0]["role"] == "left_leg" and "two left_leg participants" in refused[0]["reason"], refused
assert not d.get("restarts"), d.get("restarts")' "$second"
    assert_nothing_left
    echo "ok: the late second left leg (pid $second) was refused and named; the run went on to the same bytes"
    ;;

  shm)
    [[ ${KNEECOSIM_PRIVATE_SHM:-} == 1 ]] || fail "not in a private /dev/shm"
    # files: every Fast DDS file; segments: all but the port files (fastrtps_port<N> and their
    # sem. mutexes), which Fast DDS keeps for a port once a process using it was killed and
    # reuses (one set per port in use, docs/faults.md): the segments and data-sharing files are
    # what kneecosim removes after a kill.
    files() {
      find /dev/shm -maxdepth 1 \( -name 'fastrtps_*' -o -name 'fast_datasharing_*' -o -name 'sem.fastrtps_*' \) | wc -l
    }
    segments() {
      find /dev/shm -maxdepth 1 \( -name 'fastrtps_*' -o -name 'fast_datasharing_*' -o -name 'sem.fastrtps_*' \) \
        ! -name 'fastrtps_port*' ! -name 'sem.fastrtps_port*' | wc -l
    }
    # Counted after a short normal run: its processes clean what killed ones left at start-up
    # and shutdown, except files younger than 1 s: let those age first (bounded). Sets
    # counted_files and counted_segments.
    count_after_clean_run() {
      local deadline=$((SECONDS + 10))
      while [[ -n $(find /dev/shm -maxdepth 1 -name 'fast*' -newermt '-1.5 seconds' -print -quit) ]]; do
        ((SECONDS < deadline)) || fail "Fast DDS files in /dev/shm keep changing"
        sleep 0.1
      done
      "$bin/kneecosim" run "$scenario" --set cosim.t_end=0.2 --no-plots --out "$work/clean-$1" \
        --domain "$domain" --dds-transport default >"$work/clean-$1.log" 2>&1 ||
        fail "the normal run ($1) failed"
      counted_files=$(files)
      counted_segments=$(segments)
    }
    # A run over Fast DDS's default transports (shared memory, data-sharing: the ones that leave
    # files) with ROLE ($1) killed at 2000 rows and replaced: same bytes, one restart.
    restart_run() {
      rm -rf "$work/run"
      start_run --dds-transport default
      wait_for_rows "$out/trajectory.csv.partial" 2000 30
      # The run does use shared memory (else there is nothing to count).
      during=$(segments)
      ((during > 0)) || fail "no Fast DDS segment in /dev/shm during a --dds-transport default run"
      victim=$(child_pid "$launcher" "kneecosim-$1") || fail "no $1"
      kill -9 "$victim"
      wait_for "$launcher" 30
      status=$?
      [[ $status -ne 124 ]] || fail "the run with $1 killed (--dds-transport default) did not end"
      if [[ $status -ne 0 ]]; then
        # Fast DDS 2.9's shared memory after a kill -9 (docs/faults.md, "Shared memory"): about
        # 1 run in 4 here loses a live survivor or a sample and ends on the rejoin or step
        # timeout. Said, not failed: this case counts files; the restart cases (udp, the
        # default transport) assert the bytes. It must still end, clean, with nothing left.
        echo "note: the run with $1 killed over shared memory failed (exit $status), the known" \
          "Fast DDS shared-memory problem: $(grep -m1 'run aborted' "$log" || tail -1 "$log")"
        right_after=$(files)
        return
      fi
      assert_same_bytes "$out"
      # The killed role's restart is there. (Over shared memory a kill -9 can also make a
      # survivor abort, `Interprocess mutex timeout when locking` (docs/faults.md), which is
      # restarted too: said, not failed here, as this case counts files; the restart cases
      # over udp assert exactly one restart.)
      jcheck "$out/run.json" 'restarts = d.get("restarts", [])
assert any(r["role"] == args[0] and r["pid_before"] == int(args[1]) for r in restarts), restarts
for r in restarts:
    assert r["rolled_back_to_step"] <= r["last_row_before"], r
    if r["pid_before"] != int(args[1]):
        print("note: another restart in the same run:", r["role"], "pid", r["pid_before"], "->", r["pid_after"])' \
        "${1//-/_}" "$victim"
      right_after=$(files)
    }
    reference
    count_after_clean_run before
    before_files=$counted_files before_segments=$counted_segments
    restart_run left-leg
    right_after_1=$right_after during_1=$during
    count_after_clean_run after-1
    after1_files=$counted_files after1_segments=$counted_segments
    restart_run crank
    right_after_2=$right_after
    count_after_clean_run after-2
    after2_files=$counted_files after2_segments=$counted_segments
    assert_nothing_left
    echo "measured: Fast DDS files in /dev/shm (of them segments and data-sharing files):" \
      "after a clean run $before_files ($before_segments);" \
      "during restart run 1 ($during_1 segments), right after it $right_after_1, after a clean run $after1_files ($after1_segments);" \
      "right after restart run 2 $right_after_2, after a clean run $after2_files ($after2_segments)"
    ((after1_segments <= before_segments && after2_segments <= before_segments)) ||
      { ls -la /dev/shm >&2; fail "segments or data-sharing files left after the restarts"; }
    # Port files: two ports per DDS participant id, a port file and its mutex each; at most five
    # processes (the orchestrator, three participants, a replacement) are on the domain at once,
    # so ids 0..4: 20 files whatever the number of restarts (which set is left varies: 8 or 12
    # files seen after one run).
    ((after1_files - after1_segments <= 20 && after2_files - after2_segments <= 20)) ||
      { ls -la /dev/shm >&2; fail "more port files than five participants' ($after1_files, then $after2_files)"; }
    echo "ok: no Fast DDS segment or data-sharing file left after the restarts; port files $after1_files, then $after2_files (at most 20)"
    ;;

  *)
    echo "unknown case $case_name" >&2
    exit 64
    ;;
esac
