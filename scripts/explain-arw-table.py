#!/usr/bin/env python3
"""driftlab explain's white rate on ADIS16405 axes beside the classic ARW = sigma(1 s) (scripts/classic-allan.py,
computed without driftwatch's code), for docs/characterise.md.

  scripts/explain-arw-table.py EXPLAIN.json...     (each from `driftlab explain ... --json`, deg/s input)

Per JSON: the record's file and column (baseline.record), the classic sigma(1 s) of that column, and from the
extended model: the white rate's N (filtered_arw, else arw), and the model's white-rate density between its
correlation rates and the filter, N_w = sqrt(N^2 + 2 sigma^2 alpha): gm_angle's rate PSD (Eq. 13 times
omega^2) tends to 2 sigma^2 alpha for omega >> alpha, so for 1/alpha above tau it reads as white rate too.
Prints a Markdown table. ~10 s per axis (pure-Python Allan deviation of 10^6 samples).
"""
import importlib.util
import json
import math
import os
import sys

here = os.path.dirname(os.path.abspath(__file__))
spec = importlib.util.spec_from_file_location("classic_allan", os.path.join(here, "classic-allan.py"))
classic = importlib.util.module_from_spec(spec)
spec.loader.exec_module(classic)

DEG = 180.0 / math.pi
TO_DEG_SQRT_H = DEG * 60.0  # rad/s^0.5 -> deg/sqrt(h)


def main():
    print("| axis | classic ARW σ(1 s)·60 [°/√h] | baseline arw N (ratio) | extended: white component, N [°/√h] (ratio) "
          "| extended N_w incl. gm_angle [°/√h] (ratio) | filter T / τ0 | causes | first octaves χ²: filtered_arw vs gm_rate |")
    print("|---|---|---|---|---|---|---|---|")
    for path in sys.argv[1:]:
        with open(path) as f:
            j = json.load(f)
        rec = j["baseline"]["record"]
        tau0 = rec["tau0_s"]
        names, cols = classic.read_columns(rec["input"], [rec["column"]])
        x = classic.angle(cols[0], tau0)
        arw_c = classic.adev(x, int(round(1.0 / tau0)), tau0) * 60.0  # input in deg/s
        base_n = j["baseline"]["params"]["arw"]["N"] * TO_DEG_SQRT_H
        p = j["extended"]["params"]
        white = "filtered_arw" if "filtered_arw" in p else "arw"
        n = p[white]["N"] * TO_DEG_SQRT_H
        nw2 = p[white]["N"] ** 2
        if "gm_angle" in p:
            nw2 += 2.0 * p["gm_angle"]["sigma"] ** 2 * p["gm_angle"]["alpha"]
        nw = math.sqrt(nw2) * TO_DEG_SQRT_H
        t = f"{1.0 / (p[white]['inv_T'] * tau0):.2f}" if white == "filtered_arw" else "-"
        fg = j["gain"].get("filter_vs_gm_rate", {"tested": False})
        dec = (f"{fg['chi2_first_octaves_filtered_arw']:.3g} vs {fg['chi2_first_octaves_gm_rate']:.3g} -> {fg['winner']}"
               if fg["tested"] else "not tested")
        causes = ", ".join(c["component"] for c in j["causes"])
        axis = os.path.basename(rec["input"]).split(".")[0].replace("adis16405_", "") + " " + rec["column"]
        print(f"| {axis} | {arw_c:.3f} | {base_n:.3f} ({base_n / arw_c:.3f}) | {white} {n:.3f} ({n / arw_c:.3f}) "
              f"| {nw:.3f} ({nw / arw_c:.3f}) | {t} | {causes} | {dec} |")


if __name__ == "__main__":
    main()
