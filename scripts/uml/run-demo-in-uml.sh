#!/usr/bin/env bash
# The driftwatch demo: boots User-Mode Linux, creates vcan0, runs `driftsim feed` (3 axes, 1 kHz, one minute
# of synthetic gyro data at 4x real time, with an ARW increase at 20-35 s and a stuck sensor at 45-50 s)
# into `driftwatch`, and prints the health frames it publishes on CAN, decoded, as they change, then the
# heartbeat's mode changes and one structure-function report (candump + canmatrix against docs/driftwatch.dbc).
#   scripts/uml/run-demo-in-uml.sh [BUILD_DIR]     (default: $DRIFTWATCH_BUILD or build/host)
# Needs the targets driftwatch, driftsim and health_listen built in BUILD_DIR, and Debian's user-mode-linux.
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
build="${1:-${DRIFTWATCH_BUILD:-$top/build/host}}"
build="$(cd "$build" 2>/dev/null && pwd || echo "$build")"
for b in firmware/driftwatch host-sim/driftsim tests/vcan/health_listen; do
  if [[ ! -x "$build/$b" ]]; then
    echo "run-demo-in-uml: $build/$b is missing; build first:" >&2
    echo "  cmake -S $top -B $build && cmake --build $build --target driftwatch driftsim health_listen" >&2
    exit 1
  fi
done
export DRIFTWATCH_BIN="$build" DRIFTWATCH_SRC="$top"
exec "$top/scripts/uml/run-in-uml.sh" --timeout 300 -- bash "$top/scripts/uml/demo-guest.sh"
