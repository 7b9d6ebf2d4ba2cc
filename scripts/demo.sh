#!/usr/bin/env bash
# The main job: installs what is missing, builds, and runs the reference experiments of the 2015
# thesis with the MPC and the PID baseline side by side (like its Table 8.1).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
build/bin/swarm-agent experiment --all --compare
