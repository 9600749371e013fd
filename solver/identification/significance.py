"""Which fitted components are significant: the drop-and-refit loop and the band-edge rule."""
from __future__ import annotations


import numpy as np

from .constants import EDGE_FRACTION, EDGE_MAX_ZETA, MAX_ZETA, MIN_AMPLITUDE_SNR
from .model import _modes_from, _unpack
from .varpro import fit_damped_sinusoids


def _fit_with_drops(tt, y, poles, fmin, fmax, max_nfev=None):
    """Drop-and-refit (section 3): ``(modes, params, cov, rss, rejected)``, never empty when good components exist.

    Components below :data:`MIN_AMPLITUDE_SNR`, with ``zeta`` clearly negative
    or above :data:`MAX_ZETA`, or outside ``[fmin, fmax]`` are dropped: every
    one under an SNR of 1 at once, then the least significant, until none is
    bad (at most one refit per component). When the loop ends empty, the
    components that were good in the first fit are fitted alone.
    """
    rejected = []
    first_good = None
    last = None
    for _ in range(max(poles.size, 1) + 1):
        if poles.size == 0:
            break
        sig, om = -poles.real, poles.imag
        p, cov, rss = fit_damped_sinusoids(tt, y, sig, om, max_nfev=max_nfev)
        n = sig.size
        ms = _modes_from(p, cov, n)
        snr = np.array([m.amplitude / max(m.amplitude_se, 1e-300) for m in ms])
        zeta = np.array([m.damping_ratio for m in ms])
        zse = np.array([m.damping_se for m in ms])
        fr = np.array([m.frequency_hz for m in ms])
        # an undamped line (hum) may fit a hair below zero: flagged later as interference, not dropped
        negative = zeta < -np.maximum(3.0 * zse, 1e-4)
        bad = (snr < MIN_AMPLITUDE_SNR) | negative | (zeta > MAX_ZETA) | (fr > fmax) | (fr < fmin)
        if first_good is None:
            first_good = [k for k in range(n) if not bad[k]]
            first_poles = -p[1:1 + n] + 1j * p[1 + n:1 + 2 * n]
        _, s_, w_, _, _ = _unpack(p, n)
        new_poles = -s_ + 1j * w_
        last = (ms, p, cov, rss)
        if not bad.any():
            return ms, p, cov, rss, rejected
        drop = np.flatnonzero(bad & (snr < 1.0))
        if drop.size == 0:
            drop = np.array([np.flatnonzero(bad)[np.argmin(snr[bad])]])
        for k in drop:
            why = ("amplitude below the noise" if snr[k] < MIN_AMPLITUDE_SNR else
                   "negative damping" if negative[k] else
                   f"damping ratio {zeta[k]:.3g} above {MAX_ZETA}" if zeta[k] > MAX_ZETA else "outside the band")
            rejected.append({"frequency_hz": float(fr[k]), "damping_ratio": float(zeta[k]), "snr": float(snr[k]),
                             "reason": why})
        poles = np.delete(new_poles, drop)
    if first_good:
        sig, om = -first_poles.real[first_good], first_poles.imag[first_good]
        p, cov, rss = fit_damped_sinusoids(tt, y, sig, om, max_nfev=max_nfev)
        return _modes_from(p, cov, len(first_good)), p, cov, rss, rejected
    if last is not None:
        return [], None, None, last[3], rejected
    return [], None, None, float(np.sum((y - y.mean()) ** 2)), rejected


def _reject_band_edge(modes, fmin, fmax, rejected):
    """Components at the band's edges with implausible damping are the edge's leakage, not modes."""
    keep = []
    for m in modes:
        near = m.frequency_hz > (1.0 - EDGE_FRACTION) * fmax or (fmin > 0 and m.frequency_hz < (1 + EDGE_FRACTION) * fmin)
        if near and m.damping_ratio > EDGE_MAX_ZETA:
            rejected.append({"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                             "snr": m.amplitude / max(m.amplitude_se, 1e-300),
                             "reason": f"at the band edge with damping ratio {m.damping_ratio:.3g} "
                                       f"(above {EDGE_MAX_ZETA})"})
        else:
            keep.append(m)
    return keep
