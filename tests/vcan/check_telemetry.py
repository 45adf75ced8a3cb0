#!/usr/bin/python3
"""Checks what the driftwatch daemon sent, captured by `candump -L`, decoded with canmatrix against the DBC.

usage: check_telemetry.py DBC CANDUMP_LOG MODEL_JSON --axes A --orders 1,2,3 --taus L --period P --cap C
                          --tick T --rate HZ

Every check and its tolerance (printed with what was measured):
  all frames      each frame of the daemon decodes with the DBC (canmatrix), and its CRC-8 SAE J1850, recomputed
                  here over [PGN low byte, PGN bits 8..15, data 0..6], matches byte 7
  heartbeat       rolling counter +1 mod 16 on every frame (no loss, no repeat); uptime +1 s per frame (0..2 allowed
                  after a stalled loop); protocol version 1; each interval 0.5..2.0 s (generous: UML on a loaded
                  host stalls for a few 100 ms) and the mean interval 1.00 +- 0.05 s (the schedule is a 1 s grid
                  from the first tick, so a stall delays one frame, not the rate); modes: "starting" first (the feed
                  starts 1.5 s after the daemon), "monitoring" while the feed runs
  SF telemetry    every configured (axis, order, tau index, window) arrives in at least 2 reports; values finite and
                  >= 0; the PGN 0xFF30 counter +1 mod 16 on every frame; the values of the last complete report
                  against the closed forms of the feed's model (white rate N: D^N = C(2N-2, N-1) N^2 tau, bias a1
                  adds (a1 tau)^2 to D^1; the rrw term is < 1e-4 of it at these tau): cumulative, tau <= 16 tau0,
                  ratio 0.75..1.33; live, tau <= 4 tau0, ratio 0.6..1.6 (statistical: >= ~400 resp. ~300
                  independent increments, so > 3.5 sigma)
  model frames    per axis, each parameter of the model file as binary32 (relative 1e-7), state "fitted";
                  counter +1 mod 16
  pacing          SF + model frames in any interval of length L: at most depth + cap x (L + tick), depth = max(1,
                  cap x tick): the daemon's token bucket bounds depth + cap x L on its own tick clock, whatever the
                  load; candump's stamps are the kernel's receive times of each frame, up to about a tick off that
                  clock (measured: the bound on the stamps alone was exceeded by 0.18 frames); the frames per
                  report equal A x (model params + 2 x orders x taus)
  health          every axis's health frames keep arriving during the feed: largest gap <= 1.0 s (nominal 0.1 s)
Exit 0 when all hold, 1 otherwise, 2 on bad input.
"""
import argparse
import collections
import json
import math
import struct
import sys

PGN_HEALTH, PGN_SF, PGN_MP, PGN_HB = 0xFF20, 0xFF30, 0xFF31, 0xFF3F
MODES = {0: "starting", 1: "warming_up", 2: "monitoring", 3: "degraded_input", 4: "fault"}


def crc8_j1850(data):
    reg = 0xFF
    for byte in data:
        reg ^= byte
        for _ in range(8):
            reg = ((reg << 1) ^ 0x1D) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
    return reg ^ 0xFF


def read_candump(path):
    frames = []
    with open(path) as f:
        for line in f:
            p = line.split()
            if len(p) != 3 or "#" not in p[2]:
                continue
            ident, data = p[2].split("#", 1)
            frames.append((float(p[0].strip("()")), int(ident, 16), bytes.fromhex(data)))
    return frames


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dbc")
    ap.add_argument("candump")
    ap.add_argument("model")
    ap.add_argument("--axes", type=int, required=True)
    ap.add_argument("--orders", required=True)
    ap.add_argument("--taus", type=int, required=True)
    ap.add_argument("--period", type=float, required=True)
    ap.add_argument("--cap", type=float, required=True)
    ap.add_argument("--tick", type=float, required=True)
    ap.add_argument("--rate", type=float, required=True)
    a = ap.parse_args()
    orders = [int(x) for x in a.orders.split(",")]
    try:
        import canmatrix
        import canmatrix.formats
    except ImportError as e:
        print(f"check_telemetry: canmatrix not importable by {sys.executable}: {e}", file=sys.stderr)
        return 2
    db = canmatrix.formats.loadp_flat(a.dbc)
    model = json.load(open(a.model))
    errors = []

    def fail(msg):
        errors.append(msg)
        print("  FAIL:", msg)

    frames = read_candump(a.candump)
    decoded = []  # (t, pgn, signals)
    for t, ident, data in frames:
        pgn = (ident >> 8) & 0x3FFFF
        if len(data) != 8 or crc8_j1850(bytes([pgn & 0xFF, (pgn >> 8) & 0xFF]) + data[:7]) != data[7]:
            fail(f"frame {ident:08X}#{data.hex()}: CRC-8 mismatch or DLC != 8")
            continue
        arb = canmatrix.ArbitrationId(ident, extended=True)
        fr = db.frame_by_pgn(arb.pgn)
        if fr is None:
            fail(f"frame {ident:08X}: PGN {pgn:#x} not in the DBC")
            continue
        sig = {name: float(s.phys_value) for name, s in db.decode(arb, data).items()}
        decoded.append((t, pgn, sig))
    by_pgn = collections.defaultdict(list)
    for t, pgn, sig in decoded:
        by_pgn[pgn].append((t, sig))
    print(f"  {len(frames)} frames from the daemon: " +
          ", ".join(f"{k:#x}: {len(v)}" for k, v in sorted(by_pgn.items())))

    def counters_ok(name, rows, key):
        bad = sum(1 for i in range(1, len(rows)) if int(rows[i][1][key]) != (int(rows[i - 1][1][key]) + 1) % 16)
        print(f"  {name}: {len(rows)} frames, {bad} counter breaks")
        if bad:
            fail(f"{name}: {bad} counter breaks")

    # Heartbeat.
    hb = by_pgn[PGN_HB]
    if len(hb) < 8:
        fail(f"heartbeat: only {len(hb)} frames")
    else:
        counters_ok("heartbeat", hb, "HbCounter")
        iv = [hb[i][0] - hb[i - 1][0] for i in range(1, len(hb))]
        mean = (hb[-1][0] - hb[0][0]) / (len(hb) - 1)
        print(f"  heartbeat intervals: min {min(iv):.3f} s, max {max(iv):.3f} s, mean {mean:.4f} s "
              f"(each 0.5..2.0, mean 1.00 +- 0.05)")
        if min(iv) < 0.5 or max(iv) > 2.0:
            fail("heartbeat interval outside 0.5..2.0 s")
        if abs(mean - 1.0) > 0.05:
            fail(f"heartbeat mean interval {mean:.4f} s")
        up = [int(s["Uptime"]) for _, s in hb]
        steps = [up[i] - up[i - 1] for i in range(1, len(up))]
        print(f"  uptime {up[0]}..{up[-1]} s, steps {sorted(set(steps))}")
        if any(d < 0 or d > 2 for d in steps) or up[0] > 1:
            fail("heartbeat uptime does not count seconds from the start")
        if any(int(s["ProtocolVersion"]) != 1 for _, s in hb):
            fail("heartbeat protocol version != 1")
        modes = []
        for _, s in hb:
            m = MODES.get(int(s["Mode"]), "?")
            if not modes or modes[-1] != m:
                modes.append(m)
        print("  heartbeat modes:", " -> ".join(modes))
        if modes[0] != "starting" or "monitoring" not in modes:
            fail("heartbeat modes: expected 'starting' first and 'monitoring' while fed")

    # SF telemetry.
    sf = by_pgn[PGN_SF]
    counters_ok("SF telemetry", sf, "SfCounter")
    want = {(ax, n, k, w) for ax in range(a.axes) for n in orders for k in range(a.taus) for w in (0, 1)}
    seen = collections.Counter((int(s["SfAxis"]), int(s["SfOrder"]), int(s["SfTauIndex"]), int(s["SfWindow"])) for _, s in sf)
    missing = want - set(seen)
    extra = set(seen) - want
    print(f"  SF combinations: {len(set(seen) & want)} of {len(want)} configured seen, fewest reports "
          f"{min((seen[c] for c in want), default=0)}, unexpected {len(extra)}")
    if missing or extra or min((seen[c] for c in want), default=0) < 2:
        fail(f"SF telemetry: missing {sorted(missing)[:5]} extra {sorted(extra)[:5]} or fewer than 2 reports")
    if any(not math.isfinite(s["SfValue"]) or s["SfValue"] < 0 for _, s in sf):
        fail("SF telemetry: a value is not finite or negative")
    # The last complete report: the last len(want) SF frames ending at a report boundary.
    per_report = len(want)
    last = sf[(len(sf) // per_report - 1) * per_report:(len(sf) // per_report) * per_report] if len(sf) >= per_report else []
    n_arw = model.get("arw", {}).get("N", 0.0)
    a1 = model.get("bias", {}).get("a1", 0.0)
    tau0 = 1.0 / a.rate
    binom = {1: 1, 2: 2, 3: 6, 4: 20}
    ratios = []
    for _, s in last:
        ax, n, k, w = int(s["SfAxis"]), int(s["SfOrder"]), int(s["SfTauIndex"]), int(s["SfWindow"])
        m = 1 << k
        if (w == 0 and m > 16) or (w == 1 and m > 4):
            continue
        tau = m * tau0
        expect = binom[n] * n_arw ** 2 * tau + ((a1 * tau) ** 2 if n == 1 else 0.0)
        r = s["SfValue"] / expect
        lo, hi = (0.75, 1.33) if w == 0 else (0.6, 1.6)
        ratios.append(r)
        if not lo <= r <= hi:
            fail(f"SF axis {ax} N={n} m={m} {'live' if w else 'cumulative'}: {s['SfValue']:.4g} rad^2 is "
                 f"{r:.3f} x the model's {expect:.4g}")
    if len(ratios) < a.axes * len(orders) * (5 + 3):
        fail(f"SF values checked against the model: only {len(ratios)}")
    elif ratios:
        print(f"  SF values of the last report vs the model: {len(ratios)} checked, ratio {min(ratios):.3f}..{max(ratios):.3f}")

    # Model parameters: single-parameter components of the model file, param index 0.
    mp = by_pgn[PGN_MP]
    counters_ok("model parameters", mp, "MpCounter")
    comp_names = db.frame_by_pgn(PGN_MP).signal_by_name("MpComponent").values
    got = {}
    for _, s in mp:
        key = (int(s["MpAxis"]), comp_names.get(int(s["MpComponent"]), "?"), int(s["MpParamIndex"]))
        got[key] = (s["MpValue"], int(s["MpState"]))
    params_per_axis = 0
    for comp, params in model.items():
        vals = list(params.values())
        params_per_axis += len(vals)
        for ax in range(a.axes):
            for idx, v in enumerate(vals):
                g = got.get((ax, comp, idx))
                want_v = struct.unpack("<f", struct.pack("<f", v))[0]
                if g is None or abs(g[0] - want_v) > 1e-7 * abs(want_v) or g[1] != 0:
                    fail(f"model parameter axis {ax} {comp}[{idx}]: got {g}, want {want_v} fitted")
    print(f"  model parameters: {len(got)} distinct (axis, component, index), want {a.axes * params_per_axis}")
    if len(got) != a.axes * params_per_axis:
        fail("model parameters: unexpected set")

    # Pacing: the token bucket bound, and the report size.
    depth = max(1.0, a.cap * a.tick)
    tt = sorted([t for t, _ in sf] + [t for t, _ in mp])
    worst = -math.inf
    for i in range(len(tt)):
        for j in range(i, len(tt)):
            excess = (j - i + 1) - (depth + a.cap * (tt[j] - tt[i] + a.tick))
            worst = max(worst, excess)
    frames_per_report = a.axes * (params_per_axis + 2 * len(orders) * a.taus)
    in_1s = max((sum(1 for x in tt if t0 <= x < t0 + 1.0) for t0 in tt), default=0)
    print(f"  pacing: {frames_per_report} frames per report = {frames_per_report / a.period:.1f} frames/s; busiest 1 s "
          f"window {in_1s} frames; bound depth {depth:g} + cap {a.cap:g} x (L + {a.tick:g} s): {worst:+.2f} frames at worst (<= 0)")
    if worst > 1e-6:
        fail("pacing: more report frames than the token bucket allows")

    # Health frames keep their period while the reports go out (during the feed: modes monitoring..).
    hb_mon = [t for t, s in hb if MODES.get(int(s["Mode"])) != "starting"]
    if hb_mon:
        t_from, t_to = hb_mon[0], hb_mon[-1]
        for ax in range(a.axes):
            ts = [t for t, _ in by_pgn[PGN_HEALTH + ax] if t_from <= t <= t_to]
            gap = max((ts[i] - ts[i - 1] for i in range(1, len(ts))), default=99.0)
            print(f"  health axis {ax}: {len(ts)} frames while fed, largest gap {gap:.3f} s (<= 1.0)")
            if gap > 1.0:
                fail(f"health axis {ax}: gap of {gap:.3f} s")
    print(f"  {len(errors)} problem(s)")
    return 0 if not errors else 1


if __name__ == "__main__":
    sys.exit(main())
