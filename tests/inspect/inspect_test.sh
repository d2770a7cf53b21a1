#!/bin/bash
# Inspection tests: `topics`, `echo`, `hz` and `record` against a real `kneecosim run` over DDS.
#   inspect_test.sh BIN_DIR INSPECT SCENARIO_DIR DOMAIN CASE [ARGS...]
# BIN_DIR holds kneecosim and the four kneecosim-* executables; INSPECT runs the inspection
# commands (`kneecosim` itself, or the test driver kneecosim-inspect-test); DOMAIN is a DDS
# domain id of this test alone. Cases:
#   topics             during a run: the four processes with role, host, pid and run id; every
#                      project topic with its type, writer/reader counts and QoS
#   echo               echo in text, json and csv started before a run print the samples; the
#                      run (with them attached) is byte-identical to --transport inproc
#   hz                 during a run: rate and spread lines, a plausible rate
#   record TRANSPORT   record started before a run: done seen, record.json written, the
#                      left/right/crank columns equal trajectory.csv's for every step (string
#                      equality of the %.17g numbers); the run is byte-identical to inproc
#   bad_input          unknown topic, bad format, existing --out: exit 2, one-line error
#   hz_silent          nobody writes: hz (with and without --count), echo and record end by
#                      themselves with --timeout, exit 1
# Every child is killed by the EXIT trap; every wait is bounded.
set -uo pipefail
# shellcheck source=../lib/test_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../lib/test_lib.sh"

if [[ $# -lt 5 ]]; then
  echo "usage: $0 BIN_DIR INSPECT SCENARIO_DIR DOMAIN CASE [ARGS...]" >&2
  exit 64
fi
bin=$(realpath "$1")
inspect=$(realpath "$2")
scenarios=$(realpath "$3")
domain=$4
case_name=$5
shift 5
start_work

# Starts `kneecosim run SCENARIO` over DDS in the background (run id $run_id, out $work/run).
start_run() {
  local scenario=$1
  shift
  "$bin/kneecosim" run "$scenarios/$scenario.toml" --transport dds --domain "$domain" \
    --run-id "$run_id" --no-plots --out "$work/run" "$@" >"$work/run.log" 2>&1 &
  run_pid=$!
  pids+=("$run_pid")
}

# Starts an inspection command in the background; its stdout goes to $work/$1.out, stderr to
# $work/$1.log. Sets last_pid.
start_tool() {
  local name=$1
  shift
  "$inspect" "$@" >"$work/$name.out" 2>"$work/$name.log" &
  last_pid=$!
  pids+=("$last_pid")
}

# Blocks until the run is stepping: one left-leg state sample of this run has been seen.
wait_until_stepping() {
  "$inspect" echo kneecosim/left_leg/state --domain "$domain" --run-id "$run_id" --count 1 \
    --timeout 30 >"$work/probe.out" 2>"$work/probe.log" || fail "the run never started stepping"
}

# trajectory.csv of an inproc run of the same scenario equals the DDS run's.
compare_with_inproc() {
  local scenario=$1
  shift
  "$bin/kneecosim" run "$scenarios/$scenario.toml" --transport inproc --no-plots \
    --out "$work/inproc" "$@" >"$work/inproc.log" 2>&1 || fail "inproc run failed"
  cmp "$work/inproc/trajectory.csv" "$work/run/trajectory.csv" ||
    fail "the DDS run watched by the tools differs from --transport inproc"
}

run_id="inspect-test-$domain-$$"
case $case_name in
  topics)
    # Paced (2x real time: 5 s): unpaced, a waveform run is over in a fraction of a second.
    start_run paper --set cosim.t_end=10 --pace 2
    wait_until_stepping
    "$inspect" topics --domain "$domain" --wait 1.5 >"$work/topics.out" 2>"$work/topics.log" ||
      fail "topics exited non-zero"
    cat "$work/topics.out"
    for role in orchestrator left_leg right_leg crank; do
      # host and pid come from the participant user data ("kneecosim host=H pid=P"), "-" from a
      # build whose Domain does not write it.
      grep -Eq "^  $role +[^ ]+ +([0-9]+|-)  $run_id\$" "$work/topics.out" ||
        fail "no participant line 'role host pid run id' for $role"
    done
    # Writers and readers as docs/protocol.md has them (the probe echo has left by now). The paper
    # scenario's links to the crank have zero gain: only the right leg (tau link) and the
    # orchestrator read the left leg; only the orchestrator reads the right leg and the crank.
    for expected in \
      "kneecosim/config +kneecosim::RunConfigMsg +1 +3 .*w:TRANSIENT_LOCAL" \
      "kneecosim/grant +kneecosim::StepGrantMsg +1 +3 " \
      "kneecosim/left_leg/state +kneecosim::LegWaveformMsg +1 +2 +r:RELIABLE w:RELIABLE +r:VOLATILE w:VOLATILE" \
      "kneecosim/right_leg/state +kneecosim::LegWaveformMsg +1 +1 " \
      "kneecosim/crank/state +kneecosim::CrankWaveformMsg +1 +1 " \
      "kneecosim/abort +kneecosim::AbortMsg +4 +4 " \
      "kneecosim/rollback +kneecosim::RollbackMsg +1 +3 .*w:TRANSIENT_LOCAL"; do
      grep -Eq "^  $expected" "$work/topics.out" || fail "topics lacks a line like '$expected'"
    done
    grep -q "(foreign)\|type mismatch" "$work/topics.out" && fail "a kneecosim topic marked foreign"
    wait_for "$run_pid" 60 || fail "the run failed with topics watching"
    ;;

  echo)
    start_tool echo_json echo kneecosim/left_leg/state --domain "$domain" --format json --count 5
    json_pid=$last_pid
    start_tool echo_csv echo kneecosim/crank/state --domain "$domain" --format csv --count 2 \
      --run-id "$run_id"
    csv_pid=$last_pid
    start_tool echo_text echo kneecosim/config --domain "$domain" --count 1
    text_pid=$last_pid
    for name in echo_json echo_csv echo_text; do wait_for_text "$work/$name.log" listening 20; done
    start_run paper --set cosim.t_end=2
    wait_for "$json_pid" 30 || fail "echo --format json did not print 5 samples"
    wait_for "$csv_pid" 30 || fail "echo --format csv did not print 2 samples"
    wait_for "$text_pid" 30 || fail "echo of kneecosim/config did not print it"
    wait_for "$run_pid" 60 || fail "the run failed with echo attached"
    python3 - "$work/echo_json.out" "$run_id" <<'EOF' || fail "echo --format json: not 5 waveform samples of JSON lines"
import json, sys
samples = set()
for line in open(sys.argv[1]):
    point = json.loads(line)
    assert point["run_id"] == sys.argv[2] and point["role"] == "left_leg", point
    assert set(point) == {"run_id", "window", "iteration", "residual", "epoch", "step", "role", "q_rad",
                          "qdot_rad_s", "qddot_rad_s2", "drive_torque", "kink_torque",
                          "kink_torque_rate"}, point
    samples.add((point["window"], point["iteration"]))
# One line per macro point; --count counts samples (waveforms: the initial one, window -1, then
# one a window: the paper scenario takes one iteration). BEST_EFFORT may lose one.
assert len(samples) == 5 and all(i == (0 if w < 0 else 1) for w, i in samples), samples
EOF
    head -n 1 "$work/echo_csv.out" |
      grep -q "^run_id,window,iteration,residual,epoch,step,theta_rad,omega_rad_s,alpha_rad_s2,q_ref_left_rad" ||
      fail "echo --format csv has no header"
    # The header and two samples, a line a point: the initial waveform has one, a window 100.
    lines=$(wc -l <"$work/echo_csv.out")
    ((lines >= 3 && lines <= 201)) || fail "echo --format csv printed $lines lines"
    grep -q "^run_id=$run_id step=-1 protocol_version=3 build_id=.* step_count=2000 scenario_json=" \
      "$work/echo_text.out" || fail "echo of kneecosim/config: unexpected text"
    compare_with_inproc paper --set cosim.t_end=2
    ;;

  hz)
    # Jacobi: one waveform sample per step, the per-step rate hz is made for; paced (2x real
    # time: 5 s) so that the run outlasts hz's two windows even on a loaded machine.
    start_run paper --set cosim.t_end=10 --set cosim.scheme=jacobi --pace 2
    wait_until_stepping
    "$inspect" hz kneecosim/crank/state --domain "$domain" --window 0.5 --count 2 --timeout 30 \
      >"$work/hz.out" 2>"$work/hz.log" || fail "hz exited non-zero"
    cat "$work/hz.out"
    [[ $(wc -l <"$work/hz.out") -eq 2 ]] || fail "hz --count 2 printed other than 2 lines"
    # Lockstep over DDS runs at several hundred to thousands of steps per second.
    awk '{ if ($2 != "rate" || $3 + 0 < 100) exit 1 }' "$work/hz.out" ||
      fail "hz: no rate line, or a rate below 100 Hz"
    grep -q "interval min .* ms  max .* ms  mean .* ms  std .* ms" "$work/hz.out" ||
      fail "hz: no spread"
    wait_for "$run_pid" 60 || fail "the run failed with hz watching"
    ;;

  hz_silent)
    # Issue 12: hz on a topic nobody writes ends by itself with --timeout (exit 1, saying so);
    # echo and record do the same with theirs.
    started=$SECONDS
    "$inspect" hz kneecosim/crank/state --domain "$domain" --count 2 --timeout 2 \
      >"$work/hz.out" 2>"$work/hz.log" &
    hz=$!
    pids+=("$hz")
    wait_for "$hz" 15
    status=$?
    [[ $status -eq 1 ]] || fail "hz --timeout 2 on a silent topic exited with $status, not 1"
    grep -q "hz: timeout after 2 s: 0 samples on kneecosim/crank/state, 0 of 2 windows" \
      "$work/hz.log" || fail "hz did not say it timed out: $(cat "$work/hz.log")"
    [[ ! -s $work/hz.out ]] || fail "hz printed a rate for a silent topic"
    "$inspect" hz kneecosim/crank/state --domain "$domain" --timeout 1 >"$work/hz2.out" 2>"$work/hz2.log"
    [[ $? -eq 1 ]] || fail "hz --timeout 1 without --count did not exit 1"
    "$inspect" echo kneecosim/crank/state --domain "$domain" --count 1 --timeout 1 \
      >"$work/echo.out" 2>"$work/echo.log"
    [[ $? -eq 1 ]] || fail "echo --timeout 1 on a silent topic did not exit 1"
    "$inspect" record --out "$work/rec" --domain "$domain" --timeout 1 >"$work/rec.out" 2>"$work/rec.log"
    [[ $? -eq 1 ]] || fail "record --timeout 1 with no run did not exit 1"
    echo "silent topic: every watch command ended by itself in $((SECONDS - started)) s"
    ;;

  record)
    transport=$1
    start_tool record record --out "$work/rec" --domain "$domain" --dds-transport "$transport" \
      --timeout 60
    record_pid=$last_pid
    wait_for_text "$work/record.log" listening 20
    start_run paper --set cosim.t_end=2 --dds-transport "$transport"
    wait_for "$run_pid" 60 || fail "the run failed with record attached"
    wait_for "$record_pid" 30 || fail "record did not finish with the run"
    json_is "$work/rec/record.json" stopped_by done || fail "record.json: not stopped by done"
    json_is "$work/rec/record.json" run_id "$run_id" || fail "record.json: wrong run id"
    python3 - "$work/run/trajectory.csv" "$work/rec" <<'EOF' || fail "recorded states differ from trajectory.csv"
import csv, sys
trajectory = list(csv.DictReader(open(sys.argv[1])))
def rows(name):
    return {int(r["step"]): r for r in csv.DictReader(open(f"{sys.argv[2]}/{name}.csv"))}
# The waveform topics, read RELIABLE: every sample. The paper scenario takes one iteration a
# window, so each step is in exactly one sample.
left, right = rows("kneecosim_left_leg_state"), rows("kneecosim_right_leg_state")
crank = rows("kneecosim_crank_state")
checked_states = 0
for step, row in enumerate(trajectory):
    for side, table in (("left", left), ("right", right)):
        r = table[step]
        got = (r["q_rad"], r["qdot_rad_s"], r["drive_torque"])
        want = (row[f"{side}_q"], row[f"{side}_qdot"], row[f"{side}_torque"])
        assert got == want, (side, step, got, want)
        checked_states += 1
    got = (crank[step]["theta_rad"], crank[step]["omega_rad_s"])
    assert got == (row["crank_theta"], row["crank_omega"]), ("crank", step, got)
grants = list(csv.DictReader(open(f"{sys.argv[2]}/kneecosim_grant.csv")))
rosters = {(g["roster_left_leg"], g["roster_right_leg"], g["roster_crank"]) for g in grants}
assert len(rosters) == 1, ("the roster changed during the run", rosters)
roster = rosters.pop()
assert len(set(roster)) == 3 and all(len(p.split(".")) == 12 for p in roster), roster
assert "00.00.00.00.00.00.00.00.00.00.00.00" not in roster, roster
print(f"{len(trajectory)} steps equal in the recorded waveforms ({checked_states} leg rows); "
      f"roster {roster}")
EOF
    compare_with_inproc paper --set cosim.t_end=2
    ;;

  bad_input)
    "$inspect" echo kneecosim/nope --domain "$domain" >"$work/bad.out" 2>"$work/bad.log"
    [[ $? -eq 2 ]] || fail "unknown topic: exit status not 2"
    grep -q "topic 'kneecosim/nope': not a kneecosim topic; valid: kneecosim/config, " \
      "$work/bad.log" || fail "unknown topic: no list of valid topics"
    [[ $(wc -l <"$work/bad.log") -eq 1 ]] || fail "unknown topic: error is not one line"
    "$inspect" hz kneecosim/nope --domain "$domain" >"$work/bad.out" 2>"$work/bad.log"
    [[ $? -eq 2 ]] || fail "hz unknown topic: exit status not 2"
    "$inspect" echo kneecosim/grant --format xml --domain "$domain" >"$work/bad.out" 2>"$work/bad.log"
    [[ $? -eq 2 ]] || fail "bad --format: exit status not 2"
    mkdir "$work/exists"
    "$inspect" record --out "$work/exists" --domain "$domain" >"$work/bad.out" 2>"$work/bad.log"
    [[ $? -eq 2 ]] || fail "existing --out: exit status not 2"
    grep -q "already exists" "$work/bad.log" || fail "existing --out: no reason given"
    [[ -z $(ls -A "$work/exists") ]] || fail "existing --out: something was written"
    "$inspect" echo kneecosim/grant --run-id 'bad id!' --domain "$domain" >"$work/bad.out" 2>"$work/bad.log"
    [[ $? -eq 2 ]] || fail "bad --run-id: exit status not 2"
    # No run on the domain: record times out, exit 1, and leaves no folder (issue 19 item 4).
    "$inspect" record --out "$work/none" --timeout 1 --domain "$domain" >"$work/bad.out" 2>"$work/bad.log"
    [[ $? -eq 1 ]] || fail "record with no run: exit status not 1"
    [[ ! -e $work/none ]] || fail "record with no run left the folder $(ls -A "$work/none")"
    grep -q "record: no sample of any run came (--timeout 1 s); nothing written" "$work/bad.log" ||
      fail "record with no run: does not say so: $(cat "$work/bad.log")"
    ;;

  *)
    fail "unknown case $case_name"
    ;;
esac
echo "PASS ($case_name)"
