"""Identification of records as students make them (issue 23 items 2 and 4): a dominant mode, repeated
taps, clipping, close pairs.

The records are sums of damped sines written here (the truth is the frequencies the test chose, not anything
the identification computed), with white noise; the peak threshold is checked against its own false-alarm
rate on pure noise.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.identification import find_clipping, identify, spectral_peaks
from cablelink.solver.parameters import ParameterError

FS = 1000.0


def decay(t, freqs, zetas, amps):
    """``sum A e^{-zeta w t} sin(w_d t)`` for ``t >= 0``, zero before (the test's own model)."""
    out = np.zeros_like(t)
    for f, z, a in zip(freqs, zetas, amps):
        wn = 2 * math.pi * f
        tt = np.maximum(t, 0.0)
        out += np.where(t >= 0, a * np.exp(-z * wn * tt) * np.sin(wn * math.sqrt(1 - z * z) * tt), 0.0)
    return out


def near(modes, f, k=5.0):
    """The mode within k standard errors (and 0.5 %) of f, or None."""
    best = [m for m in modes if abs(m.frequency_hz - f) < max(k * m.frequency_se_hz, 1e-6 * f) and
            abs(m.frequency_hz / f - 1) < 5e-3]
    return best[0] if best else None


@pytest.mark.parametrize("dominance_db", [20.0, 30.0, 40.0])
def test_a_mode_dominant_by_20_to_40_db_and_the_weak_ones_are_identified(dominance_db):
    t = np.arange(int(8 * FS)) / FS
    weak = 10 ** (-dominance_db / 20)
    freqs, zetas = [8.0, 47.0, 131.0], [0.01, 0.005, 0.004]
    y = decay(t, freqs, zetas, [1e-3, 1e-3 * weak, 1e-3 * weak]) + np.random.default_rng(1).normal(0, 3e-3 * weak * 1e-3,
                                                                                                    t.size)
    ident = identify(t, y)
    for f in freqs:
        assert near(ident.structural, f) is not None, (f, [m.frequency_hz for m in ident.modes])


def test_a_fundamental_ten_times_every_other_peak_in_acceleration():
    t = np.arange(int(8 * FS)) / FS
    freqs, zetas = [6.5, 41.0, 115.0, 225.0], [0.003, 0.002, 0.003, 0.003]
    # acceleration amplitudes 1 : 0.1 : 0.1 : 0.1 (the spectrum's peaks, up to their damping)
    acc = np.array([1.0, 0.1, 0.1, 0.1])
    y = decay(t, freqs, zetas, -acc)
    y = y + np.random.default_rng(2).normal(0, 2e-3, t.size)
    ident = identify(t, y, quantity="acceleration")
    assert near(ident.structural, 6.5) is not None
    assert ident.structural[0].amplitude == max(m.amplitude for m in ident.structural)
    for f in freqs[1:]:
        assert near(ident.structural, f) is not None, f


def test_the_fundamental_of_a_record_plucked_twice_is_never_lost():
    """Two plucks 10 s apart: without tap detection the order+2/+4 test dropped the 8 Hz pole at the chosen
    order although it is stable at the low ones; it must be identified or rejected with a reason."""
    t = np.arange(int(20 * FS)) / FS
    y = decay(t, [8.0, 50.0], [0.01, 0.005], [1e-3, 1e-4]) + decay(t - 10.0, [8.0, 50.0], [0.01, 0.005], [1e-3, 1e-4])
    y = y + np.random.default_rng(0).normal(0, 1e-6, t.size)
    ident = identify(t, y, taps=False)
    found = [m.frequency_hz for m in ident.modes] + [r["frequency_hz"] for r in ident.rejected]
    assert any(abs(f / 8.0 - 1) < 5e-3 for f in found), found


def test_the_peak_threshold_holds_its_false_alarm_rate_on_noise_and_finds_a_line():
    rng = np.random.default_rng(3)
    alarms = sum(bool(spectral_peaks(rng.normal(0, 1, 4000), FS, 0.0, 450.0, false_alarm=0.05)) for _ in range(80))
    # binomial(80, <= 0.05): mean 4, P(> 11) < 1e-3
    assert alarms <= 11
    # a line of amplitude A in unit noise: Hann periodogram (A N / 4)^2 against the noise's mean 3 N / 8, i.e.
    # A^2 N / 6 = 60 times the mean (the threshold: ln(K / 0.01) / ln 2 = 17.5 medians = 12 means)
    t = np.arange(4000) / FS
    line = math.sqrt(6 * 60 / t.size) * np.sin(2 * math.pi * 123.0 * t)
    peaks = spectral_peaks(rng.normal(0, 1, t.size) + line, FS, 0.0, 450.0)
    assert any(abs(f - 123.0) < 0.5 for f, _ in peaks)
    assert not spectral_peaks(rng.normal(0, 1, t.size) + line / 4, FS, 0.0, 450.0)    # 3.75 means: noise


def test_five_plucks_one_second_apart_are_one_mode_from_five_decays():
    t = np.arange(int(6 * FS)) / FS
    y = sum(decay(t - k, [20.0, 120.0], [0.02, 0.01], [1e-3 * (1 - 0.1 * k), 1e-4]) for k in range(5))
    y = y + np.random.default_rng(4).normal(0, 1e-6, t.size)
    ident = identify(t, y)
    assert ident.taps is not None and ident.taps["count"] == 5
    assert np.allclose(ident.taps["starts_s"], np.arange(5) + ident.taps["starts_s"][0], atol=0.05)
    below_60 = [m for m in ident.structural if m.frequency_hz < 60]
    assert len(below_60) == 1, [m.frequency_hz for m in ident.modes]     # not a comb 1 Hz apart
    m = below_60[0]
    assert m.n_taps == 5 and abs(m.frequency_hz - 20.0) < max(5 * m.frequency_se_hz, 1e-5)
    assert near(ident.structural, 120.0) is not None
    assert identify(t[:900], y[:900]).taps is None           # one decay: no taps


def test_clipped_samples_are_left_out_with_a_note():
    t = np.arange(int(8 * FS)) / FS
    clean = decay(t, [20.0, 120.0], [0.01, 0.005], [1e-3, 1e-4])
    y = clean + np.random.default_rng(5).normal(0, 1e-6, t.size)
    clipped = np.clip(y, -6e-4, 6e-4)
    ident = identify(t, clipped)
    assert ident.clipped is not None and ident.clipped["count"] == int(np.sum(np.abs(clipped) >= 6e-4))
    last = t[np.flatnonzero(np.abs(clipped) >= 6e-4)[-1]]
    assert ident.clipped["last_s"] == pytest.approx(last) and ident.window_s[0] > last
    assert near(ident.structural, 20.0) is not None and near(ident.structural, 120.0) is not None
    stated = identify(t, y, clip_range=(-6e-4, 6e-4))
    assert stated.clipped is not None and stated.window_s[0] > last
    assert identify(t, y).clipped is None
    # a 12-bit converter's codes of a clean decay: its highest peak is a plateau of equal codes, but once
    tq = np.arange(int(8 * 4000.0)) / 4000.0
    codes = np.round(2048 + 1500 * decay(tq, [8.0], [0.003], [1.0]) + np.random.default_rng(6).normal(0, 0.3, tq.size))
    assert find_clipping(codes) is None
    assert find_clipping(np.clip(codes, 1048, 3048)) is not None


def test_a_record_clipped_throughout_is_refused_naming_it():
    t = np.arange(int(4 * FS)) / FS
    y = np.clip(decay(t, [20.0], [0.001], [1e-3]), -1e-4, 1e-4)
    with pytest.raises(ParameterError, match="clipped"):
        identify(t, y, label="ruler.csv")


def test_a_close_pair_is_flagged_and_a_separate_mode_is_not():
    t = np.arange(int(8 * FS)) / FS
    y = decay(t, [20.0, 61.16, 62.87], [0.01, 0.01, 0.01], [1e-3, 1e-3, 8e-4])
    ident = identify(t, y + np.random.default_rng(7).normal(0, 1e-6, t.size))
    a, b, c = near(ident.modes, 20.0), near(ident.modes, 61.16), near(ident.modes, 62.87)
    assert a is not None and b is not None and c is not None
    assert any(abs(x - c.frequency_hz) < 1e-9 for x in b.close_to_hz)
    assert any(abs(x - b.frequency_hz) < 1e-9 for x in c.close_to_hz)
    assert a.close_to_hz == ()


def test_a_damping_that_falls_with_the_amplitude_is_one_mode_flagged():
    """Air drag ``c |v| v`` on a 20 Hz oscillator (integrated here): the equivalent damping ratio falls with
    the amplitude; a linear one of the same frequency is not flagged."""
    from scipy.integrate import solve_ivp

    t = np.arange(int(10 * FS)) / FS
    w0, z0 = 2 * math.pi * 20.0, 0.002
    rng = np.random.default_rng(8)
    for drag, flagged in ((40.0, True), (0.0, False)):
        sol = solve_ivp(lambda _, u: [u[1], -2 * z0 * w0 * u[1] - drag * abs(u[1]) * u[1] - w0**2 * u[0]],
                        (0.0, t[-1]), [0.0, 1e-3 * w0], t_eval=t, rtol=1e-10, atol=1e-14)
        ident = identify(t, sol.y[0] + rng.normal(0, 1e-7, t.size))
        near_20 = [m for m in ident.structural if abs(m.frequency_hz / 20.0 - 1) < 0.1]
        assert len(near_20) == 1, [m.frequency_hz for m in ident.modes]
        assert near_20[0].amplitude_dependent is flagged
        assert ("damping" in near_20[0].amplitude_dependence) is flagged


def test_a_stated_clip_range_in_adc_counts_reaches_the_identification_through_the_manifest(tmp_path):
    """``clip_range = [low, high]`` in the file's units (a 10-bit converter's counts 0 and 1023, before
    ``signal_scale``): its rails, scaled to SI, leave the clipped start out. Without the key the same counts,
    clipped on few peaks (fewer than the rails found by themselves need), are analysed whole."""
    from cablelink.solver.calibration import measured_records
    from cablelink.solver.records import load_manifest

    fs, scale = 2000.0, 2e-6                                 # metres per count
    t = np.arange(int(6 * fs)) / fs
    counts = np.round(512 + decay(t, [20.0], [0.02], [1.0]) * 560 + np.random.default_rng(8).normal(0, 0.4, t.size))
    clipped = np.clip(counts, 0, 1023)
    rails = np.flatnonzero((clipped == 0) | (clipped == 1023))
    assert rails.size > 0 and find_clipping(clipped) is None      # two flattened peaks: too few to be found alone
    (tmp_path / "adc.csv").write_text("time_s,counts\n" + "\n".join(f"{a:.6f},{b:.0f}" for a, b in zip(t, clipped)))
    base = ('[params]\ncables = false\nEI = 0.31\nrho = 0.39\nL = 0.3\nmp = 0.0\nJp = 0.0\n[[record]]\n'
            f'name = "adc"\nfile = "adc.csv"\nsignal_column = "counts"\nsignal_scale = {scale}\n')
    (tmp_path / "stated.toml").write_text(base + "clip_range = [0, 1023]\n")
    (rec,) = load_manifest(tmp_path / "stated.toml").records
    assert rec.clip_range == pytest.approx((0.0, 1023 * scale))
    (ident,) = [m.identification for m in measured_records(load_manifest(tmp_path / "stated.toml"))]
    assert ident.clipped is not None and ident.clipped["count"] == rails.size
    assert ident.window_s[0] > t[rails[-1]]
    (tmp_path / "unstated.toml").write_text(base)
    (plain,) = [m.identification for m in measured_records(load_manifest(tmp_path / "unstated.toml"))]
    assert plain.clipped is None
    (tmp_path / "bad.toml").write_text(base + "clip_range = [1023, 0]\n")
    with pytest.raises(ParameterError, match="clip_range"):
        load_manifest(tmp_path / "bad.toml")
