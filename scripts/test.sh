#!/usr/bin/env bash
# Installs what is missing, checks that every C++ file is clang-formatted, builds the host tree and
# the flight core for the Cortex-M4F (mcu preset), and runs every test: unit tests, the CLI tests
# and the check of the MCU build of the core; then the sanitizer tree (fuzz preset: clang, ASan,
# UBSan): the unit tests again, on one core, while every libFuzzer target runs for 20 s on the
# other (scripts/fuzz.sh), and the system test of the sanitized programs (no abort at a swarm that
# does not answer, answers slowly, or is being discovered). Says how long each part took.
set -euo pipefail
cd "$(dirname "$0")/.."
started=$SECONDS
phase() { echo "test: $1 after $((SECONDS - started)) s"; }
bash scripts/setup.sh
bash scripts/format.sh --check
bash scripts/build.sh --mcu
phase "host and MCU trees built"
# The tests' independent clients, from the npm registry, pinned by their package-lock.json: the
# official MCAP library (@mcap/core) reads recordings back; the official Foxglove WebSocket client
# and playwright-core (driving Debian's Chromium, no browser download) check swarm-gs serve.
npm ci --prefix tests/tools/mcap-reader --no-audit --no-fund --loglevel=error
npm ci --prefix tests/tools/live-view --no-audit --no-fund --loglevel=error
ctest --preset host
phase "host tests passed"
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
phase "sanitizer tree built"
ctest --preset sanitized-unit >build-fuzz/sanitized-unit.log 2>&1 &
unit=$!
fuzz_status=0
bash scripts/fuzz.sh 20 || fuzz_status=$?
unit_status=0
wait "$unit" || unit_status=$?
if [ "$unit_status" -ne 0 ]; then
  grep -B2 -A60 -E 'ERROR: AddressSanitizer|runtime error|\[  FAILED  \]' build-fuzz/sanitized-unit.log | head -200
  echo "test: the unit tests failed under ASan/UBSan; the log is build-fuzz/sanitized-unit.log"
  exit 1
fi
echo "test: unit tests under ASan and UBSan: $(grep -E 'tests passed' build-fuzz/sanitized-unit.log)"
[ "$fuzz_status" -eq 0 ] || exit "$fuzz_status"
phase "sanitized unit tests and fuzzing passed"
ctest --preset sanitized-system
phase "sanitized system tests passed"
