#!/bin/bash
# The daemon's own output on the bus besides the health frames: the 1 Hz heartbeat, the structure-function
# telemetry for every configured (axis, order, tau, window) and the reference model's parameters. can-utils'
# candump captures every frame the daemon sends (source address 0x80); check_telemetry.py decodes them with
# canmatrix against docs/driftwatch.dbc (an independent decoder), recomputes each CRC-8 and checks counters,
# the heartbeat period, the pacing and the values against the closed forms of the feed's model.
# 3 axes at 1 kHz, 24 s of data at 2x real time: about 15 s of wall time after the UML boot.
source "$(dirname "$0")/common.sh"
write_config "$WORK/dw.ini" 3
# Reports every 3 s of N = 1, 2, 3 on the 11 tau of max_m = 1024, both windows: 3 x (3 + 2 x 3 x 11) = 207 frames
# per report, 69 frames/s (the cap of 100 frames/s gives a token bucket 5 frames deep at 50 ms ticks).
cat >> "$WORK/dw.ini" <<INI
[telemetry]
period_s = 3
orders = 1,2,3
windows = both
model_params = true
max_frames_per_s = 100
INI
candump -L -r 8388608 vcan0,00000080:000000FF > "$WORK/candump.log" 2>/dev/null &
CANDUMP_PID=$!
sleep 0.3
start_daemon "$WORK/dw.ini" "$WORK/daemon.log"
sleep 1.5  # heartbeats before the first sample say "starting"
"$SIM" feed --iface vcan0 --model "$HERE/model_nominal.json" --axes 3 --rate 1000 --duration 24 --seed 31 --speed 2 --quiet
feed_rc=$?
sleep 1
stop_pid "$DW_PID"
prev=-1
for _ in $(seq 1 30); do  # candump may still be writing what its socket buffer holds
  size=$(stat -c %s "$WORK/candump.log")
  [[ "$size" == "$prev" ]] && break
  prev="$size"
  sleep 0.5
done
stop_pid "$CANDUMP_PID"
check "feed ran" test "$feed_rc" -eq 0
grep "telemetry:" "$WORK/daemon.log"
head -1 "$WORK/status.txt"
check "heartbeat, SF telemetry and model frames on the bus (canmatrix, DBC)" \
  /usr/bin/python3 "$HERE/check_telemetry.py" "$SRC/docs/driftwatch.dbc" "$WORK/candump.log" "$HERE/model_nominal.json" \
  --axes 3 --orders 1,2,3 --taus 11 --period 3 --cap 100 --tick 0.05 --rate 1000
finish
