# Helpers shared by the bash drivers of the DDS tests (tests/multiprocess, faults, inspect,
# secure, multihost). Source it; it defines functions only.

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

# EXIT trap: kills every child listed in the array `pids`, reaps them, removes `$work`.
cleanup() {
  for pid in "${pids[@]}"; do kill -9 "$pid" 2>/dev/null; done
  wait 2>/dev/null
  rm -rf "$work"
}
