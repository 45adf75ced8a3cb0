#!/usr/bin/env python3
"""Summary of docs/results/imu*_*/result.json (driftlab explain --json) as Markdown on stdout:
one table over all recordings and axes, then a section per recording and axis with its plots."""
import glob, json, math, os, sys

out = sys.argv[1] if len(sys.argv) > 1 else "docs/results"
DEG = 180.0 / math.pi


def fmt(v):
    return "%.3g" % v if isinstance(v, (int, float)) else str(v)


def params(p, se=None):
    # A parameter without a standard error is core/fit's "unresolved": the data cannot tell it from zero.
    def one(k, v):
        tag = " (unresolved)" if se is not None and se.get(k) is None else ""
        return "%s = %s%s" % (k, fmt(v), tag)
    return ", ".join(one(k, v) for k, v in p.items())


rows = []
for path in sorted(glob.glob(os.path.join(out, "imu*_*", "result.json"))):
    name = os.path.basename(os.path.dirname(path))
    try:
        with open(path) as f:
            j = json.load(f)
    except (OSError, ValueError):
        continue
    rows.append((name, j))

print("| record | axis | baseline chi2/dof | misfit runs (orders above / below) | causes | extended chi2/dof (limit) | status | hold-out error base -> ext | AIC delta | loop rms meas / base / ext (mrad) |")
print("|---|---|---|---|---|---|---|---|---|---|")
for name, j in rows:
    imu, axis = name.split("_")
    mf = j["misfit"]
    above = sorted({m["order"] for m in mf if m["direction"] == "above"})
    below = sorted({m["order"] for m in mf if m["direction"] == "below"})
    causes = ", ".join(c["component"] for c in j["causes"]) or "none"
    g = j["gain"]
    lp = g["loop"]
    e = j["extended"]
    print("| %s | %s | %.3g | %d (%s / %s) | %s | %.3g (%.3g) | %s | %.3g -> %.3g | %.4g | %.3g / %.3g / %.3g |" % (
        imu, axis, j["baseline"]["chi2_dof"], len(mf), ",".join(map(str, above)) or "-", ",".join(map(str, below)) or "-",
        causes, e["chi2_dof"], e["chi2_dof_limit"], e["status"], g["holdout_error_baseline"], g["holdout_error_extended"], g["aic_delta"],
        1e3 * lp["measured_rms_rad"], 1e3 * lp["baseline_rms_rad"], 1e3 * lp["extended_rms_rad"]))

for name, j in rows:
    imu, axis = name.split("_")
    print("\n## %s, gyro %s\n" % (imu.replace("imu", "adis16405_imu") + ".csv.gz", axis))
    print("Command: `driftlab explain $DRIFTWATCH_DATA/imudata-adis16405/adis16405_%s.csv.gz --column gyro_%s_dps "
          "--rate 100 --unit deg/s --runs 50 --seed 1 --report docs/results/%s --json` (full report: [%s/README.md](%s/README.md))\n"
          % (imu, axis, name, name, name))
    b = j["baseline"]
    print("Baseline (%s): %s; chi2/dof %.3g.\n" % (" + ".join(b["components"]),
          "; ".join("%s: %s" % (k, params(v, b["stderr"].get(k, {}))) for k, v in b["params"].items()), b["chi2_dof"]))
    if j["misfit"]:
        print("Misfit (factor = measured / band center at the most extreme point):\n")
        print("| order | tau (s) | direction | factor | points | max abs z |\n|---|---|---|---|---|---|")
        for m in j["misfit"]:
            print("| %d | %.3g – %.3g | %s | %.3g | %d | %.3g |" % (m["order"], m["tau_s"][0], m["tau_s"][1], m["direction"],
                                                             m["factor"], m["points"], m["max_abs_z"]))
    else:
        print("No misfit: the baseline suffices.")
    print()
    for c in j["causes"]:
        print("- cause **%s** (%s; dBIC %.4g): %s." % (c["component"], params(c["params"]), c["delta_bic"], c["evidence"]))
    e = j["extended"]
    g = j["gain"]
    print("\nExtended (%s): chi2/dof %.3g (limit %.3g), status %s, %d remaining misfit run(s). Gain: hold-out error %.3g -> %.3g "
          "(first half -> second half %.3g -> %.3g); AIC %+.4g, BIC %+.4g; loop (%s) rms measured %.3g mrad, "
          "baseline predicts %.3g, extended %.3g.\n" % (
              " + ".join(e["components"]), e["chi2_dof"], e["chi2_dof_limit"], e["status"], len(e.get("misfit", [])), g["holdout_error_baseline"],
              g["holdout_error_extended"], g["holdout_first_to_second"]["baseline"], g["holdout_first_to_second"]["extended"],
              g["aic_delta"], g["bic_delta"], g["loop"]["h"], 1e3 * g["loop"]["measured_rms_rad"],
              1e3 * g["loop"]["baseline_rms_rad"], 1e3 * g["loop"]["extended_rms_rad"]))
    print("| D^1 | D^2 | D^3 | loop |\n|---|---|---|---|")
    print("| ![](%s/sf_order1.png) | ![](%s/sf_order2.png) | ![](%s/sf_order3.png) | ![](%s/loop.png) |" % ((name,) * 4))
