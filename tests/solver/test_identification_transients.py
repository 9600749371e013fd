"""Short-lived components (solver/identification/transients.py): a hit's transient fitted as a broad damped
sinusoid is rejected with its reason, a real heavily damped mode stays a mode. The truth is written here: the
synthetic decays' poles, the transient's shape (a Gaussian burst, not an exponential), and on the shared real
record the peer's published frequencies (tests/solver/data/usc-steel-cantilever/README.md)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cablelink.solver.identification import identify
from cablelink.solver.identification.constants import MIN_AMPLITUDE_SNR
from cablelink.solver.identification.model import _modes_from
from cablelink.solver.identification.transients import _reject_transients
from cablelink.solver.identification.varpro import fit_damped_sinusoids

FS = 1651.6                                     # the real record's rate [Hz]
T = np.arange(int(10.0 * FS)) / FS              # 10 s, as the peer's segment
#: the long-lived modes: (natural frequency [Hz], damping ratio, amplitude), like the real record's first four
MODES = ((6.6, 0.003, 3.0), (41.4, 0.0015, 1.0), (116.9, 0.0025, 0.5), (230.0, 0.0015, 0.2))
NOISE = 0.01
REAL = Path(__file__).resolve().parent / "data" / "usc-steel-cantilever" / "usc_beam_0-12s.csv"


def decay(f, z, a, ph=0.3):
    wn = 2 * math.pi * f
    return a * np.exp(-z * wn * T) * np.cos(wn * math.sqrt(1 - z * z) * T + ph)


def pole_arrays(pairs):
    """``(sigma, omega_d)`` [1/s, rad/s] of (frequency [Hz], damping ratio) pairs."""
    wn = np.array([2 * math.pi * f for f, _ in pairs])
    z = np.array([z for _, z in pairs])
    return z * wn, wn * np.sqrt(1 - z * z)


def fitted(y, pairs):
    """The whole-record fit from the poles ``pairs``: ``(params, modes)``."""
    sig, om = pole_arrays(pairs)
    p, cov, _ = fit_damped_sinusoids(T, y, sig, om)
    return p, _modes_from(p, cov, len(pairs))


def clean():
    return sum(decay(f, z, a) for f, z, a in MODES)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_hits_transient_fitted_as_a_broad_component_is_rejected_with_its_reason(seed):
    """A Gaussian burst at 140 Hz in the first 20 ms (a hammer's contact: not an exponential) fitted with a fifth
    component: broad (zeta over 10 %) and significant, it would pass every other rule; one decay time later the
    burst is gone, so it is rejected, and the four modes stay."""
    rng = np.random.default_rng(seed)
    burst = np.exp(-(T / 0.01) ** 2) * np.cos(2 * math.pi * 140.0 * T)
    y = clean() + burst + NOISE * rng.standard_normal(T.size)
    p, ms = fitted(y, [(f, z) for f, z, _ in MODES] + [(140.0, 0.14)])
    broad = ms[-1]
    assert broad.damping_ratio > 0.05 and broad.amplitude / broad.amplitude_se > 5 * MIN_AMPLITUDE_SNR
    rejected: list = []
    kept = _reject_transients(T, y, p, ms, rejected)
    assert [round(m.frequency_hz, 1) for m in kept] == [f for f, _, _ in MODES]
    assert len(rejected) == 1 and rejected[0]["frequency_hz"] == broad.frequency_hz
    assert rejected[0]["reason"].startswith("short-lived") and "later" in rejected[0]["reason"]


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("zeta, amplitude", [(0.08, 1.0), (0.12, 0.5), (0.05, 0.1)])
def test_a_heavily_damped_mode_stays_a_mode(seed, zeta, amplitude):
    """A real mode at 150 Hz with zeta 5-12 % (decay times 9-21 ms, as short as the artefacts') is an exponential
    from the start: found again one decay time later, it is kept, at its true frequency within 3 standard errors."""
    rng = np.random.default_rng(seed)
    y = clean() + decay(150.0, zeta, amplitude) + NOISE * rng.standard_normal(T.size)
    p, ms = fitted(y, [(f, z) for f, z, _ in MODES] + [(150.0, zeta)])
    rejected: list = []
    kept = _reject_transients(T, y, p, ms, rejected)
    assert rejected == [] and len(kept) == 5
    damped = kept[-1]
    assert abs(damped.frequency_hz - 150.0) < 3 * damped.frequency_se_hz
    assert abs(damped.damping_ratio - zeta) < 3 * damped.damping_se


def test_a_heavily_damped_mode_stays_a_mode_through_identify():
    rng = np.random.default_rng(7)
    y = clean() + decay(150.0, 0.08, 1.0) + NOISE * rng.standard_normal(T.size)
    ident = identify(T, y, fmax=400.0)
    damped = [m for m in ident.structural if abs(m.frequency_hz - 150.0) < 1.0]
    assert len(damped) == 1 and abs(damped[0].damping_ratio - 0.08) < 3 * damped[0].damping_se
    assert not [r for r in ident.rejected if r["reason"].startswith("short-lived")]


def test_the_real_records_broad_components_are_not_structural_modes():
    """The shared record's first 10 s after the hit, the band found (743 Hz): the broad components the fit made of
    the hit (131 Hz at zeta 12 %, 427 Hz at 6 %; the peer has nothing there) are rejected as short-lived, and the
    three published modes stay, near the peer's values."""
    d = np.loadtxt(REAL, delimiter=",", skiprows=2)
    i0, i1 = np.searchsorted(d[:, 0], [1.105, 11.105])
    ident = identify(d[i0:i1, 0], d[i0:i1, 1], quantity="acceleration", segments=False)
    assert all(m.damping_ratio < 0.05 for m in ident.structural), [(m.frequency_hz, m.damping_ratio)
                                                                     for m in ident.structural]
    short = [r for r in ident.rejected if r["reason"].startswith("short-lived")]
    assert all(r["damping_ratio"] > 0.05 for r in short) and len(short) >= 2
    assert any(120 < r["frequency_hz"] < 140 for r in short) and any(400 < r["frequency_hz"] < 450 for r in short)
    for peer in (6.6188, 41.3777, 116.889):     # the peer's LSCF (README.md); 0.1 %: the two published disagree so
        assert min(abs(m.frequency_hz / peer - 1) for m in ident.structural) < 1e-3


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_lightly_damped_weak_mode_of_a_long_record_is_a_mode_not_a_transient(seed):
    """A 30 s record at 200 Hz (a tapped rig's laser): a 60 Hz mode with zeta 1.5 % decays in 177 ms, under the
    short-lived fraction of the window, but rings 10.6 periods in it: a mode, kept, whatever its refit one decay
    time later shows at its weak amplitude (the unequal-pretension decay of tests/solver/test_pretension_amplitude.py
    lost its fifth mode so, and its calibration was then "explained" on four)."""
    t = np.arange(int(30.0 * 200.0)) / 200.0           # 30 s at 200 Hz
    modes = ((2.6, 0.01, 1.0), (15.8, 0.01, 0.8), (59.8, 0.015, 0.1))
    rng = np.random.default_rng(seed)

    def ring(f, z, a):
        wn = 2 * math.pi * f
        return a * np.exp(-z * wn * t) * np.cos(wn * math.sqrt(1 - z * z) * t + 0.3)

    y = sum(ring(*m) for m in modes) + 0.02 * rng.standard_normal(t.size)
    sig, om = pole_arrays([(f, z) for f, z, _ in modes])
    p, cov, _ = fit_damped_sinusoids(t, y, sig, om)
    ms = _modes_from(p, cov, len(modes))
    weak = ms[-1]
    assert 1.0 / (weak.damping_ratio * 2 * math.pi * weak.frequency_hz) < 0.011 * t[-1]    # short by the fraction
    rejected: list = []
    kept = _reject_transients(t, y, p, ms, rejected)
    assert rejected == [] and len(kept) == 3
    assert abs(kept[-1].frequency_hz - 59.8 * math.sqrt(1 - 0.015**2)) < 3 * kept[-1].frequency_se_hz
