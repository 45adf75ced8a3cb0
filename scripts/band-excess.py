#!/usr/bin/env python3
"""Narrow-band excesses of a rate record's spectrum, computed with numpy independently of driftwatch's code.

  scripts/band-excess.py FILE.csv[.gz] --rate HZ [--columns a,b,c]

For each column (default: every column whose name starts with 'gyro'): the one-sided PSD by Welch's method
(Hann window, segments of 2^14 samples, half overlap; unit^2/Hz), its broad baseline (the running median over
+-5 Hz), and the band around the PSD's largest ratio
(above 0.1 Hz) to that baseline: centre f, half-power width (FWHM, where
the excess is above half its peak), the excess power integrated over the band where it is above a tenth of the
peak and its rms. A line (a tone) is as narrow as the Welch resolution (rate / 2^14); a resonance is wider.
Output: one tab-separated line per column: file, column, f_peak [Hz], peak/baseline, FWHM [Hz], excess rms
[unit], rms of the whole record [unit].
"""
import argparse
import gzip

import numpy as np


def welch(y, rate, nseg=1 << 14):
    w = np.hanning(nseg)
    step = nseg // 2
    segs = [y[i:i + nseg] for i in range(0, len(y) - nseg + 1, step)]
    p = np.mean([np.abs(np.fft.rfft(w * (s - s.mean()))) ** 2 for s in segs], axis=0)
    return np.fft.rfftfreq(nseg, 1.0 / rate), 2.0 * p / (rate * np.sum(w * w))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--rate", type=float, required=True)
    ap.add_argument("--columns")
    a = ap.parse_args()
    opener = gzip.open if a.file.endswith(".gz") else open
    with opener(a.file, "rt") as f:
        header = f.readline().strip().split(",")
        data = np.loadtxt(f, delimiter=",")
    names = a.columns.split(",") if a.columns else [h for h in header if h.startswith("gyro")]
    for name in names:
        y = data[:, header.index(name)]
        f, p = welch(y, a.rate)
        df = f[1] - f[0]
        half = int(round(5.0 / df))
        base = np.array([np.median(p[max(1, i - half):i + half + 1]) for i in range(len(p))])
        ratio = p / base
        ratio[f < 0.1] = 0.0  # the flicker and random-walk rise below 0.1 Hz is not a band
        j = int(np.argmax(ratio))
        excess = np.clip(p - base, 0.0, None)
        lo = hi = j
        while lo > 1 and excess[lo - 1] > excess[j] / 2:
            lo -= 1
        while hi < len(p) - 1 and excess[hi + 1] > excess[j] / 2:
            hi += 1
        fwhm = (hi - lo + 1) * df
        lo10 = hi10 = j
        while lo10 > 1 and excess[lo10 - 1] > excess[j] / 10:
            lo10 -= 1
        while hi10 < len(p) - 1 and excess[hi10 + 1] > excess[j] / 10:
            hi10 += 1
        power = excess[lo10:hi10 + 1].sum() * df
        print(f"{a.file}\t{name}\t{f[j]:.3f}\t{ratio[j]:.1f}\t{fwhm:.3f}\t{np.sqrt(power):.4g}\t{y.std():.4g}", flush=True)


if __name__ == "__main__":
    main()
