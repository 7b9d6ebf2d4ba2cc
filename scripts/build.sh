#!/usr/bin/env bash
# Configures and builds the host tree (build/) with both cores; warnings are errors.
set -euo pipefail
cd "$(dirname "$0")/.."
export SWARM_WERROR=ON
cmake --preset host >/dev/null
cmake --build --preset host
