"""The variable projection's compressed problem on a uniform grid (solver/identification/varpro.py, ``_GramModel``).

Levenberg-Marquardt is given ``2n + 1`` rows ``f' = [c', s]``, ``J' = [T; 0]`` instead of the record's ``N``: the
claims are ``|f'|^2 = |r|^2`` (the residual of the amplitudes' least squares), ``J'^T f' = J^T r`` (half the
gradient of ``|r|^2``) and ``J'^T J' = J^T J`` (Kaufman's Gauss-Newton matrix). Each is checked here against what
the code does not compute: the columns ``[1, e^{-sigma t} cos, e^{-sigma t} sin]`` built sample by sample,
numpy's ``lstsq`` for the amplitudes, central differences of that ``|r|^2`` for the gradient and a dense
projector for Kaufman's matrix. The grids are the awkward ones: ``N`` not a multiple of the block size, a start
``t_0 > 0``, an undamped line (its pair sums at ``q = 0``), a broad component, a close pair, and two equal poles
(dependent columns: the fallback).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.identification.varpro import _GramModel, _uniform_step, fit_damped_sinusoids

FS = 1651.6


def columns(t, sig, om):
    """``[1, e^{-sig t} cos(om t), e^{-sig t} sin(om t)]``, sample by sample (not the code's tables)."""
    e = np.exp(-np.outer(t, sig))
    return np.hstack([np.ones((t.size, 1)), e * np.cos(np.outer(t, om)), e * np.sin(np.outer(t, om))])


def rss(t, y, theta):
    n = theta.size // 2
    A = columns(t, theta[:n], theta[n:])
    coef = np.linalg.lstsq(A, y, rcond=None)[0]
    r = A @ coef - y
    return float(r @ r), A, coef


def kaufman_gauss_newton(t, y, theta):
    """``J^T J`` with ``J = P_perp D``, ``D = dA/dtheta A^+ y``: a dense projector from numpy's QR."""
    n = theta.size // 2
    _, A, coef = rss(t, y, theta)
    sig, om, a, b = theta[:n], theta[n:], coef[1:1 + n], coef[1 + n:]
    e = np.exp(-np.outer(t, sig))
    co, si = np.cos(np.outer(t, om)), np.sin(np.outer(t, om))
    tt = t[:, None]
    D = np.hstack([-tt * e * (a * co + b * si), tt * e * (-a * si + b * co)])
    Q = np.linalg.qr(A)[0]
    J = D - Q @ (Q.T @ D)
    return J.T @ J


def record(t, pairs, noise, seed):
    rng = np.random.default_rng(seed)
    y = 0.05 + sum(a * math.exp(0.0) * np.exp(-z * 2 * math.pi * f * t) * np.cos(2 * math.pi * f * t + ph)
                   for f, z, a, ph in pairs)
    return y + noise * rng.standard_normal(t.size)


CASES = {
    # (N, t0, components (f [Hz], zeta, amplitude, phase), the poles evaluated at (f, zeta))
    "real record's kind": (16516, 0.0, [(6.6, 0.003, 3.0, 0.3), (41.4, 0.0015, 1.0, 1.1), (130.0, 0.11, 0.8, 2.0)],
                           [(6.61, 0.0035), (41.38, 0.0014), (131.0, 0.10)]),
    "late start, hum": (4989, 0.37, [(6.6, 0.003, 3.0, 0.3), (50.0, 0.0, 0.1, 0.7), (116.9, 0.0025, 0.5, 0.2)],
                        [(6.6, 0.003), (50.0, 0.0), (116.8, 0.002)]),
    "close pair": (3001, 0.0, [(568.5, 0.0008, 0.3, 0.1), (568.65, 0.0004, 0.3, 1.9)],
                   [(568.51, 0.0008), (568.64, 0.0005)]),
}



def poles(at) -> np.ndarray:
    """``theta = (sigma, omega_d)`` [1/s, rad/s] of the poles at ``at``: pairs (f [Hz], zeta)."""
    wn = np.array([2 * math.pi * f for f, _ in at])
    z = np.array([z for _, z in at])
    return np.concatenate([z * wn, wn * np.sqrt(1 - z * z)])


def case_record(case):
    """``(N, t, y, theta)`` of ``CASES[case]``: its samples, its noisy record and its poles."""
    N, t0, comps, at = CASES[case]
    t = t0 + np.arange(N) / FS
    return N, t, record(t, comps, 0.01, seed=len(case)), poles(at)

@pytest.mark.parametrize("case", sorted(CASES))
def test_compressed_problem_is_the_full_one(case):
    N, t, y, theta = case_record(case)
    assert _uniform_step(t) is not None
    model = _GramModel(t, y, _uniform_step(t))
    assert model.B * (model.M - 1) < N < model.B * model.M          # the last block is partial
    f, Jc = model.residual(theta), model.jacobian(theta)
    assert f.shape == (theta.size + 1,) and Jc.shape == (theta.size + 1, theta.size)
    r2, _, coef = rss(t, y, theta)
    # |f'|^2 = |r|^2: to rounding of the sums (relative 1e-10: cond(A)^2 eps with one refinement is far below)
    assert f @ f == pytest.approx(r2, rel=1e-10)
    p = model.parameters(theta)
    n = theta.size // 2
    assert np.allclose(p[1 + 2 * n:], coef[1:], rtol=1e-8, atol=1e-10 * np.abs(coef).max())
    # J'^T f' = half the gradient of |r|^2, by central differences (steps 1e-6 relative; the error of the
    # difference is O(h^2) and its rounding ~ eps |r|^2 / h, both below 1e-5 of the gradient's largest entry)
    grad = np.empty(theta.size)
    for k in range(theta.size):
        hk = 1e-6 * max(abs(theta[k]), 1.0)
        up, dn = theta.copy(), theta.copy()
        up[k] += hk
        dn[k] -= hk
        grad[k] = 0.25 * (rss(t, y, up)[0] - rss(t, y, dn)[0]) / hk
    assert np.allclose(Jc.T @ f, grad, rtol=1e-4, atol=1e-5 * np.abs(grad).max())
    # J'^T J' = Kaufman's Gauss-Newton matrix from a dense projector
    G = kaufman_gauss_newton(t, y, theta)
    assert np.allclose(Jc.T @ Jc, G, rtol=1e-8, atol=1e-9 * np.abs(G).max())


def test_dependent_columns_fall_back_and_keep_the_norm():
    """Two equal poles: ``A^T A`` is singular, the evaluation falls back to the orthonormal basis; ``|f'|^2``
    is still the least-squares residual (lstsq's minimum-norm solution has the same residual)."""
    t = np.arange(2500) / FS
    y = record(t, [(41.4, 0.002, 1.0, 0.4)], 0.01, seed=5)
    wn = 2 * math.pi * 41.4
    theta = np.array([0.002 * wn, 0.002 * wn, wn, wn])
    model = _GramModel(t, y, _uniform_step(t))
    f = model.residual(theta)
    assert np.isfinite(f).all()
    assert f @ f == pytest.approx(rss(t, y, theta)[0], rel=1e-8)


def test_fit_ends_where_the_gradient_vanishes():
    """The fit on a uniform grid stops at the full problem's minimum: the gradient of |r|^2 there (central
    differences of the dense least squares) is below 1e-3 of a standard error's worth (``|g_k| se_k`` against
    the cost ``sigma^2``)."""
    t = np.arange(8000) / FS
    comps = [(6.6, 0.003, 3.0, 0.3), (41.4, 0.0015, 1.0, 1.1), (116.9, 0.0025, 0.5, 0.2)]
    y = record(t, comps, 0.01, seed=9)
    wn = np.array([2 * math.pi * f for f, *_ in comps]) * 1.0005
    z = np.array([1.3 * c[1] for c in comps])
    p, cov, r2 = fit_damped_sinusoids(t, y, z * wn, wn * np.sqrt(1 - z * z))
    n = len(comps)
    theta = p[1:1 + 2 * n]
    s2 = r2 / (t.size - p.size)
    se = np.sqrt(np.diag(cov))[1:1 + 2 * n]
    for k in range(theta.size):
        hk = 1e-3 * se[k]
        up, dn = theta.copy(), theta.copy()
        up[k] += hk
        dn[k] -= hk
        g = 0.5 * (rss(t, y, up)[0] - rss(t, y, dn)[0]) / hk       # d|r|^2 / dtheta_k
        # a step of k standard errors lowers |r|^2 by k^2 sigma^2: at the minimum the slope over one standard
        # error, g se, is below 2 x 1e-2 sigma^2 (stopped within ~1e-2 of a standard error, the rounding of the
        # difference included)
        assert abs(g) * se[k] < 2e-2 * s2, (k, g * se[k] / s2)


def test_amplitudes_refined_beyond_the_normal_equations():
    """A close pair of equal damping (``cond(A)`` about 600): the Gram matrix's normal equations alone lose
    ``cond(A)^2 eps`` of the amplitudes; refined once with the residual on the samples they are well below it
    (numpy's lstsq on the columns, good to ``cond(A) eps``, is the reference)."""
    t = np.arange(3001) / FS
    y = record(t, [(568.5, 0.0008, 0.3, 0.1), (568.51, 0.0008, 0.3, 1.9)], 0.01, seed=3)
    theta = poles([(568.5, 0.0008), (568.51, 0.0008)])
    _, A, coef = rss(t, y, theta)
    cond = np.linalg.cond(A)
    assert 300 < cond < 3000
    p = _GramModel(t, y, _uniform_step(t)).parameters(theta)
    err = np.max(np.abs(p[5:] - coef[1:])) / np.abs(coef).max()
    assert err < 0.25 * cond**2 * np.finfo(float).eps, (err, cond**2 * np.finfo(float).eps)


@pytest.mark.parametrize("case", sorted(CASES))
def test_full_models_gram_is_its_jacobians(case):
    """The covariance's ``J^T J`` (parameters ``(c, sigma, omega, a, b)``) from the pair sums equals the one
    of the model's Jacobian taken by central differences of its values, sample by sample (steps 1e-6
    relative: truncation and rounding below 1e-6 of the largest entry)."""
    N, t, y, theta = case_record(case)
    model = _GramModel(t, y, _uniform_step(t))
    p = model.parameters(theta)
    n = theta.size // 2

    def values(q):
        A = columns(t, q[1:1 + n], q[1 + n:1 + 2 * n])
        return q[0] + A[:, 1:] @ q[1 + 2 * n:]

    J = np.empty((t.size, p.size))
    for k in range(p.size):
        hk = 1e-6 * max(abs(p[k]), 1e-3)
        up, dn = p.copy(), p.copy()
        up[k] += hk
        dn[k] -= hk
        J[:, k] = (values(up) - values(dn)) / (2 * hk)
    G = J.T @ J
    assert np.allclose(model.full_gram(theta), G, rtol=1e-6, atol=1e-6 * np.abs(G).max())


def test_a_component_grown_by_orders_of_magnitude_is_evaluated_on_the_basis():
    """A Levenberg-Marquardt trial with growing components (sigma = -30 and -15 1/s over 10 s: columns 1e130
    apart in scale, cond(A) far beyond 1e6), the real record's low band's (``bands_apart``) trial: the Gram
    matrix's normal equations are finite but are not the least squares the full problem solved before (numpy's
    lstsq on the columns, as the orthonormal basis, fits the growing column alone), and a fit that followed
    them stalled and lost the 116.8/116.9 Hz pair. The evaluation there is the basis's: ``|f'|^2`` is lstsq's."""
    fs = 825.8
    t = 0.0145 + np.arange(8234) / fs
    y = record(t - t[0], [(6.62, 0.003, 3.0, 0.3), (41.38, 0.0015, 1.0, 1.1), (116.86, 0.0025, 0.5, 0.2),
                          (192.2, 0.002, 0.2, 0.5)], 0.05, seed=11)
    sig = np.array([0.13075593, 0.38703799, 1.88344917, -30.0, 2.64963311, 1.32063252, -15.31466742, 0.92611463,
                    2.82883166])
    f = np.array([6.62121446, 41.3846703, 116.85479431, 112.68181891, 192.17997265, 229.74606366, 370.76074125,
                  380.50900921, 387.34495752])
    theta = np.concatenate([sig, 2 * math.pi * f])
    fp = _GramModel(t, y, _uniform_step(t)).residual(theta)
    assert fp @ fp == pytest.approx(rss(t, y, theta)[0], rel=1e-8)
