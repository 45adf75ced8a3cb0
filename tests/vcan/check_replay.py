#!/usr/bin/env python3
"""Compare the live daemon's health timeline (its frames in a candump log of the bus) with `driftwatch --replay`'s.

Health frames (PGN 0xFF20 + axis, source address 0x80; 2 bits per check from bit 0, the newest sample index in
bits 24..47 of the little-endian payload, docs/protocol.md) are reduced per axis to the list of flag states as
they changed, each with the sample index of the first frame that carried it. `silent` (a wall-clock flag: the live
daemon is silent before the feed starts) and the overall level are left out. Required: the same states in the
same order on every axis, each change within --tolerance samples (the live daemon publishes at its next wall-clock
tick and reads the socket in batches, so its frames carry a later sample index than the replay's: at 2x real time
one 50 ms tick is 100 samples), and the same sample counters (frames, samples, gaps, missing, duplicates, late,
rejected) in both status texts, with no socket drops live. Exit status 0 when all hold.
"""
import argparse
import re
import sys

FLAGS = ["arw", "bias_instability", "rrw", "ramp", "bias_range", "frames_lost", "silent", "stuck", "saturation", "bus_errors"]
LINE = re.compile(r"^\((\d+)\.(\d{6})\) (\S+) ([0-9A-Fa-f]{8})#([0-9A-Fa-f]*)")
COUNTERS = ["frames", "samples", "gaps", "missing", "duplicates", "late", "rejected", "outliers", "resyncs"]


def timeline(path):
    per_axis = {}
    with open(path) as f:
        for line in f:
            m = LINE.match(line)
            if not m:
                continue
            can_id = int(m.group(4), 16)
            pgn, sa = (can_id >> 8) & 0xFFFF, can_id & 0xFF
            if sa != 0x80 or not 0xFF20 <= pgn <= 0xFF22:
                continue
            w = int.from_bytes(bytes.fromhex(m.group(5)), "little")
            flags = tuple((w >> (2 * i)) & 3 for i in range(len(FLAGS)) if FLAGS[i] != "silent")
            idx = (w >> 24) & 0xFFFFFF
            changes = per_axis.setdefault(pgn - 0xFF20, [])
            if not changes or changes[-1][1] != flags:
                changes.append((idx, flags))
    return per_axis


def counters(path):
    with open(path) as f:
        for line in f:
            if line.startswith("frames="):
                return dict(tok.split("=", 1) for tok in line.split() if "=" in tok)
    return {}


def named(flags):
    names = [n for n in FLAGS if n != "silent"]
    raised = [f"{n}={v}" for n, v in zip(names, flags) if v]
    return ",".join(raised) or "all nominal"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("live")
    ap.add_argument("replay")
    ap.add_argument("live_status")
    ap.add_argument("replay_status")
    ap.add_argument("--tolerance", type=int, default=300)
    a = ap.parse_args()
    ok = True
    live, rep = timeline(a.live), timeline(a.replay)
    for axis in sorted(set(live) | set(rep)):
        lv, rv = live.get(axis, []), rep.get(axis, [])
        print(f"  axis {axis}: {len(lv)} states live, {len(rv)} replayed")
        if [s for _, s in lv] != [s for _, s in rv]:
            ok = False
            print(f"FAIL axis {axis}: the states differ")
            print("   live:  ", [(i, named(s)) for i, s in lv])
            print("   replay:", [(i, named(s)) for i, s in rv])
            continue
        for (li, ls), (ri, _) in zip(lv, rv):
            d = li - ri
            print(f"    {named(ls):40s} live at {li:6d}, replay at {ri:6d} ({d:+d})")
            if abs(d) > a.tolerance:
                ok = False
                print(f"FAIL axis {axis}: {named(ls)} {d:+d} samples apart (tolerance {a.tolerance})")
    if not live or not any(len(v) > 1 for v in live.values()):
        ok = False
        print("FAIL the live timeline has no flag change (the faults did not show)")
    lc, rc = counters(a.live_status), counters(a.replay_status)
    for k in COUNTERS:
        if lc.get(k) != rc.get(k):
            ok = False
            print(f"FAIL counter {k}: live {lc.get(k)}, replay {rc.get(k)}")
    if lc.get("socket_drops") != "0":
        ok = False
        print(f"FAIL live socket_drops={lc.get('socket_drops')} (the recording is not what the daemon saw)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
