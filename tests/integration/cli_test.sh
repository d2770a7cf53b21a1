#!/usr/bin/env bash
# The kneecosim command as a user runs it (in-process transport): outputs and their record,
# byte-identical reruns, refusal to overwrite, and bad input (exit 2, one line, nothing created).
# Usage: cli_test.sh KNEECOSIM_BINARY SOURCE_DIR
set -euo pipefail
bin=$1
src=$2
# wait_for, wait_for_text, fail, check (tests/lib/test_lib.sh); the EXIT trap below replaces its
# cleanup.
# shellcheck source=../lib/test_lib.sh
source "$src/tests/lib/test_lib.sh"
case_name=cli
work=$(mktemp -d)
pids=()
trap 'for pid in "${pids[@]}"; do kill -9 "$pid" 2>/dev/null || true; done; rm -rf "$work"' EXIT
cd "$work"

# A full paper run and its outputs.
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out a > a.log
check "paper run prints where the CSV is" grep -q "trajectory: a/trajectory.csv" a.log
check "header" test "$(head -1 a/trajectory.csv)" = "t,left_q,left_qdot,left_torque,right_q,right_qdot,right_torque,crank_theta,crank_omega"
check "10001 rows" test "$(($(wc -l < a/trajectory.csv) - 1))" -eq 10001
check "last row is t = 10" test "$(tail -1 a/trajectory.csv | cut -d, -f1)" = "10"
check "no partial file left" test ! -e a/trajectory.csv.partial
check "plot written" test -s a/trajectory.png
check "plot is a PNG" test "$(head -c 8 a/trajectory.png | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a
check "run.json lists the plot" json_is a/run.json plots.0 trajectory.png
check "run.json times the plot" json_true a/run.json 'd["plots_wall_time_s"] > 0'
check "run.json completed" json_is a/run.json status completed
sha=$(sha256sum a/trajectory.csv | cut -d' ' -f1)
check "run.json has the CSV's SHA-256" json_is a/run.json trajectory_sha256 "$sha"
for field in scenario_hash mode transport steps wall_time_s steps_per_second participants \
  participants.0.host participants.0.pid; do
  check "run.json has $field" json_get a/run.json $field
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

# Issue 12, item 12: every range has a human bound; --domain abc is not a number; an
# out-of-range double is not a string; --set is trimmed.
bad_case domain_word "--domain abc: not a whole number; expected a whole number from 0 to 232" "$src/scenarios/paper.toml" --domain abc
bad_case domain_range "--domain 300: out of range; expected a whole number from 0 to 232" "$src/scenarios/paper.toml" --domain 300
bad_case join_timeout "--join-timeout -1: out of range; expected a finite number > 0" "$src/scenarios/paper.toml" --join-timeout -1
bad_case huge_double "model.J = 1e400: beyond the range of a double" "$src/scenarios/paper.toml" --set model.J=1e400
bad_case untrimmed_bad "model.J = 0: expected a number > 0" "$src/scenarios/paper.toml" --set 'model.J = 0'
for f in err_domain_word err_domain_range err_join_timeout; do
  check "$f has no 300-digit bound" test "$(grep -c '[0-9]\{30\}' $f)" -eq 0
done
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out trimmed --no-plots --set 'model.x = 4' --set cosim.t_end=0.5 > /dev/null
check "--set 'model.x = 4' is trimmed" json_true trimmed/run.json 'd["parameters"]["model"]["x"] == 4'
# Item 14: --out "" refused; run.json records the --set overrides; an empty file says so.
mkdir case_empty_out
set +e
(cd case_empty_out && "$bin" run "$src/scenarios/paper.toml" --transport inproc --out "" > /dev/null 2> ../err_empty_out)
status=$?
set -e
check "--out \"\" exits 2" test $status -eq 2
check "--out \"\" one line" test "$(wc -l < err_empty_out)" -eq 1
check "--out \"\" says so" grep -q 'an empty folder name' err_empty_out
check "--out \"\" creates nothing" test -z "$(ls -A case_empty_out)"
check "run.json lists the --set overrides" json_true trimmed/run.json 'len(d["overrides"]) == 2'
check "run.json has the override as typed" json_is trimmed/run.json overrides.0 "model.x = 4"
: > empty.toml
"$bin" run empty.toml --transport inproc --out empty --no-plots --set cosim.t_end=0.5 > empty.log 2> empty.err
check "an empty scenario says every default applies" grep -q "empty.toml sets no key: every default applies" empty.err
# Item 5: a scenario name is never a path.
printf '[scenario]\nname = "../../escaped"\n[cosim]\nt_end = 0.2\n' > escape.toml
mkdir -p jail/inner && (cd jail/inner && "$bin" run "$work/escape.toml" --transport inproc --no-plots > ../../escape.log)
check "scenario name ../../x stays under runs/" test "$(ls jail/inner/runs | wc -l)" -eq 1
check "nothing written outside runs/" test "$(ls -A jail | tr '\n' ' ')" = "inner "
check "no folder named escaped* outside" test -z "$(find "$work" -maxdepth 2 -name '*escaped*' -not -path '*/runs/*')"
printf '[sweep]\nkey = "model.x"\nvalues = [1, 2]\nfigure = "../../fig"\n' > badfig.toml
bad_case sweep_figure 'sweep.figure = "../../fig": expected "fig6", "fig7" or "fig8"' "$work/badfig.toml"
# Item 4: a run whose output cannot fit is refused with the estimate and the free space.
bad_case too_big "the run would write about 168 GB of output (1000000001 rows" "$src/scenarios/paper.toml" --set cosim.t_end=1e6
check "too big names the free space" grep -q "free: shorten cosim.t_end or raise cosim.step" err_too_big
# Item 6: --set sweep.values overrides a sweep's values, and makes a sweep of a plain scenario.
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --transport inproc --out sv --no-plots --set 'sweep.values=[1,3]' --set cosim.t_end=0.5 > sv.log
check "--set sweep.values=[1,3] runs two points" test "$(ls -d sv/a_* | tr '\n' ' ')" = "sv/a_1 sv/a_3 "
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out sk --no-plots --set sweep.key=model.J --set 'sweep.values=[1, 2]' --set cosim.t_end=0.5 > sk.log
check "--set sweep.key and sweep.values sweep a plain scenario" test "$(ls -d sk/J_* | wc -l)" -eq 2
check "the sweep's run.json lists its overrides" json_true sk/run.json '"sweep.key=model.J" in d["overrides"]'
bad_case sweep_bad_key "sweep.colour" "$src/scenarios/sweep_fig8_a.toml" --set sweep.colour=red
# Item 7: every sweep point is validated before the first runs; the message names the file.
printf '[sweep]\nkey = "cosim.step"\nvalues = [0.001, 0.0005, 0.003]\n' > steps.toml
bad_case sweep_bad_point "$work/steps.toml [sweep] point cosim.step = 0.003: model.tau / cosim.step" "$work/steps.toml"
bad_case sweep_duplicate "appears twice" "$src/scenarios/sweep_fig8_a.toml" --set 'sweep.values=[1,1]'
# Item 10: unknown commands, help, --version.
unknown_command() {  # unknown_command NAME EXPECTED ARGS...
  local name=$1 expected=$2
  shift 2
  set +e
  "$bin" "$@" > "out_$name" 2> "err_$name"
  local status=$?
  set -e
  check "$name exits 2" test $status -eq 2
  check "$name one line" test "$(wc -l < "err_$name")" -eq 1
  check "$name says '$expected'" grep -qF -- "$expected" "err_$name"
}
unknown_command runn "unknown command 'runn'; commands: " runn x.toml
check "runn suggests run" grep -q "did you mean run?" err_runn
unknown_command sweep "unknown command 'sweep'" sweep --help
"$bin" help > help.out
check "kneecosim help prints the commands" grep -q "run" help.out
"$bin" help run > help_run.out
check "kneecosim help run prints run's options" grep -q -- "--transport" help_run.out
"$bin" --version > version.out
check "--version prints the build id" grep -Eq '^kneecosim [0-9]+\.[0-9]+\.[0-9]+' version.out
check "--version: one line" test "$(wc -l < version.out)" -eq 1
# Item 13: the summary rows follow the run's span; the crank is shown when it is coupled.
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out span30 --no-plots --set cosim.t_end=30 > span30.log
check "30 s run: summary rows at 3, 6, 15, 30 s" test "$(grep -Eo '^ *[0-9]+\.[0-9]+ ' span30.log | tr -d ' ' | tr '\n' ' ')" = "3.00 6.00 15.00 30.00 "
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out span05 --no-plots --set cosim.t_end=0.5 > span05.log
check "0.5 s run: summary rows at 0.05, 0.1, 0.25, 0.5 s" test "$(grep -Eo '^ *[0-9]+\.[0-9]+ ' span05.log | tr -d ' ' | tr '\n' ' ')" = "0.050 0.100 0.250 0.500 "
"$bin" run "$src/scenarios/pedaling.toml" --transport inproc --out pedal --no-plots --set cosim.t_end=1 > pedal.log
check "pedaling summary shows the crank" grep -q "crank theta" pedal.log
check "paper summary leaves the uncoupled crank out" test "$(grep -c 'crank theta' span30.log)" -eq 0

# Items 1, 4, 15: a long in-process run, its stderr a file (not a terminal): the estimate over
# 1 GB on screen, a progress line while it runs, and SIGINT / SIGTERM / SIGHUP end it as an
# aborted run (run.json, the partial trajectory, exit 1).
signal_run() {  # signal_run SIGNAL FOLDER ARGS...: starts the run, waits for rows, signals it
  local signal=$1 folder=$2
  shift 2
  "$bin" run "$src/scenarios/paper.toml" --transport inproc --no-plots --out "$folder" "$@" \
    > "$folder.log" 2> "$folder.err" &
  local pid=$!
  pids+=("$pid")
  if [[ $signal == INT ]]; then
    wait_for_text "$folder.err" "paper: step [0-9]*/7000000" 30  # the progress line, mid-run
  else
    local deadline=$((SECONDS + 30))
    until [[ -s $folder/trajectory.csv.partial ]]; do
      ((SECONDS >= deadline)) && fail "no rows in $folder after 30 s"
      sleep 0.05
    done
  fi
  kill -0 "$pid" || fail "the run of $folder ended before SIG$signal"
  kill -"$signal" "$pid"
  set +e
  wait_for "$pid" 10
  signal_status=$?
  set -e
}
signal_run INT sigint --set cosim.t_end=7000
check "over 1 GB: the estimate is on screen" grep -q "this run writes about 1.2 GB of output (7000001 rows" sigint.err
check "progress on a pipe: a line while it runs" grep -q "paper: step [0-9]*/7000000  t = " sigint.err
for signal in INT TERM HUP; do
  folder=sig$(echo $signal | tr A-Z a-z)
  [[ $signal == INT ]] || signal_run $signal $folder --set cosim.t_end=600
  check "SIG$signal: exit 1" test "${signal_status:-x}" -eq 1
  check "SIG$signal: run.json aborted" json_is $folder/run.json status aborted
  check "SIG$signal: the reason names it" json_matches $folder/run.json reason "^interrupted by SIG$signal"
  check "SIG$signal: partial kept, no complete-looking CSV" test -s $folder/trajectory.csv.partial -a ! -e $folder/trajectory.csv
  check "SIG$signal: says so" grep -q "run aborted: interrupted by SIG$signal" $folder.err
done
signal_run TERM sigmono --mode monolithic --set cosim.t_end=20000
check "monolithic SIGTERM: exit 1" test "$signal_status" -eq 1
check "monolithic SIGTERM: run.json aborted" json_matches sigmono/run.json reason "^interrupted by SIGTERM"

# Items 1, 15: a sweep, its stdout a file: each point's line arrives as it starts; SIGHUP ends
# the sweep (no further point) with an aborted sweep run.json.
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --transport inproc --no-plots --jobs 1 --out sweepsig --set cosim.t_end=600 > sweepsig.log 2> sweepsig.err &
pid=$!
pids+=("$pid")
wait_for_text sweepsig.log "\[1/4\] model.a = 1 -> sweepsig/a_1" 30
deadline=$((SECONDS + 30))
until [[ -s sweepsig/a_1/trajectory.csv.partial ]]; do
  ((SECONDS >= deadline)) && fail "no rows in the first sweep point after 30 s"
  sleep 0.05
done
kill -0 "$pid" || fail "the sweep ended before SIGHUP"
kill -HUP "$pid"
set +e
wait_for "$pid" 10
status=$?
set -e
check "sweep SIGHUP: exit 1" test $status -eq 1
check "sweep SIGHUP: run.json aborted" json_is sweepsig/run.json status aborted
check "sweep SIGHUP: the reason" json_matches sweepsig/run.json reason "^interrupted by SIGHUP"
check "sweep SIGHUP: no further point ran" test "$(ls -d sweepsig/a_* | wc -l)" -eq 1
check "sweep SIGHUP: the rest are listed as not run" json_true sweepsig/run.json 'sum(p["status"] == "not run" for p in d["points"]) == 3'

# A numerical fault aborts the run: exit 1, the reason names role and step, partial data kept.
set +e
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out fault --no-plots --set model.c=1e300 > /dev/null 2> fault.err
status=$?
set -e
check "solver failure exits 1" test $status -eq 1
check "solver failure names the role and window" grep -q "left_leg: ERKStep failed between t = 0 and 0.1.*iteration 1 of window 0" fault.err
check "solver failure leads with the model's terms" grep -q "run aborted: the solver could not integrate the left knee's equation" fault.err
check "solver failure says what to try" grep -q "try values closer to the paper's" fault.err
check "solver failure keeps the solver's text" grep -q "Solver: left_leg: ERKStep failed" fault.err
check "solver failure leaves no complete-looking CSV" test ! -e fault/trajectory.csv
check "solver failure keeps the partial CSV" test -s fault/trajectory.csv.partial
check "run.json says aborted" json_is fault/run.json status aborted
check "run.json gives the reason" json_matches fault/run.json reason "^the solver could not integrate the left knee.*Solver: left_leg: ERKStep failed"

# The monolithic reference and a sweep with its force-velocity table.
"$bin" run "$src/scenarios/pedaling.toml" --mode monolithic --out mono --no-plots > /dev/null
check "monolithic run.json" json_is mono/run.json mode monolithic
check "monolithic run.json: no transport" json_is mono/run.json transport none
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --transport inproc --out sweep --jobs 2 --set cosim.t_end=4 --set cosim.step=0.002 > sweep.log
check "sweep has one folder per value" test "$(ls -d sweep/a_* | wc -l)" -eq 4
check "sweep table" test "$(wc -l < sweep/force_velocity.csv)" -eq 5
check "sweep verdict printed" grep -q "falls monotonically\|does NOT fall" sweep.log
check "a sweep of a: the paper's verdict" grep -q "(the paper's claim holds)" sweep.log
check "sweep overlay plot" test -s sweep/fig8_overlay.png
check "sweep point plots" test "$(ls sweep/a_*/trajectory.png | wc -l)" -eq 4
# --jobs 2 (points at the same time) gives the bytes of a serial sweep, point by point.
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --transport inproc --out sweep_serial --jobs 1 --no-plots --set cosim.t_end=4 --set cosim.step=0.002 > /dev/null
for point in sweep/a_*; do
  check "--jobs 2 = --jobs 1: $point/trajectory.csv" cmp -s "$point/trajectory.csv" "sweep_serial/${point#sweep/}/trajectory.csv"
done
check "--jobs 2 = --jobs 1: force_velocity.csv" cmp -s sweep/force_velocity.csv sweep_serial/force_velocity.csv
check "sweep run.json lists the points in order" json_true sweep/run.json '[p["folder"] for p in d["points"]] == ["a_1", "a_2", "a_5", "a_10"]'
# Item 8: the paper's verdict only for J and a, and only when every point has a peak in its run.
"$bin" run "$src/scenarios/sweep_fig6_x.toml" --transport inproc --out sweepx --no-plots --set cosim.t_end=6 --set cosim.step=0.002 > sweepx.log
check "a sweep of x: what was measured" grep -q "left knee: peak |q'| .* as x grows" sweepx.log
check "a sweep of x: no claim of the paper" test "$(grep -c "paper" sweepx.log)" -eq 0
"$bin" run "$src/scenarios/sweep_fig7_J.toml" --transport inproc --out sweepshort --no-plots --set cosim.t_end=0.2 > sweepshort.log
check "too short for a peak: says so" grep -q "left knee: no peak of |q'| within t_end = 0.2 s" sweepshort.log
check "too short for a peak: no verdict" test "$(grep -c "claim holds\|claim does not hold" sweepshort.log)" -eq 0
check "too short for a peak: cannot be judged" grep -q "the paper's claim cannot be judged" sweepshort.log

# Analytic figures and help texts.
"$bin" figures --out figs --points 40 > /dev/null
for f in fig2_kink_antikink fig3_soliton_antisoliton fig4_kink_soliton; do check "$f.png" test -s "figs/$f.png"; done
check "run --help explains --set" sh -c "'$bin' run --help | grep -q -- '--set'"

# Issue 19 item 8: counts in run.json are whole numbers; echo's help says what --count counts.
check "run.json: max_iterations is 30, not 30.0" python3 -c "
import json; c = json.load(open('a/run.json'))['parameters']['cosim']
assert all(isinstance(c[k], int) for k in ('max_iterations', 'window', 'checkpoint_every', 'extrapolation')), c"
check "echo --help: one line per point" sh -c "'$bin' echo --help | grep -q 'one line per point'"

# Issue 19 item 10: `kneecosim scenarios` lists every shipped scenario, its description and keys.
"$bin" scenarios > scenarios.log
for file in "$src"/scenarios/*.toml; do
  check "scenarios lists $(basename "$file")" grep -qx "$(basename "$file")" scenarios.log
  description=$(sed -n 's/^description = "\(.*\)"$/\1/p' "$file")
  check "scenarios gives the description of $(basename "$file")" grep -qF -- "$description" scenarios.log
done
check "scenarios: the main keys" grep -q "cosim.t_end = 10 s, cosim.step = 0.001 s, cosim.scheme = waveform" scenarios.log
check "scenarios: the crank of pedaling" grep -q "crank: k = 10, d = 1, I = 10, d_c = 0.1, cosine map, 60 rpm" scenarios.log
check "scenarios: a sweep's values" grep -q "sweep model.a = 1, 2, 5, 10" scenarios.log

# Item 11: `kneecosim compare`: the largest difference per column, where, exit 0; a plot; runs
# on different time grids refused in one line.
"$bin" compare a b > same.log
check "compare of identical runs" grep -q "identical in every column" same.log
"$bin" run "$src/scenarios/paper.toml" --mode monolithic --out mono_paper --no-plots > /dev/null
"$bin" compare a mono_paper --plot diff.png > compare.log
check "compare: a row per column" test "$(grep -cE '^(left|right|crank)_[a-z]+ +[0-9.e+-]+ +[0-9.]+ ' compare.log)" -eq 8
check "compare: the largest difference" grep -q "^largest difference: [a-z_]* [0-9.e+-]* at t = " compare.log
check "compare: the plot" test "$(head -c 8 diff.png | od -An -tx1 | tr -d ' \n')" = 89504e470d0a1a0a
# The figures printed are those of the CSVs (computed again here, independently).
expected=$(python3 - a/trajectory.csv mono_paper/trajectory.csv <<'PY'
import csv, sys
a = list(csv.DictReader(open(sys.argv[1])))
b = list(csv.DictReader(open(sys.argv[2])))
d = [abs(float(x["left_qdot"]) - float(y["left_qdot"])) for x, y in zip(a, b)]
i = max(range(len(d)), key=d.__getitem__)
print(f"left_qdot {d[i]:.3e} {float(a[i]['t']):.4f}")
PY
)
check "compare: left_qdot's largest difference and its t ($expected)" sh -c "awk '\$1 == \"left_qdot\" {print \$1, \$2, \$3}' compare.log | grep -qx '$expected'"
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out coarse --no-plots --set cosim.step=0.002 --set cosim.t_end=1 > /dev/null
set +e
"$bin" compare a coarse > grid.log 2> grid.err
status=$?
set -e
check "compare: other time grids exit 2" test $status -eq 2
check "compare: other time grids, one line" test "$(wc -l < grid.err)" -eq 1
check "compare: names both grids" grep -q "different time grids (RUN_A .*10001 rows.*RUN_B .*501 rows, t = 0 to 1 s, h = 0.002 s)" grid.err

# Item 12: `run --quiet`: only the paths of the outputs (and errors).
"$bin" run "$src/scenarios/paper.toml" --transport inproc --out quiet --quiet > quiet.log 2> quiet.err
check "--quiet: three lines, the paths" test "$(cat quiet.log)" = "$(printf 'trajectory: quiet/trajectory.csv\nrun record: quiet/run.json\nplot:       quiet/trajectory.png')"
check "--quiet: nothing on stderr" test ! -s quiet.err
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --transport inproc --out quiet_sweep --quiet --no-plots --set cosim.t_end=0.5 > quiet_sweep.log 2>&1
check "--quiet sweep: only the sweep record" test "$(cat quiet_sweep.log)" = "sweep record: quiet_sweep/run.json"

check_summary cli
