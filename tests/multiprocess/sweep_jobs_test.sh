#!/usr/bin/env bash
# A sweep over DDS with --jobs 2 (two points' orchestrators and participants at the same time,
# on one domain, each point its own run id) gives, point by point, the bytes of a serial
# in-process sweep: the points never cross.
# Usage: sweep_jobs_test.sh KNEECOSIM_BINARY SOURCE_DIR DOMAIN
set -euo pipefail
bin=$1
src=$2
domain=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work"
# check, check_summary (tests/lib/test_lib.sh)
# shellcheck source=../lib/test_lib.sh
source "$src/tests/lib/test_lib.sh"
short=(--set cosim.t_end=0.5 --no-plots)
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --domain "$domain" --jobs 2 "${short[@]}" --out dds > dds.log
"$bin" run "$src/scenarios/sweep_fig8_a.toml" --transport inproc --jobs 1 "${short[@]}" --out serial > /dev/null
check "four points" test "$(ls -d dds/a_* | wc -l)" -eq 4
for point in serial/a_*; do
  name=${point#serial/}
  check "$name: DDS --jobs 2 = inproc --jobs 1" cmp -s "$point/trajectory.csv" "dds/$name/trajectory.csv"
  check "$name: over DDS" json_is "dds/$name/run.json" transport dds
done
check "force_velocity.csv identical" cmp -s serial/force_velocity.csv dds/force_velocity.csv
check "every point its own run id" test "$(for f in dds/a_*/run.json; do json_get "$f" run_id; echo; done | sort -u | grep -c .)" -eq 4
check_summary sweep_jobs
