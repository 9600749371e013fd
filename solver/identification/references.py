"""References to compare with: the plain FFT peak (the paper's method) and the Cramer-Rao bound."""
from __future__ import annotations

import math

import numpy as np

from .model import _jacobian, _modes_from


def fft_peak(t, y, n_peaks: int, *, near=None, min_separation_hz: float = 0.3, window: float = 0.15):
    """The paper's method: peaks of the plain FFT magnitude, half-power damping.

    With ``near`` (approximate frequencies, as an operator reading the plot
    knows them) the highest bin within ``+-window`` of each is taken;
    otherwise the ``n_peaks`` largest local maxima. Returns ``(freqs, zetas)``.
    """
    y = np.asarray(y, float) - np.mean(y)
    fs = 1.0 / float(np.median(np.diff(t)))
    Y = np.abs(np.fft.rfft(y))
    f = np.fft.rfftfreq(y.size, 1.0 / fs)
    if near is not None:
        chosen = []
        for f0 in near:
            idx = np.flatnonzero((f > f0 * (1 - window)) & (f < f0 * (1 + window)))
            chosen.append(int(idx[np.argmax(Y[idx])]) if idx.size else int(np.argmin(np.abs(f - f0))))
    else:
        loc = np.flatnonzero((Y[1:-1] > Y[:-2]) & (Y[1:-1] >= Y[2:])) + 1
        loc = loc[np.argsort(-Y[loc])]
        chosen = []
        for i in loc:
            if all(abs(f[i] - f[j]) > min_separation_hz for j in chosen):
                chosen.append(i)
            if len(chosen) == n_peaks:
                break
        chosen = sorted(chosen)
    freqs, zetas = [], []
    for i in chosen:
        half = Y[i] / math.sqrt(2)
        lo = i
        while lo > 0 and Y[lo] > half:
            lo -= 1
        hi = i
        while hi < Y.size - 1 and Y[hi] > half:
            hi += 1

        def cross(a, b):
            if Y[a] == Y[b]:
                return f[a]
            return f[a] + (half - Y[a]) * (f[b] - f[a]) / (Y[b] - Y[a])
        f_lo, f_hi = cross(lo, lo + 1), cross(hi - 1, hi)
        freqs.append(f[i])
        zetas.append((f_hi - f_lo) / (2 * f[i]))
    return np.array(freqs), np.array(zetas)


def crb_damped_sinusoids(t, c, freqs_hz, zetas, amps, phases, noise_sigma):
    """Cramer-Rao bound (one standard deviation) of each natural frequency and damping ratio.

    For white Gaussian noise of standard deviation ``noise_sigma`` on the model
    of :func:`damped_sinusoids` (offset included as a nuisance parameter).
    """
    t = np.asarray(t, float) - float(np.asarray(t)[0])
    fr, z = np.asarray(freqs_hz, float), np.asarray(zetas, float)
    wn = 2 * math.pi * fr
    sig = z * wn
    om = wn * np.sqrt(1 - z**2)
    A, ph = np.asarray(amps, float), np.asarray(phases, float)
    a, b = A * np.cos(ph), -A * np.sin(ph)
    n = fr.size
    p = np.concatenate([[c], sig, om, a, b])
    J = _jacobian(t, p, n)
    cov = noise_sigma**2 * np.linalg.inv(J.T @ J)
    ms = _modes_from(p, cov, n)
    return np.array([m.frequency_se_hz for m in ms]), np.array([m.damping_se for m in ms])
