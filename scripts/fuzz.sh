#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz preset: clang, ASan, UBSan) and runs each for SECONDS (default
# 30) on a copy of its seed corpus (tests/fuzz/corpus/NAME/, never modified here), after replaying
# its regression inputs (tests/fuzz/regressions/NAME/: crashes found before, each must pass now).
# Prints per target the executions and the coverage reached; fails on the first crash, leaving the
# input in build-fuzz/crashes/NAME/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-30}"
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
printf '%-22s %12s %8s %8s\n' target executions cov ft
for bin in build-fuzz/bin/fuzz_*; do
  name="$(basename "$bin")"
  mkdir -p "$work/$name" "build-fuzz/crashes/$name"
  cp -r "tests/fuzz/corpus/$name/." "$work/$name/"
  if [ -d "tests/fuzz/regressions/$name" ] && [ -n "$(ls -A "tests/fuzz/regressions/$name")" ]; then
    "$bin" -runs=0 "tests/fuzz/regressions/$name"/* >"$work/$name.regress.log" 2>&1 ||
      { cat "$work/$name.regress.log"; echo "fuzz: $name fails on a regression input"; exit 1; }
  fi
  if ! "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
      -artifact_prefix="build-fuzz/crashes/$name/" "$work/$name" >"$work/$name.log" 2>&1; then
    tail -40 "$work/$name.log"
    echo "fuzz: $name crashed; the input is in build-fuzz/crashes/$name/"
    exit 1
  fi
  runs="$(sed -n 's/^stat::number_of_executed_units: *//p' "$work/$name.log" | tail -1)"
  cov="$(grep -o 'cov: [0-9]*' "$work/$name.log" | tail -1 | cut -d' ' -f2)"
  ft="$(grep -o 'ft: [0-9]*' "$work/$name.log" | tail -1 | cut -d' ' -f2)"
  printf '%-22s %12s %8s %8s\n' "$name" "$runs" "$cov" "$ft"
done
