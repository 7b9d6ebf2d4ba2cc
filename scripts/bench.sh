#!/usr/bin/env bash
# The long measurements that do not belong in the test command: benchmarks that print figures as a
# table and as JSON lines, collected in build/bench/ and turned into BENCHMARKS.md, and the soak.
# Builds first, like the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
out=build/bench
mkdir -p "$out"
cat >"$out/machine.json" <<JSON
{"cpu": "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')",
 "cores": $(nproc),
 "memory_gib": $(awk '/MemTotal/ {printf "%.0f", $2 / 1048576}' /proc/meminfo),
 "os": "$(. /etc/os-release && echo "$PRETTY_NAME"), Linux $(uname -r)",
 "date": "$(date -u +%Y-%m-%d)",
 "commit": "$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"}
JSON
echo "== planning cost: a grid formation for 10 ... 1,000 vehicles"
build/bin/bench_plan --vehicles 10,100,500,1000 | tee "$out/plan.txt" | grep -v '^{'
grep '^{' "$out/plan.txt" >"$out/plan.jsonl"
node scripts/benchmarks_md.mjs "$out" BENCHMARKS.md
echo "== soak: 20 vehicles at 10x for 10 simulated minutes, a command to each every 100 ms"
build/bin/bench_soak --vehicles 20 --speed 10 --minutes 10 --every-ms 100
