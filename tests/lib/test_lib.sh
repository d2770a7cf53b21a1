# Helpers shared by the bash drivers of the DDS tests (tests/multiprocess, faults, inspect,
# secure, multihost). Source it; it defines functions only.

# Makes the test's folder $work and an empty `pids`, and sets the traps: EXIT runs `cleanup`,
# INT and TERM exit 130 (which runs the EXIT trap).
start_work() {
  work=$(mktemp -d)
  pids=()
  trap cleanup EXIT
  trap 'exit 130' INT TERM
}

# Fails the test: "FAIL (<fail_label, default $case_name>): message" on stderr, then the last
# lines of every log in $work and $work/run/run.json if there is one; exit 1.
fail() {
  echo "FAIL (${fail_label:-$case_name}): $*" >&2
  for log in "$work"/*.log; do
    [[ -f $log ]] && { echo "--- $(basename "$log")" >&2; tail -n 30 "$log" >&2; }
  done
  [[ -f $work/run/run.json ]] && { echo "--- run.json" >&2; head -c 3000 "$work/run/run.json" >&2; }
  exit 1
}

# Waits up to $2 seconds for process $1 to exit; returns its status (124 on timeout).
wait_for() {
  local pid=$1 seconds=$2
  local deadline=$((SECONDS + seconds))
  while kill -0 "$pid" 2>/dev/null; do
    ((SECONDS >= deadline)) && return 124
    sleep 0.05
  done
  wait "$pid"
}

# EXIT trap: kills every process listed in the array `pids` and their children (a backgrounded
# function or `kneecosim run` has some), reaps them, removes `$work`.
cleanup() {
  for pid in "${pids[@]}"; do
    pkill -9 -P "$pid" 2>/dev/null
    kill -9 "$pid" 2>/dev/null
  done
  wait 2>/dev/null
  rm -rf "$work"
}

# Waits up to $3 seconds until file $1 contains the text $2; else fails the test (the driver's
# `fail`).
wait_for_text() {
  local file=$1 text=$2 seconds=$3
  local deadline=$((SECONDS + seconds))
  until grep -q -- "$text" "$file" 2>/dev/null; do
    ((SECONDS >= deadline)) && fail "waited $seconds s for '$text' in $(basename "$file")"
    sleep 0.02
  done
}

# Counted checks for the drivers that run many small checks and report at the end
# (cli_test.sh, animate_test.sh, sweep_jobs_test.sh): `check NAME COMMAND...` runs COMMAND and
# counts it; `check_summary LABEL` prints "LABEL: N passed, M failed" and fails if any failed.
passed=0
failed=0
check() {
  local name=$1
  shift
  if "$@"; then passed=$((passed + 1)); else echo "FAILED: $name"; failed=$((failed + 1)); fi
}
check_summary() {
  echo "$1: $passed passed, $failed failed"
  test "$failed" -eq 0
}

# Wall-clock timestamps and their differences, in seconds (the "measured:" lines).
now() { date +%s.%N; }
elapsed() { echo "$(now) - $1" | bc; }
less_than() { (($(echo "$1 < $2" | bc))); }

# Waits up to $3 s until file $1 has at least $2 lines.
wait_for_rows() {
  local file=$1 rows=$2 seconds=$3
  local deadline=$((SECONDS + seconds))
  until [[ -f $file ]] && (($(wc -l <"$file") >= rows)); do
    ((SECONDS >= deadline)) && fail "waited $seconds s for $rows rows in $file"
    sleep 0.02
  done
}

# The pid of child executable $2 (in $bin) of process $1, waiting up to 10 s for it.
child_pid() {
  local parent=$1 name=$2 deadline=$((SECONDS + 10)) pid
  while true; do
    pid=$(pgrep -P "$parent" -f "^$bin/$name( |$)" | head -1)
    [[ -n $pid ]] && { echo "$pid"; return; }
    ((SECONDS >= deadline)) && return 1
    sleep 0.02
  done
}

# JSON files (run.json, record.json, checkpoints) are read with a JSON parser, never grep.
# json_get FILE PATH: prints the value at PATH (keys and list indices joined by '.', e.g.
# `status`, `scheme.windows`, `restarts.0.pid_before`): a string as it is, anything else as JSON;
# returns 1 (printing nothing) if the file or the value is not there.
json_get() {
  python3 - "$1" "$2" 2>/dev/null <<'EOF'
import json, sys
try:
    value = json.load(open(sys.argv[1]))
    for key in sys.argv[2].split("."):
        value = value[int(key)] if isinstance(value, list) else value[key]
except (OSError, ValueError, KeyError, IndexError, TypeError):
    sys.exit(1)
print(value if isinstance(value, str) else json.dumps(value))
EOF
}
# json_is FILE PATH VALUE: true if the value at PATH (as json_get prints it) is VALUE.
json_is() {
  local value
  value=$(json_get "$1" "$2") && [[ $value == "$3" ]]
}
# json_matches FILE PATH REGEX: true if a line of the value at PATH matches REGEX, a grep basic
# regex (parentheses are plain characters).
json_matches() {
  local value
  value=$(json_get "$1" "$2") && grep -q -- "$3" <<<"$value"
}
# json_true FILE EXPRESSION [ARGS...]: true if the Python expression holds for the parsed file
# `d` (further arguments in `args`), e.g. json_true run.json 'len(d["restarts"]) == 1'.
json_true() {
  python3 - "$@" 2>/dev/null <<'EOF'
import json, sys
try:
    d = json.load(open(sys.argv[1]))
    args = sys.argv[3:]
    sys.exit(0 if eval(sys.argv[2]) else 1)
except Exception:
    sys.exit(1)
EOF
}
