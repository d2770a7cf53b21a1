#!/bin/bash
# Multi-host test (ctest label `multihost`): the orchestrator and each participant on its own
# "host", i.e. its own network namespace and its own /dev/shm (a private mount namespace, so
# Fast DDS's shared memory cannot short-cut the network), joined by veth pairs to a bridge in a
# fifth namespace. Addresses 10.213.N.0/24 are chosen here and exist only inside these
# namespaces: no packet leaves them.
#   multihost_test.sh BIN_DIR SCENARIO_DIR DOMAIN VARIANT [--set k=v]...
# VARIANT:
#   multicast   plain SIMPLE discovery (multicast route on each host)
#   server      no multicast route anywhere; `fast-discovery-server` (fastdds-tools) on the
#               orchestrator's host; every process a client (--discovery-server). First checks
#               that plain discovery really fails without multicast.
#   server-inprocess  the same with the orchestrator serving (--start-discovery-server)
#   secure      multicast discovery with --security (a fresh `kneecosim security init`)
# Each: trajectory.csv byte-identical to --transport inproc; run.json lists each participant
# with its own address. Needs root and `ip netns`: otherwise prints SKIPPED and exits 77.
# Every namespace and child is removed by the EXIT trap; every wait is bounded.
set -uo pipefail
# shellcheck source=../lib/test_lib.sh
source "$(dirname "${BASH_SOURCE[0]}")/../lib/test_lib.sh"

readonly kSkip=77
if [[ $# -lt 4 ]]; then
  echo "usage: $0 BIN_DIR SCENARIO_DIR DOMAIN multicast|server|secure [--set k=v]..." >&2
  exit 64
fi
if [[ $(id -u) -ne 0 ]] || ! command -v ip >/dev/null || ! command -v unshare >/dev/null ||
  ! ip netns list >/dev/null 2>&1; then
  echo "SKIPPED: needs root and network namespaces (ip netns, unshare)"
  exit $kSkip
fi
bin=$(realpath "$1")
scenarios=$(realpath "$2")
domain=$3
variant=$4
shift 4
case $variant in multicast | server | server-inprocess | secure) ;; *)
  echo "unknown variant '$variant'; valid: multicast, server, server-inprocess, secure" >&2
  exit 64
  ;;
esac

work=$(mktemp -d)
prefix="kc$$"
subnet="10.213.$(($$ % 200 + 20))"
hosts=(orch left right crank)
declare -A address=([orch]=$subnet.1 [left]=$subnet.2 [right]=$subnet.3 [crank]=$subnet.4)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -9 "$pid" 2>/dev/null; done
  wait 2>/dev/null
  for ns in "${hosts[@]}" br; do ip netns delete "$prefix-$ns" 2>/dev/null; done
  [[ -n ${KEEP_WORK:-} ]] && echo "kept $work" || rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM # runs the EXIT trap
# Namespaces of an earlier run of this test that was SIGKILLed (e.g. a ctest timeout): its pid is
# in their names and no longer alive.
for ns in $(ip netns list | grep -oE '^kc[0-9]+-(orch|left|right|crank|br)'); do
  owner=${ns#kc}
  owner=${owner%%-*}
  kill -0 "$owner" 2>/dev/null || ip netns delete "$ns" 2>/dev/null
done

fail_label="multihost $variant"

# ---- the network: bridge namespace + one namespace per host.
ip netns add "$prefix-br" || fail "cannot create a network namespace"
ip -n "$prefix-br" link add br0 type bridge mcast_snooping 0 || fail "cannot create a bridge"
ip -n "$prefix-br" link set br0 up
i=0
for host in "${hosts[@]}"; do
  ns="$prefix-$host"
  ip netns add "$ns" || fail "cannot create namespace $ns"
  ip -n "$ns" link set lo up
  # Created in the bridge namespace, the peer straight in the host's: nothing in this namespace.
  ip -n "$prefix-br" link add "veth$i" type veth peer name eth0 netns "$ns" ||
    fail "cannot create a veth pair for $host"
  ip -n "$prefix-br" link set "veth$i" master br0 up
  ip -n "$ns" addr add "${address[$host]}/24" dev eth0
  ip -n "$ns" link set eth0 up
  if [[ $variant == server* ]]; then
    # No multicast on this network: the hosts' interfaces refuse it and the bridge floods none.
    ip -n "$ns" link set eth0 multicast off
    ip -n "$prefix-br" link set "veth$i" multicast off
    bridge -n "$prefix-br" link set dev "veth$i" mcast_flood off 2>/dev/null
  else
    ip -n "$ns" route add 224.0.0.0/4 dev eth0 # multicast discovery on this link
  fi
  i=$((i + 1))
done

# Runs "$@" on host $1 (its network namespace, a private mount namespace with its own tmpfs
# /dev/shm) in the background, output to $work/$2.log; appends the pid to pids.
on_host() {
  local host=$1 log=$2
  shift 2
  ip netns exec "$prefix-$host" unshare -m --propagation private \
    sh -c 'mount -t tmpfs tmpfs /dev/shm && exec "$@"' sh "$@" >"$work/$log.log" 2>&1 &
  pids+=($!)
}

# One run on the four hosts: $1 output folder name, then extra options for every process.
# Returns the orchestrator's exit status.
run_on_hosts() {
  local name=$1
  shift
  local run_id="multihost-$variant-$$-$name"
  on_host orch "$name-orchestrator" "$bin/kneecosim-orchestrator" "$scenarios/paper.toml" \
    --out "$work/$name" --no-plots --domain "$domain" --run-id "$run_id" --join-timeout "$join" \
    "${sets[@]}" "${orchestrator_extra[@]}" "$@"
  local orchestrator=$!
  run_pids=()
  on_host left "$name-left" "$bin/kneecosim-left-leg" --domain "$domain" --run-id "$run_id" \
    --join-timeout "$join" "$@"
  run_pids+=($!)
  on_host right "$name-right" "$bin/kneecosim-right-leg" --domain "$domain" --run-id "$run_id" \
    --join-timeout "$join" "$@"
  run_pids+=($!)
  on_host crank "$name-crank" "$bin/kneecosim-crank" --domain "$domain" --run-id "$run_id" \
    --join-timeout "$join" "$@"
  run_pids+=($!)
  wait_for "$orchestrator" 60
}

sets=("$@")
orchestrator_extra=()
join=10
"$bin/kneecosim" run "$scenarios/paper.toml" --transport inproc --no-plots --out "$work/inproc" \
  "${sets[@]}" >"$work/inproc.log" 2>&1 || fail "inproc run failed"

extra=()
case $variant in
  server | server-inprocess)
    # Without a multicast route plain discovery must fail: else this test proves nothing.
    join=3
    run_on_hosts no-multicast
    status=$?
    [[ $status -eq 1 ]] ||
      fail "without multicast and without a discovery server the run gave status $status, not 1"
    grep -q "missing" "$work/no-multicast-orchestrator.log" ||
      fail "the orchestrator did not name the missing roles without multicast"
    for pid in "${pids[@]}"; do kill -9 "$pid" 2>/dev/null; done
    wait 2>/dev/null
    pids=()
    echo "ok: without multicast, plain discovery finds nobody"
    join=10
    server="${address[orch]}:11811"
    extra=(--discovery-server "$server")
    if [[ $variant == server ]]; then
      on_host orch discovery-server fast-discovery-server -i 0 -l "${address[orch]}" -p 11811
    else
      orchestrator_extra=(--start-discovery-server)
    fi
    ;;
  secure)
    "$bin/kneecosim" security init "$work/keys" >"$work/security-init.log" 2>&1 ||
      fail "security init failed"
    extra=(--security "$work/keys")
    ;;
esac

start=$SECONDS
run_on_hosts run "${extra[@]}"
status=$?
[[ $status -eq 0 ]] || fail "the run on four hosts exited with status $status"
for pid in "${run_pids[@]}"; do
  wait_for "$pid" 10 || fail "a participant (pid $pid) did not exit 0 after the run"
done
cmp "$work/inproc/trajectory.csv" "$work/run/trajectory.csv" ||
  fail "trajectory.csv differs from the inproc run"
python3 - "$work/run/run.json" "${address[left]}" "${address[right]}" "${address[crank]}" <<'EOF' ||
import json, sys
run = json.load(open(sys.argv[1]))
expected = dict(zip(["left_leg", "right_leg", "crank"], sys.argv[2:5]))
seen = {p["role"]: p.get("addresses", []) for p in run["participants"]}
for role, ip in expected.items():
    if seen.get(role) != [ip]:
        sys.exit(f"run.json: {role} addresses {seen.get(role)}, expected [{ip}]")
print("ok: run.json addresses", seen)
EOF
  fail "run.json does not list each participant's own address"
echo "PASS (multihost $variant): byte-identical to inproc in $((SECONDS - start)) s;" \
  "$(grep -o 'all joined and matched [0-9.]* s' "$work/run-orchestrator.log");" \
  "steps_per_second $(json_get "$work/run/run.json" steps_per_second)"
