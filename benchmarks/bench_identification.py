"""Identification benchmark: plain FFT peak (the paper's method) vs ours vs the Cramer-Rao bound.

The case of /work/shared/notes/reference-figures.md: three modes (2.724,
6.935, 14.38 Hz; damping 0.02, 0.01, 0.005; amplitudes 1, 0.2, 0.05 mm),
200 Hz, white noise at 40 and 20 dB, 50 noise seeds, 10 s and 2 s records, a
laser offset of 50 mm. Relative errors, median / 95th percentile pooled over
the modes; the bound's row is the CRB standard deviation's median / 95th
percentile of |N(0, crb)|. Run: ``python benchmarks/bench_identification.py [--seeds N]``.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from solver.identification import crb_damped_sinusoids, damped_sinusoids, fft_peak, identify  # noqa: E402

FS = 200.0
F = np.array([2.724, 6.935, 14.38])
Z = np.array([0.02, 0.01, 0.005])
A = np.array([1e-3, 2e-4, 5e-5])


def make(t, ph, snr_db, rng):
    wn = 2 * np.pi * F
    clean = damped_sinusoids(t, 0.05, Z * wn, wn * np.sqrt(1 - Z**2), A * np.cos(ph), -A * np.sin(ph))
    sigma = math.sqrt(np.mean((clean - clean.mean()) ** 2) / 10 ** (snr_db / 10))
    return clean + rng.normal(0, sigma, t.size), sigma


def pct(x):
    x = np.abs(np.asarray(x)).ravel() * 100
    return f"{np.median(x):.4g} / {np.percentile(x, 95):.4g} %"


def run(seeds: int):
    rows = []
    for duration in (10.0, 2.0):
        t = np.arange(int(duration * FS)) / FS
        for snr in (40.0, 20.0):
            rng = np.random.default_rng(int(snr + duration))
            ef, ez, of, oz, cf, cz = [], [], [], [], [], []
            t_fft = t_ours = 0.0
            missed = 0
            for _ in range(seeds):
                ph = rng.uniform(0, 2 * np.pi, 3)
                y, sigma = make(t, ph, snr, rng)
                t0 = time.perf_counter()
                f, z = fft_peak(t, y, 3, near=F)
                t_fft += time.perf_counter() - t0
                if f.size == 3:
                    ef.append(f / F - 1)
                    ez.append(z / Z - 1)
                t0 = time.perf_counter()
                ident = identify(t, y)
                t_ours += time.perf_counter() - t0
                m = ident.structural
                if len(m) == 3:
                    of.append(np.array([x.frequency_hz for x in m]) / F - 1)
                    oz.append(np.array([x.damping_ratio for x in m]) / Z - 1)
                else:
                    missed += 1
                sf, sz = crb_damped_sinusoids(t, 0.05, F, Z, A, ph, sigma)
                cf.append(rng.normal(0, sf) / F)
                cz.append(rng.normal(0, sz) / Z)
            rows.append((f"{duration:g} s, {snr:g} dB", "FFT peak, half-power", pct(ef), pct(ez), f"{1e3 * t_fft / seeds:.2f}", ""))
            rows.append(("", "matrix pencil + NLS (ours)", pct(of), pct(oz), f"{1e3 * t_ours / seeds:.1f}",
                         f"{missed} missed" if missed else ""))
            rows.append(("", "Cramer-Rao bound", pct(cf), pct(cz), "", ""))
            # ratio of RMS errors to the bound (frequency, per mode)
            rms_ours = np.sqrt(np.mean(np.square(of), axis=0))
            rms_crb = np.sqrt(np.mean(np.square(cf), axis=0))
            rows.append(("", "ours / bound (rms f, per mode)", " ".join(f"{r:.2f}" for r in rms_ours / rms_crb), "", "", ""))
    head = ("case", "method", "f: median / 95th", "zeta: median / 95th", "ms", "")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths))
    print(line(head))
    print("  ".join("-" * w for w in widths))
    for r in rows:
        print(line(r))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=50)
    run(ap.parse_args().seeds)
