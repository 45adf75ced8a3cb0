#!/usr/bin/env bash
# Instructions per sample of the whole daemon process, from callgrind: `driftwatch --replay` of two
# driftsim candump logs (3 axes x 1 kHz, T1 and T2 seconds) and (I(T2) - I(T1)) / (3 * 1000 * (T2 - T1)),
# so that start-up and shutdown cancel. The configuration is the daemon's defaults with 3 axes at 1 kHz
# (telemetry on) and the vcan tests' nominal model.
# Usage: scripts/bench-replay.sh [BUILD_DIR (build/host)] [T1 (60)] [T2 (120)]
set -euo pipefail
src="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$src/build/host}"
t1="${2:-60}"
t2="${3:-120}"
dw="$build/firmware/driftwatch"
sim="$build/host-sim/driftsim"
for exe in "$dw" "$sim"; do
  [[ -x "$exe" ]] || { echo "bench-replay: $exe not built (cmake --build $build --target driftwatch driftsim)" >&2; exit 2; }
done
command -v valgrind >/dev/null || { echo "bench-replay: valgrind not installed" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cat > "$work/driftwatch.ini" <<INI
[can]
iface = vcan0
[sensor]
axes = 3
rate_hz = 1000
rate_lsb_rad_s = 1e-6
[model]
file = $src/tests/vcan/model_nominal.json
INI
count() {
  "$sim" generate --model "$src/tests/vcan/model_nominal.json" --rate 1000 --duration "$1" --axes 3 --seed 1 \
    --format candump --out "$work/log.log"
  valgrind --tool=callgrind --callgrind-out-file=/dev/null "$dw" --config "$work/driftwatch.ini" --replay "$work/log.log" \
    2>&1 >/dev/null | awk '/Collected/ {gsub(",", "", $NF); print $NF}'
}
i1=$(count "$t1")
i2=$(count "$t2")
echo "replay 3 axes x 1 kHz: ${t1} s -> $i1 instr, ${t2} s -> $i2 instr"
awk -v a="$i1" -v b="$i2" -v s="$((3 * 1000 * (t2 - t1)))" 'BEGIN{printf "instructions/sample: %.0f\n", (b-a)/s}'
