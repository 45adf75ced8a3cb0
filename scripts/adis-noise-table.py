#!/usr/bin/env python3
"""The ADIS16405 noise table of docs/model.md: driftlab fit's ARW and bias instability per gyro axis beside the
classic Allan read-offs of the same axis (scripts/classic-allan.py, computed without driftwatch's code).

  scripts/adis-noise-table.py [--driftlab build/host/host-sim/driftlab] [--data $DRIFTWATCH_DATA]
                              [--models sensor,all]
Prints a Markdown table. ~1 min (pure-Python Allan deviations of 9 x 10^6 samples, 2 fits per axis).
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

DEG = 180.0 / math.pi


def fit(driftlab, path, column, model):
    r = subprocess.run([driftlab, "fit", path, "--column", column, "--rate", "100", "--model", model, "--json"],
                       capture_output=True, text=True)
    j = json.loads(r.stdout)
    p = j["params"]
    n = p["filtered_arw" if "filtered_arw" in p else "arw"]["N"]["value"]
    b = p["bias_instability"]["B"]["value"]
    return n * DEG * 60.0, b * DEG * 3600.0, j["fit"]["status"], j["chi2_dof"], r.returncode


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--driftlab", default=os.path.join(here, "..", "build", "host", "host-sim", "driftlab"))
    ap.add_argument("--data", default=os.environ.get("DRIFTWATCH_DATA", os.path.join(here, "..", "..", "shared", "data")))
    ap.add_argument("--models", default="sensor,all")
    a = ap.parse_args()
    models = a.models.split(",")
    head = "| axis | classic ARW σ(1 s)·60 [°/√h] | classic BI σ_min/0.664 [°/h] (τ_min) |"
    for m in models:
        head += f" `{m}` ARW (ratio) | `{m}` BI (ratio) | `{m}` status, χ²/dof |"
    print(head)
    print("|" + "---|" * (3 + 3 * len(models)))
    for imu in (1, 2, 3):
        path = os.path.join(a.data, "imudata-adis16405", f"adis16405_imu{imu}.csv.gz")
        names, cols = classic.read_columns(path, None)
        for name, y in zip(names, cols):
            x = classic.angle(y, 0.01)
            s1 = classic.adev(x, 100, 0.01)
            best, tau_min = math.inf, 0.0
            j = 0
            while 10.0 ** (j / 10.0) <= len(y) * 0.01 / 9.0:
                m = int(round(10.0 ** (j / 10.0) / 0.01))
                s = classic.adev(x, m, 0.01, max(1, m // 16))
                if s < best:
                    best, tau_min = s, m * 0.01
                j += 1
            arw_c, bi_c = s1 * 60.0, best * 3600.0 / 0.664
            row = f"| imu{imu} {name} | {arw_c:.3f} | {bi_c:.1f} ({tau_min:.0f} s) |"
            for model in models:
                arw, bi, st, c2, _ = fit(a.driftlab, path, name, model)
                row += f" {arw:.3f} ({arw / arw_c:.3f}) | {bi:.1f} ({bi / bi_c:.2f}) | {st}, {c2:.3g} |"
            print(row, flush=True)


if __name__ == "__main__":
    main()
