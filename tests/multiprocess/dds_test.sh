#!/bin/bash
# Multiprocess tests: the real executables over Fast DDS on this host.
#   dds_test.sh BIN_DIR SCENARIO_DIR DOMAIN CASE [ARGS...]
# BIN_DIR holds kneecosim and the four kneecosim-* executables; DOMAIN is a DDS domain id of
# this test alone (so `ctest -j` never mixes two tests' samples). Cases:
#   compare SCENARIO TRANSPORT [--set k=v]...  `kneecosim run` over DDS (TRANSPORT) writes a
#                                              trajectory.csv byte-identical to --transport inproc
#   repeat SCENARIO TRANSPORT N [--set k=v]... the same N times in a row
#   by_hand ORDER [--set k=v]...               the four executables started one by one in ORDER
#                                              (e.g. "crank orchestrator left-leg right-leg")
#   orchestrator_lost                          kill -9 the orchestrator mid-run: every participant
#                                              exits non-zero within 3 s saying so
#   duplicate_role                             two cranks: the run does not start, the
#                                              orchestrator exits 1 naming both
#   join_timeout                               no participant: exit 1 naming the missing roles
#   bad_input                                  a bad --set: exit 2, nothing spawned or written
#   non_convergence                            a window that cannot converge: exit 1 naming it
#   round_trace                                KNEECOSIM_ROUND_TRACE=DIR: each participant
#                                              writes its round breakdown there (one entry per
#                                              round, each a time > 0), the bytes unchanged
# Every child is killed by the EXIT trap; every wait is bounded.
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

# inproc reference for SCENARIO with the --set arguments given.
reference() {
  local scenario=$1
  shift
  "$bin/kneecosim" run "$scenarios/$scenario.toml" --transport inproc --no-plots \
    --out "$work/inproc" "$@" >"$work/inproc.log" 2>&1 || fail "inproc run failed"
}

case $case_name in
  compare | repeat)
    scenario=$1 transport=$2
    shift 2
    count=1
    if [[ $case_name == repeat ]]; then
      count=$1
      shift
    fi
    reference "$scenario" "$@"
    for ((i = 1; i <= count; i++)); do
      out="$work/dds-$i"
      "$bin/kneecosim" run "$scenarios/$scenario.toml" --transport dds --dds-transport "$transport" \
        --domain "$domain" --no-plots --out "$out" "$@" >"$work/dds-$i.log" 2>&1 ||
        fail "dds run $i ($transport) exited non-zero"
      cmp "$work/inproc/trajectory.csv" "$out/trajectory.csv" ||
        fail "dds run $i ($transport): trajectory.csv differs from inproc"
      json_is "$out/run.json" status completed || fail "run.json does not say completed"
      json_is "$out/run.json" transport dds || fail "run.json does not say dds"
      json_true "$out/run.json" 'len({p["pid"] for p in d["participants"]}) == 3' ||
        fail "run.json lacks the three pids"
    done
    echo "ok: $scenario over dds/$transport x$count is byte-identical to inproc"
    ;;

  by_hand)
    order=$1
    shift
    reference paper "$@"
    for name in $order; do
      if [[ $name == orchestrator ]]; then
        "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" "$@" --out "$work/dds" \
          --domain "$domain" --no-plots >"$work/orchestrator.log" 2>&1 &
        orchestrator=$!
        pids+=("$orchestrator")
      else
        "$bin/kneecosim-$name" --domain "$domain" >"$work/$name.log" 2>&1 &
        pids+=($!)
      fi
    done
    wait_for "$orchestrator" 60 || fail "orchestrator exited with $?"
    for pid in "${pids[@]}"; do
      wait_for "$pid" 10 || fail "process $pid exited with $?"
    done
    cmp "$work/inproc/trajectory.csv" "$work/dds/trajectory.csv" ||
      fail "trajectory.csv differs from inproc"
    echo "ok: started by hand in the order '$order', byte-identical to inproc"
    ;;

  orchestrator_lost)
    "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" --set cosim.t_end=3600 --no-plots \
      --out "$work/dds" --domain "$domain" >"$work/orchestrator.log" 2>&1 &
    orchestrator=$!
    pids+=("$orchestrator")
    participants=()
    for name in left-leg right-leg crank; do
      "$bin/kneecosim-$name" --domain "$domain" >"$work/$name.log" 2>&1 &
      participants+=($!)
      pids+=($!)
    done
    # Stepping has started once every participant joined and matched (the first grant follows).
    wait_for_text "$work/orchestrator.log" "all joined and matched" 20
    kill -9 "$orchestrator"
    killed_at=$(date +%s.%N)
    for pid in "${participants[@]}"; do
      wait_for "$pid" 5
      status=$?
      [[ $status -ne 0 && $status -ne 124 ]] || fail "participant $pid exited with $status"
    done
    elapsed=$(echo "$(date +%s.%N) - $killed_at" | bc)
    # docs/design.md: noticed within 2 s (measured about 1 s, docs/faults.md); asserted
    # loosely for a loaded 2-core machine running the suite in parallel.
    (($(echo "$elapsed < 5" | bc))) || fail "participants took $elapsed s to notice"
    for name in left-leg right-leg crank; do
      grep -q "orchestrator lost" "$work/$name.log" || fail "$name does not say why it exited"
    done
    echo "ok: every participant exited $elapsed s after the orchestrator was killed"
    ;;

  duplicate_role)
    "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" --set cosim.t_end=1 --no-plots \
      --out "$work/dds" --domain "$domain" >"$work/orchestrator.log" 2>&1 &
    orchestrator=$!
    pids+=("$orchestrator")
    for name in crank crank; do
      "$bin/kneecosim-$name" --domain "$domain" >>"$work/$name.log" 2>&1 &
      pids+=($!)
    done
    wait_for "$orchestrator" 20
    status=$?
    [[ $status -eq 1 ]] || fail "orchestrator exited with $status, expected 1"
    grep -q "two crank participants" "$work/orchestrator.log" || fail "no message naming both"
    [[ ! -e $work/dds/trajectory.csv ]] || fail "a trajectory was written"
    echo "ok: $(grep -o 'two crank participants.*' "$work/orchestrator.log" | head -1)"
    ;;

  join_timeout)
    "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" --join-timeout 1 --no-plots \
      --out "$work/dds" --domain "$domain" >"$work/orchestrator.log" 2>&1 &
    orchestrator=$!
    pids+=("$orchestrator")
    wait_for "$orchestrator" 10
    status=$?
    [[ $status -eq 1 ]] || fail "orchestrator exited with $status, expected 1"
    grep -q "missing left_leg, right_leg, crank" "$work/orchestrator.log" ||
      fail "the message does not name the missing roles"
    echo "ok: $(grep -o 'join timeout.*' "$work/orchestrator.log")"
    ;;

  bad_input)
    "$bin/kneecosim" run "$scenarios/paper.toml" --set model.nonsense=1 --domain "$domain" \
      --out "$work/dds" >"$work/kneecosim.log" 2>&1
    status=$?
    [[ $status -eq 2 ]] || fail "exit status $status, expected 2"
    [[ ! -e $work/dds ]] || fail "the output folder was created"
    [[ $(wc -l <"$work/kneecosim.log") -eq 1 ]] || fail "expected a one-line error"
    echo "ok: $(cat "$work/kneecosim.log")"
    ;;

  non_convergence)
    # A window that cannot converge: every process ends, exit 1, the reason names the window,
    # its time span, the iterations and each role's residual; the rows before it are kept.
    "$bin/kneecosim" run "$scenarios/pedaling.toml" --domain "$domain" --no-plots \
      --out "$work/dds" --set cosim.max_iterations=2 --set cosim.tolerance=1e-14 \
      >"$work/kneecosim.log" 2>&1
    status=$?
    cat "$work/kneecosim.log"
    [[ $status -eq 1 ]] || fail "exit status $status, expected 1"
    grep -q "window 0 (t = 0 to 0.1 s, steps 0 to 100) did not converge in 2 iterations" \
      "$work/kneecosim.log" || fail "the reason does not name the window and its span"
    grep -Eq "residuals at iteration 2: left_leg [0-9.e-]+, right_leg [0-9.e-]+, crank [0-9.e-]+" \
      "$work/kneecosim.log" || fail "the reason does not give each role's residual"
    json_is "$work/dds/run.json" status aborted || fail "run.json does not say aborted"
    ls "$work/dds"/trajectory.csv* >/dev/null 2>&1 || fail "no partial trajectory kept"
    # The advice is an action that can succeed (issue 19 item 3): not `kneecosim resume` (the
    # same window would fail again) but a new run, as a command to copy; it converges.
    ! grep -q "kneecosim resume" "$work/kneecosim.log" ||
      fail "a convergence failure advises kneecosim resume, which fails the same way"
    advice=$(grep -o "start a new one with more iterations.*: kneecosim run .*" "$work/kneecosim.log") ||
      fail "no advice to start a new run"
    command=${advice#*: kneecosim run }
    # shellcheck disable=SC2086 # the advised command line, word by word
    "$bin/kneecosim" run $command --transport inproc --no-plots --set cosim.t_end=0.5 \
      --out "$work/advised" >"$work/advised.log" 2>&1 ||
      fail "the advised command failed: kneecosim run $command"
    echo "ok: the advised command converges: kneecosim run $command"
    ;;

  quiet)
    # `kneecosim run --quiet` over DDS: the paths of the outputs on stdout, nothing else, and
    # nothing on stderr (issue 19 item 12).
    "$bin/kneecosim" run "$scenarios/paper.toml" --domain "$domain" --quiet --set cosim.t_end=1 \
      --out "$work/dds" >"$work/quiet.out" 2>"$work/quiet.err" || fail "the run failed: $(cat "$work/quiet.err")"
    expected=$(printf 'trajectory: %s\nrun record: %s\nplot:       %s' "$work/dds/trajectory.csv" \
      "$work/dds/run.json" "$work/dds/trajectory.png")
    [[ $(cat "$work/quiet.out") == "$expected" ]] ||
      fail "--quiet printed: $(cat "$work/quiet.out")"
    [[ ! -s $work/quiet.err ]] || fail "--quiet wrote on stderr: $(cat "$work/quiet.err")"
    echo "ok: --quiet over DDS prints the three paths only"
    ;;

  memory)
    # Each process's peak resident memory (VmHWM) during a DDS run stays under 30 MiB (issue 19
    # item 9: 55 MiB while every KEEP_ALL endpoint preallocated 256 samples of the largest
    # waveform). Read after 2 and 6 s of the 10 s ride (paced: 5 s of wall time; the file lags
    # the participants by up to a second of buffered rows).
    "$bin/kneecosim" run "$scenarios/pedaling.toml" --domain "$domain" --no-plots --pace 2 \
      --out "$work/dds" >"$work/kneecosim.log" 2>&1 &
    run_pid=$!
    pids+=("$run_pid")
    wait_for_text "$work/kneecosim.log" "all joined and matched" 30
    peak() { awk '/VmHWM/ {print int($2 / 1024)}' "/proc/$1/status"; }
    for rows in 2000 6000; do
      wait_for_rows "$work/dds/trajectory.csv.partial" "$rows" 30
      for name in kneecosim-orchestrator kneecosim-left-leg kneecosim-right-leg kneecosim-crank; do
        pid=$(child_pid "$run_pid" "$name")
        mib=$(peak "$pid") || fail "$name (pid $pid) ended before its memory was read"
        echo "measured: $name peak resident $mib MiB after $rows rows"
        ((mib < 30)) || fail "$name holds $mib MiB at its peak (limit 30 MiB)"
      done
    done
    wait_for "$run_pid" 30 || fail "the run failed: $(tail -3 "$work/kneecosim.log")"
    ;;

  round_trace)
    reference pedaling --set cosim.t_end=1
    mkdir "$work/trace"
    KNEECOSIM_ROUND_TRACE=$work/trace "$bin/kneecosim" run "$scenarios/pedaling.toml" \
      --transport dds --domain "$domain" --no-plots --set cosim.t_end=1 --out "$work/dds" \
      >"$work/dds.log" 2>&1 || fail "the traced run failed: $(tail -3 "$work/dds.log")"
    cmp "$work/inproc/trajectory.csv" "$work/dds/trajectory.csv" ||
      fail "the traced run's trajectory differs from inproc"
    python3 - "$work/trace" "$work/dds/run.json" <<'EOF' || fail "the round trace is wrong"
import glob, json, os, sys
record = json.load(open(sys.argv[2]))
rounds = round(record["scheme"]["iterations_per_window_mean"] * record["scheme"]["windows"])
files = sorted(glob.glob(os.path.join(sys.argv[1], "*.json")))
roles = sorted(json.load(open(f))["role"] for f in files)
assert roles == ["crank", "left_leg", "right_leg"], roles
for f in files:
    d = json.load(open(f))
    # One publish per round and the initial state; a cycle and a computing time per round after
    # the first publish; a delivery per waveform heard.
    assert len(d["publish_us"]) == rounds + 1, (d["role"], len(d["publish_us"]), rounds)
    assert len(d["cycle_us"]) == rounds, (d["role"], len(d["cycle_us"]))
    assert 0 < len(d["compute_us"]) <= rounds, (d["role"], len(d["compute_us"]))
    assert len(d["delivery_us"]) >= rounds, (d["role"], len(d["delivery_us"]))
    for key in ("publish_us", "cycle_us", "compute_us", "delivery_us", "wake_us"):
        assert all(v > 0 for v in d[key]), (d["role"], key, min(d[key], default=None))
print("ok: the round trace of", ", ".join(roles), "with", rounds, "rounds each")
EOF
    ;;

  *)
    echo "unknown case $case_name" >&2
    exit 64
    ;;
esac
