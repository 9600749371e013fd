"""Short-lived components: a damped mode, or the hit's transient fitted as a broad damped sinusoid?

A free decay's mode is ``A e^{-sigma t} cos(omega t + phi)`` from the window's start on: started one decay
time ``1/sigma`` later, the same component is there with the same frequency and damping and ``1/e`` of the
amplitude. A hit's contact, the sensor's or the filter's transient, or the leakage of the window's start are
not exponentials: fitted, they make broad components (zeta 5-15 %) whose frequency, damping and amplitude
depend on where the window starts. The segments (:mod:`.segments`) cannot tell them apart: such a component
has decayed before the second segment begins.
"""
from __future__ import annotations

import math

import numpy as np

from .constants import MIN_AMPLITUDE_SNR, SHORT_LIVED_FRACTION, SHORT_LIVED_PERIODS, TRANSIENT_T
from .model import _modes_from, _unpack, damped_sinusoids
from .varpro import fit_damped_sinusoids


def _later_fit(tf, yf, p, n, k):
    """``(mode, shift_s)``: component ``k`` refitted alone on the window started one decay time later.

    The other components (and the constant) of the whole-record fit ``p`` are held at their values and taken
    off the record; the rest is fitted with one damped sinusoid from component ``k``'s pole over at least
    ten of its decay times or 20 periods. ``(None, shift)`` when too few samples are left.
    """
    c, sig, om, a, b = _unpack(p, n)
    others = np.array([j for j in range(n) if j != k], dtype=int)
    tau = 1.0 / sig[k]
    f = math.hypot(sig[k], om[k]) / (2 * math.pi)
    lo = int(np.searchsorted(tf, tf[0] + tau))
    hi = int(np.searchsorted(tf, tf[lo] + max(10.0 * tau, 20.0 / f) if lo < tf.size else tf[-1], side="right"))
    if hi - lo < 16:
        return None, float(tf[min(lo, tf.size - 1)] - tf[0])
    t = tf[lo:hi]
    rest = yf[lo:hi] - damped_sinusoids(t, c, sig[others], om[others], a[others], b[others])
    p1, cov1, _ = fit_damped_sinusoids(t - t[0], rest, sig[k:k + 1], om[k:k + 1], max_nfev=60)
    return _modes_from(p1, cov1, 1)[0], float(t[0] - tf[0])


def _reject_transients(tf, yf, p, modes, rejected):
    """The components of the whole-record fit (``modes``, parameters ``p``) that behave as modes.

    A component whose decay time is below :data:`SHORT_LIVED_FRACTION` of the window and that rings fewer than
    :data:`SHORT_LIVED_PERIODS` periods in it (a broad one) is refitted one decay time later (:func:`_later_fit`); it is a mode when it is found again there (amplitude at least
    :data:`MIN_AMPLITUDE_SNR` standard errors) with its frequency, damping ratio and amplitude ``A e^{-sigma
    shift}`` within :data:`TRANSIENT_T` combined standard errors. Otherwise it is appended to ``rejected``
    with what moved (the fit is not redone: the transient is part of the record, and the other components
    were fitted with it modelled). Returns the components kept, in their order.
    """
    n = len(modes)
    if p is None or n == 0:
        return list(modes)
    window = float(tf[-1] - tf[0])
    keep = []
    for k, m in enumerate(modes):
        sigma = m.damping_ratio * 2 * math.pi * m.frequency_hz
        if not sigma > 0 or 1.0 / sigma >= SHORT_LIVED_FRACTION * window \
                or m.frequency_hz / sigma >= SHORT_LIVED_PERIODS:
            keep.append(m)
            continue
        later, shift = _later_fit(tf, yf, p, n, k)
        why = _disagreement(m, later, math.exp(-sigma * shift))
        if why is None:
            keep.append(m)
            continue
        rejected.append({"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                         "snr": m.amplitude / max(m.amplitude_se, 1e-300),
                         "reason": f"short-lived (decay time {1e3 / sigma:.3g} ms), not a free decay: refitted "
                                   f"{1e3 * shift:.3g} ms later {why} (the hit's or the window start's transient)"})
    return keep


def _disagreement(m, later, fall):
    """What of mode ``m`` the later fit ``later`` contradicts (its amplitude expected ``fall`` times lower), or None."""
    if later is None:
        return "too few samples were left"
    snr = later.amplitude / max(later.amplitude_se, 1e-300)
    if snr < MIN_AMPLITUDE_SNR:
        return f"it is below the noise (amplitude {snr:.2g} standard errors)"
    checks = (("frequency", m.frequency_hz, later.frequency_hz, m.frequency_se_hz, later.frequency_se_hz, "Hz"),
              ("damping ratio", m.damping_ratio, later.damping_ratio, m.damping_se, later.damping_se, ""),
              ("amplitude", fall * m.amplitude, later.amplitude, fall * m.amplitude_se, later.amplitude_se, ""))
    for name, before, after, se0, se1, unit in checks:
        se = math.hypot(se0, se1)
        if abs(after - before) > TRANSIENT_T * se:
            return (f"its {name} moved from {before:.4g} to {after:.4g}{' ' + unit if unit else ''} "
                    f"({abs(after - before) / max(se, 1e-300):.3g} standard errors)")
    return None
