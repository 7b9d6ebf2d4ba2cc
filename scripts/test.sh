#!/usr/bin/env bash
# Installs what is missing, builds the host tree and the flight core for the Cortex-M4F (mcu preset),
# and runs every test: unit tests, the CLI tests and the check of the MCU build of the core; then
# every libFuzzer target for 30 s (scripts/fuzz.sh).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
SWARM_WERROR=ON cmake --preset mcu >/dev/null
cmake --build --preset mcu
# The tests read recordings back with the official MCAP library (@mcap/core, from the npm registry,
# pinned by tests/tools/mcap-reader/package-lock.json).
npm ci --prefix tests/tools/mcap-reader --no-audit --no-fund --loglevel=error
ctest --preset host
bash scripts/fuzz.sh 30
