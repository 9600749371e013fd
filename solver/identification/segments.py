"""Successive segments of a long decay: frequency and damping against amplitude (the backbone)."""
from __future__ import annotations

import math

import numpy as np

from .constants import BACKBONE_T, MAX_SEGMENTS, MAX_ZETA, MIN_AMPLITUDE_SNR, SEGMENT_CYCLES, SEGMENT_SAMPLES
from .model import _modes_from, _to_displacement
from .varpro import fit_damped_sinusoids


def _groups(modes, width_hz):
    """Chains of components closer than ``width_hz`` (or 0.5 %): unresolvable within one segment."""
    order = sorted(range(len(modes)), key=lambda k: modes[k].frequency_hz)
    groups = []
    for k in order:
        f = modes[k].frequency_hz
        if groups and f - modes[groups[-1][-1]].frequency_hz < max(width_hz, 0.005 * f):
            groups[-1].append(k)
        else:
            groups.append([k])
    return groups


def _segment_analysis(tt, y, modes, fs, fmin, fmax, quantity, progress=None):
    """Successive segments, one component per group of close ones: ``(groups, per_group, seg_info)``.

    The record is cut into up to :data:`MAX_SEGMENTS` segments of at least
    :data:`SEGMENT_CYCLES` periods of the lowest component (each at most
    :data:`SEGMENT_SAMPLES` samples, taken from the start of its share of the
    record). Each segment is fitted from the whole record's poles, close
    components merged (amplitude-weighted); components insignificant in a
    segment, or gone off their group's frequency by more than the group's
    width, two segment resolutions or 1 % (to another mode's), are dropped
    there and in the later segments. Returns, per group, the segments' times,
    frequencies, standard errors, damping ratios and displacement amplitudes
    at the segment's middle.
    """
    if not modes:
        return [], [], None
    span = float(tt[-1] - tt[0])
    flow = min(m.frequency_hz for m in modes)
    length = max(span / MAX_SEGMENTS, SEGMENT_CYCLES / flow)
    K = int(span // length)
    if K < 3:
        return [], [], None
    share = int(tt.size // K)
    ls = int(min(share, SEGMENT_SAMPLES, round(length * fs)))
    groups = _groups(modes, 1.0 / (ls / fs))
    sig0, om0 = [], []
    for g in groups:
        w = np.array([modes[k].amplitude for k in g])
        f = float(np.sum(w * [modes[k].frequency_hz for k in g]) / w.sum())
        z = float(np.sum(w * [modes[k].damping_ratio for k in g]) / w.sum())
        wn = 2 * math.pi * f
        sig0.append(max(z, 0.0) * wn)
        om0.append(wn * math.sqrt(max(1 - z * z, 0.0)))
    sig0, om0 = np.array(sig0), np.array(om0)
    f_init = np.hypot(sig0, om0) / (2 * math.pi)
    # a segment's component that wandered off to another mode's frequency is not this group's
    seg_dur = ls / fs
    tol = np.array([max(np.ptp([modes[k].frequency_hz for k in g]), 2.0 / seg_dur, 0.01 * fi)
                    for g, fi in zip(groups, f_init)])
    per = [{"t_s": [], "frequency_hz": [], "frequency_se_hz": [], "damping_ratio": [], "damping_se": [],
            "amplitude_m": []}
           for _ in groups]
    starts = []
    active = [True] * len(groups)
    for k in range(K):
        if progress:
            progress(f"segment {k + 1} of {K}", 0.6 + 0.35 * k / K)
        i0 = k * share
        seg_t = tt[i0:i0 + ls]
        seg_y = y[i0:i0 + ls]
        starts.append(float(seg_t[0]))
        # a component gone below the noise in a free decay does not come back: later segments leave it out
        idx = [j for j in range(len(groups)) if active[j]]
        for _ in range(3):
            if not idx:
                break
            p, cov, _ = fit_damped_sinusoids(seg_t - seg_t[0], seg_y, sig0[idx], om0[idx], max_nfev=60)
            ms = _modes_from(p, cov, len(idx))
            snr = np.array([m.amplitude / max(m.amplitude_se, 1e-300) for m in ms])
            fr = np.array([m.frequency_hz for m in ms])
            zz = np.array([m.damping_ratio for m in ms])
            wandered = np.abs(fr - f_init[idx]) > tol[idx]
            bad = (snr < MIN_AMPLITUDE_SNR) | (fr < fmin) | (fr > fmax) | (zz > MAX_ZETA) | (zz < -0.01) | wandered
            if not bad.any():
                break
            for j, b in zip(idx, bad):
                if b and k > 0:
                    active[j] = False
            idx = [j for j, b in zip(idx, bad) if not b]
        else:
            idx = []
        if not idx:
            if not any(active):
                break
            continue
        mid = 0.5 * (seg_t[-1] - seg_t[0])
        for j, m in zip(idx, _to_displacement(ms, quantity)):
            sig = m.damping_ratio * 2 * math.pi * m.frequency_hz
            per[j]["t_s"].append(float(seg_t[0] + mid))
            per[j]["frequency_hz"].append(m.frequency_hz)
            per[j]["frequency_se_hz"].append(m.frequency_se_hz)
            per[j]["damping_ratio"].append(m.damping_ratio)
            per[j]["damping_se"].append(m.damping_se)
            per[j]["amplitude_m"].append(m.amplitude * math.exp(-sig * mid))
    info = {"count": K, "length_s": ls / fs, "starts_s": starts}
    return groups, per, info


def _backbone(points):
    """Frequency against amplitude from the segments: the constant and the ``f0 + c A^2`` fits.

    ``c A^2`` is the first term of a cubic (Duffing) spring's backbone,
    ``omega = omega_0 (1 + 3 eps A^2 / 8)``. ``amplitude_dependent`` when the
    slope is more than :data:`BACKBONE_T` of its standard error *and* the
    segments disagree with one constant frequency (chi^2 above its 99 %
    quantile). ``excess_var`` is the between-segment variance not explained by
    the segments' own standard errors (0 when they agree).
    """
    from scipy.stats import chi2 as chi2_dist

    f = np.asarray(points["frequency_hz"], float)
    se = np.maximum(np.asarray(points["frequency_se_hz"], float), 1e-12 * np.abs(f).max(initial=1.0))
    A = np.asarray(points["amplitude_m"], float)
    K = f.size
    out = {**points, "n_segments": int(K), "amplitude_dependent": False, "excess_var": 0.0,
           "consistent": True, "f0_hz": None, "f0_se_hz": None, "slope_hz_per_m2": None, "slope_se": None}
    if K < 3:
        return out
    w = 1.0 / se**2
    fw = float(np.sum(w * f) / np.sum(w))
    chi2 = float(np.sum(w * (f - fw) ** 2))
    inconsistent = chi2 > chi2_dist.ppf(0.99, K - 1)
    out["consistent"] = not inconsistent
    if inconsistent:
        out["excess_var"] = float(max(np.var(f, ddof=1) - np.mean(se**2), 0.0))
    X = np.column_stack([np.ones(K), A**2])
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(X * sw[:, None], f * sw, rcond=None)
    r = f - X @ coef
    s2 = max(1.0, float(np.sum(w * r**2)) / max(K - 2, 1))
    cov = s2 * np.linalg.pinv((X * w[:, None]).T @ X)
    out["f0_hz"], out["slope_hz_per_m2"] = float(coef[0]), float(coef[1])
    out["f0_se_hz"], out["slope_se"] = float(math.sqrt(cov[0, 0])), float(math.sqrt(cov[1, 1]))
    out["amplitude_dependent"] = bool(inconsistent and abs(coef[1]) > BACKBONE_T * out["slope_se"])
    return out


# --------------------------------------------------------------------------
# never miss a strong mode (issue 23): poles stable at low orders, peaks the fit left


def _damping_moves_with_amplitude(points) -> bool:
    """The segments' damping ratios move with the amplitude (air or friction damping, a loosening clamp).

    As :func:`_backbone` for the frequency: one constant damping ratio is refused (chi^2 above its 99 %
    quantile, with the segments' own standard errors) *and* the slope of ``zeta`` against the amplitude is
    more than :data:`BACKBONE_T` standard errors (weighted least squares, scaled by the fit's chi^2).
    """
    from scipy.stats import chi2 as chi2_dist

    z = np.asarray(points.get("damping_ratio", []), float)
    se = np.asarray(points.get("damping_se", []), float)
    A = np.asarray(points.get("amplitude_m", []), float)
    K = z.size
    if K < 3 or se.size != K or not np.all(se > 0):
        return False
    w = 1.0 / se**2
    zw = float(np.sum(w * z) / np.sum(w))
    if float(np.sum(w * (z - zw) ** 2)) <= chi2_dist.ppf(0.99, K - 1):
        return False
    X = np.column_stack([np.ones(K), A])
    sw = np.sqrt(w)
    coef, *_ = np.linalg.lstsq(X * sw[:, None], z * sw, rcond=None)
    r = z - X @ coef
    s2 = max(1.0, float(np.sum(w * r**2)) / max(K - 2, 1))
    cov = s2 * np.linalg.pinv((X * w[:, None]).T @ X)
    return bool(abs(coef[1]) > BACKBONE_T * math.sqrt(cov[1, 1]))
