#!/usr/bin/env python3
"""Checks the health-frame timeline recorded by health_listen against the injected faults.

Bounds (samples at 1 kHz; configuration of tests/vcan/common.sh: live window W = 4096 points, block B = 500
samples, raise_after R = 3 (drift flags), data_raise_after RD = 1 (data flags), clear_after C = 4,
stuck_samples S = 200) -- the same formulas as core/health/axis_monitor.hpp and docs/driftwatch.md:
  drift flags (arw, bias_range, ramp):   raise <= 2W + (R + 1) B = 10192,   clear <= 2W + (C + 1) B = 10692
  frames_lost:                           raise <= (RD + 1) B = 1000,        clear <= (C + 1) B = 2500
  stuck:                                 raise <= (RD + 1) B + S = 1200,    clear <= (C + 1) B = 2500
  silent (wall clock):                   raise <= timeout 0.6 s + RD ticks of 0.05 s + one tick, checked <= 1.5 s
(the timeout is generous because a loaded CI host can stall the feeding process inside UML for a few 100 ms,
which the daemon would rightly call a silence)
The health frame reporting a change is published on the next wall-clock tick (0.05 s) at the latest, which is
up to PUBLISH = 2 ticks x speed 5 x 1 kHz = 500 samples of the accelerated feed: every bound below is checked
with PUBLISH added.
A flag may be raised only inside an injected window, from its start to its end plus the clear bound; a flag
seen anywhere else is a false flag and fails the test (the nominal stretches: 0-60 s, and between windows).
"""
import sys

FLAGS = ["arw", "bias_instability", "rrw", "ramp", "bias_range", "frames_lost", "silent", "stuck", "saturation", "bus_errors", "integrity"]
W, B, R, RD, C, S = 4096, 500, 3, 1, 4, 200
DRIFT_RAISE, DRIFT_CLEAR = 2 * W + (R + 1) * B, 2 * W + (C + 1) * B
DATA_RAISE, DATA_CLEAR = (RD + 1) * B, (C + 1) * B
RATE = 1000
PUBLISH = 2 * 50 * 5  # 2 ticks of 50 ms at speed 5, in samples


def read_health(path, axis=0):
    rows = []
    errors = []
    with open(path) as f:
        for line in f:
            p = line.split()
            if not p:
                continue
            if p[0] == "E":
                errors.append(line.strip())
            if p[0] != "H" or int(p[2]) != axis:
                continue
            rows.append({"t": int(p[1]), "idx": int(p[3]), "overall": int(p[5]),
                         **{FLAGS[i]: int(p[6 + i]) for i in range(len(FLAGS))}})
    return rows, errors


def fail(msg):
    print("  FAIL:", msg)
    return False


def check_window(rows, flag, start_s, end_s, raise_bound, clear_bound, min_level=1):
    ok = True
    s, e = int(start_s * RATE), int(end_s * RATE)
    raised = next((r for r in rows if r["idx"] >= s and r[flag] >= min_level), None)
    if raised is None or raised["idx"] > e + clear_bound:
        return fail(f"{flag}: never raised for the window {start_s}-{end_s} s")
    d = raised["idx"] - s
    print(f"  {flag}: raised to {raised[flag]} after {d} samples (bound {raise_bound} + {PUBLISH} publishing)")
    if d > raise_bound + PUBLISH:
        ok = fail(f"{flag}: raised after {d} samples, bound {raise_bound}")
    after = [r for r in rows if r["idx"] >= e]
    cleared = next((r for r in after if r[flag] == 0), None)
    if cleared is None:
        return fail(f"{flag}: never cleared after {end_s} s")
    dc = cleared["idx"] - e
    print(f"  {flag}: cleared {dc} samples after recovery (bound {clear_bound} + {PUBLISH} publishing)")
    if dc > clear_bound + PUBLISH:
        ok = fail(f"{flag}: cleared after {dc} samples, bound {clear_bound}")
    return ok


def check_no_false_flags(rows, allowed):
    """allowed: list of (flags, start_idx, end_idx) in which those flags may be raised."""
    ok = True
    bad = 0
    for r in rows:
        for fl in FLAGS:
            if r[fl] == 0:
                continue
            if any(fl in fs and a <= r["idx"] <= b for fs, a, b in allowed):
                continue
            if bad < 5:
                fail(f"false flag {fl}={r[fl]} at sample {r['idx']} ({r['idx'] / RATE:.1f} s)")
            bad += 1
            ok = False
    if bad:
        print(f"  {bad} false-flag frame(s)")
    else:
        print("  no false flags outside the injected windows")
    return ok


def read_status(path):
    st = {}
    with open(path) as f:
        first = f.readline().split()
    for kv in first:
        if "=" in kv:
            k, v = kv.split("=", 1)
            st[k] = v
    return st


def read_faults(path):
    counts = {}
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            k = line.split()[0]
            counts[k] = counts.get(k, 0) + 1
    return counts


def faults(health, status, fault_log):
    rows, errors = read_health(health)
    ok = True
    print(f"  {len(rows)} health frames for axis 0, {len(errors)} undecodable")
    if errors:
        ok = fail(f"undecodable health frames: {errors[:3]}")
    if len(rows) < 100:
        return fail("too few health frames")
    # Windows (s): arw 60+20, bias step 100+20, ramp 140+20, frame faults 180+20, silence 220+10, stuck 250+10.
    ok &= check_window(rows, "arw", 60, 80, DRIFT_RAISE, DRIFT_CLEAR, min_level=2)
    ok &= check_window(rows, "bias_range", 100, 120, DRIFT_RAISE, DRIFT_CLEAR, min_level=2)
    ok &= check_window(rows, "ramp", 140, 160, DRIFT_RAISE, DRIFT_CLEAR)
    ok &= check_window(rows, "frames_lost", 180, 200, DATA_RAISE, DATA_CLEAR)
    ok &= check_window(rows, "stuck", 250, 260, DATA_RAISE + S, DATA_CLEAR, min_level=2)
    # Silence: no samples arrive, so the frames keep the last index; judge it in wall time.
    s_idx = 220 * RATE
    before = [r for r in rows if r["idx"] < s_idx]
    last_idx = before[-1]["idx"] if before else None
    first_last = next((r for r in rows if r["idx"] == last_idx), None)
    silent = next((r for r in rows if r["idx"] >= s_idx - 1 and r["silent"] == 2), None)
    if silent is None or first_last is None:
        ok = fail("silent: never raised during the 10 s silence")
    else:
        dt = (silent["t"] - first_last["t"]) * 1e-9
        print(f"  silent: raised {dt:.3f} s (wall) after the last sample (bound 1.5 s), at sample {silent['idx']}")
        if dt > 1.5:
            ok = fail(f"silent raised after {dt:.3f} s")
        cleared = next((r for r in rows if r["idx"] > s_idx + 10 * RATE and r["silent"] == 0), None)
        if cleared is None:
            ok = fail("silent: never cleared after the silence")
        else:
            print(f"  silent: cleared {cleared['idx'] - (s_idx + 10 * RATE)} samples after frames resumed")
    last = rows[-1]["idx"]
    allowed = [
        # Before the feed starts and after it ends the sensor is silent: that is a true flag.
        # ... and stays flagged for clear_after ticks once samples flow (C + 1 ticks at speed 5: 1250 samples).
        (("silent",), 0, (C + 1) * 50 * 5 + PUBLISH),
        (("silent",), last, last),
        # ARW doubled: the long-tau flags are attributed (docs/driftwatch.md), so only arw may rise.
        (("arw",), 60 * RATE, 80 * RATE + DRIFT_CLEAR + PUBLISH),
        # A bias step: its excess of D^2 at long tau is a level shift, attributed (docs/driftwatch.md), so only
        # bias_range may rise.
        (("bias_range",), 100 * RATE, 120 * RATE + DRIFT_CLEAR + PUBLISH),
        (("ramp", "bias_range", "rrw", "bias_instability"), 140 * RATE, 160 * RATE + DRIFT_CLEAR + PUBLISH),
        (("frames_lost",), 180 * RATE, 200 * RATE + DATA_CLEAR + PUBLISH),
        # The silence ends in a sequence gap of 10 000 samples: frames_lost follows it.
        (("silent", "frames_lost"), 220 * RATE - 2, 230 * RATE + DATA_CLEAR + PUBLISH),
        # A stuck output holds one noisy value: a rate step in and out of the window, which moves the mean
        # (bias_range); its start and end are level shifts, attributed at long tau (no bias_instability, rrw).
        (("stuck", "bias_range"), 250 * RATE, 260 * RATE + DRIFT_CLEAR + PUBLISH),
    ]
    ok &= check_no_false_flags(rows, allowed)
    st = read_status(status)
    fl = read_faults(fault_log)
    print(f"  fault log: {fl}; daemon: rejected={st.get('rejected')} duplicates={st.get('duplicates')} late={st.get('late')} "
          f"gaps={st.get('gaps')} socket_drops={st.get('socket_drops')}")
    if int(st.get("rejected", -1)) != fl.get("corrupt", 0):
        ok = fail(f"daemon rejected {st.get('rejected')} frames, the feeder corrupted {fl.get('corrupt', 0)}")
    if int(st.get("duplicates", -1)) != fl.get("dup", 0):
        ok = fail(f"daemon saw {st.get('duplicates')} duplicates, the feeder sent {fl.get('dup', 0)}")
    if int(st.get("late", -1)) != fl.get("reorder", 0):
        ok = fail(f"daemon saw {st.get('late')} late frames, the feeder reordered {fl.get('reorder', 0)}")
    if int(st.get("socket_drops", -1)) != 0:
        ok = fail(f"daemon socket dropped {st.get('socket_drops')} frames")
    return ok


def nominal(health, axes, speed):
    ok = True
    for axis in range(int(axes)):
        rows, errors = read_health(health, axis)
        print(f"  axis {axis}: {len(rows)} health frames, {len(errors)} undecodable")
        if len(rows) < 50 or errors:
            ok = fail(f"axis {axis}: too few or undecodable health frames")
            continue
        settle = (C + 1) * 50 * float(speed) + 2 * 50 * float(speed)
        allowed = [(("silent",), 0, settle), (("silent",), rows[-1]["idx"], rows[-1]["idx"])]
        ok &= check_no_false_flags(rows, allowed)
    return ok


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "faults":
        sys.exit(0 if faults(*sys.argv[2:5]) else 1)
    if mode == "nominal":
        sys.exit(0 if nominal(*sys.argv[2:5]) else 1)
    print("unknown mode", mode)
    sys.exit(2)
