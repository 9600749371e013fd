"""Spectra of a record: the band of interest, decimation to it, peaks above the noise, the reported spectrum."""
from __future__ import annotations

import math

import numpy as np

from .constants import BAND_PEAK_FACTOR, DECIMATE_FS_OVER_FMAX, PEAK_FALSE_ALARM
from .model import _unpack, damped_sinusoids


def band_of_interest(y, fs) -> float:
    """Top of the band where the record has content [Hz]: 1.3 times the highest spectral peak above the noise.

    Max-hold of Hann-windowed periodograms (a decaying mode stands out in the
    first segments even when the record is mostly noise), against the median
    over frequency as the noise floor: a peak counts at :data:`BAND_PEAK_FACTOR`
    times the floor, far above the largest noise bin (about ln(bins x
    segments) / ln(segments) times the median).
    """
    y = np.asarray(y, float) - np.mean(y)
    nper = int(min(y.size, 4096))
    step = nper // 2
    w = np.hanning(nper)
    starts = range(0, max(y.size - nper, 0) + 1, step)
    hold = None
    for k, i in enumerate(starts):
        if k >= 256:
            break
        P = np.abs(np.fft.rfft((y[i:i + nper] - y[i:i + nper].mean()) * w)) ** 2
        hold = P if hold is None else np.maximum(hold, P)
    f = np.fft.rfftfreq(nper, 1.0 / fs)
    floor = float(np.median(hold[1:])) or 1e-300
    over = np.flatnonzero(hold[1:] > BAND_PEAK_FACTOR * floor) + 1
    if over.size == 0:
        return 0.45 * fs
    return float(min(0.45 * fs, 1.3 * f[over[-1]] + 3 * fs / nper))


def _decimate(y, fs, fmax, q=None):
    """``(y, q)``: ``y`` low-passed and down-sampled by ``q`` so that the new rate is about 4 fmax.

    A zero-phase FIR (:func:`_decimation_filter`, applied by
    :func:`scipy.signal.resample_poly`) multiplies each damped exponential
    ``e^{s t}`` by the constant ``H(s)`` (:func:`_decimation_gain`): the
    poles are kept; the filter's start and end transients (10 output samples
    each) are cut off. ``q`` given: that factor (``fmax`` unused).
    """
    from scipy.signal import resample_poly

    if q is None:
        q = int(fs // (DECIMATE_FS_OVER_FMAX * fmax))
    if q < 2:
        return y, 1
    mean = float(np.mean(y))
    out = resample_poly(y - mean, 1, q, window=_decimation_filter(q)) + mean
    edge = 12
    return out[edge:out.size - edge], q


def _decimation_filter(q):
    """The decimation's low-pass FIR: ``20 q + 1`` taps, cut-off at the new Nyquist frequency, Kaiser window
    (beta 8): the filter :func:`scipy.signal.resample_poly` designs for ``down = q``, made here once."""
    from scipy.signal import firwin

    return firwin(20 * q + 1, 1.0 / q, window=("kaiser", 8.0))


def _decimation_gain(s, fs, q):
    """``H(s)``: what the decimation filter multiplies ``e^{s t}`` by (``s`` complex [1/s], array).

    The filter is zero-phase, ``y_out(t) = sum_m h_m x(t - m / fs)`` over ``m = -10 q ... 10 q``, so
    ``H(s) = sum_m h_m e^{-s m / fs}``.
    """
    h = _decimation_filter(q)
    m = np.arange(h.size) - (h.size - 1) // 2
    return np.exp(-np.outer(np.atleast_1d(s), m) / fs) @ h


def spectral_peaks(y, fs, fmin, fmax, false_alarm: float = None):
    """Peaks of the Hann periodogram of ``y`` that noise would not make: ``[(f_hz, ratio_to_floor), ...]``.

    For white noise each bin is an exponential variable (chi-square with two
    degrees of freedom): ``P(bin > x mean) = e^{-x}``, and the median is ``ln 2``
    times the mean. Over the ``K`` bins of the band ``[fmin, fmax]`` the
    largest noise bin exceeds ``ln(K / alpha) / ln 2`` times the median with
    probability ``alpha`` (:data:`PEAK_FALSE_ALARM`): a local maximum above
    that is a peak. The floor is the median over the band (a record that is
    all modes makes it high: peaks are then missed, never invented).
    """
    alpha = PEAK_FALSE_ALARM if false_alarm is None else false_alarm
    y = np.asarray(y, float) - np.mean(y)
    P = np.abs(np.fft.rfft(y * np.hanning(y.size))) ** 2
    f = np.fft.rfftfreq(y.size, 1.0 / fs)
    band = np.flatnonzero((f >= max(fmin, 2.0 * fs / y.size)) & (f <= fmax))
    if band.size < 8:
        return []
    floor = float(np.median(P[band])) or 1e-300
    level = math.log(band.size / alpha) / math.log(2.0)
    Pb = P[band]
    loc = np.flatnonzero((Pb[1:-1] > Pb[:-2]) & (Pb[1:-1] >= Pb[2:]) & (Pb[1:-1] > level * floor)) + 1
    return [(float(f[band[i]]), float(Pb[i] / floor)) for i in loc]


def _uncovered(peaks, components, resolution_hz):
    """The peaks ``[(f_hz, ratio), ...]`` no component explains: outside :func:`_near_components`."""
    return [(fp, r) for fp, r in peaks if not _near_components(np.array(fp), components, resolution_hz)]


def _near_components(f, components, resolution_hz):
    """Mask of the frequencies ``f`` within three resolutions or two half-power bandwidths of a component
    ``(frequency_hz, damping_ratio)``: where a component's own misfit lies (:func:`_uncovered`'s zone)."""
    near = np.zeros(np.shape(f), bool)
    for fc, zc in components:
        near |= np.abs(f - fc) < max(3.0 * resolution_hz, 4.0 * abs(zc) * fc)
    return near


def _residual_peaks(resid, fs, fmin, fmax, components=(), false_alarm: float | None = None):
    """Lines of a fit's residual above the residual's noise: ``[(f_hz, ratio_to_noise), ...]``.

    The residual's noise is its mean Hann-periodogram power over the band *away from the components*
    (outside :func:`_near_components`): there the residual is what the model does not describe, noise and
    lines, while next to a component it is that component's misfit (a frequency moving with the amplitude,
    a beat), which is said by the mode's own flags. For white noise each bin is exponential about that mean,
    so the largest of the band's ``K`` bins exceeds ``ln(K / alpha)`` means with probability ``alpha``
    (:data:`PEAK_FALSE_ALARM`); each run of bins above that, away from every component, is one line,
    listed at its highest bin. A line
    of amplitude ``A`` in noise of standard deviation ``sigma`` stands ``A^2 N / (6 sigma^2)`` means high.
    """
    alpha = PEAK_FALSE_ALARM if false_alarm is None else false_alarm
    resid = np.asarray(resid, float) - np.mean(resid)
    P = np.abs(np.fft.rfft(resid * np.hanning(resid.size))) ** 2
    f = np.fft.rfftfreq(resid.size, 1.0 / fs)
    in_band = (f >= max(fmin, 2.0 * fs / resid.size)) & (f <= fmax)
    away = in_band & ~_near_components(f, components, fs / resid.size)
    if np.count_nonzero(away) < 8:
        return []
    noise = float(np.mean(P[away])) or 1e-300
    level = math.log(np.count_nonzero(in_band) / alpha)
    over = away & (P > level * noise)
    # one line per run of bins above the level (its side lobes and a hump's ripples are not lines of their own)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], over.view(np.int8), [0]])))
    peaks = [a + int(np.argmax(P[a:b])) for a, b in zip(edges[::2], edges[1::2])]
    return [(float(f[i]), float(P[i] / noise)) for i in peaks]


def _missed_peaks(tf, yf, fs, fmin, fmax, p, n, rejected):
    """Lines of the fit's residual above its noise (:func:`_residual_peaks`) that no component explains.

    Listed only away from every component, fitted or rejected, and when the residual holds at least half
    of the record's power in that bin (the model left the line, rather than a skirt of what it explains).
    """
    if p is None:
        resid = yf
        comps = []
    else:
        c, sig, om, a, b = _unpack(p, n)
        resid = yf - damped_sinusoids(tf, c, sig, om, a, b)
        comps = [(math.hypot(s_, w_) / (2 * math.pi), s_ / max(math.hypot(s_, w_), 1e-300)) for s_, w_ in zip(sig, om)]
    comps += [(r["frequency_hz"], r["damping_ratio"] or 0.0) for r in rejected]
    peaks = _residual_peaks(resid, fs, fmin, fmax, comps)
    if not peaks or p is None:
        return peaks
    w = np.hanning(yf.size)
    P_res = np.abs(np.fft.rfft((resid - resid.mean()) * w)) ** 2
    P_rec = np.abs(np.fft.rfft((yf - yf.mean()) * w)) ** 2
    df = fs / yf.size
    return [(fp, r) for fp, r in peaks if P_res[int(round(fp / df))] >= 0.5 * P_rec[int(round(fp / df))]]


# --------------------------------------------------------------------------
# signal artefacts: clipping, repeated taps, close pairs (issue 23)


def _dominant_frequency(y, fs) -> float:
    """The highest periodogram bin's frequency above two record-resolutions [Hz]."""
    y = np.asarray(y, float) - np.mean(y)
    P = np.abs(np.fft.rfft(y * np.hanning(y.size))) ** 2
    f = np.fft.rfftfreq(y.size, 1.0 / fs)
    ok = f > 2.0 * fs / y.size
    if not ok.any():
        return fs / 4
    return float(f[ok][np.argmax(P[ok])])


def _spectrum(y, fs):
    y = np.asarray(y, float) - np.mean(y)
    n = 1 << int(math.ceil(math.log2(max(4 * y.size, 16))))
    w = np.hanning(y.size)
    Y = np.abs(np.fft.rfft(y * w, n)) * 2.0 / w.sum()
    return np.fft.rfftfreq(n, 1.0 / fs), Y


# --------------------------------------------------------------------------
# references: plain FFT peak, Cramer-Rao bound
