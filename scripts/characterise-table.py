#!/usr/bin/env python3
"""The comparison table of docs/characterise.md: driftlab characterise's ARW and bias instability on every gyro
axis of the ADIS16405 records beside the classic Allan read-offs of the same axis, computed without driftwatch's
code by scripts/classic-allan.py.

  scripts/characterise-table.py [--driftlab build/host/host-sim/driftlab] [--data $DRIFTWATCH_DATA] [--threads N]
Prints a Markdown table. One characterise run over the three records (9 fits of 10^6 samples) and the pure-Python
Allan deviations of 9 x 10^6 samples.
"""
import argparse
import importlib.util
import json
import math
import os
import subprocess

here = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("classic_allan", os.path.join(here, "classic-allan.py"))
classic = importlib.util.module_from_spec(spec)
spec.loader.exec_module(classic)


def classic_reading(y, tau0):
    """sigma(1 s) and sigma_min (from 1 s to T/9, 10 per decade), as scripts/classic-allan.py reads them."""
    x = classic.angle(y, tau0)
    s1 = classic.adev(x, int(round(1.0 / tau0)), tau0)
    best, tau_min = math.inf, 0.0
    j = 0
    while 10.0 ** (j / 10.0) <= len(y) * tau0 / 9.0:
        m = int(round(10.0 ** (j / 10.0) / tau0))
        s = classic.adev(x, m, tau0, max(1, m // 16))
        if s < best:
            best, tau_min = s, m * tau0
        j += 1
    return s1, best, tau_min


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--driftlab", default=os.path.join(here, "..", "build", "host", "host-sim", "driftlab"))
    ap.add_argument("--data", default=os.environ.get("DRIFTWATCH_DATA", os.path.join(here, "..", "..", "shared", "data")))
    ap.add_argument("--threads", default="2")
    ap.add_argument("--from-json", nargs="+", help="JSON outputs of earlier characterise runs instead of a new run")
    a = ap.parse_args()
    if a.from_json:
        axes = [ax for f in a.from_json for ax in json.load(open(f)) if ax["sensor"] == "gyro"]
        code = None
    else:
        files = [os.path.join(a.data, "imudata-adis16405", f"adis16405_imu{i}.csv.gz") for i in (1, 2, 3)]
        r = subprocess.run([a.driftlab, "characterise", *files, "--rate", "100", "--json", "-", "--threads", a.threads],
                           capture_output=True, text=True)
        axes = json.loads(r.stdout)
        code = r.returncode
    print("| axis | classic ARW σ(1 s)·60 [°/√h] | characterise ARW [°/√h] (ratio) | classic BI σ_min/0.664 [°/h] (τ_min) "
          "| characterise bias instability: fitted floor/0.664 [°/h] (ratio) (τ) | flicker B [°/h] (ratio) | RRW [°/h/√h] fit (classic +½ line) | filter T / τ0 | tone | resonance: σ [°/s] at f0 [Hz], Q | status, χ²/dof (limit) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    cache = {}
    for ax in axes:
        path, col = ax["input"], ax["column"]
        if path not in cache:
            names, cols = classic.read_columns(path, None)
            cache[path] = dict(zip(names, cols))
        s1, smin, tau_min = classic_reading(cache[path][col], 0.01)
        arw_c, bi_c = s1 * 60.0, smin * 3600.0 / 0.664
        p = ax["parameters"]
        arw, bi = p["arw"]["value"], p["flicker_b"]["value"]
        rrw, rrw_c = p["rrw"]["value"], p["rrw"].get("classic")
        rrw_c = "-" if rrw_c is None else f"{rrw_c:.1f}"
        t = ax["filter"].get("window_over_tau0")
        fl = p.get("bias_instability_floor")
        floor = "-" if fl is None else f"{fl['value']:.1f} ({fl['value'] / bi_c:.2f}) ({fl['tau_s']:.0f} s)"
        tn = p.get("tone", {})
        if tn.get("fitted"):
            tone = f"{tn['amplitude']:.3g} {tn['unit']} at {tn['f_hz']:.4g} Hz"
        elif tn.get("searched"):
            tone = f"none (peak {tn['periodogram']['peak_to_background']:.0f}x)"
        else:
            tone = "not searched"
        rs = p.get("resonance", {})
        if rs.get("fitted"):
            res = (f"{rs['sigma'] / 3600.0:.3f} at {rs['f0_hz']:.2f} ({'held' if rs['f0_held'] else 'fitted'}), "
                   f"Q {rs['q']:.0f}")
        elif rs.get("searched"):
            res = f"none (band {rs['welch_band']['peak_to_baseline']:.1f}x)"
        else:
            res = "not searched"
        f = ax["fit"]
        imu = os.path.basename(path).split("_")[1].split(".")[0]
        print(f"| {imu} {col} | {arw_c:.3f} | {arw:.3f} ({arw / arw_c:.3f}) | {bi_c:.1f} ({tau_min:.0f} s) | "
              f"{floor} | {bi:.1f} ({bi / bi_c:.2f}) | {rrw:.1f} ({rrw_c}) | {t:.2f} | {tone} | {res} | "
              f"{ax['status']}, {f['chi2_dof']:.3g} ({f['chi2_dof_limit']:.3g}) |", flush=True)
    if code is not None:
        print(f"\nexit status of driftlab characterise: {code}")


if __name__ == "__main__":
    main()
