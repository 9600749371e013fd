r"""Each mode's frequency and damping against its amplitude along a free decay: the backbone as a result (issue 21).

The identification's segments (:func:`solver.identification.identify`, ``backbone``) are long: at least
:data:`~solver.identification.SEGMENT_CYCLES` periods of the *lowest* component, so a faster mode that
decays within the first of them has no backbone. Here every mode gets its own: contiguous segments of
:data:`BACKBONE_CYCLES` of its own periods from the window's start, each fitted by least squares
(:func:`solver.identification.fit_damped_sinusoids`) with every component as a damped sinusoid started
from the whole record's poles (components closer than one segment's resolution merged, amplitude-weighted),
until the mode's amplitude falls below :data:`~solver.identification.MIN_AMPLITUDE_SNR` of its standard
error or its frequency wanders off by more than the segment's resolution. Amplitudes are the mode's tip
displacement [m] (displacement records; others are left without a backbone) at the segment's *effective*
amplitude: a decaying segment's least-squares frequency is a weighted mean of the instantaneous one, the
phase's regression with the weight ``w = A(t)^2`` giving the kernel

.. math::  K(t) = \int_t^T w(s) (s - \bar t) ds \Big/ \int_0^T w(s) (s - \bar t)^2 ds,
           \qquad \bar t = \int w s / \int w                                      \qquad (1)

(``K >= 0``, ``int K = 1``; integrate ``phi = int omega`` by parts in the slope's estimate), so the amplitude
reported is ``sqrt(int K A^2)``: exact for a backbone linear in ``A^2`` (a cubic spring), and the amplitude a
model's backbone is to be read at.
"""
from __future__ import annotations

import math

import numpy as np

from .identification import MIN_AMPLITUDE_SNR, fit_damped_sinusoids

__all__ = ["BACKBONE_CYCLES", "mode_backbones", "regression_kernel"]

#: periods of the mode in each of its segments
BACKBONE_CYCLES = 8.0
#: fewest samples in a segment
MIN_SEGMENT_SAMPLES = 48


def regression_kernel(t_s: np.ndarray, weight: np.ndarray) -> np.ndarray:
    """Eq. 1 on the uniform grid ``t_s`` [s]: the kernel's weights (summing to 1) of a least-squares frequency."""
    t = np.asarray(t_s, float)
    w = np.asarray(weight, float)
    tbar = float(np.sum(w * t) / np.sum(w))
    tail = np.cumsum((w * (t - tbar))[::-1])[::-1]          # int_t^T w (s - tbar) ds, up to the step
    k = np.maximum(tail, 0.0)
    return k / k.sum()


def _uniform(t, y, window):
    sel = (t >= window[0] - 1e-12) & (t <= window[1] + 1e-12)
    t, y = t[sel], y[sel]
    step = float(np.median(np.diff(t)))
    tu = t[0] + step * np.arange(int(round((t[-1] - t[0]) / step)) + 1)
    return tu - tu[0], np.interp(tu, t, y), step


def mode_backbones(rec) -> list[dict]:
    """Per structural component of a sampled record: its backbone along the record.

    Returns dicts with ``component`` (index in ``rec.freqs``), ``t_s`` (segment middles, the record's times
    [s]), ``amplitude_m``, ``frequency_hz``, ``frequency_se_hz``, ``damping_ratio``; only components with at
    least 3 segments.
    """
    ident = rec.identification
    if ident is None or rec.time_s is None or getattr(ident, "quantity", "displacement") != "displacement":
        return []
    comps = ident.structural
    if not comps:
        return []
    tt, y, step = _uniform(np.asarray(rec.time_s, float), np.asarray(rec.tip_m, float), ident.window_s)
    t0 = float(ident.window_s[0])
    f = np.array([m.frequency_hz for m in comps])
    z = np.array([max(m.damping_ratio, 0.0) for m in comps])
    A = np.array([m.amplitude for m in comps])
    out = []
    for j in range(f.size):
        seg = BACKBONE_CYCLES / f[j]
        n_seg = int(round(seg / step))
        if n_seg < MIN_SEGMENT_SAMPLES:
            continue
        # the components one segment resolves: closer ones merged (amplitude-weighted), j's group first
        order = np.argsort(f)
        groups: list[list[int]] = []
        for k in order:
            if groups and f[k] - f[groups[-1][-1]] < max(1.0 / seg, 0.005 * f[k]):
                groups[-1].append(int(k))
            else:
                groups.append([int(k)])
        gj = next(i for i, g in enumerate(groups) if j in g)
        if max(groups[gj], key=lambda k: A[k]) != j:
            continue                       # the group's backbone belongs to its strongest component
        fg = np.array([np.sum(A[g] * f[g]) / np.sum(A[g]) for g in groups])
        zg = np.array([np.sum(A[g] * z[g]) / np.sum(A[g]) for g in groups])
        Ag = np.array([np.sum(A[g]) for g in groups])
        pts: dict = {"component": j, "t_s": [], "amplitude_m": [], "frequency_hz": [], "frequency_se_hz": [],
                     "damping_ratio": []}
        for s in range(int(tt.size // n_seg)):
            i0 = s * n_seg
            ts, ys = tt[i0:i0 + n_seg] - tt[i0], y[i0:i0 + n_seg]
            # the components still above the noise at this segment (a free decay does not come back)
            live = [g for g in range(len(groups)) if g == gj or Ag[g] * math.exp(-zg[g] * 2 * math.pi * fg[g] * tt[i0])
                    > 0.1 * Ag[gj] * math.exp(-zg[gj] * 2 * math.pi * fg[gj] * tt[i0])]
            wn = 2 * math.pi * fg[live]
            p, cov, _ = fit_damped_sinusoids(ts, ys, zg[live] * wn, wn * np.sqrt(1 - zg[live] ** 2), max_nfev=60)
            n = len(live)
            k = live.index(gj)
            sig, om, a, b = p[1 + k], p[1 + n + k], p[1 + 2 * n + k], p[1 + 3 * n + k]
            w = math.hypot(sig, om)
            C = cov[np.ix_([1 + k, 1 + n + k], [1 + k, 1 + n + k])]
            g = np.array([sig, om]) / w / (2 * math.pi)
            fse = float(math.sqrt(max(g @ C @ g, 0.0)))
            amp = math.hypot(a, b)
            Ca = cov[np.ix_([1 + 2 * n + k, 1 + 3 * n + k], [1 + 2 * n + k, 1 + 3 * n + k])]
            ga = np.array([a, b]) / max(amp, 1e-300)
            amp_se = float(math.sqrt(max(ga @ Ca @ ga, 0.0)))
            fk = w / (2 * math.pi)
            if amp < MIN_AMPLITUDE_SNR * amp_se or abs(fk - fg[gj]) > max(2.0 / seg, 0.01 * fg[gj]):
                break
            mid = 0.5 * ts[-1]
            decay = np.exp(-2.0 * sig * ts)                   # A(t)^2 / A(0)^2 over the segment
            pts["t_s"].append(t0 + float(tt[i0]) + mid)
            pts["amplitude_m"].append(amp * math.sqrt(float(regression_kernel(ts, decay) @ decay)))
            pts["frequency_hz"].append(fk)
            pts["frequency_se_hz"].append(fse)
            pts["damping_ratio"].append(sig / w)
        if len(pts["t_s"]) >= 3:
            out.append(pts)
    return out
