"""Identification of free-decay records against truths the code did not compute.

* the Cramer-Rao bound, computed here from an independent model and a
  finite-difference Fisher matrix (not the identification's Jacobian);
* the FE model's eigenfrequencies (solver.fem), for records it generated;
* the exact period of a bilinear (taut/slack) oscillator integrated here.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from cablelink.solver.fem import fe_frequencies
from cablelink.solver.identification import fft_peak, identify
from cablelink.solver.parameters import Rig
from cablelink.solver.synthetic import free_decay

FS = 200.0
FREQS = np.array([2.724, 6.935, 14.38])
ZETAS = np.array([0.02, 0.01, 0.005])
AMPS = np.array([1e-3, 2e-4, 5e-5])


def signal(t, c, f, z, A, ph):
    """The test's own damped-sinusoid model, parameterised by natural frequency and damping ratio."""
    out = np.full(t.shape, float(c))
    for fk, zk, Ak, pk in zip(f, z, A, ph):
        wn = 2 * math.pi * fk
        out += Ak * np.exp(-zk * wn * t) * np.cos(wn * math.sqrt(1 - zk**2) * t + pk)
    return out


def crb(t, c, f, z, A, ph, sigma):
    """One-sigma Cramer-Rao bounds of f and zeta: Fisher matrix from central differences."""
    theta = np.concatenate([[c], f, z, A, ph])
    n = len(f)

    def model(th):
        return signal(t, th[0], th[1:1 + n], th[1 + n:1 + 2 * n], th[1 + 2 * n:1 + 3 * n], th[1 + 3 * n:])

    J = np.empty((t.size, theta.size))
    for i in range(theta.size):
        h = 1e-6 * max(abs(theta[i]), 1e-3)
        tp, tm = theta.copy(), theta.copy()
        tp[i] += h
        tm[i] -= h
        J[:, i] = (model(tp) - model(tm)) / (2 * h)
    cov = sigma**2 * np.linalg.inv(J.T @ J)
    sd = np.sqrt(np.diag(cov))
    return sd[1:1 + n], sd[1 + n:1 + 2 * n]


def _noisy(t, snr_db, rng, offset=0.05, ph=None):
    ph = rng.uniform(0, 2 * math.pi, 3) if ph is None else ph
    clean = signal(t, offset, FREQS, ZETAS, AMPS, ph)
    sigma = math.sqrt(np.mean((clean - clean.mean()) ** 2) / 10 ** (snr_db / 10))
    return clean + rng.normal(0, sigma, t.size), sigma, ph


@pytest.mark.parametrize("snr_db, duration", [(40.0, 10.0), (20.0, 10.0), (40.0, 2.0)])
def test_frequency_within_1p5_of_cramer_rao(snr_db, duration):
    t = np.arange(int(duration * FS)) / FS
    rng = np.random.default_rng(int(snr_db * 10 + duration))
    ph = np.array([0.3, 1.1, 2.0])
    errs, zerrs = [], []
    for _ in range(30):
        y, sigma, _ = _noisy(t, snr_db, rng, ph=ph)
        ident = identify(t, y)
        f = np.array([m.frequency_hz for m in ident.structural])
        assert f.size == 3, f
        errs.append(f - FREQS)
        zerrs.append(np.array([m.damping_ratio for m in ident.structural]) - ZETAS)
    sd_f, sd_z = crb(t, 0.05, FREQS, ZETAS, AMPS, ph, sigma)
    rmse_f = np.sqrt(np.mean(np.square(errs), axis=0))
    assert np.all(rmse_f < 1.5 * sd_f), (rmse_f / sd_f)
    if snr_db >= 40:
        rmse_z = np.sqrt(np.mean(np.square(zerrs), axis=0))
        assert np.all(rmse_z < 1.5 * sd_z), (rmse_z / sd_z)


def test_standard_errors_match_the_bound():
    t = np.arange(2000) / FS
    rng = np.random.default_rng(5)
    y, sigma, ph = _noisy(t, 30.0, rng)
    ident = identify(t, y)
    sd_f, _ = crb(t, 0.05, FREQS, ZETAS, AMPS, ph, sigma)
    se = np.array([m.frequency_se_hz for m in ident.structural])
    assert np.all(np.abs(se / sd_f - 1) < 0.25), se / sd_f


def test_offset_does_not_matter():
    t = np.arange(2000) / FS
    rng = np.random.default_rng(2)
    y, _, _ = _noisy(t, 35.0, rng, offset=0.0)
    a = identify(t, y)
    b = identify(t, y + 0.7)          # a laser stand-off 700 times the amplitude
    fa = np.array([m.frequency_hz for m in a.structural])
    fb = np.array([m.frequency_hz for m in b.structural])
    assert np.allclose(fa, fb, rtol=1e-7)
    assert abs(b.offset - a.offset - 0.7) < 1e-6


def test_ours_beats_the_fft_peak():
    t = np.arange(2000) / FS
    rng = np.random.default_rng(3)
    y, _, _ = _noisy(t, 35.0, rng)
    ours = np.array([m.frequency_hz for m in identify(t, y).structural])
    fft, _ = fft_peak(t, y, 3, near=FREQS)
    assert np.max(np.abs(ours / FREQS - 1)) < 0.1 * np.max(np.abs(fft / FREQS - 1))


def test_bilinear_spring_harmonic_is_not_a_mode():
    """A slack cable: stiffness w1^2 for x > 0, w2^2 for x < 0; the 2f line must be flagged."""
    f1, f2, zeta = 2.5, 2.0, 0.01
    w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2

    def rhs(_, u):
        w = w1 if u[0] > 0 else w2
        return [u[1], -2 * zeta * w * u[1] - w * w * u[0]]

    t = np.arange(int(12 * FS)) / FS
    sol = solve_ivp(rhs, (0, t[-1]), [0.0, 1e-3 * w1], t_eval=t, rtol=1e-10, atol=1e-14, max_step=1 / FS / 4)
    y = sol.y[0]
    rng = np.random.default_rng(0)
    sigma = math.sqrt(np.mean((y - y.mean()) ** 2) / 10 ** 3.5)
    ident = identify(t, y + 0.03 + rng.normal(0, sigma, t.size))
    # the exact damped period: a half cycle at each stiffness
    fd = 1.0 / (math.pi / (w1 * math.sqrt(1 - zeta**2)) + math.pi / (w2 * math.sqrt(1 - zeta**2)))
    assert len(ident.structural) == 1
    m = ident.structural[0]
    assert abs(m.frequency_hz * math.sqrt(1 - m.damping_ratio**2) / fd - 1) < 2e-4
    assert any(h.harmonic_order == 2 for h in ident.harmonics)


@pytest.mark.parametrize("cables, EI", [(False, 0.1775), (True, 0.1775), (True, 0.0943)])
def test_fe_generated_record_gives_fe_frequencies(cables, EI):
    rig = Rig(EI=EI, cables=cables)
    t, y, info = free_decay(rig, tap_position=0.7, zeta=0.01, snr_db=35.0, rng=7)
    ident = identify(t, y)
    fe = fe_frequencies(rig, 6, 60)
    found = ident.structural
    assert len(found) >= 3
    for m in found:
        j = int(np.argmin(np.abs(fe - m.frequency_hz)))
        assert abs(m.frequency_hz - fe[j]) < 5 * m.frequency_se_hz + 1e-9 * fe[j], (m, fe[j])
        assert abs(m.damping_ratio - 0.01) < 5 * m.damping_se + 1e-6
