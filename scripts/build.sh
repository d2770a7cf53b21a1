#!/usr/bin/env bash
# Installs the dependencies, configures and builds kneecosim (release preset, build/release).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset release -G Ninja > /dev/null
cmake --build --preset release -j "$(nproc)"
