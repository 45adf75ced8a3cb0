#!/usr/bin/env python3
"""driftlab explain's white rate on ADIS16405 axes beside the classic ARW = sigma(1 s) (scripts/classic-allan.py,
computed without driftwatch's code), for docs/characterise.md.

  scripts/explain-arw-table.py EXPLAIN.json...     (each from `driftlab explain ... --json`, deg/s input)

Per JSON: the record's file and column (baseline.record), the classic sigma(1 s) of that column, and from the
extended model: the white rate's N (filtered_arw, else arw) with its standard error, and what the review of the
baseline's gm_angle decided (gain.gm_angle_review: dropped or kept, the BIC its removal costs, its share
2 sigma^2 alpha / (N^2 + 2 sigma^2 alpha) of the white rate above alpha). When a gm_angle stays in the extended
model, its white part above alpha is shown too: N_w = sqrt(N^2 + 2 sigma^2 alpha) (gm_angle's rate PSD, Eq. 13
times omega^2, tends to 2 sigma^2 alpha for omega >> alpha). The columns of a record are read once.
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


def classic_arw(inputs):
    """{(file, column): sigma(1 s) * 60 [deg/sqrt(h)]}, each file read once for all its columns."""
    out = {}
    for path, (tau0, columns) in inputs.items():
        names, cols = classic.read_columns(path, sorted(columns))
        for name, col in zip(names, cols):
            x = classic.angle(col, tau0)
            out[(path, name)] = classic.adev(x, int(round(1.0 / tau0)), tau0) * 60.0  # input in deg/s
    return out


def review_text(j):
    rs = j["gain"].get("gm_angle_review", [])
    if not rs:
        return "not in the model"
    r = rs[-1]
    word = "dropped" if r["dropped"] else "kept"
    return (f"{word} after cause {r['after_cause']} (removal dBIC {r['delta_bic_removal']:.3g}; "
            f"1/α {1.0 / r['alpha']:.3g} s; {100.0 * r['white_share']:.0f} % of the white rate)")


def main():
    runs = []
    inputs = {}
    for path in sys.argv[1:]:
        with open(path) as f:
            j = json.load(f)
        rec = j["baseline"]["record"]
        inputs.setdefault(rec["input"], (rec["tau0_s"], set()))[1].add(rec["column"])
        runs.append(j)
    arw = classic_arw(inputs)
    print("| axis | classic ARW σ(1 s)·60 [°/√h] | baseline arw N (ratio) | extended: white rate N ± stderr [°/√h] (ratio) "
          "| baseline gm_angle in the extended model | filter T / τ0 | causes | status |")
    print("|---|---|---|---|---|---|---|---|")
    for j in runs:
        rec = j["baseline"]["record"]
        tau0 = rec["tau0_s"]
        arw_c = arw[(rec["input"], rec["column"])]
        base_n = j["baseline"]["params"]["arw"]["N"] * TO_DEG_SQRT_H
        p = j["extended"]["params"]
        se = j["extended"]["stderr"]
        white = "filtered_arw" if "filtered_arw" in p else "arw"
        n = p[white]["N"] * TO_DEG_SQRT_H
        n_se = se[white]["N"]
        n_se = f"{n_se * TO_DEG_SQRT_H:.2g}" if n_se is not None else "unresolved"
        nw = ""
        if "gm_angle" in p:
            nw2 = p[white]["N"] ** 2 + 2.0 * p["gm_angle"]["sigma"] ** 2 * p["gm_angle"]["alpha"]
            nw = f"; N_w {math.sqrt(nw2) * TO_DEG_SQRT_H:.3f} ({math.sqrt(nw2) * TO_DEG_SQRT_H / arw_c:.3f})"
        t = f"{1.0 / (p[white]['inv_T'] * tau0):.2f}" if white == "filtered_arw" else "-"
        causes = ", ".join(c["component"] for c in j["causes"])
        axis = os.path.basename(rec["input"]).split(".")[0].replace("adis16405_", "") + " " + rec["column"]
        print(f"| {axis} | {arw_c:.3f} | {base_n:.3f} ({base_n / arw_c:.3f}) | {white} {n:.3f} ± {n_se} "
              f"(**{n / arw_c:.3f}**){nw} | {review_text(j)} | {t} | {causes} | {j['extended']['status']} |")


if __name__ == "__main__":
    main()
