#!/usr/bin/env python3
"""Is there a slow disturbance common to the gyro and accelerometer channels of the ADIS16405 recordings?

The recordings have no temperature channel (PROVENANCE.md: gyro x/y/z, accel x/y/z only), so a temperature
regression cannot be fitted. What can be tested: whether the slow changes of the gyro rates move with those of
the accelerometers *of the same recording* (a shared driver: temperature, supply, ...) more than with those of
another recording (no physical link: the control).

  scripts/common-mode.py                      correlation table (stdout, Markdown)
  scripts/common-mode.py --write-corrected D  also write D/imuN_z.csv: gyro_z_dps minus its regression on the
                                              accelerometers' 100-s running means (for driftlab explain)
  ... --write-corrected D --control           the same with the accelerometers of ANOTHER recording (imuN+1):
                                              what the regression removes by fitting alone, with no shared cause

Method: 100 s window means (10 000 samples) of every column; their first differences (a random walk's
differences are independent, so two unrelated drifts do not correlate by accident as their levels do);
Pearson r of each gyro axis with each accel axis. The regression for --write-corrected: the gyro z window-mean
differences on the three accel ones by least squares (no intercept), applied to the accelerometers' centred
100-s running means sample by sample. Pure Python, ~10 s per recording.
"""
import gzip, math, os, sys
from array import array

# DRIFTWATCH_DATA, default ../shared/data next to the source tree (as CMakeLists.txt).
_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(os.environ.get("DRIFTWATCH_DATA", os.path.join(_ROOT, "..", "shared", "data")), "imudata-adis16405")
W = 10000


def read(path):
    """Columns as arrays of doubles (8 bytes per value)."""
    with gzip.open(path, "rt") as f:
        cols = f.readline().strip().split(",")
        data = [array("d") for _ in cols]
        for line in f:
            for j, x in enumerate(line.split(",")):
                data[j].append(float(x))
    return cols, data


def window_means(data):
    n = len(data[0]) // W
    return [[sum(data[j][k * W:(k + 1) * W]) / W for j in range(6)] for k in range(n)]


def corr(a, b):
    ma, mb = sum(a) / len(a), sum(b) / len(b)
    sab = sum((x - ma) * (y - mb) for x, y in zip(a, b))
    saa = sum((x - ma) ** 2 for x in a)
    sbb = sum((y - mb) ** 2 for y in b)
    return sab / math.sqrt(saa * sbb)


def solve3(m, v):
    # Gaussian elimination, 3x3.
    a = [row[:] + [v[i]] for i, row in enumerate(m)]
    for c in range(3):
        p = max(range(c, 3), key=lambda r: abs(a[r][c]))
        a[c], a[p] = a[p], a[c]
        for r in range(c + 1, 3):
            f = a[r][c] / a[c][c]
            for k in range(c, 4):
                a[r][k] -= f * a[c][k]
    x = [0.0] * 3
    for i in (2, 1, 0):
        x[i] = (a[i][3] - sum(a[i][k] * x[k] for k in range(i + 1, 3))) / a[i][i]
    return x


def main():
    out_dir = None
    control = "--control" in sys.argv[1:]
    args = [a for a in sys.argv[1:] if a != "--control"]
    if len(args) == 2 and args[0] == "--write-corrected":
        out_dir = args[1]
        os.makedirs(out_dir, exist_ok=True)
    recs = {}
    for i in (1, 2, 3):
        cols, rows = read(os.path.join(DATA, "adis16405_imu%d.csv.gz" % i))
        wm = window_means(rows)
        diffs = [[wm[k + 1][j] - wm[k][j] for j in range(6)] for k in range(len(wm) - 1)]
        recs[i] = (cols, rows, diffs)
    cols = recs[1][0]
    print("Pearson r of the first differences of 100 s window means (%d differences), gyro axis vs accel axis:\n"
          % len(recs[1][2]))
    print("| gyro of | accel of | r (9 axis pairs): min .. max | mean |")
    print("|---|---|---|---|")
    for gi in (1, 2, 3):
        for ai in (1, 2, 3):
            rs = [corr([d[g] for d in recs[gi][2]], [d[a] for d in recs[ai][2]]) for g in range(3) for a in range(3, 6)]
            print("| imu%d | imu%d%s | %+.2f .. %+.2f | %+.2f |" % (gi, ai, " (same record)" if gi == ai else "",
                                                                   min(rs), max(rs), sum(rs) / len(rs)))
    print("\nPer axis, same record (gyro vs acc_x, acc_y, acc_z):\n")
    print("| record | gyro x | gyro y | gyro z |")
    print("|---|---|---|---|")
    for i in (1, 2, 3):
        d = recs[i][2]
        cells = []
        for g in range(3):
            cells.append(" ".join("%+.2f" % corr([x[g] for x in d], [x[a] for x in d]) for a in range(3, 6)))
        print("| imu%d | %s |" % (i, " | ".join(cells)))
    if out_dir is None:
        return
    print("\nRegression of gyro z on the accelerometers%s (window-mean differences), deg/s per g:\n"
          % (" of the next recording (control)" if control else ""))
    for i in (1, 2, 3):
        _, data, d = recs[i]
        if control:
            # The accelerometer columns (and their window-mean differences) of another recording.
            other = i % 3 + 1
            data = data[:3] + recs[other][1][3:]
            d = [x[:3] + y[3:] for x, y in zip(d, recs[other][2])]
        m = [[sum(x[3 + a] * x[3 + b] for x in d) for b in range(3)] for a in range(3)]
        v = [sum(x[3 + a] * x[2] for x in d) for a in range(3)]
        beta = solve3(m, v)
        fitted = [sum(beta[a] * x[3 + a] for a in range(3)) for x in d]
        resid = [x[2] - f for x, f in zip(d, fitted)]
        mean_d = sum(x[2] for x in d) / len(d)
        r2 = 1.0 - sum(e * e for e in resid) / sum((x[2] - mean_d) ** 2 for x in d)
        print("imu%d: beta = %s, R^2 of the differences %.2f" % (i, ", ".join("%.3g" % b for b in beta), r2))
        n = len(data[2])
        means = [sum(data[3 + a]) / n for a in range(3)]
        # Centred running means over W samples (prefix sums).
        pre = []
        for a in range(3):
            p = array("d", [0.0]) * (n + 1)
            acc = 0.0
            col = data[3 + a]
            for k in range(n):
                acc += col[k]
                p[k + 1] = acc
            pre.append(p)
        with open(os.path.join(out_dir, "imu%d_z.csv" % i), "w") as f:
            f.write("gyro_z_dps,gyro_z_corr_dps\n")
            h = W // 2
            g = data[2]
            for k in range(n):
                lo, hi = max(0, k - h), min(n, k + h)
                corr_k = sum(beta[a] * ((pre[a][hi] - pre[a][lo]) / (hi - lo) - means[a]) for a in range(3))
                f.write("%.2f,%.6f\n" % (g[k], g[k] - corr_k))

if __name__ == "__main__":
    main()
