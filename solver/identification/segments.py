"""Successive segments of a long decay: frequency and damping against amplitude (the backbone)."""
from __future__ import annotations

import math

import numpy as np

from .constants import BACKBONE_T, MAX_SEGMENTS, MAX_ZETA, MIN_AMPLITUDE_SNR, SEGMENT_CYCLES, SEGMENT_SAMPLES
from .model import _modes_from, _to_displacement
from .results import Mode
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
        idx, ms = _fit_segment(seg_t, seg_y, idx, (sig0, om0, f_init, tol), fmin, fmax,
                               active if k > 0 else None)
        if not idx:
            if not any(active):
                break
            continue
        _record_segment(per, idx, ms, seg_t, quantity)
    info = {"count": K, "length_s": ls / fs, "starts_s": starts}
    return groups, per, info


def _fit_segment(seg_t, seg_y, idx, start, fmin, fmax, active=None):
    """``(idx, modes)``: the groups ``idx`` significant in one segment and their fitted components.

    The segment is fitted from the groups' start poles (``start = (sig0, om0, f_init, tol)``, per group);
    components insignificant, outside the band or the damping range, or gone off their group's frequency by
    more than its ``tol`` are dropped and the rest refitted, at most three fits. Dropped groups are marked
    inactive in ``active`` (for the later segments) when it is given. ``([], None)`` when none is left.
    """
    sig0, om0, f_init, tol = start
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
            return idx, ms
        if active is not None:
            for j, b in zip(idx, bad):
                if b:
                    active[j] = False
        idx = [j for j, b in zip(idx, bad) if not b]
    return [], None


def _record_segment(per, idx, modes, seg_t, quantity):
    """Append each group's component of one segment to ``per[group]``: the segment's middle time, frequency,
    damping ratio (with standard errors) and displacement amplitude at the middle."""
    mid = 0.5 * (seg_t[-1] - seg_t[0])
    for j, m in zip(idx, _to_displacement(modes, quantity)):
        sig = m.damping_ratio * 2 * math.pi * m.frequency_hz
        per[j]["t_s"].append(float(seg_t[0] + mid))
        per[j]["frequency_hz"].append(m.frequency_hz)
        per[j]["frequency_se_hz"].append(m.frequency_se_hz)
        per[j]["damping_ratio"].append(m.damping_ratio)
        per[j]["damping_se"].append(m.damping_se)
        per[j]["amplitude_m"].append(m.amplitude * math.exp(-sig * mid))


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


def _modes_from_segments(tt, y, modes, fs, fmin, fmax, quantity, progress=None):
    """``(modes, backbone, seg_info)``: the whole-record ``modes`` revised by the segments (section 5).

    Per group of close components (:func:`_segment_analysis`), the segments' frequencies against the
    amplitude (:func:`_backbone`, :func:`_damping_moves_with_amplitude`): a group of several components
    whose frequency moves with the amplitude is one mode (:func:`_merged_mode`); otherwise each component is
    kept with the segments' verdicts (:func:`_kept_modes`). ``backbone`` lists the groups seen in at least
    three segments; ``seg_info`` is None (and ``modes`` unchanged) when the record is too short for three.
    """
    groups, per, seg_info = _segment_analysis(tt, y, modes, fs, fmin, fmax, quantity, progress)
    new = [] if seg_info is not None else list(modes)
    backbone = []
    for g, pts in zip(groups, per):
        bb = _backbone(pts)
        bb["damping_amplitude_dependent"] = _damping_moves_with_amplitude(pts)
        comps = [modes[k] for k in g]
        if len(g) > 1 and bb["amplitude_dependent"]:
            kept = [_merged_mode(comps, bb)]
            bb["mode_frequency_hz"] = kept[0].frequency_hz
        else:
            kept = _kept_modes(comps, bb)
            bb["mode_frequency_hz"] = kept[0].frequency_hz if len(g) == 1 else None
        new.extend(kept)
        if bb["n_segments"] >= 3:
            backbone.append({k: v for k, v in bb.items() if k != "excess_var"} |
                            {"frequency_mean_hz": float(np.mean(bb["frequency_hz"])),
                             "components_hz": [c.frequency_hz for c in comps]})
    return new, backbone, seg_info


def _merged_mode(comps, bb):
    """One mode whose frequency moves with its amplitude, split into ``comps`` by a constant-frequency fit.

    Its frequency is the segments' mean, its standard error their spread and their own standard errors
    combined; its damping ratio the segments' mean; its amplitude the first segment's carried back to the
    record's start.
    """
    fk = np.asarray(bb["frequency_hz"])
    sek = np.asarray(bb["frequency_se_hz"])
    fbar = float(np.mean(fk))
    se_tot = float(math.sqrt(np.var(fk, ddof=1) + np.mean(sek**2)))
    zk = np.asarray(bb["damping_ratio"])
    strongest = max(comps, key=lambda m: m.amplitude)
    return Mode(**{**strongest.__dict__, "frequency_hz": fbar, "frequency_se_hz": se_tot,
                   "frequency_scatter_hz": float(np.std(fk, ddof=1)),
                   "damping_ratio": float(np.mean(zk)),
                   "damping_se": float(max(np.std(zk, ddof=1), strongest.damping_se)),
                   "amplitude": float(bb["amplitude_m"][0] * math.exp(
                       2 * math.pi * fbar * float(np.mean(zk)) * bb["t_s"][0])),
                   "amplitude_dependent": True, "amplitude_dependence": ("frequency",),
                   "n_segments": bb["n_segments"],
                   "merged_hz": tuple(m.frequency_hz for m in comps)})


def _kept_modes(comps, bb):
    """The components of one group kept, each with what its segments say.

    A group of one gets the segments' count, their excess scatter added to its frequency's standard error in
    quadrature, and the amplitude-dependence flags; a group of several (a close pair whose frequency does not
    move with the amplitude) is flagged ``close_to_hz``.
    """
    out = []
    for m in comps:
        extra = bb["excess_var"] if len(comps) == 1 else 0.0
        kw: dict = {"n_segments": bb["n_segments"] if len(comps) == 1 else 0}
        if extra > 0:
            kw.update(frequency_se_hz=float(math.sqrt(m.frequency_se_hz**2 + extra)),
                      frequency_scatter_hz=float(math.sqrt(extra)))
        if len(comps) == 1 and (bb["amplitude_dependent"] or bb["damping_amplitude_dependent"]):
            kw["amplitude_dependent"] = True
            kw["amplitude_dependence"] = tuple(
                q for q, on in (("frequency", bb["amplitude_dependent"]),
                                ("damping", bb["damping_amplitude_dependent"])) if on)
        if len(comps) > 1:
            kw["close_to_hz"] = tuple(c.frequency_hz for c in comps if c is not m)
        out.append(Mode(**{**m.__dict__, **kw}))
    return out
