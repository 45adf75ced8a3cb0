#!/usr/bin/python3
"""Batch baseline for `driftlab sf`: the same structure functions with numpy, whole-array strided differences.

Usage: sf-numpy-baseline.py FILE.i32 RATE_HZ LSB [MAX_ORDER]
Reads raw little-endian int32 rate counts, integrates them to angle (x_0 = 0, x_k = tau0 * lsb * sum of the
first k rates), and for the octave m = 1, 2, 4, ... up to the largest m with one increment of MAX_ORDER
(default 3) prints D^N(m) = mean of the squared N-th overlapping increments (Eq. 3-4 of docs/paper.md) for
N = 1..MAX_ORDER, every increment (full overlap), in double precision. It is the whole-process reference
of docs/benchmarks.md, not a reference for the values (driftlab's integer sums are exact; these are not).
Needs numpy (Debian: python3-numpy, found by /usr/bin/python3).
"""
import sys

import numpy as np


def main():
    path, rate, lsb = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
    max_order = int(sys.argv[4]) if len(sys.argv) > 4 else 3
    counts = np.fromfile(path, dtype="<i4")
    tau0 = 1.0 / rate
    x = np.empty(counts.size + 1)
    x[0] = 0.0
    np.cumsum(counts * (lsb * tau0), out=x[1:])
    points = x.size
    m = 1
    while points - max_order * m >= 1:
        for n in range(1, max_order + 1):
            span = n * m
            d = x[span:].copy()
            if n == 1:
                d -= x[:-span]
            elif n == 2:
                d -= 2.0 * x[m:-m]
                d += x[:-span]
            elif n == 3:
                d -= 3.0 * x[2 * m:-m]
                d += 3.0 * x[m:-2 * m]
                d -= x[:-span]
            else:
                d -= 4.0 * x[3 * m:-m]
                d += 6.0 * x[2 * m:-2 * m]
                d -= 4.0 * x[m:-3 * m]
                d += x[:-span]
            print(f"{n} {m} {d.size} {np.mean(d * d):.10g} {np.mean(d):.10g}")
        m *= 2


if __name__ == "__main__":
    main()
