"""Two disjoint frequency bands fitted apart (solver/identification/bands.py, ``identify(bands_apart=True)``):
the decimation filter's gain against the filtered samples of an exponential, the split, and the answer against
the joint fit and against the synthetic record's truth (written here)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.identification import identify
from cablelink.solver.identification.bands import _band_split
from cablelink.solver.identification.spectrum import _decimate, _decimation_gain

FS = 1651.6                                     # the shared real record's rate [Hz]
T = np.arange(int(10.0 * FS)) / FS
#: (natural frequency [Hz], damping ratio, amplitude): a low band to 380 Hz, a high one at 570 Hz
MODES = ((6.6, 0.003, 3.0), (41.4, 0.0015, 1.0), (116.9, 0.0025, 0.5), (230.0, 0.0015, 0.2), (380.0, 0.001, 0.1),
         (570.0, 0.0008, 0.1), (578.0, 0.0006, 0.05))


def decay(f, z, a, ph=0.3):
    wn = 2 * math.pi * f
    return a * np.exp(-z * wn * T) * np.cos(wn * math.sqrt(1 - z * z) * T + ph)


def poles(pairs):
    return np.array([complex(-z * 2 * math.pi * f, 2 * math.pi * f * math.sqrt(1 - z * z)) for f, z in pairs])


@pytest.mark.parametrize("q", [2, 3, 5])
@pytest.mark.parametrize("f, z", [(40.0, 0.01), (0.8 * FS / 2 / 2, 0.002), (120.0, 0.1)])
def test_the_gain_is_what_the_decimation_does_to_an_exponential(q, f, z):
    """``_decimate`` of ``Re[(a - i b) e^{s t}]`` is ``Re[H(s) (a - i b) e^{s t}]`` at the kept samples."""
    s = poles([(f, z)])[0]
    amp = 0.7 - 0.4j
    y = (amp * np.exp(s * T)).real
    out, got_q = _decimate(y, FS, None, q=q)
    kept = T[12 * q::q][:out.size]
    want = (_decimation_gain(s, FS, q)[0] * amp * np.exp(s * kept)).real
    assert got_q == q and out.size == kept.size
    assert np.max(np.abs(out - want)) < 1e-9 * np.max(np.abs(y))


def test_the_split_is_at_the_gap_and_none_without_one():
    ps = poles([(f, z) for f, z, _ in MODES])
    q, j = _band_split(ps, FS)
    # at one of the two gaps (230 | 380 Hz or 380 | 570 Hz), every low pole kept and every high one stopped
    assert j in (4, 5) and q >= 2
    assert np.abs(_decimation_gain(ps[:j], FS, q)).min() >= 0.5
    assert np.abs(_decimation_gain(ps[j:], FS, q)).max() <= 1e-3
    # evenly spread poles: no split pays
    assert _band_split(poles([(f, 0.002) for f in np.linspace(50.0, 700.0, 8)]), FS) is None


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bands_apart_give_the_joint_fits_modes_within_their_standard_errors(seed):
    y = sum(decay(*m) for m in MODES) + 0.01 * np.random.default_rng(seed).standard_normal(T.size)
    joint = identify(T, y, segments=False, find_start=False, taps=False)
    apart = identify(T, y, segments=False, find_start=False, taps=False, bands_apart=True)
    assert len(apart.structural) == len(joint.structural) == len(MODES)
    for mj, ma, (f, z, _) in zip(joint.structural, apart.structural, MODES):
        assert abs(ma.frequency_hz - mj.frequency_hz) < mj.frequency_se_hz
        assert abs(ma.damping_ratio - mj.damping_ratio) < mj.damping_se
        assert 0.8 < ma.frequency_se_hz / mj.frequency_se_hz < 1.25
        assert abs(ma.frequency_hz - f) < 4 * ma.frequency_se_hz and abs(ma.damping_ratio - z) < 4 * ma.damping_se
        assert abs(ma.amplitude / mj.amplitude - 1) < 4 * mj.amplitude_se / mj.amplitude


@pytest.mark.slow
def test_bands_apart_standard_errors_match_the_spread_over_30_seeds():
    """Monte Carlo: over 30 noise seeds the spread of each frequency and damping ratio against the mean reported
    standard error; for a correct standard error the ratio is ``sqrt(chi2_29 / 29)``, within its 1e-4 and
    1 - 1e-4 quantiles (0.55, 1.51) for each of the 14 estimates."""
    from scipy.stats import chi2

    lo, hi = (math.sqrt(chi2.ppf(p, 29) / 29) for p in (1e-4, 1 - 1e-4))
    clean = sum(decay(*m) for m in MODES)
    est = []
    for seed in range(30):
        y = clean + 0.01 * np.random.default_rng(100 + seed).standard_normal(T.size)
        ident = identify(T, y, segments=False, find_start=False, taps=False, bands_apart=True)
        assert len(ident.structural) == len(MODES)
        est.append([(m.frequency_hz, m.frequency_se_hz, m.damping_ratio, m.damping_se) for m in ident.structural])
    est = np.array(est)
    for k in range(len(MODES)):
        for value, se in ((0, 1), (2, 3)):
            ratio = est[:, k, value].std(ddof=1) / est[:, k, se].mean()
            assert lo < ratio < hi, (MODES[k], value, ratio)
