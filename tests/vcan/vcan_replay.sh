#!/bin/bash
# `driftwatch --replay` against the live daemon: one feed over vcan (1 axis at 1 kHz, 24 s in real time: a
# bias step at 8-14 s, 0.2 % dropped frames at 16-18 s) is received by the daemon and recorded by candump at
# once (candump inside UML keeps up with about 1 000 frames/s; with 3 axes at 2x it lost half of them); the
# recording is then replayed offline (no CAN) with the same configuration. check_replay.py compares the two
# health timelines (the flags of every axis as they changed, at which sample) and the counters.
source "$(dirname "$0")/common.sh"
write_config "$WORK/dw.ini" 1
candump -L -r 8388608 vcan0 > "$WORK/live.log" 2>/dev/null &
CANDUMP_PID=$!
sleep 0.3
start_daemon "$WORK/dw.ini" "$WORK/daemon.log"
"$SIM" feed --iface vcan0 --model "$HERE/model_nominal.json" --axes 1 --rate 1000 --duration 24 --seed 41 --speed 1 \
  --anomaly "$HERE/bias_step.json@8+6" --faults drop=0.002,seed=5 --faults-window 16+2 --quiet
feed_rc=$?
sleep 1
kill -HUP "$DW_PID"  # the status file now, before the silence at the end counts in it
sleep 0.5
cp "$WORK/status.txt" "$WORK/live_status.txt"
stop_pid "$DW_PID"
prev=-1
for _ in $(seq 1 30); do  # candump may still be writing what its socket buffer holds
  size=$(stat -c %s "$WORK/live.log")
  [[ "$size" == "$prev" ]] && break
  prev="$size"
  sleep 0.5
done
stop_pid "$CANDUMP_PID"
check "feed ran" test "$feed_rc" -eq 0
"$DW" --config "$WORK/dw.ini" --replay "$WORK/live.log" > "$WORK/replay.log" 2> "$WORK/replay_status.txt"
check "replay ran" test $? -eq 0
head -1 "$WORK/live_status.txt"
head -1 "$WORK/replay_status.txt"
check "replay reproduces the live health timeline and counters" \
  /usr/bin/python3 "$HERE/check_replay.py" "$WORK/live.log" "$WORK/replay.log" "$WORK/live_status.txt" "$WORK/replay_status.txt" \
  --tolerance 300
finish
