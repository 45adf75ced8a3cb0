#!/usr/bin/env bash
# The main job: builds driftwatch, then runs a simulated gyro over real SocketCAN (vcan0 inside
# User-Mode Linux): driftsim feed -> vcan0 -> driftwatch -> health frames, printed as they arrive, then a
# heartbeat line and one decoded SF telemetry report.
#   scripts/run-demo.sh            simulated gyro over vcan (default)
#   scripts/run-demo.sh --offline  no CAN: generate a record with driftsim, analyse it with driftlab
set -euo pipefail
top="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${DRIFTWATCH_BUILD:-$top/build/host}"
jobs="$(nproc 2>/dev/null || echo 2)"
cmake -S "$top" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" -j "$jobs" --target driftlab driftsim driftwatch health_listen >/dev/null

offline() {
  local out
  out="$(mktemp -d "${TMPDIR:-/tmp}/driftwatch-demo.XXXXXX")"
  cat > "$out/model.json" <<'JSON'
{"bias": {"a1": 1e-4}, "arw": {"N": 2e-4}, "gm_angle": {"sigma": 3e-4, "alpha": 0.05}, "bias_instability": {"B": 3e-5}}
JSON
  echo "== driftsim generate: 2e5 samples at 100 Hz of bias + ARW + Gauss-Markov angle + bias instability"
  "$build/host-sim/driftsim" generate --model "$out/model.json" --rate 100 --samples 200000 --seed 1 --out "$out/gyro.csv"
  echo "== driftlab sf: structure functions D^1..D^3 (CSV)"
  "$build/host-sim/driftlab" sf "$out/gyro.csv" --rate 100 --unit rad/s --orders 1,2,3 --format csv | head -n 20
  echo "== driftlab fit --model paper"
  "$build/host-sim/driftlab" fit "$out/gyro.csv" --rate 100 --unit rad/s --model paper || true
  echo "(files in $out)"
}

if [[ "${1:-}" == "--offline" ]]; then
  offline
  exit 0
fi
if [[ -x "$top/scripts/uml/run-demo-in-uml.sh" ]]; then
  exec "$top/scripts/uml/run-demo-in-uml.sh" "$build"
fi
echo "run-demo: scripts/uml/run-demo-in-uml.sh is missing; running the offline demo instead" >&2
offline
