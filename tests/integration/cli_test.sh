#!/usr/bin/env bash
# The kneecosim command as a user runs it (in-process transport): outputs and their record,
# byte-identical reruns, refusal to overwrite, and bad input (exit 2, one line, nothing created).
# Usage: cli_test.sh KNEECOSIM_BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
passed=0
failed=0
check() {  # check NAME COMMAND...: runs a check, counts it
  local name=$1
  shift
  if "$@"; then passed=$((passed + 1)); else echo "FAILED: $name"; failed=$((failed + 1)); fi
}

# A full paper run and its outputs.
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out a > a.log
check "paper run prints where the CSV is" grep -q "trajectory: a/trajectory.csv" a.log
check "header" test "$(head -1 a/trajectory.csv)" = "t,left_q,left_qdot,left_torque,right_q,right_qdot,right_torque,crank_theta,crank_omega"
check "10001 rows" test "$(($(wc -l < a/trajectory.csv) - 1))" -eq 10001
check "last row is t = 10" test "$(tail -1 a/trajectory.csv | cut -d, -f1)" = "10"
check "no partial file left" test ! -e a/trajectory.csv.partial
check "plot written" test -s a/trajectory.png
check "plot is a PNG" test "$(head -c 8 a/trajectory.png | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a
check "run.json lists the plot" grep -q '"plots_wall_time_s"' a/run.json
check "run.json completed" grep -q '"status": "completed"' a/run.json
sha=$(sha256sum a/trajectory.csv | cut -d' ' -f1)
check "run.json has the CSV's SHA-256" grep -q "\"trajectory_sha256\": \"$sha\"" a/run.json
for field in scenario_hash mode transport steps wall_time_s steps_per_second participants host pid; do
  check "run.json has $field" grep -q "\"$field\"" a/run.json
done

# kneecosim-plot (a run's plot): bad input is one line, exit 2, no PNG.
set +e
"$(dirname "$bin")/kneecosim-plot" --csv nope.csv --out nope.png 2> plot.err
status=$?
set -e
check "kneecosim-plot bad input exits 2" test $status -eq 2
check "kneecosim-plot bad input one line" test "$(wc -l < plot.err)" -eq 1
check "kneecosim-plot bad input names the file" grep -q "nope.csv" plot.err
check "kneecosim-plot bad input writes no PNG" test ! -e nope.png -a ! -e nope.png.partial

# Determinism: a second run gives the same bytes.
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out b --no-plots > /dev/null
check "rerun is byte-identical" cmp -s a/trajectory.csv b/trajectory.csv

# An existing output folder is refused and left untouched.
before=$(ls -l a | md5sum)
set +e
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out a 2> refuse.err
status=$?
set -e
check "existing --out exits 2" test $status -eq 2
check "existing --out says so" grep -q "already exists" refuse.err
check "existing --out untouched" test "$(ls -l a | md5sum)" = "$before"

# Without --out each run gets a new folder.
mkdir fresh && (cd fresh && "$bin" run "$src/scenarios/paper.toml" --transport inproc --no-plots --set cosim.t_end=0.5 > /dev/null &&
  "$bin" run "$src/scenarios/paper.toml" --transport inproc --no-plots --set cosim.t_end=0.5 > /dev/null)
check "two default folders" test "$(ls fresh/runs | wc -l)" -eq 2

# Bad input: exit 2, one line on stderr naming the problem, no output folder.
printf '[model\nx = 1\n' > malformed.toml
printf '[model]\nJ = "heavy"\n' > wrongtype.toml
bad_case() {  # bad_case NAME EXPECTED_TEXT ARGS...
  local name=$1 expected=$2
  shift 2
  mkdir "case_$name"
  set +e
  (cd "case_$name" && "$bin" run "$@" --transport inproc --out out > /dev/null 2> ../err_$name)
  local status=$?
  set -e
  check "$name exits 2" test $status -eq 2
  check "$name one line" test "$(wc -l < err_$name)" -eq 1
  check "$name names '$expected'" grep -qF -- "$expected" "err_$name"
  check "$name creates nothing" test -z "$(ls -A case_$name)"
}
bad_case missing_file "no such file" "$work/nope.toml"
bad_case malformed "malformed TOML" "$work/malformed.toml"
bad_case wrong_type "model.J" "$work/wrongtype.toml"
bad_case unknown_key "model.K" "$src/scenarios/paper.toml" --set model.K=1
bad_case nonpositive_J "model.J = 0" "$src/scenarios/paper.toml" --set model.J=0
bad_case negative_a "model.a = -1" "$src/scenarios/paper.toml" --set model.a=-1
bad_case step_zero "cosim.step = 0" "$src/scenarios/paper.toml" --set cosim.step=0
bad_case t_end_zero "cosim.t_end = 0" "$src/scenarios/paper.toml" --set cosim.t_end=0
bad_case tau_ratio "whole number" "$src/scenarios/paper.toml" --set cosim.step=0.003
bad_case rtol "cosim.rtol" "$src/scenarios/paper.toml" --set cosim.rtol=0
bad_case nonfinite "not finite" "$src/scenarios/paper.toml" --set model.x=inf
bad_case kinematics "cosine" "$src/scenarios/paper.toml" --set crank.kinematics=oval
bad_case bad_mode "--mode" "$src/scenarios/paper.toml" --mode fast
bad_case bad_jobs "--jobs" "$src/scenarios/sweep_fig8_a.toml" --jobs 0

# A numerical fault aborts the run: exit 1, the reason names role and step, partial data kept.
set +e
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out fault --no-plots --set model.c=1e300 > /dev/null 2> fault.err
status=$?
set -e
check "solver failure exits 1" test $status -eq 1
check "solver failure names the role and window" grep -q "left_leg: CVode failed.*iteration 1 of window 0" fault.err
check "solver failure leaves no complete-looking CSV" test ! -e fault/trajectory.csv
check "solver failure keeps the partial CSV" test -s fault/trajectory.csv.partial
check "run.json says aborted" grep -q '"status": "aborted"' fault/run.json
check "run.json gives the reason" grep -q '"reason": "left_leg: CVode failed' fault/run.json

# The monolithic reference and a sweep with its force-velocity table.
"$bin" run "$src/scenarios/pedaling.toml" --mode monolithic --out mono --no-plots > /dev/null
check "monolithic run.json" grep -q '"mode": "monolithic"' mono/run.json
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --transport inproc --out sweep --jobs 2 --set cosim.t_end=2 --set cosim.step=0.002 > sweep.log
check "sweep has one folder per value" test "$(ls -d sweep/a_* | wc -l)" -eq 4
check "sweep table" test "$(wc -l < sweep/force_velocity.csv)" -eq 5
check "sweep verdict printed" grep -q "falls monotonically\|does NOT fall" sweep.log
check "sweep overlay plot" test -s sweep/fig8_overlay.png
check "sweep point plots" test "$(ls sweep/a_*/trajectory.png | wc -l)" -eq 4
# --jobs 2 (points at the same time) gives the bytes of a serial sweep, point by point.
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --transport inproc --out sweep_serial --jobs 1 --no-plots --set cosim.t_end=2 --set cosim.step=0.002 > /dev/null
for point in sweep/a_*; do
  check "--jobs 2 = --jobs 1: $point/trajectory.csv" cmp -s "$point/trajectory.csv" "sweep_serial/${point#sweep/}/trajectory.csv"
done
check "--jobs 2 = --jobs 1: force_velocity.csv" cmp -s sweep/force_velocity.csv sweep_serial/force_velocity.csv
check "sweep run.json lists the points in order" test "$(grep -o '"folder": "a_[0-9]*"' sweep/run.json | tr -d '\n')" = '"folder": "a_1""folder": "a_2""folder": "a_5""folder": "a_10"'

# Analytic figures and help texts.
"$bin" figures --out figs --points 40 > /dev/null
for f in fig2_kink_antikink fig3_soliton_antisoliton fig4_kink_soliton; do check "$f.png" test -s "figs/$f.png"; done
check "run --help explains --set" sh -c "'$bin' run --help | grep -q -- '--set'"

echo "cli: $passed passed, $failed failed"
test "$failed" -eq 0
