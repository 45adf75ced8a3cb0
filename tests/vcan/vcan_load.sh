#!/bin/bash
# 3 axes x 1 kHz in real time for 30 s: driftwatch loses no frame (its counters say so), no flag is raised,
# and its CPU use is reported (docs/driftwatch.md records the figure).
source "$(dirname "$0")/common.sh"
write_config "$WORK/dw.ini" 3
start_daemon "$WORK/dw.ini" "$WORK/daemon.log"
start_listener "$WORK/health.txt"
# An independent receiver too: can-utils' candump logs every frame on the bus (candump must receive the
# feed in full).
candump -L -r 33554432 vcan0 > "$WORK/candump.log" 2>/dev/null &
CANDUMP_PID=$!
sleep 0.5
"$SIM" feed --iface vcan0 --model "$HERE/model_nominal.json" --axes 3 --duration 30 --seed 21 --realtime
feed_rc=$?
sleep 1
stop_pid "$DW_PID"
stop_pid "$LISTEN_PID"
# candump may still be writing what its (large) socket buffer holds: wait until its log stops growing.
prev=-1
for _ in $(seq 1 120); do
  size=$(stat -c %s "$WORK/candump.log")
  [[ "$size" == "$prev" ]] && break
  prev="$size"
  sleep 1
done
stop_pid "$CANDUMP_PID"
check "feed ran" test "$feed_rc" -eq 0
cat "$WORK/status.txt"
grep "cpu:" "$WORK/daemon.log"
check "zero frames lost at 3 x 1 kHz" python3 - "$WORK/status.txt" <<'PY'
import sys
st = dict(kv.split("=", 1) for kv in open(sys.argv[1]).readline().split() if "=" in kv)
want = 3 * 30000
bad = {k: st[k] for k in ("gaps", "missing", "rejected", "socket_drops", "duplicates", "late") if int(st[k]) != 0}
print(f"  samples={st['samples']} (want {want}) {bad if bad else 'no losses'}")
sys.exit(0 if int(st["samples"]) == want and not bad else 1)
PY
check "candump received every sample frame (3 x 30000, native rate PGN 0xFF10-0xFF12)" python3 - "$WORK/candump.log" <<'PY'
import collections, sys
n = collections.Counter()
for line in open(sys.argv[1]):
    parts = line.split()
    if len(parts) == 3 and "#" in parts[2]:
        can_id = int(parts[2].split("#")[0], 16)
        pgn = (can_id >> 8) & 0xFFFF
        if 0xFF10 <= pgn <= 0xFF12:
            n[pgn] += 1
print("  candump frames per axis:", {hex(k): v for k, v in sorted(n.items())})
sys.exit(0 if [n[0xFF10], n[0xFF11], n[0xFF12]] == [30000] * 3 else 1)
PY
check "no flag raised in 3 x 30 s of nominal data" python3 "$HERE/check_health.py" nominal "$WORK/health.txt" 3 1
finish
