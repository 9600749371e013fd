"""The steps of :func:`identify` (solver/identification/pipeline.py, segments.py), each alone, on synthetic
signals whose truth is written here: the samples, the poles, the window's indices, the band's top, the
amplitude dependence that was put in."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.identification.constants import MAX_IDENT_SAMPLES, MIN_AMPLITUDE_SNR
from cablelink.solver.identification.pipeline import (
    _analysis_window, _band, _checked_record, _decimated, _initial_poles, _keep_most_significant, _offset,
    _start_of_decay, _whole_record_fit,
)
from cablelink.solver.identification.results import Mode
from cablelink.solver.identification.segments import _modes_from_segments
from cablelink.solver.parameters import ParameterError


def decay(t, freqs, zetas, amps, phases=None):
    """Damped cosines with natural frequencies ``freqs`` [Hz] and damping ratios ``zetas`` (the test's model)."""
    out = np.zeros_like(t)
    phases = np.zeros(len(freqs)) if phases is None else phases
    for f, z, a, ph in zip(freqs, zetas, amps, phases):
        wn = 2 * math.pi * f
        out += a * np.exp(-z * wn * t) * np.cos(wn * math.sqrt(1 - z * z) * t + ph)
    return out


def test_checked_record_names_what_is_wrong():
    t = np.arange(100) / 100.0
    assert _checked_record(t.tolist(), np.sin(t).tolist(), label="r", quantity="velocity", max_modes=3)[0].dtype == float
    with pytest.raises(ParameterError, match="quantity"):
        _checked_record(t, t, label="r", quantity="jerk", max_modes=3)
    with pytest.raises(ParameterError, match="max_modes"):
        _checked_record(t, t, label="r", quantity="velocity", max_modes=0)
    bad = t.copy()
    bad[5] = np.nan
    with pytest.raises(ParameterError, match="^rec"):
        _checked_record(t, bad, label="rec", quantity="velocity", max_modes=3)


def test_analysis_window_holds_the_samples_of_the_stated_times():
    step = 1e-3
    t = 2.0 + step * np.arange(1000)              # 2.000 ... 2.999 s
    assert _analysis_window(t, step, None, None) == (0, 1000)
    lo, hi = _analysis_window(t, step, 2.1, 2.2)
    assert (lo, hi) == (100, 201)                 # t[100] = 2.1 s and t[200] = 2.2 s both in
    assert _analysis_window(t, step, 2.0 - 0.4 * step, None)[0] == 0    # within half a step: the first sample
    with pytest.raises(ParameterError, match="t_start"):
        _analysis_window(t, step, 1.9, None)
    with pytest.raises(ParameterError, match="t_end"):
        _analysis_window(t, step, None, 3.5)
    with pytest.raises(ParameterError, match="fewer than 16"):
        _analysis_window(t, step, 2.1, 2.105)


def test_start_of_decay_is_after_the_quiet_lead_in_and_after_the_clipped_span():
    """A decay struck at 1.5 s after a quiet second and a half starts there (plus the hammer's 1 ms); the same
    decay clipped at +-0.6 starts after its last clipped sample, and says what was left out."""
    fs = 1000.0
    t = np.arange(int(6 * fs)) / fs
    struck = 1.5
    rng = np.random.default_rng(2)
    y = np.where(t >= struck, decay(t - struck, [12.0], [0.01], [1.0], [math.pi / 2]), 0.0)
    y = y + rng.normal(0, 1e-4, t.size)
    lo, tap, clipped = _start_of_decay(t, y, 0, t.size, fs, find_start=True, clip_range=None, label="r")
    assert clipped is None and tap is not None and struck <= tap <= struck + 0.03 and t[lo] == tap
    assert _start_of_decay(t, y, 0, t.size, fs, find_start=False, clip_range=None, label="r")[:2] == (0, None)
    clip = np.clip(y, -0.6, 0.6)
    last_clipped = float(t[np.flatnonzero(np.abs(clip) >= 0.6)[-1]])
    lo, tap, clipped = _start_of_decay(t, clip, 0, t.size, fs, find_start=False, clip_range=(-0.6, 0.6), label="r")
    assert clipped is not None and clipped["last_s"] == pytest.approx(last_clipped)
    assert last_clipped < t[lo] <= last_clipped + 0.003 and "resume" not in clipped


def test_band_top_is_above_the_highest_mode_of_a_long_record():
    fs = 2000.0
    t = np.arange(MAX_IDENT_SAMPLES + 10000) / fs
    rng = np.random.default_rng(4)
    y = decay(t, [37.0, 80.0], [0.01, 0.01], [1.0, 0.3]) + rng.normal(0, 1e-3, t.size)
    fmin, fmax, auto = _band(y, fs, None, None)
    # 1.3 x the highest peak (80 Hz, or a bin of its skirt) plus three bins: above the mode, not far
    assert auto and fmin == 0.0 and 1.3 * 80.0 < fmax < 1.5 * 80.0
    # a short record is not decimated: its band is 0.45 fs; a stated fmax above Nyquist stops there
    assert _band(y[:4000], fs, 0.0, None)[1] == pytest.approx(0.45 * fs)
    assert _band(y, fs, 0.0, 5000.0) == (0.0, 1000.0, False)
    with pytest.raises(ParameterError, match="fmin"):
        _band(y, fs, 300.0, 200.0)


def test_decimated_samples_are_the_decay_at_their_stated_times():
    """A zero-phase filter keeps a damped sinusoid in the pass band as it is: the kept samples equal the
    analytic decay at the times the step returns (a wrong time offset of one input step shows as 3e-2)."""
    fs = 4000.0
    t = 0.5 + np.arange(40000) / fs
    y = decay(t - 0.5, [20.0], [0.01], [1.0], [0.3]) + 0.25
    td, yd, fsd, q = _decimated(t, y, fs, 100.0)
    assert q == 10 and fsd == pytest.approx(400.0)
    assert np.allclose(np.diff(td), 1.0 / fsd)
    truth = decay(td - 0.5, [20.0], [0.01], [1.0], [0.3]) + 0.25
    assert np.max(np.abs(yd - truth)) < 2e-3
    # a record that is short enough is passed through
    t2, y2, fs2, q2 = _decimated(t[:1000], y[:1000], fs, 100.0)
    assert q2 == 1 and fs2 == fs and np.array_equal(t2, t[:1000]) and np.array_equal(y2, y[:1000])


def test_initial_poles_are_the_decays_poles():
    fs = 200.0
    t = np.arange(2000) / fs
    freqs, zetas = [5.0, 12.0], [0.01, 0.02]
    y = decay(t, freqs, zetas, [1.0, 0.5], [0.2, 1.0]) + np.random.default_rng(1).normal(0, 1e-4, t.size)
    poles, used, stab = _initial_poles(y, fs, None, 0.0, 90.0)
    f = np.abs(poles) / (2 * math.pi)
    z = -poles.real / np.abs(poles)
    assert f.size == 2 and used >= 4 and stab
    assert np.allclose(f, freqs, rtol=1e-4) and np.allclose(z, zetas, rtol=2e-2)
    # the band is respected
    assert np.allclose(np.abs(_initial_poles(y, fs, None, 8.0, 90.0)[0]) / (2 * math.pi), [12.0], rtol=1e-4)


def test_whole_record_fit_from_rough_poles_finds_the_truth_within_its_standard_errors():
    fs = 200.0
    t = np.arange(4000) / fs
    freqs, zetas, sigma = np.array([3.0, 7.5]), np.array([0.02, 0.01]), 2e-3
    rng = np.random.default_rng(7)
    y = decay(t, freqs, zetas, [1.0, 0.2], [0.5, 2.0]) + 0.1 + rng.normal(0, sigma, t.size)
    wn = 2 * math.pi * freqs * 1.01                  # 1 % off, damping 50 % off
    poles = -1.5 * zetas * wn + 1j * wn
    ms, p, cov, rss, rejected = _whole_record_fit(t, y, fs, 0.0, 90.0, poles)
    assert len(ms) == 2 and not rejected
    for m, f, z in zip(ms, freqs, zetas):
        assert abs(m.frequency_hz - f) < 4 * m.frequency_se_hz
        assert abs(m.damping_ratio - z) < 4 * m.damping_se
    offset, offset_se = _offset(p, cov, y)
    assert abs(offset - 0.1) < 4 * offset_se
    assert math.sqrt(rss / (t.size - 9)) == pytest.approx(sigma, rel=0.05)
    assert _offset(None, None, np.array([1.0, 3.0])) == pytest.approx((2.0, 1.0 / math.sqrt(2.0)))


def _mode(f, snr):
    return Mode(frequency_hz=f, frequency_se_hz=1e-3, damping_ratio=0.01, damping_se=1e-4, amplitude=snr * 1e-6,
                amplitude_se=1e-6)


def test_keep_most_significant_keeps_the_highest_amplitude_over_standard_error():
    rejected: list = []
    kept = _keep_most_significant([_mode(1.0, 10.0), _mode(2.0, 50.0), _mode(3.0, 5.0)], 2, rejected)
    assert sorted(m.frequency_hz for m in kept) == [1.0, 2.0]
    assert [(r["frequency_hz"], r["reason"]) for r in rejected] == [(3.0, "beyond max_modes = 2")]
    assert rejected[0]["snr"] == pytest.approx(5.0)
    assert len(_keep_most_significant([_mode(1.0, 10.0)], 2, rejected)) == 1 and len(rejected) == 1


def _whole_fit_modes(t, y, fs, f0, z0):
    wn = 2 * math.pi * f0
    ms, *_ = _whole_record_fit(t, y, fs, 0.0, 0.45 * fs, np.array([complex(-z0 * wn, wn)]))
    return ms


def test_segments_flag_a_frequency_that_moves_with_the_amplitude_and_not_a_constant_one():
    """A decay whose frequency rises by 1 % as its amplitude falls (a softening spring, written here as the
    phase's integral) is flagged in frequency; the same decay at one frequency is not, and its segments
    agree with the truth."""
    fs, f0, zeta = 200.0, 10.0, 0.004
    t = np.arange(int(40 * fs)) / fs
    env = np.exp(-zeta * 2 * math.pi * f0 * t)
    rng = np.random.default_rng(11)
    noise = rng.normal(0, 1e-4, t.size)
    steady = env * np.cos(2 * math.pi * f0 * t) + noise
    f_inst = f0 * (1.0 + 0.01 * (1.0 - env**2))
    phase = 2 * math.pi * np.concatenate([[0.0], np.cumsum(0.5 * (f_inst[1:] + f_inst[:-1]) / fs)])
    moving = env * np.cos(phase) + noise
    for y, expect in ((steady, False), (moving, True)):
        ms = _whole_fit_modes(t, y, fs, f0, zeta)
        new, backbone, info = _modes_from_segments(t, y, ms, fs, 0.0, 90.0, "displacement")
        assert info is not None and info["count"] >= 3 and len(backbone) >= 1
        bb = backbone[0]
        assert bb["amplitude_dependent"] is expect
        flagged = [m for m in new if m.amplitude_dependent]
        assert bool(flagged) is expect
        if expect:
            assert "frequency" in flagged[0].amplitude_dependence
            # each segment's frequency is one the signal has within the segment (within 4 standard errors),
            # and the first one's is below the last one's by most of the 1 % swing
            for f_seg, se, mid in zip(bb["frequency_hz"], bb["frequency_se_hz"], bb["t_s"]):
                inside = np.abs(t - mid) <= 0.5 * info["length_s"]
                assert f_inst[inside].min() - 4 * se < f_seg < f_inst[inside].max() + 4 * se
            assert bb["frequency_hz"][-1] - bb["frequency_hz"][0] > 0.3 * 0.01 * f0
        else:
            natural = f0 * math.sqrt(1 + zeta**2)        # the damped frequency is f0, written so above
            assert all(abs(f - natural) < 4 * se for f, se in zip(bb["frequency_hz"], bb["frequency_se_hz"]))
        assert all(m.amplitude / m.amplitude_se > MIN_AMPLITUDE_SNR for m in new)


def test_fit_segment_keeps_the_real_component_and_drops_a_ghost_for_the_later_segments():
    """One segment holding a 10 Hz decay, fitted from two groups' start poles, 10 Hz and a 23 Hz ghost (no
    content there): the ghost is dropped, marked inactive when the caller asks, the 10 Hz one fitted to its
    truth within 4 standard errors."""
    from cablelink.solver.identification.segments import _fit_segment

    fs = 200.0
    t = 3.0 + np.arange(1000) / fs
    y = decay(t - 3.0, [10.0], [0.01], [1.0]) + np.random.default_rng(8).normal(0, 1e-3, t.size)
    f0 = np.array([10.05, 23.0])
    wn = 2 * math.pi * f0
    start = (0.01 * wn, wn, f0, np.array([0.2, 0.2]))
    active = [True, True]
    idx, modes = _fit_segment(t, y, [0, 1], start, 0.0, 90.0, active)
    assert idx == [0] and active == [True, False]
    assert abs(modes[0].frequency_hz - 10.0) < 4 * modes[0].frequency_se_hz          # the natural frequency
    active = [True, True]
    assert _fit_segment(t, y, [0, 1], start, 0.0, 90.0, None)[0] == [0] and active == [True, True]
    # a band that excludes the mode leaves nothing
    assert _fit_segment(t, y, [0], start, 15.0, 90.0, None) == ([], None)
