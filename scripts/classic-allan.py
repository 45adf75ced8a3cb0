#!/usr/bin/env python3
"""The classic Allan-deviation read-offs of a gyro record, computed independently of driftwatch's code.

  scripts/classic-allan.py FILE.csv[.gz] --rate HZ [--columns a,b,c] [--unit deg/s]

For each column (default: every column whose name starts with 'gyro'): the overlapping Allan deviation
(IEEE Std 952 / NIST SP 1065 Eq. 14 on the angle x_k = tau0 sum y_i)
    sigma^2(tau) = sum_k (x_{k+2m} - 2 x_{k+m} + x_k)^2 / (2 tau^2 K),   tau = m tau0,
and the two classic read-offs:
    ARW = sigma(1 s) * 60         [deg/sqrt(h)]  (the -1/2 slope line read at tau = 1 s; sqrt(h) = 60 sqrt(s))
    BI  = sigma_min / 0.664 * 3600 [deg/h]       (the flicker floor: sigma = sqrt(2 ln 2 / pi) B = 0.664 B)
sigma(1 s) uses every overlapping term; sigma_min is the smallest sigma on a 10-per-decade grid of tau from 1 s to
T / 9 (T the record length), each with the terms at a stride of max(1, m / 16) samples (still nearly fully
overlapping, same expectation). Pure Python (no numpy needed); ~10 s per column of 10^6 samples.
Output: one line per column, tab-separated: file, column, sigma(1 s) [unit], ARW [deg/sqrt(h)], tau_min [s],
sigma_min [unit], BI [deg/h].
"""
import argparse
import csv
import gzip
import math
import sys


def read_columns(path, names):
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rt") as f:
        rows = csv.reader(f)
        header = [h.strip().strip('"') for h in next(rows)]
        if names is None:
            names = [h for h in header if h.startswith("gyro")]
        idx = [header.index(n) for n in names]
        cols = [[] for _ in idx]
        for r in rows:
            if not r:
                continue
            for c, i in zip(cols, idx):
                c.append(float(r[i]))
    return names, cols


def angle(y, tau0):
    x = [0.0] * (len(y) + 1)
    s = 0.0
    for k, v in enumerate(y):
        s += v * tau0
        x[k + 1] = s
    return x


def adev(x, m, tau0, stride=1):
    tau = m * tau0
    n = len(x)
    acc = 0.0
    count = 0
    for k in range(0, n - 2 * m, stride):
        d = x[k + 2 * m] - 2.0 * x[k + m] + x[k]
        acc += d * d
        count += 1
    return math.sqrt(acc / (2.0 * tau * tau * count))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("files", nargs="+")
    ap.add_argument("--rate", type=float, required=True)
    ap.add_argument("--columns")
    ap.add_argument("--unit", default="deg/s", choices=["deg/s", "rad/s"])
    a = ap.parse_args()
    tau0 = 1.0 / a.rate
    to_deg = 1.0 if a.unit == "deg/s" else 180.0 / math.pi
    print("file\tcolumn\tsigma_1s\tARW_deg_sqrth\ttau_min_s\tsigma_min\tBI_deg_h")
    for path in a.files:
        names, cols = read_columns(path, a.columns.split(",") if a.columns else None)
        for name, y in zip(names, cols):
            x = angle(y, tau0)
            m1 = int(round(1.0 / tau0))
            s1 = adev(x, m1, tau0)
            t_max = len(y) * tau0 / 9.0
            best = (math.inf, 0.0)
            j = 0
            while True:
                tau = 10.0 ** (j / 10.0)
                if tau > t_max:
                    break
                m = int(round(tau / tau0))
                s = adev(x, m, tau0, max(1, m // 16))
                if s < best[0]:
                    best = (s, m * tau0)
                j += 1
            arw = s1 * to_deg * 60.0
            bi = best[0] * to_deg * 3600.0 / 0.664
            print(f"{path.split('/')[-1]}\t{name}\t{s1:.6g}\t{arw:.4g}\t{best[1]:.4g}\t{best[0]:.6g}\t{bi:.4g}")
            sys.stdout.flush()


if __name__ == "__main__":
    main()
