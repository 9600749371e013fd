"""Disjoint frequency bands fitted apart (``identify(..., bands_apart=True)``).

The whole-record least squares costs about ``N n^2`` per evaluation (``N`` samples, ``n`` components). When
the poles fall into two bands with a gap between them, the low band is fitted on the record decimated to its
own rate (:func:`._decimate`: the high band's components filtered out), and the high band at the full rate on
the record with the low band's components taken off (held at their fit): about ``N (n_low^2 / q + n_high^2)``.
The cross-band covariances are left out (the bands are disjoint: the columns of the two bands' exponentials
are nearly orthogonal over a record of many periods).
"""
from __future__ import annotations

import math

import numpy as np

from .constants import BAND_PASS_GAIN, BAND_STOP_GAIN, MAX_NFEV
from .model import _modes_from, _unpack, damped_sinusoids
from .significance import _fit_with_drops
from .spectrum import _decimate, _decimation_gain


def _band_split(poles, fs):
    """``(q, n_low)``: the cheapest split of the ascending ``poles`` into a low band decimated by ``q`` and a high
    band, or None when no split pays (the estimated cost not below half the joint fit's).

    A split is possible where every low pole keeps :data:`BAND_PASS_GAIN` through the decimation filter and
    every high pole is below :data:`BAND_STOP_GAIN`.
    """
    n = poles.size
    best = None
    f = np.abs(poles) / (2 * math.pi)
    for j in range(1, n):
        # the gain is 1/2 at the new Nyquist frequency fs / 2q: the largest q keeping pole j - 1, or one less
        top = int(fs // (2 * f[j - 1]))
        for q in (top, top - 1):
            if q < 2:
                continue
            gain = np.abs(_decimation_gain(poles, fs, q))
            if gain[:j].min() >= BAND_PASS_GAIN and gain[j:].max() <= BAND_STOP_GAIN:
                cost = j * j / q + (n - j) ** 2
                if cost < 0.5 * n * n and (best is None or cost < best[0]):
                    best = (cost, q, j)
                break
    return None if best is None else (best[1], best[2])


def _fit_bands(tf, yf, fs, fmin, fmax, poles, split):
    """``(modes, params, cov, rss, rejected)`` as :func:`_fit_with_drops`, the two bands of ``split`` fitted apart.

    The low band: the drop-and-refit on the record decimated by ``q`` (times those of the kept samples), its
    amplitudes divided by the filter's gain ``H(s)`` (:func:`_decimation_gain`); the high band: the
    drop-and-refit at the full rate on the record less the low band's model. None when either band is left
    without components (the joint fit is then the answer).
    """
    q, j = split
    y_low, _ = _decimate(yf, fs, None, q=q)
    t_low = tf[12 * q::q][:y_low.size]
    nyq = fs / (2 * q)
    ms_l, p_l, cov_l, _, rej = _fit_with_drops(t_low, y_low, poles[:j], fmin, min(fmax, nyq), max_nfev=MAX_NFEV)
    if p_l is None:
        return None
    n_l = len(ms_l)
    c_l, sig_l, om_l, a_l, b_l = _unpack(p_l, n_l)
    # (a - i b) H(s) is what the filtered record holds: back to the record's own amplitudes
    g = 1.0 / _decimation_gain(-sig_l + 1j * om_l, fs, q)
    a_r, b_r = g.real * a_l + g.imag * b_l, -g.imag * a_l + g.real * b_l
    rest = yf - damped_sinusoids(tf, c_l, sig_l, om_l, a_r, b_r)
    ms_h, p_h, cov_h, _, rej_h = _fit_with_drops(tf, rest, poles[j:], nyq, fmax, max_nfev=MAX_NFEV)
    if p_h is None:
        return None
    n_h = len(ms_h)
    c_h, sig_h, om_h, a_h, b_h = _unpack(p_h, n_h)
    n = n_l + n_h
    p = np.concatenate([[c_l + c_h], sig_l, sig_h, om_l, om_h, a_r, a_h, b_r, b_h])
    cov = np.zeros((1 + 4 * n, 1 + 4 * n))
    for cv, first, size, amp_map in ((cov_l, 0, n_l, g), (cov_h, n_l, n_h, None)):
        src = np.concatenate([[0], *[1 + blk * size + np.arange(size) for blk in range(4)]])
        dst = np.concatenate([[0], *[1 + blk * n + first + np.arange(size) for blk in range(4)]])
        T = np.eye(src.size)
        if amp_map is not None:     # the amplitudes' linear map, (a', b') -> (a, b), per component
            ia, ib = 1 + 2 * size + np.arange(size), 1 + 3 * size + np.arange(size)
            T[ia, ia], T[ia, ib], T[ib, ia], T[ib, ib] = amp_map.real, amp_map.imag, -amp_map.imag, amp_map.real
        cov[np.ix_(dst, dst)] += T @ cv[np.ix_(src, src)] @ T.T
    rss = float(np.sum((yf - damped_sinusoids(tf, p[0], p[1:1 + n], p[1 + n:1 + 2 * n], p[1 + 2 * n:1 + 3 * n],
                                              p[1 + 3 * n:])) ** 2))
    return _modes_from(p, cov, n), p, cov, rss, rej + rej_h
