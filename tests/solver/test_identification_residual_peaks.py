"""The residual-peak rule (issue 23): a line the fit left in its residual is listed, noise and a mode's own
misfit are not. Truths written here: the line's frequency and size against the noise (a Hann periodogram
line of amplitude A in white noise of standard deviation sigma stands A^2 N / (6 sigma^2) means high)."""
from __future__ import annotations

import math

import numpy as np

from cablelink.solver.identification import identify
from cablelink.solver.identification.pipeline import _whole_record_fit
from cablelink.solver.identification.spectrum import _residual_peaks

FS = 400.0
FREQS, ZETAS, AMPS = (6.5, 41.0), (0.004, 0.002), (1.0, 0.1)


def decay(t):
    out = np.zeros_like(t)
    for f, z, a in zip(FREQS, ZETAS, AMPS):
        wn = 2 * math.pi * f
        out += a * np.exp(-z * wn * t) * np.cos(wn * math.sqrt(1 - z * z) * t)
    return out


def decay_poles():
    wn = 2 * math.pi * np.array(FREQS)
    return -np.array(ZETAS) * wn + 1j * wn * np.sqrt(1 - np.array(ZETAS) ** 2)


def residual_listings(rejected):
    return [r["frequency_hz"] for r in rejected if r.get("peak_to_floor") is not None]


def test_a_line_the_model_left_is_listed_and_noise_alone_lists_none():
    """The fit is given the decay's two poles only (the line is unmodelled): the line at 97 Hz, 40 means above
    the noise (A^2 N / 6 sigma^2), is listed, alone; the same record without it lists nothing."""
    t = np.arange(int(20 * FS)) / FS
    sigma = 1e-3
    amp = sigma * math.sqrt(6 * 40 / t.size)
    line = amp * np.sin(2 * math.pi * 97.0 * t)
    for seed in range(4):
        noise = np.random.default_rng(seed).normal(0, sigma, t.size)
        *_, rejected = _whole_record_fit(t, decay(t) + noise + line, FS, 0.0, 180.0, decay_poles())
        listed = residual_listings(rejected)
        assert len(listed) == 1 and abs(listed[0] - 97.0) < 2 * FS / t.size, listed
        *_, rejected = _whole_record_fit(t, decay(t) + noise, FS, 0.0, 180.0, decay_poles())
        assert residual_listings(rejected) == []


def test_the_rule_holds_its_false_alarm_rate_on_noise_and_misses_a_line_below_it():
    rng = np.random.default_rng(3)
    alarms = sum(bool(_residual_peaks(rng.normal(0, 1, 4000), FS, 0.0, 180.0, false_alarm=0.05)) for _ in range(80))
    assert alarms <= 11                              # binomial(80, <= 0.05): mean 4, P(> 11) < 1e-3
    t = np.arange(4000) / FS
    line = math.sqrt(6 * 60 / t.size) * np.sin(2 * math.pi * 123.0 * t)     # 60 means: ln(K / 0.01) = 11.8
    found = _residual_peaks(rng.normal(0, 1, t.size) + line, FS, 0.0, 180.0)
    assert [round(f) for f, _ in found] == [123]
    assert not _residual_peaks(rng.normal(0, 1, t.size) + line / 4, FS, 0.0, 180.0)     # 3.75 means: noise


def test_a_modes_misfit_is_not_listed_but_a_line_beside_it_is():
    """A mode whose frequency moves with its amplitude (+0.5 % as it decays) leaves a hump of misfit around it
    far above the noise: not a line to look at (the mode's own flag says it). A line at 30 Hz, 60 dB below the
    mode and 10 times the noise's standard deviation, is."""
    t = np.arange(int(20 * FS)) / FS
    f0, zeta, sigma = 10.0, 0.004, 1e-4
    env = np.exp(-zeta * 2 * math.pi * f0 * t)
    f_inst = f0 * (1 + 0.005 * (1 - env**2))
    phase = 2 * math.pi * np.concatenate([[0.0], np.cumsum(0.5 * (f_inst[1:] + f_inst[:-1]) / FS)])
    y = env * np.cos(phase) + np.random.default_rng(5).normal(0, sigma, t.size)
    wn = 2 * math.pi * f0
    *_, rejected = _whole_record_fit(t, y, FS, 0.0, 180.0, np.array([complex(-zeta * wn, wn)]))
    assert residual_listings(rejected) == []
    line = 10 * sigma * np.sin(2 * math.pi * 30.0 * t)
    *_, rejected = _whole_record_fit(t, y + line, FS, 0.0, 180.0, np.array([complex(-zeta * wn, wn)]))
    listed = residual_listings(rejected)
    assert len(listed) == 1 and abs(listed[0] - 30.0) < 0.2, listed


def test_identify_on_a_decay_in_noise_lists_no_residual_peak():
    t = np.arange(int(20 * FS)) / FS
    for seed in range(3):
        y = decay(t) + np.random.default_rng(10 + seed).normal(0, 1e-3, t.size)
        ident = identify(t, y, fmax=180.0)
        assert residual_listings(ident.rejected) == []
        assert sorted(round(m.frequency_hz, 1) for m in ident.structural) == [6.5, 41.0]
