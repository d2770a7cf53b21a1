#!/usr/bin/env bash
# The main job: install what it needs, build its targets, and run the paper scenario end to end;
# prints where the CSV and the plots are. Extra arguments go to `kneecosim run` (e.g. --transport
# inproc, --out DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh --main
./build/release/app/kneecosim run scenarios/paper.toml "$@"
