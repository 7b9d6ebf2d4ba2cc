#!/usr/bin/env bash
# Installs every Debian package the project needs to build, test and benchmark (Debian 12, as root).
# Idempotent: packages already present are left alone; nothing is downloaded from outside Debian.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config git
  libeigen3-dev libyaml-cpp-dev libspdlog-dev libfmt-dev libcli11-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev googletest libbenchmark-dev
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  qemu-system-arm
  clang libclang-common-14-dev clang-format
  openssl libssl-dev
  libwebsocketpp-dev libasio-dev
  chromium
)

# websocketpp on standalone asio: swarm-gs serve (Foxglove WebSocket, dashboard). chromium: the
# dashboard's test drives Debian's headless browser (playwright-core never downloads one).
# node runs the tests' independent clients (tests/tools/mcap-reader, tests/tools/live-view); a node
# already on the machine will do.
command -v node >/dev/null && command -v npm >/dev/null || packages+=(nodejs npm)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

if [ "$(id -u)" -ne 0 ]; then
  echo "setup: missing packages (${missing[*]}) and not root; run as root" >&2
  exit 1
fi

echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -q
apt-get install -y -q --no-install-recommends "${missing[@]}"
