#!/usr/bin/env python3
"""The step locator's statistic (host-sim/explain/step_locator.hpp) on untouched ADIS16405 records.

For every gyro axis of imu1-3: the whole record and each of its 30 stretches of 32768 samples. Prints the
largest local step z = max_L max_k |d_L(k)| / sigma_L (L = n/16 .. n/256, sigma_L the robust sd of d_L over
positions L/4 apart), the threshold's calibration in docs/validation-measured.md. An independent
implementation (Python standard library) of the same statistic.

  scripts/step-scan.py [--data DIR]
"""
import argparse
import gzip
import os

MAD_TO_SD = 1.0 / 0.6744897501960817
MIN_SCALE = 64


def largest_local_step(rate):
    n = len(rate)
    cum = [0.0]
    for v in rate:
        cum.append(cum[-1] + v)
    best = (0.0, 0, 0)
    for k in range(4, 9):
        L = n >> k
        if L < MIN_SCALE:
            continue
        stride = max(1, L // 4)
        grid = sorted(abs((cum[i + L] - cum[i]) - (cum[i] - cum[i - L])) / L for i in range(L, n - L + 1, stride))
        if len(grid) < 12:
            continue
        sigma = grid[len(grid) // 2] * MAD_TO_SD
        if sigma <= 0.0:
            continue
        dmax, at = 0.0, 0
        for i in range(L, n - L + 1):
            d = abs(2.0 * cum[i] - cum[i + L] - cum[i - L])
            if d > dmax:
                dmax, at = d, i
        z = dmax / L / sigma
        if z > best[0]:
            best = (z, at, L)
    return best


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", default=os.environ.get("DRIFTWATCH_DATA", ""))
    args = ap.parse_args()
    stretch = 32768
    worst = []
    for rec in ("imu1", "imu2", "imu3"):
        path = os.path.join(args.data, "imudata-adis16405", "adis16405_%s.csv.gz" % rec)
        cols = ([], [], [])
        with gzip.open(path, "rt") as f:
            header = f.readline().strip().split(",")
            idx = [header.index("gyro_%s_dps" % a) for a in "xyz"]
            last = [0.0, 0.0, 0.0]
            for line in f:
                p = line.split(",")
                for c in range(3):
                    cell = p[idx[c]].strip()
                    last[c] = float(cell) if cell else last[c]  # a missing sample holds the last rate
                    cols[c].append(last[c])
        for c, axis in enumerate("xyz"):
            z, at, L = largest_local_step(cols[c])
            print("%s %s whole: z %.2f at %.1f s (L %.3g s)" % (rec, axis, z, at / 100.0, L / 100.0))
            for s in range(len(cols[c]) // stretch):
                zs = largest_local_step(cols[c][s * stretch:(s + 1) * stretch])
                worst.append((zs[0], rec, axis, s))
    worst.sort(reverse=True)
    print("stretches: %d, largest z %.2f (%s %s stretch %d), median %.2f" % (
        len(worst), worst[0][0], worst[0][1], worst[0][2], worst[0][3], worst[len(worst) // 2][0]))


if __name__ == "__main__":
    main()
