#!/usr/bin/env bash
# Installs the dependencies, configures and builds kneecosim (release preset, build/release).
#   build.sh          everything, the test suite included (scripts/run-tests.sh)
#   build.sh --main   only the main job: its packages, and kneecosim with the four executables
#                     it starts and its plotter (scripts/run-main.sh); no test is built
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ ${1:-} == --main ]]; then
  bash scripts/install-deps.sh --main
  cmake --preset release -G Ninja -DKNEECOSIM_BUILD_TESTS=OFF > /dev/null
  cmake --build --preset release -j "$(nproc)" --target kneecosim
else
  bash scripts/install-deps.sh
  cmake --preset release -G Ninja -DKNEECOSIM_BUILD_TESTS=ON > /dev/null
  cmake --build --preset release -j "$(nproc)"
fi
