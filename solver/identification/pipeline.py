"""The identification of one record, :func:`identify`, in steps (see the package's docstring)."""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..parameters import ParameterError
from ..timebase import check_time_base, uniform_samples
from .bands import _band_split, _fit_bands
from .artefacts import _combine_taps, _leave_out_clipped, find_tap, find_taps
from .constants import MAX_FIT_SAMPLES, MAX_IDENT_SAMPLES, MAX_NFEV, QUANTITIES
from .flags import _flag_close_pairs, _flag_harmonics, _flag_interference
from .model import _to_displacement
from .pencil import _low_order_poles, matrix_pencil
from .results import Identification, Mode
from .segments import _modes_from_segments
from .significance import _fit_with_drops, _reject_band_edge
from .spectrum import _decimate, _missed_peaks, _spectrum, band_of_interest
from .transients import _reject_transients


def identify(t, y, *, max_modes: int = 12, fmin: float | None = 0.0, fmax: float | None = None,
             order: int | None = None, label: str = "record", quantity: str = "displacement",
             t_start: float | None = None, t_end: float | None = None, find_start: bool = True,
             segments: bool = True, progress: Callable | None = None, clip_range=None,
             taps: bool = True, bands_apart: bool = False) -> Identification:
    """Modes of a free-decay record ``y(t)``: frequency, damping, standard errors, and what is not a mode.

    Parameters
    ----------
    t, y : array
        Time stamps [s] (uniform up to a jitter: :mod:`solver.timebase`) and
        the tip's ``quantity`` (displacement [m], velocity [m/s] or
        acceleration [m/s^2]).
    max_modes : int
        Most components kept (the most significant).
    fmin, fmax : float or None
        Band searched [Hz]; ``fmax=None``: found in the spectrum
        (:func:`band_of_interest`). Records longer than
        :data:`MAX_IDENT_SAMPLES` are decimated to about 4 fmax.
    t_start, t_end : float or None
        Analysis window [s], in the record's own times. Without ``t_start`` a
        quiet stretch before the tap is skipped (:func:`find_tap`) when
        ``find_start``.
    segments : bool
        Fit successive segments (records of at least 3 x
        :data:`SEGMENT_CYCLES` periods): frequency against amplitude
        (``backbone``), close pairs that are one amplitude-dependent mode
        merged, and the between-segment scatter added to each frequency's
        standard error.
    progress : callable(stage: str, fraction: float), optional
    clip_range : (low, high) or None
        The instrument's range in the record's unit (an ADXL345's +-16 g in
        m/s^2, an ADC's codes): samples at or beyond it are clipped. Without
        it, runs of :data:`CLIP_RUN` equal samples on the record's extreme
        values are (:func:`find_clipping`). The clipped span at the start of the
        decay is left out (``clipped`` says what).
    taps : bool
        Look for repeated taps (:func:`find_taps`, when no window is given):
        each decay is identified apart and the modes combined
        (:func:`_combine_taps`; ``taps`` and each mode's ``n_taps``).
    bands_apart : bool
        Fit two disjoint frequency bands apart when the poles allow it (:mod:`.bands`: the low band on its own
        decimated record, the high band with the low band's components held): faster, the same modes within
        their standard errors (``docs/validation.md``).

    Returns
    -------
    Identification
    """
    def tell(stage, frac):
        if progress:
            progress(stage, frac)

    t, y = _checked_record(t, y, label=label, quantity=quantity, max_modes=max_modes)
    tell("time base", 0.0)
    tb, problem = check_time_base(t)
    if problem is not None:
        raise ParameterError(f"{label}:sample {problem[0]}", problem[1])
    t, y, tb = uniform_samples(t, y, tb)
    fs = 1.0 / tb.step_s
    lo, hi = _analysis_window(t, tb.step_s, t_start, t_end)
    if taps and t_start is None and t_end is None:
        windows = find_taps(y[lo:hi], fs)
        if len(windows) >= 2:
            return _identify_taps(t[lo:hi], y[lo:hi], windows, tb, label=label, max_modes=max_modes, fmin=fmin,
                                  fmax=fmax, order=order, quantity=quantity, segments=segments,
                                  clip_range=clip_range, bands_apart=bands_apart)
    lo, tap, clipped = _start_of_decay(t, y, lo, hi, fs, find_start=t_start is None and find_start,
                                       clip_range=clip_range, label=label)
    t, y = t[lo:hi], y[lo:hi]
    fmin, fmax, band_auto = _band(y, fs, fmin, fmax)
    if y.size > MAX_IDENT_SAMPLES:
        tell("decimating", 0.05)
    t, y, fs, q = _decimated(t, y, fs, fmax)
    tt = t - t[0]
    # the whole-record fit on the first MAX_FIT_SAMPLES (the decay's strongest part)
    nfit = min(y.size, MAX_FIT_SAMPLES)
    tf, yf = tt[:nfit], y[:nfit]
    tell("poles (matrix pencil)", 0.1)
    poles, used, stab = _initial_poles(yf, fs, order, fmin, fmax)
    tell("least-squares fit", 0.3)
    ms, p, cov, rss, rejected = _whole_record_fit(tf, yf, fs, fmin, fmax, poles, bands_apart)
    offset, offset_se = _offset(p, cov, yf)
    ms = _reject_transients(tf, yf, p, ms, rejected)
    ms = _reject_band_edge(ms, fmin, fmax, rejected)
    ms = [Mode(**{**m.__dict__, "frequency_se_fit_hz": m.frequency_se_hz}) for m in _to_displacement(ms, quantity)]
    backbone, seg_info = [], None
    if segments and ms:
        tell("segments", 0.6)
        ms, backbone, seg_info = _modes_from_segments(tt, y, ms, fs, fmin, fmax, quantity, progress)
    ms = _flag_interference(ms)
    ms = _flag_close_pairs(ms, 1.0 / (seg_info["length_s"] if seg_info else max(float(tf[-1]), 1.0 / fs)))
    modes = _flag_harmonics(_keep_most_significant(ms, max_modes, rejected))
    for bb in backbone:
        bb["mode"] = next((i for i, m in enumerate(modes) if m.frequency_hz == bb["mode_frequency_hz"]), None)
    dof = max(yf.size - (1 + 4 * len(modes)), 1)
    tell("spectrum", 0.97)
    freqs, spec = _spectrum(y[:min(y.size, 1 << 16)], fs)
    tell("done", 1.0)
    return Identification(modes=modes, offset=offset, offset_se=offset_se, noise_rms=math.sqrt(rss / dof), fs=fs,
                          n_samples=int(y.size), order=int(used), spectrum_hz=freqs, spectrum=spec,
                          band_hz=(fmin, fmax), band_auto=band_auto, decimation=q, quantity=quantity,
                          time_base=tb, window_s=(float(t[0]), float(t[-1])), tap_s=tap,
                          segments=seg_info, backbone=tuple(backbone), rejected=tuple(rejected),
                          stabilisation=stab, clipped=clipped)


# --------------------------------------------------------------------------
# the steps, each a function of its own


def _checked_record(t, y, *, label, quantity, max_modes):
    """``(t, y)`` as float arrays, or ParameterError naming what is wrong (shape, NaN, quantity, max_modes)."""
    t = np.asarray(t, float)
    y = np.asarray(y, float)
    if t.shape != y.shape or t.ndim != 1 or t.size < 16:
        raise ParameterError(label, "needs matching time and signal arrays of at least 16 samples")
    if not (np.isfinite(t).all() and np.isfinite(y).all()):
        raise ParameterError(label, "has NaN or infinite samples")
    if quantity not in QUANTITIES:
        raise ParameterError("quantity", f"must be one of {', '.join(QUANTITIES)}, got {quantity!r}")
    if not (isinstance(max_modes, (int, np.integer)) and max_modes >= 1):
        raise ParameterError("max_modes", f"must be a positive integer, got {max_modes!r}")
    return t, y


def _analysis_window(t, step_s, t_start, t_end):
    """``(lo, hi)``: the samples ``t[lo:hi]`` of the window ``[t_start, t_end]`` (either may be None) [s].

    A bound half a step outside the record is on its first or last sample; farther out, or a window of
    fewer than 16 samples, is a ParameterError naming ``t_start`` or ``t_end``.
    """
    lo, hi = 0, t.size
    if t_start is not None:
        if not t[0] - 0.5 * step_s <= t_start < t[-1]:
            raise ParameterError("t_start", f"{t_start:g} s is outside the record ({t[0]:.6g} to {t[-1]:.6g} s)")
        lo = int(np.searchsorted(t, t_start - 1e-9 * step_s))
    if t_end is not None:
        if not t[0] < t_end <= t[-1] + 0.5 * step_s:
            raise ParameterError("t_end", f"{t_end:g} s is outside the record ({t[0]:.6g} to {t[-1]:.6g} s)")
        hi = int(np.searchsorted(t, t_end + 1e-9 * step_s, side="right"))
    if hi - lo < 16:
        raise ParameterError("t_end" if t_end is not None else "t_start", "the window holds fewer than 16 samples")
    return lo, hi


def _start_of_decay(t, y, lo, hi, fs, *, find_start, clip_range, label):
    """``(lo, tap_s, clipped)``: where the analysis of ``y[lo:hi]`` starts.

    With ``find_start``, after a quiet stretch before the tap (:func:`find_tap`; ``tap_s`` its time, else
    None); then after the clipped span at the decay's start (:func:`_leave_out_clipped`; ``clipped`` says
    what was left out, None when nothing was).
    """
    tap = None
    if find_start:
        k = find_tap(y[lo:hi], fs)
        if k > 0:
            lo += k
            tap = float(t[lo])
    clipped = _leave_out_clipped(t, y, lo, hi, fs, clip_range, label)
    if clipped is not None:
        lo = clipped.pop("resume")
    return lo, tap, clipped


def _band(y, fs, fmin, fmax):
    """``(fmin, fmax, band_auto)`` [Hz]: the band searched.

    ``fmax=None``: found in the spectrum (:func:`band_of_interest`) for a record that will be decimated
    (over :data:`MAX_IDENT_SAMPLES`), else 0.45 fs; a given ``fmax`` is capped at the Nyquist frequency.
    """
    fmin = 0.0 if fmin is None else float(fmin)
    band_auto = fmax is None
    if fmax is None:
        fmax = band_of_interest(y, fs) if y.size > MAX_IDENT_SAMPLES else 0.45 * fs
    fmax = float(min(fmax, 0.45 * fs)) if band_auto else float(min(fmax, 0.5 * fs))
    if not 0 <= fmin < fmax:
        raise ParameterError("fmin", f"must be from 0 to below fmax = {fmax:g} Hz, got {fmin:g}")
    return fmin, fmax, band_auto


def _decimated(t, y, fs, fmax):
    """``(t, y, fs, q)``: a record over :data:`MAX_IDENT_SAMPLES` decimated by ``q`` to about 4 fmax (:func:`_decimate`).

    The times are the kept samples': the filter's first 12 output samples are cut, so the record starts
    ``12 q`` input steps later.
    """
    if y.size <= MAX_IDENT_SAMPLES:
        return t, y, fs, 1
    y, q = _decimate(y, fs, fmax)
    if q > 1:
        t = t[0] + 12 * q / fs + (q / fs) * np.arange(y.size)
        fs = fs / q
    return t, y, fs, q


def _initial_poles(yf, fs, order, fmin, fmax):
    """``(poles, order_used, stabilisation)``: the matrix pencil's poles in ``[fmin, fmax]``, ascending.

    The stable poles (all of them when none is stable), poles within 0.1 % of the one below merged, and
    with ``order=None`` the poles stable over the low orders of the diagram added (:func:`_low_order_poles`).
    """
    poles, used, stab = matrix_pencil(yf, fs, order=order, diagram=True)
    if poles.size == 0:
        poles, used = matrix_pencil(yf, fs, order=order, stabilise=False)
    f = np.abs(poles) / (2 * math.pi)
    poles = poles[(f >= fmin) & (f <= fmax)]
    poles = poles[np.argsort(np.abs(poles.imag))]
    merged: list = []
    for p in poles:
        if merged and abs(p.imag - merged[-1].imag) < 1e-3 * abs(p.imag):
            continue
        merged.append(p)
    poles = np.array(merged, dtype=complex)
    if order is None:
        poles = _low_order_poles(poles, stab, fmin, fmax)
    return poles, used, stab


def _whole_record_fit(tf, yf, fs, fmin, fmax, poles, bands_apart=False):
    """``(modes, params, cov, rss, rejected)``: the drop-and-refit (:func:`_fit_with_drops`) from ``poles``.

    With ``bands_apart``, two disjoint bands fitted apart (:func:`_fit_bands`) when :func:`_band_split` finds
    a split that pays.

    A peak of the residual above the noise that no component is near (:func:`_missed_peaks`) is listed among
    the rejected, not lost (a refit with its pole added made the real record's fit wander off its strongest
    mode).
    """
    split = _band_split(poles, fs) if bands_apart else None
    fit = _fit_bands(tf, yf, fs, fmin, fmax, poles, split) if split else None
    ms, p, cov, rss, rejected = fit or _fit_with_drops(tf, yf, poles, fmin, fmax, max_nfev=MAX_NFEV)
    for fp, ratio in _missed_peaks(tf, yf, fs, fmin, fmax, p, len(ms), rejected):
        rejected.append({"frequency_hz": fp, "damping_ratio": None, "snr": None, "peak_to_floor": ratio,
                         "reason": f"spectral peak {ratio:.0f} x the noise floor of the residual that no "
                                   "significant damped sinusoid fits"})
    return ms, p, cov, rss, rejected


def _offset(p, cov, yf):
    """``(offset, offset_se)``: the fit's constant ``c`` and its standard error, or the mean without a fit."""
    if p is not None:
        return float(p[0]), float(math.sqrt(max(cov[0, 0], 0.0)))
    return float(yf.mean()), float(np.std(yf) / math.sqrt(yf.size))


def _keep_most_significant(modes, max_modes, rejected):
    """The ``max_modes`` components of highest amplitude/standard error; the others appended to ``rejected``."""
    if len(modes) <= max_modes:
        return list(modes)
    ranked = sorted(modes, key=lambda m: -m.amplitude / max(m.amplitude_se, 1e-300))
    rejected += [{"frequency_hz": m.frequency_hz, "damping_ratio": m.damping_ratio,
                  "snr": m.amplitude / max(m.amplitude_se, 1e-300), "reason": f"beyond max_modes = {max_modes}"}
                 for m in ranked[max_modes:]]
    return ranked[:max_modes]


def _identify_taps(t, y, windows, tb, *, label, **options):
    """A record of repeated taps: each decay identified apart (:func:`identify`), the modes combined."""
    from dataclasses import replace

    parts, starts, skipped = [], [], []
    for a, b in windows:
        try:
            parts.append(identify(t[a:b], y[a:b], label=f"{label} (tap at {t[a]:.6g} s)", find_start=False,
                                  taps=False, **options))
            starts.append(float(t[a]))
        except ParameterError as err:   # a decay too short or clipped throughout: said, not fatal
            skipped.append({"start_s": float(t[a]), "reason": str(err)})
    if not parts:
        raise ParameterError(label, f"none of its {len(windows)} taps could be identified: {skipped[0]['reason']}")
    modes, info = _combine_taps(parts, starts)
    info["skipped"] = skipped
    modes = _flag_interference(modes)
    length = min(p.segments["length_s"] if p.segments else p.window_s[1] - p.window_s[0] for p in parts)
    modes = _flag_close_pairs(modes, 1.0 / max(length, 1e-300))
    clips = [p.clipped for p in parts if p.clipped]
    clipped = None
    if clips:
        clipped = {"count": sum(c["count"] for c in clips), "first_s": clips[0]["first_s"],
                   "last_s": clips[-1]["last_s"], "low": min(c["low"] for c in clips),
                   "high": max(c["high"] for c in clips), "left_out_s": [c["left_out_s"] for c in clips],
                   "note": "; ".join(c["note"] for c in clips)}
    return replace(parts[0], modes=_flag_harmonics(modes), time_base=tb, window_s=(float(t[0]), float(t[-1])),
                   tap_s=starts[0], rejected=tuple(r for p in parts for r in p.rejected),
                   backbone=tuple({**b, "tap": i, "mode": None} for i, p in enumerate(parts) for b in p.backbone), clipped=clipped, taps=info)
