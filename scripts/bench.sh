#!/usr/bin/env bash
# The long measurements that do not belong in the test command: soaks and benchmarks that print
# figures (the README quotes them with the machine they ran on). Builds first, like the tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
echo "== soak: 20 vehicles at 10x for 10 simulated minutes, a command to each every 100 ms"
build/bin/bench_soak --vehicles 20 --speed 10 --minutes 10 --every-ms 100
