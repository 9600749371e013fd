"""Signal artefacts of a record: where the decay starts, clipping, repeated taps (found and combined)."""
from __future__ import annotations

import math

import numpy as np

from ..parameters import ParameterError
from .constants import CLIP_PEAKS, CLIP_RUN, TAP_BLOCK_PERIODS, TAP_MIN_LEVEL, TAP_QUIET, TAP_QUIET_BLOCKS, TAP_RISE
from .results import Mode
from .spectrum import _dominant_frequency


def find_tap(y, fs) -> int:
    """Index where the free decay begins in a record that starts before the tap (0 if it does not).

    The record is cut in 400 blocks; it *starts before the tap* when its first
    :data:`TAP_QUIET_BLOCKS` blocks are quiet: rms about the record's median
    (a decay ends at the offset, where the record waited before the tap)
    below :data:`TAP_QUIET` of the loudest block's. Several blocks, because a
    decay that starts at a zero crossing is briefly small. The tap is the first
    sample after the quiet blocks more than 5 pre-tap standard deviations off
    the pre-tap level; the decay is taken from the largest excursion within
    two blocks of it, plus 1 ms for the hammer's contact.
    """
    y = np.asarray(y, float)
    n = y.size
    B = max(8, n // 400)
    nb = n // B
    if nb < 2 * TAP_QUIET_BLOCKS:
        return 0
    base = float(np.median(y))
    blocks = (y[:nb * B] - base).reshape(nb, B)
    rms = np.sqrt(np.mean(blocks**2, axis=1))
    m = int(np.argmax(rms))
    if m < TAP_QUIET_BLOCKS or np.any(rms[:TAP_QUIET_BLOCKS] >= TAP_QUIET * rms[m]):
        return 0
    loud = int(np.flatnonzero(rms > TAP_QUIET * rms[m])[0])
    quiet = max(loud - 1, 1)
    level = float(np.median(y[:quiet * B]))
    sd = float(np.std(y[:quiet * B])) or float(rms[0]) or 1e-300
    lo = (quiet - 1) * B
    dev = np.abs(y[lo:] - level)
    over = np.flatnonzero(dev > 5.0 * sd)
    if over.size == 0:
        return 0
    i0 = lo + int(over[0])
    hi = min(n, i0 + 2 * B)
    peak = i0 + int(np.argmax(np.abs(y[i0:hi] - level)))
    return int(min(peak + max(2, int(round(1e-3 * fs))), n - 16))


def find_clipping(y, clip_range=None) -> dict | None:
    """The clipped samples of a record: ``{"count", "first", "last", "low", "high"}`` (indices), or None.

    A sample is clipped when it lies on a rail: at or beyond ``clip_range``
    ``(low, high)`` when given (an ADXL345's +-16 g, an ADC's 0 and 4095),
    else on the record's own extreme value when that value is taken on at
    least :data:`CLIP_PEAKS` separate peaks, one of them a run of
    :data:`CLIP_RUN` equal samples: a converter at its rail repeats its code
    cycle after cycle, while a decay's successive peaks differ (a quantised
    record's highest peak may be a plateau of equal codes, but only once).
    """
    y = np.asarray(y, float)
    if clip_range is not None:
        low, high = float(clip_range[0]), float(clip_range[1])
        on = (y <= low) | (y >= high)
    else:
        low, high = float(y.min()), float(y.max())
        on = np.zeros(y.size, bool)
        for rail in (low, high):
            at = y == rail
            # runs of equal samples on the rail
            edges = np.flatnonzero(np.diff(np.concatenate([[0], at.view(np.int8), [0]])))
            runs = edges[1::2] - edges[::2]
            # a rail: several peaks flattened on one value (a decay's peaks differ), one of them a plateau
            if runs.size >= CLIP_PEAKS and runs.max() >= CLIP_RUN:
                on |= at
    idx = np.flatnonzero(on)
    if idx.size == 0:
        return None
    return {"count": int(idx.size), "first": int(idx[0]), "last": int(idx[-1]), "low": low, "high": high}


def find_taps(y, fs) -> list:
    """``[(start, end), ...]``: the decays of a record of repeated taps (indices; empty for one decay).

    The envelope is the rms over blocks of :data:`TAP_BLOCK_PERIODS` periods
    of the record's dominant frequency (about the median). A new tap is a
    block whose envelope is at least :data:`TAP_RISE` times the minimum of the
    two blocks before it, *and* rises at least :data:`TAP_RISE` times faster
    than the envelope fell into that minimum: a free decay never rises, and the
    beat of a close pair rises out of its null as fast as it fell into it,
    while a tap's rise is sudden after a slow decay. Taps below
    :data:`TAP_MIN_LEVEL` of the loudest block are ignored. The decay is taken
    from the largest excursion in the tap's block and the next.
    """
    y = np.asarray(y, float)
    y = y - np.median(y)
    n = y.size
    B = int(max(8, round(TAP_BLOCK_PERIODS * fs / _dominant_frequency(y, fs))))
    nb = n // B
    if nb < 8:
        return []
    rms = np.sqrt(np.mean(y[:nb * B].reshape(nb, B) ** 2, axis=1))
    top = float(rms.max())
    starts = []
    for k in range(2, nb):
        m = k - 1 if rms[k - 1] <= rms[k - 2] else k - 2
        low = max(float(rms[m]), 1e-300)
        rise = rms[k] / low
        fall = rms[max(m - 2, 0)] / low
        if rise < TAP_RISE or rise < TAP_RISE * fall or rms[k] < TAP_MIN_LEVEL * top:
            continue
        if starts and k - starts[-1] < 3:
            continue
        starts.append(k)
    if not starts:
        return []
    first = int(np.flatnonzero(rms > TAP_MIN_LEVEL * top)[0])
    begin = [first * B + int(np.argmax(np.abs(y[first * B:(first + 2) * B])))]
    for k in starts:
        begin.append(k * B + int(np.argmax(np.abs(y[k * B:(k + 2) * B]))))
    # each decay ends where the block of the next tap's rise begins
    ends = [(k - 1) * B for k in starts] + [n]
    return [(a, b) for a, b in zip(begin, ends) if b > a]


def _combine_taps(parts, starts_s):
    """One list of modes from the decays identified apart: mean, scatter and count per mode.

    Components of the decays are grouped by frequency (within 1 % or four
    combined standard errors of the group's first); per group the frequency and
    damping ratio are the means over the decays, their standard errors the
    larger of the scatter's (``std / sqrt(K)``) and the decays' own
    (``sqrt(sum se^2) / K``); ``n_taps`` is the count ``K`` and
    ``frequency_scatter_hz`` the standard deviation over the decays.
    """
    comps = sorted(((m, i) for i, part in enumerate(parts) for m in part.modes), key=lambda c: c[0].frequency_hz)
    groups = []
    for m, i in comps:
        g = groups[-1] if groups else None
        if g is not None and i not in {j for _, j in g}:
            m0 = g[0][0]
            if abs(m.frequency_hz - m0.frequency_hz) < max(0.01 * m0.frequency_hz,
                                                          4.0 * math.hypot(m.frequency_se_hz, m0.frequency_se_hz)):
                g.append((m, i))
                continue
        groups.append([(m, i)])
    modes = []
    for g in groups:
        ms = [m for m, _ in g]
        K = len(ms)
        f = np.array([m.frequency_hz for m in ms])
        z = np.array([m.damping_ratio for m in ms])
        if K == 1:
            modes.append(Mode(**{**ms[0].__dict__, "n_taps": 1, "harmonic_of": None, "harmonic_order": None}))
            continue
        fse = max(float(np.std(f, ddof=1)) / math.sqrt(K), math.sqrt(sum(m.frequency_se_hz**2 for m in ms)) / K)
        zse = max(float(np.std(z, ddof=1)) / math.sqrt(K), math.sqrt(sum(m.damping_se**2 for m in ms)) / K)
        strongest = max(ms, key=lambda m: m.amplitude)
        modes.append(Mode(**{**strongest.__dict__, "frequency_hz": float(np.mean(f)), "frequency_se_hz": fse,
                             "damping_ratio": float(np.mean(z)), "damping_se": zse,
                             "frequency_scatter_hz": float(np.std(f, ddof=1)), "n_taps": K,
                             "amplitude_dependent": any(m.amplitude_dependent for m in ms),
                             "harmonic_of": None, "harmonic_order": None,
                             "close_to_hz": ()}))
    info = {"count": len(parts), "starts_s": list(starts_s),
            "frequencies_hz": [[m.frequency_hz for m in p.structural] for p in parts]}
    return modes, info


def _leave_out_clipped(t, y, lo, hi, fs, clip_range, label):
    """The clipped span of the decay ``y[lo:hi]`` (:func:`find_clipping`) and where the analysis resumes.

    A free decay is largest at its start, so clipping is there: the analysis
    resumes 1 ms (at least two samples) after the last clipped sample. Clipped
    samples beyond the first half of the window leave nothing clean to
    identify: refused, naming the record.
    """
    clip = find_clipping(y[lo:hi], clip_range)
    if clip is None:
        return None
    last = lo + clip["last"]
    rails = f"({clip['low']:.6g}, {clip['high']:.6g})"
    if clip["last"] >= 0.5 * (hi - lo):
        raise ParameterError(label, f"{clip['count']} samples clipped on the rails {rails} up to "
                                    f"t = {t[last]:.6g} s, past the first half of the decay: nothing unclipped to "
                                    "identify (record with a smaller excitation or a larger range, or set t_start)")
    resume = min(last + 1 + max(2, int(round(1e-3 * fs))), hi - 16)
    return {"count": clip["count"], "first_s": float(t[lo + clip["first"]]), "last_s": float(t[last]),
            "low": clip["low"], "high": clip["high"], "left_out_s": [float(t[lo]), float(t[resume])],
            "note": f"{clip['count']} samples on the rails {rails} from {t[lo + clip['first']]:.6g} to "
                    f"{t[last]:.6g} s left out", "resume": int(resume)}
