#!/bin/bash
# DDS Security with the real executables on this host (label `secure`).
#   secure_test.sh BIN_DIR ROGUE SCENARIO_DIR DOMAIN CASE
# BIN_DIR holds kneecosim and the kneecosim-* executables; ROGUE is kneecosim_rogue_participant
# (tests/secure/rogue_participant.cpp); DOMAIN is this test's own DDS domain id. Cases:
#   same_bytes                    a secured run writes the same trajectory.csv as inproc and as an
#                                 unsecured DDS run
#   no_certificate_cannot_join    an unsecured crank never joins a secured run: the orchestrator
#                                 exits 1 naming crank as missing
#   no_certificate_cannot_read    an unsecured reader of kneecosim/crank/state matches no writer
#                                 and receives nothing during a secured run (it does receive
#                                 samples of an unsecured run: the reader itself works)
#   no_certificate_cannot_inject  an unsecured writer publishing forged crank states with the
#                                 run's id reaches no reader of a secured run and the trajectory
#                                 stays byte-identical (it does match the readers of an unsecured
#                                 run)
#   other_ca_refused              a crank whose certificate comes from another CA (another
#                                 `security init`) never joins; a reader with such a certificate
#                                 receives nothing
#   wrong_role_refused            a crank started with the left_leg certificate: its writer on
#                                 kneecosim/crank/state is refused, it exits 1 saying so, and the
#                                 run does not start
#   discovery_server              --security with --discovery-server is refused (exit 2, nothing
#                                 written): Fast DDS 2.9's Discovery Server aborts with security
#   discovery_server_auto         no security: `kneecosim run --discovery-server auto` gives the
#                                 same bytes as inproc
#   observer_watch                echo and hz with --security (the observer certificate) read a
#                                 secured run; echo without it reads nothing (exit 1, timeout)
#   watch_discovery_server        echo and topics with --discovery-server watch a run that uses
#                                 `--discovery-server auto`
# Every child is killed by the EXIT trap; every wait is bounded.
set -uo pipefail
# shellcheck source=../lib/test_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../lib/test_lib.sh"

if [[ $# -lt 5 ]]; then
  echo "usage: $0 BIN_DIR ROGUE SCENARIO_DIR DOMAIN CASE" >&2
  exit 64
fi
bin=$(realpath "$1")
rogue=$(realpath "$2")
scenarios=$(realpath "$3")
domain=$4
case_name=$5
fail_label="secure $case_name"
start_work

short=(--set cosim.t_end=2)
# The scenario of inproc and run_dds.
scenario="$scenarios/paper.toml"
keys="$work/keys"
"$bin/kneecosim" security init "$keys" >"$work/init.log" 2>&1 || fail "security init failed"

inproc() {
  "$bin/kneecosim" run "$scenario" --transport inproc --no-plots --out "$work/inproc" \
    "${short[@]}" >"$work/inproc.log" 2>&1 || fail "inproc run failed"
}

# A 4-process run with `kneecosim run`: $1 output name, the rest extra options.
# Secured joins: an authentication handshake that Fast DDS 2.9 loses is resent only after a
# while (joins measured 0.36-3.3 s; in the loaded suite, now and then more than 30 s): give them
# 60 s.
secure_join=(--join-timeout 60)

run_dds() {
  local name=$1
  shift
  "$bin/kneecosim" run "$scenario" --domain "$domain" --no-plots --out "$work/$name" \
    "${short[@]}" "$@" >"$work/$name.log" 2>&1
}

# The secured half of a test whose unsecured control ran first goes to domain + 10 (191-198): on
# the control's domain, Fast DDS 2.9 was seen to leave a secured handshake unfinished for over
# 30 s right after the unsecured processes had gone (docs/security.md).
use_secured_domain() { domain=$((domain + 10)); }

# Starts the orchestrator, left leg and right leg secured (run id $1, join timeout $2 s) in the
# background; sets orchestrator_pid.
start_secured_without_crank() {
  local run_id=$1 join=$2
  "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" "${short[@]}" --out "$work/run" --no-plots \
    --domain "$domain" --run-id "$run_id" --join-timeout "$join" --security "$keys" \
    >"$work/orchestrator.log" 2>&1 &
  orchestrator_pid=$!
  pids+=($!)
  for role in left-leg right-leg; do
    "$bin/kneecosim-$role" --domain "$domain" --run-id "$run_id" --join-timeout "$join" \
      --security "$keys" >"$work/$role.log" 2>&1 &
    pids+=($!)
  done
}

# The orchestrator (pid $1) must exit 1 within $2 s naming crank as missing.
expect_crank_missing() {
  wait_for "$1" "$2"
  local status=$?
  [[ $status -eq 1 ]] || fail "the orchestrator exited with status $status, not 1"
  grep -q "crank" "$work/orchestrator.log" || fail "the orchestrator did not name crank"
  [[ ! -s $work/run/trajectory.csv ]] || fail "a trajectory was written"
}

case $case_name in
  same_bytes)
    inproc
    start=$(date +%s.%N)
    run_dds plain || fail "unsecured DDS run failed"
    mid=$(date +%s.%N)
    run_dds secured --security "$keys" "${secure_join[@]}" || fail "secured DDS run failed"
    cmp "$work/inproc/trajectory.csv" "$work/secured/trajectory.csv" ||
      fail "secured trajectory.csv differs from inproc"
    cmp "$work/plain/trajectory.csv" "$work/secured/trajectory.csv" ||
      fail "secured trajectory.csv differs from the unsecured DDS run"
    json_is "$work/secured/run.json" dds_security true || fail "run.json does not say secured"
    for name in plain secured; do
      echo "$name: steps_per_second $(json_get "$work/$name/run.json" steps_per_second)"
    done
    ;;

  no_certificate_cannot_join)
    start_secured_without_crank "secure-$$" 4
    "$bin/kneecosim-crank" --domain "$domain" --run-id "secure-$$" --join-timeout 6 \
      >"$work/crank.log" 2>&1 &
    crank=$!
    pids+=($!)
    expect_crank_missing "$orchestrator_pid" 15
    wait_for "$crank" 15
    status=$?
    [[ $status -ne 0 ]] || fail "the unsecured crank exited 0"
    grep -q "no orchestrator acknowledged" "$work/crank.log" ||
      fail "the unsecured crank did not say that nobody answered it"
    ;;

  no_certificate_cannot_read)
    # Control: the same reader receives the samples of an unsecured run.
    "$rogue" read "$domain" 6 >"$work/rogue-plain.log" 2>&1 &
    reader=$!
    pids+=($!)
    wait_for_text "$work/rogue-plain.log" reading 10  # the reader subscribes first
    run_dds plain || fail "unsecured DDS run failed"
    wait_for "$reader" 15 || fail "the control reader failed"
    grep -Eq "matched=[1-9][0-9]* samples=[1-9]" "$work/rogue-plain.log" ||
      fail "control: the reader received nothing of an unsecured run: $(cat "$work/rogue-plain.log")"
    use_secured_domain
    "$rogue" read "$domain" 6 >"$work/rogue.log" 2>&1 &
    reader=$!
    pids+=($!)
    run_dds secured --security "$keys" "${secure_join[@]}" || fail "secured DDS run failed"
    wait_for "$reader" 15 || fail "the reader failed"
    grep -q "matched=0 samples=0" "$work/rogue.log" ||
      fail "an unsecured reader got samples of a secured run: $(cat "$work/rogue.log")"
    echo "control $(cat "$work/rogue-plain.log"); secured $(cat "$work/rogue.log")"
    ;;

  no_certificate_cannot_inject)
    # Pedaling: the legs use the crank's states (in the paper scenario they do not), so a forged
    # crank state that were taken would change the trajectory. 20 s (20,000 steps, a few seconds
    # of stepping): long enough that forged samples arrive while it steps even when the parallel
    # suite starves the forger.
    scenario="$scenarios/pedaling.toml"
    short=(--set cosim.t_end=20)
    inproc
    run_id="inject-$$"
    # Control: an unsecured run's crank-state readers (left and right leg) match the forger,
    # which forges from the moment the run has joined until it has ended (SIGTERM). (A forger
    # started before the run was seen, in CI, to have none of its samples delivered once the run
    # had its id.)
    # Paced (5x real time: 4 s): unpaced, waveform iteration steps 20,000 steps in a fraction of
    # a second, before the forger has matched every reader.
    run_dds plain --run-id "$run_id-plain" --pace 5 &
    plain=$!
    pids+=($!)
    wait_for_text "$work/plain.log" "all joined and matched" 40
    "$rogue" inject "$domain" 60 "$run_id-plain" --steps 20000 >"$work/rogue-plain.log" 2>&1 &
    forger=$!
    pids+=($!)
    wait_for "$plain" 60 || fail "unsecured run failed: $(tail -3 "$work/plain.log")"
    kill -TERM "$forger"
    wait_for "$forger" 10 || fail "the control forger failed"
    grep -Eq "matched=[1-9]" "$work/rogue-plain.log" ||
      fail "control: the forger matched no reader of an unsecured run: $(cat "$work/rogue-plain.log")"
    # Even unsecured, the legs take crank states only from the run's own crank (the roster in
    # the grant): the forged samples are ignored and counted, the bytes are unchanged.
    cmp "$work/inproc/trajectory.csv" "$work/plain/trajectory.csv" ||
      fail "the forged crank states changed an unsecured run"
    grep -q "samples from unknown writers ignored" "$work/plain.log" ||
      fail "no participant counted the forged samples: $(grep 'done:' "$work/plain.log")"
    # ... and the orchestrator takes crank records only from the crank that announced; run.json
    # has both counts: the orchestrator's, and each leg's from its done message.
    python3 - "$work/plain/run.json" <<'EOF' || fail "run.json does not count the forged samples"
import json, sys
record = json.load(open(sys.argv[1]))
assert record["unknown_writer_samples_ignored"] > 0, record["unknown_writer_samples_ignored"]
legs = record["participants_samples_ignored"]
assert set(legs) == {"left_leg", "right_leg", "crank"}, legs
for leg in ("left_leg", "right_leg"):
    assert legs[leg]["unknown_writer_samples_ignored"] > 0, legs
assert legs["crank"]["unknown_writer_samples_ignored"] == 0, legs  # nobody forged the legs
print("control run.json: orchestrator ignored", record["unknown_writer_samples_ignored"],
      "forged records; legs ignored",
      {leg: legs[leg]["unknown_writer_samples_ignored"] for leg in ("left_leg", "right_leg")},
      "forged states")
EOF
    use_secured_domain
    # The secured run joins first: with an unsecured participant present from the start, Fast
    # DDS 2.9 was seen to leave a secured process's handshake unfinished for over 30 s
    # (docs/security.md). The forger then forges while it steps, until it has ended.
    run_dds secured --security "$keys" "${secure_join[@]}" --run-id "$run_id" --pace 5 &
    secured=$!
    pids+=($!)
    wait_for_text "$work/secured.log" "all joined and matched" 70
    "$rogue" inject "$domain" 60 "$run_id" --steps 20000 >"$work/rogue.log" 2>&1 &
    forger=$!
    pids+=($!)
    wait_for "$secured" 100 || fail "secured run failed"
    kill -TERM "$forger"
    wait_for "$forger" 10 || fail "the forger failed"
    grep -Eq "samples=[1-9]" "$work/rogue.log" ||
      fail "the forger wrote nothing while the secured run stepped: $(cat "$work/rogue.log")"
    grep -q "matched=0" "$work/rogue.log" ||
      fail "a forger without a certificate matched readers of a secured run: $(cat "$work/rogue.log")"
    cmp "$work/inproc/trajectory.csv" "$work/secured/trajectory.csv" ||
      fail "the trajectory changed under injection"
    echo "control $(cat "$work/rogue-plain.log"); secured $(cat "$work/rogue.log")"
    ;;

  other_ca_refused)
    "$bin/kneecosim" security init "$work/other" >"$work/init-other.log" 2>&1 ||
      fail "second security init failed"
    start_secured_without_crank "secure-$$" 4
    "$bin/kneecosim-crank" --domain "$domain" --run-id "secure-$$" --join-timeout 6 \
      --security "$work/other" >"$work/crank.log" 2>&1 &
    crank=$!
    pids+=($!)
    "$rogue" read "$domain" 4 --security "$work/other" --identity observer >"$work/rogue.log" 2>&1 &
    reader=$!
    pids+=($!)
    expect_crank_missing "$orchestrator_pid" 15
    wait_for "$crank" 15
    [[ $? -ne 0 ]] || fail "the other CA's crank exited 0"
    wait_for "$reader" 10
    grep -q "samples=0" "$work/rogue.log" ||
      fail "a reader with another CA's certificate got samples: $(cat "$work/rogue.log")"
    ;;

  wrong_role_refused)
    start_secured_without_crank "secure-$$" 5
    "$bin/kneecosim-crank" --domain "$domain" --run-id "secure-$$" --join-timeout 6 \
      --security "$keys" --security-identity left_leg >"$work/crank.log" 2>&1 &
    crank=$!
    pids+=($!)
    wait_for "$crank" 15
    status=$?
    [[ $status -eq 1 ]] || fail "the crank with the left_leg certificate exited with status $status"
    grep -q "cannot create a writer on kneecosim/crank/state.*DDS Security" "$work/crank.log" ||
      fail "the crank did not say its writer on kneecosim/crank/state was refused"
    expect_crank_missing "$orchestrator_pid" 15
    ;;

  discovery_server)
    # Fast DDS 2.9's Discovery Server aborts with secured participants: refused up front.
    run_dds secured-ds --security "$keys" --discovery-server auto
    status=$?
    [[ $status -eq 2 ]] || fail "--security with --discovery-server gave status $status, not 2"
    grep -q "does not work with DDS Security" "$work/secured-ds.log" ||
      fail "the refusal does not say why"
    [[ ! -e $work/secured-ds ]] || fail "an output folder was written"
    ;;

  discovery_server_auto)
    # `kneecosim run --discovery-server auto`: a server in the launcher, every process a client.
    inproc
    run_dds ds --discovery-server auto || fail "run with --discovery-server auto failed"
    cmp "$work/inproc/trajectory.csv" "$work/ds/trajectory.csv" ||
      fail "trajectory.csv differs from inproc"
    json_matches "$work/ds/run.json" dds_discovery "^server 127\.0\.0\.1:" ||
      fail "run.json does not record the discovery server"
    ;;

  observer_watch)
    # The watch commands take --security and authenticate with the observer certificate that
    # `security init` wrote: they read a secured run; without it the same command reads nothing.
    scenario="$scenarios/pedaling.toml"
    # Paced at real time (60 s at most; the case stops it with SIGINT once it has read it):
    # secured discovery of each watch command takes seconds on a loaded machine, and at 5x
    # (12 s) a loaded CI clone saw the run end before hz had matched.
    short=(--set cosim.t_end=60)
    run_dds secured --security "$keys" "${secure_join[@]}" --pace 1 &
    run=$!
    pids+=($!)
    wait_for_text "$work/secured.log" "all joined and matched" 70
    "$bin/kneecosim" echo kneecosim/crank/state --domain "$domain" --security "$keys" --count 3 \
      --timeout 30 >"$work/echo.out" 2>"$work/echo.log"
    status=$?
    [[ $status -eq 0 ]] || fail "echo --security exited with $status"
    # --count counts samples: three crank waveforms, one line per macro point.
    (($(grep -c '^run_id=.* window=[0-9-]* iteration=[0-9]* .* step=[0-9]* theta_rad=' "$work/echo.out") >= 3)) ||
      fail "echo --security did not print 3 crank states: $(head -3 "$work/echo.out")"
    "$bin/kneecosim" hz kneecosim/left_leg/state --domain "$domain" --security "$keys" --count 1 \
      --timeout 30 >"$work/hz.out" 2>"$work/hz.log"
    status=$?
    [[ $status -eq 0 ]] || fail "hz --security exited with $status"
    grep -q "kneecosim/left_leg/state: rate" "$work/hz.out" || fail "hz printed no rate: $(cat "$work/hz.out")"
    # Control: the same echo without the certificate gets nothing from the running secured run.
    kill -0 "$run" 2>/dev/null || fail "the secured run ended before the control"
    "$bin/kneecosim" echo kneecosim/crank/state --domain "$domain" --count 1 --timeout 3 \
      >"$work/plain-echo.out" 2>"$work/plain-echo.log"
    status=$?
    [[ $status -eq 1 ]] || fail "echo without --security exited with $status, not 1 (timeout)"
    [[ ! -s $work/plain-echo.out ]] || fail "echo without --security read a secured run"
    pkill -INT -P "$run"
    wait_for "$run" 20
    echo "secured echo: $(head -1 "$work/echo.out" | cut -c1-80)"
    ;;

  watch_discovery_server)
    # A run that discovers through a Discovery Server is watched with --discovery-server.
    scenario="$scenarios/pedaling.toml"
    # Paced at real time (60 s at most; stopped with SIGINT once watched), as observer_watch.
    short=(--set cosim.t_end=60)
    run_dds ds --discovery-server auto --pace 1 &
    run=$!
    pids+=($!)
    wait_for_text "$work/ds.log" "all joined and matched" 40
    server="127.0.0.1:$((11900 + domain))"
    "$bin/kneecosim" echo kneecosim/crank/state --domain "$domain" --discovery-server "$server" \
      --count 3 --timeout 30 >"$work/echo.out" 2>"$work/echo.log"
    status=$?
    [[ $status -eq 0 ]] || fail "echo --discovery-server exited with $status"
    # --count counts samples: three crank waveforms, one line per macro point.
    (($(grep -c '^run_id=.* window=[0-9-]* iteration=[0-9]* .* step=[0-9]* theta_rad=' "$work/echo.out") >= 3)) ||
      fail "echo --discovery-server did not print 3 crank states: $(head -3 "$work/echo.out")"
    "$bin/kneecosim" topics --domain "$domain" --discovery-server "$server" --wait 2 \
      >"$work/topics.out" 2>"$work/topics.log" || fail "topics --discovery-server failed"
    grep -q "kneecosim/crank/state" "$work/topics.out" || fail "topics listed no crank topic"
    pkill -INT -P "$run"
    wait_for "$run" 20
    ;;

  *)
    echo "unknown case '$case_name'" >&2
    exit 64
    ;;
esac
echo "PASS (secure $case_name)"
