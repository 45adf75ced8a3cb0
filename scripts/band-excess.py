#!/usr/bin/env python3
"""Narrow-band excesses of a rate record's spectrum, computed with numpy independently of driftwatch's code.

  scripts/band-excess.py FILE.csv[.gz] --rate HZ [--columns a,b,c] [--flatten LO,HI --out OUT.csv]

For each column (default: every column whose name starts with 'gyro'): the one-sided PSD by Welch's method
(Hann window, segments of 2^14 samples, half overlap; unit^2/Hz), its broad baseline (the running median over
+-5 Hz), and the band around the PSD's largest ratio
(above 0.1 Hz) to that baseline: centre f, half-power width (FWHM, where
the excess is above half its peak), the excess power integrated over the band where it is above a tenth of the
peak and its rms. A line (a tone) is as narrow as the Welch resolution (rate / 2^14); a resonance is wider.
Output: one tab-separated line per column: file, column, f_peak [Hz], peak/baseline, FWHM [Hz], excess rms
[unit], rms of the whole record [unit].

--flatten LO,HI --out OUT.csv: the columns written to OUT.csv with their whole-record FFT bins between LO and
HI Hz scaled down to the broad level (|X|^2 smoothed over 0.2 Hz against the mean level of the 6 Hz on either
side of the band), i.e. the band taken out and white noise of the neighbours' level left: a test of how much
of a fit's misfit the band is (docs/characterise.md).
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
    ap.add_argument("--flatten")
    ap.add_argument("--out")
    a = ap.parse_args()
    if (a.flatten is None) != (a.out is None):
        ap.error("--flatten and --out go together")
    opener = gzip.open if a.file.endswith(".gz") else open
    with opener(a.file, "rt") as f:
        header = f.readline().strip().split(",")
        data = np.loadtxt(f, delimiter=",")
    names = a.columns.split(",") if a.columns else [h for h in header if h.startswith("gyro")]
    flat = []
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
        if a.flatten:
            lo, hi = (float(v) for v in a.flatten.split(","))
            flat.append(flatten(y, a.rate, lo, hi))
    if a.flatten:
        np.savetxt(a.out, np.array(flat).T, delimiter=",", header=",".join(names), comments="", fmt="%.6f")


def flatten(y, rate, lo, hi):
    x = np.fft.rfft(y - y.mean())
    f = np.fft.rfftfreq(len(y), 1.0 / rate)
    p = np.abs(x) ** 2
    k = max(1, int(0.2 / (f[1] - f[0])))
    ps = np.convolve(p, np.ones(k) / k, mode="same")
    side = ((f > lo - 6.0) & (f < lo)) | ((f > hi) & (f < hi + 6.0))
    level = np.median(p[side]) / np.log(2.0)  # |X|^2 of noise is exponential: mean = median / ln 2
    band = (f > lo) & (f < hi)
    g = np.ones_like(f)
    g[band] = np.sqrt(np.minimum(1.0, level / ps[band]))
    return np.fft.irfft(x * g, len(y)) + y.mean()


if __name__ == "__main__":
    main()
