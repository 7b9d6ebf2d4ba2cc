#!/usr/bin/env bash
# The long measurements that do not belong in the test command: benchmarks that print figures as a
# table and as JSON lines, collected in build/bench/ and turned into BENCHMARKS.md, and the soak.
# Builds first, like the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
out=build/bench
mkdir -p "$out"
# Figures are the machine's only when nothing else of the swarm runs on it (a test, an earlier run).
for _ in $(seq 60); do pgrep -x 'swarm-agent|swarm-gs|swarm-bridge' >/dev/null || break; sleep 1; done
if pgrep -x 'swarm-agent|swarm-gs|swarm-bridge' >/dev/null; then
  echo "bench: swarm programs are running on this machine (pgrep -a swarm); stop them first" >&2
  exit 1
fi
cat >"$out/machine.json" <<JSON
{"cpu": "$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | sed 's/^ *//')",
 "cores": $(nproc),
 "memory_gib": $(awk '/MemTotal/ {printf "%.0f", $2 / 1048576}' /proc/meminfo),
 "os": "$(. /etc/os-release && echo "$PRETTY_NAME"), Linux $(uname -r)",
 "date": "$(date -u +%Y-%m-%d)",
 "commit": "$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"}
JSON
# Each benchmark prints a table for people and one JSON object per line for BENCHMARKS.md.
keep_json() { tee "$out/$1.txt" | grep -v '^{'; grep '^{' "$out/$1.txt" >"$out/$1.jsonl"; }
echo "== planning cost: a grid formation for 10 ... 1,000 vehicles"
build/bin/bench_plan --vehicles 10,100,500,1000 | keep_json plan
echo "== the swarm at scale: vehicles per process, and processes with simple discovery and behind a server"
build/bin/bench_swarm_scale --seconds 5 --cases \
  10x1,100x1,1000x1,10x10,50x50,100x100,200x200,10x10:server,50x50:server,100x100:server,200x200:server |
  keep_json swarm
echo "== recording: a 50-vehicle swarm, then telemetry at rising rates"
build/bin/bench_record --seconds 5 | keep_json record
echo "== the live view: 100 vehicles served to Foxglove and to the dashboard in Chromium"
npm ci --prefix tests/tools/live-view --no-audit --no-fund --loglevel=error
build/bin/bench_serve --vehicles 100 --seconds 20 | keep_json serve
node scripts/benchmarks_md.mjs "$out" BENCHMARKS.md
echo "== soak: 20 vehicles at 10x for 5 simulated minutes, a command to each every 100 ms"
build/bin/bench_soak --vehicles 20 --speed 10 --minutes 5 --every-ms 100
