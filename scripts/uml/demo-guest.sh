#!/bin/bash
# Inside UML (see run-demo-in-uml.sh): vcan0 is up; DRIFTWATCH_BIN and DRIFTWATCH_SRC are set.
source "$DRIFTWATCH_SRC/tests/vcan/common.sh"
write_config "$WORK/dw.ini" 3
echo "== driftwatch demo: 3 axes x 1 kHz, 60 s of data at 4x real time over vcan0 (User-Mode Linux $(uname -r))"
echo "== reference model: $(cat "$HERE/model_nominal.json")"
echo "== injected: ARW doubled (N 1e-4 -> 2e-4 rad/s^0.5) at 20-35 s; stuck output at 45-50 s"
# Every frame the daemon sends (source address 0x80), for the heartbeat and SF report lines below.
candump -L -r 8388608 vcan0,00000080:000000FF > "$WORK/candump.log" 2>/dev/null &
CANDUMP_PID=$!
start_daemon "$WORK/dw.ini" "$WORK/daemon.log" || { cat "$WORK/daemon.log"; exit 1; }
start_listener "$WORK/health.txt"
"$SIM" feed --iface vcan0 --model "$HERE/model_nominal.json" --axes 3 --rate 1000 --duration 60 --seed 2 --speed 4 \
  --anomaly "$HERE/arw_extra.json@20+15" --faults "stuck=45+5" --fault-log "$WORK/faults.txt"
sleep 1
stop_pid "$DW_PID"
stop_pid "$LISTEN_PID"
sleep 0.5
stop_pid "$CANDUMP_PID"
echo "== health frames (PGN 0xFF20+axis, CRC-8 checked), printed when an axis's flags change:"
python3 - "$WORK/health.txt" <<'PY'
import sys
names = ["arw", "bias_instability", "rrw", "ramp", "bias_range", "frames_lost", "silent", "stuck", "saturation", "bus_errors"]
lv = ["nominal", "degraded", "FAULT"]
last = {}
n = 0
for line in open(sys.argv[1]):
    p = line.split()
    if not p or p[0] != "H":
        continue
    n += 1
    axis, idx, overall = int(p[2]), int(p[3]), int(p[5])
    flags = tuple(int(x) for x in p[6:16])
    if last.get(axis) == flags:
        continue
    last[axis] = flags
    raised = ", ".join(f"{names[i]}={lv[f]}" for i, f in enumerate(flags) if f) or "all nominal"
    print(f"  t={idx / 1000:6.2f} s  axis {'xyz'[axis]}  overall {lv[overall]:8s}  {raised}")
print(f"  ({n} health frames received)")
PY
echo "== heartbeat and telemetry (candump, decoded with canmatrix against docs/driftwatch.dbc):"
/usr/bin/python3 - "$SRC/docs/driftwatch.dbc" "$WORK/candump.log" 2>/dev/null <<'PY' || echo "  (not decoded: is python3-canmatrix installed?)"
import sys
import canmatrix, canmatrix.formats
db = canmatrix.formats.loadp_flat(sys.argv[1])
modes = ["starting", "warming up", "monitoring", "degraded input", "fault"]
lv = ["nominal", "degraded", "FAULT", "n/a"]
hb, sf = [], []
for line in open(sys.argv[2]):
    p = line.split()
    if len(p) != 3 or "#" not in p[2]:
        continue
    ident, data = p[2].split("#", 1)
    arb = canmatrix.ArbitrationId(int(ident, 16), extended=True)
    if db.frame_by_pgn(arb.pgn) is None or len(data) != 16:
        continue
    sig = {k: s.phys_value for k, s in db.decode(arb, bytes.fromhex(data)).items()}
    if arb.pgn == 0xFF3F:
        hb.append(sig)
    elif arb.pgn == 0xFF30:
        sf.append(sig)
if hb:
    # The heartbeat's mode as it changed (uptime in s of the daemon's clock, real time, not sample time).
    steps = [hb[0]] + [h for p, h in zip(hb, hb[1:]) if h["Mode"] != p["Mode"]]
    print(f"  heartbeat (PGN 0xFF3F, 1 Hz): {len(hb)} received, protocol {int(hb[-1]['ProtocolVersion'])}; mode: " +
          " -> ".join(f"{modes[int(h['Mode'])]} ({int(h['Uptime'])} s)" for h in steps))
# The first report: the first value of each (axis, order, window, tau); axis x, N = 2, every third tau.
first = {}
for s in sf:
    first.setdefault((int(s["SfAxis"]), int(s["SfOrder"]), int(s["SfWindow"]), int(s["SfTauIndex"])), s)
print(f"  SF telemetry (PGN 0xFF30): {len(sf)} frames; the first report, axis x, D^2(tau) in rad^2:")
print("    tau        live                  cumulative")
for ti in range(0, 11, 3):
    row = [first.get((0, 2, w, ti)) for w in (1, 0)]  # SfWindow 1 live, 0 cumulative
    if None in row:
        continue
    cell = lambda s: f"{float(s['SfValue']):.3e}" + ("" if int(s["SfState"]) == 0 else f" ({lv[int(s['SfState'])]})")
    print(f"    {f'{2 ** ti / 1000:g} s':<9s}  {cell(row[0]):<21s} {cell(row[1])}")
PY
echo "== daemon counters:"
head -1 "$WORK/status.txt"
grep "cpu:" "$WORK/daemon.log" | sed 's/^driftwatch: /  /'
rm -rf "$WORK"
