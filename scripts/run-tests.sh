#!/usr/bin/env bash
# The test suite: install, build, and run every ctest test (labels unit, integration,
# multiprocess, faults, secure, multihost). Extra arguments go to ctest (e.g. -L unit).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
ctest --preset release -j "$(nproc)" --timeout 300 --output-on-failure "$@"
