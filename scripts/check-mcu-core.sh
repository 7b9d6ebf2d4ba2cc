#!/usr/bin/env bash
# Checks the flight core as built for the Cortex-M4F (the mcu preset) against the core's rules:
#  - it needs nothing from a C/C++ runtime beyond a few libm/string functions: no malloc/new, no
#    exceptions, no RTTI, no stdio;
#  - it has no mutable static state: every object file has empty .data and .bss.
# Usage: scripts/check-mcu-core.sh [build-mcu/lib/libswarm_firmware.a]
set -euo pipefail
lib=${1:-build-mcu/lib/libswarm_firmware.a}
if [ ! -f "$lib" ]; then
  echo "check-mcu-core: $lib not found; build it with: cmake --preset mcu && cmake --build --preset mcu" >&2
  exit 1
fi
allowed="memcpy memmove memset sqrtf fabsf sinf cosf expf logf"
defined=$(arm-none-eabi-nm -g --defined-only "$lib" | awk 'NF == 3 {print $3}' | sort -u)
needed=$(arm-none-eabi-nm -u "$lib" | awk 'NF == 2 {print $2}' | sort -u)
status=0
for sym in $(comm -23 <(echo "$needed") <(echo "$defined")); do
  case " $allowed " in
    *" $sym "*) ;;
    *) echo "check-mcu-core: the core needs '$sym' from the runtime ($(echo "$sym" | c++filt))" >&2; status=1 ;;
  esac
done
while read -r size data bss _ file; do
  if [ "$data" != 0 ] || [ "$bss" != 0 ]; then
    echo "check-mcu-core: $file has mutable static state (.data $data, .bss $bss bytes)" >&2
    status=1
  fi
done < <(arm-none-eabi-size "$lib" | tail -n +2 | awk '{print $1, $2, $3, $4, $6}')
text=$(arm-none-eabi-size -t "$lib" | tail -1 | awk '{print $1}')
if [ $status -eq 0 ]; then
  echo "check-mcu-core: ok: $(echo "$defined" | wc -l) symbols, ${text} bytes of code and constants, no heap, no exceptions, no mutable statics"
fi
exit $status
