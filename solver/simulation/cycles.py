r"""A free decay's first mode cycle by cycle: its frequency against its amplitude (the backbone as it decays).

The explorer's tap view (issue 21 item 4) plots it live while the link rings. Unlike
:func:`.backbone.backbone` (a run per amplitude, at constant amplitude) and
:func:`solver.identification_backbone.mode_backbones` (least-squares segments of a measured record), this
reads one decaying record directly: the tip's signal low-passed (zero phase) below the second mode, then one
point per full cycle between successive upward zero crossings,

.. math::  f_c = 1/(t_{c+1} - t_c), \qquad A_c = \tfrac12 (\max - \min)_{[t_c, t_{c+1}]} y_f     \qquad (1)

(``t_c`` linearly interpolated between samples). A cycle of a decaying motion gives the frequency at its
mean amplitude to first order in the decay per cycle. The first and the last cycle are dropped: the
zero-phase filter's start and end transients are in them.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.signal import butter, sosfiltfilt

from ..parameters import ParameterError

__all__ = ["cycle_backbone", "first_mode_cutoff"]

#: the low-pass filter's order (Butterworth, run forward and back: twice this in the stop band's slope)
FILTER_ORDER = 4


def first_mode_cutoff(modal_frequencies_hz) -> float:
    """The low-pass edge [Hz] that keeps mode 1 and removes mode 2: their geometric mean."""
    f = np.asarray(modal_frequencies_hz, float)
    return float(math.sqrt(f[0] * f[1])) if f.size > 1 else float(2.0 * f[0])


def cycle_backbone(time_s, tip_m, cutoff_hz: float) -> dict:
    """Eq. 1 on a record ``tip_m`` [m] sampled uniformly at ``time_s`` [s], low-passed at ``cutoff_hz``.

    Returns ``t_s`` (each cycle's end [s]: when it has been seen), ``amplitude_m`` and ``frequency_hz``, in the
    record's order (lists, possibly empty).
    """
    t = np.asarray(time_s, float)
    y = np.asarray(tip_m, float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 16:
        raise ParameterError("tip_m", "must be a record of at least 16 samples, as long as its times")
    fs = (t.size - 1) / (t[-1] - t[0])
    if not (0.0 < cutoff_hz < 0.5 * fs):
        raise ParameterError("cutoff_hz", f"must be within (0, {0.5 * fs:g}) Hz, the record's Nyquist band")
    yf = sosfiltfilt(butter(FILTER_ORDER, cutoff_hz, fs=fs, output="sos"), y)
    up = np.flatnonzero((yf[:-1] < 0.0) & (yf[1:] >= 0.0))
    crossings = t[up] - yf[up] * (t[up + 1] - t[up]) / (yf[up + 1] - yf[up])
    out: dict = {"t_s": [], "amplitude_m": [], "frequency_hz": []}
    for a, b in zip(crossings[1:-2], crossings[2:-1]):      # the filter's edge cycles left out
        sel = (t >= a) & (t <= b)
        out["t_s"].append(float(b))
        out["amplitude_m"].append(0.5 * float(np.max(yf[sel]) - np.min(yf[sel])))
        out["frequency_hz"].append(1.0 / float(b - a))
    return out
