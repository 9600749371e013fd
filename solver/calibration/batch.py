"""Many parameter points at once on the vectorised solver: their residuals, and Levenberg-Marquardt from many
starts at once (the located effects' scans and refinements, and pairs holding a located effect)."""
from __future__ import annotations

import math

import numpy as np

from ..frequencies import natural_frequencies_many
from ..parameters import ParameterError
from .fit import Fit, absent_at_root, bound_note, parameter_uncertainty
from .matching import match_modes
from .observations import n_components

__all__ = ["frequencies_many", "batch_residuals", "refine_batch"]


def frequencies_many(rigs, n_modes: int) -> np.ndarray:
    """Frequencies [Hz] of many rigs (rows NaN where a rig cannot be solved) on the vectorised solver; a
    batch refused for one of its rigs is split in halves until the refused rigs are alone."""
    out = np.full((len(rigs), n_modes), np.nan)
    if not rigs:
        return out
    try:
        return np.asarray(natural_frequencies_many(rigs, n_modes), float)
    except ParameterError:
        if len(rigs) == 1:
            return out
    half = len(rigs) // 2
    out[:half] = frequencies_many(rigs[:half], n_modes)
    out[half:] = frequencies_many(rigs[half:], n_modes)
    return out


def batch_residuals(recs, effect, X, n_modes, matches=None):
    """Residual vectors (k, n) of the parameter rows ``X`` (inf where not computable), and the matches.

    Every record's rigs go to the solver in one call (the vectorised path's cost is mostly per call);
    ``matches`` (one per row, as returned) holds the matching instead of redoing it."""
    k = X.shape[0]
    phys = [effect.to_phys(x, recs) for x in X]
    rigs, bad = [], np.zeros((len(recs), k), bool)
    for ri, rec in enumerate(recs):
        for i, ph in enumerate(phys):
            try:
                rigs.append(effect.apply(rec.rig, ph, rec))
            except ParameterError:
                rigs.append(rec.rig)
                bad[ri, i] = True
    top = max(n_modes)
    F_all = frequencies_many(rigs, top).reshape(len(recs), k, top)
    cols, per_rec = [], []
    for ri, (rec, nm) in enumerate(zip(recs, n_modes)):
        F = F_all[ri, :, :nm]
        bad_r = bad[ri] | ~np.all(np.isfinite(F), axis=1)
        res = np.full((k, rec.freqs.size), np.inf)
        mt = []
        for i in range(k):
            if bad_r[i]:
                mt.append(None)
                continue
            j = matches[i][ri] if matches is not None and matches[i] is not None else match_modes(rec.freqs, F[i])
            mt.append(j)
            res[i] = (F[i][j] - rec.freqs) / rec.sigma
        cols.append(res)
        per_rec.append(mt)
    R = np.hstack(cols) if cols else np.zeros((k, 0))
    per_row = [None if any(per_rec[ri][i] is None for ri in range(len(recs))) else
               [per_rec[ri][i] for ri in range(len(recs))] for i in range(k)]
    return R, per_row


def refine_batch(recs, effect, n_modes, X0, lo, hi, max_iter: int = 40) -> list[Fit]:
    """Levenberg-Marquardt from every row of ``X0`` at once, on the vectorised solver.

    Each iteration evaluates, in one batch, every trial point and its
    forward-difference neighbours (so an accepted step brings its Jacobian);
    Marquardt's diagonal scaling (the step solves ``(J^T J + mu diag(J^T J)) d
    = -J^T r``; ``mu`` divided by 3 on an accepted step, multiplied by 4 on a
    refused one, a start given up beyond 1e8), steps clipped to the box
    ``[lo, hi]`` (rows of bounds, one per start); the matching is redone at
    every trial point. A start stops when its chi2 drops by less than 1e-10
    relative. The uncertainty is :func:`.fit.parameter_uncertainty`.
    """
    X = np.clip(np.array(X0, float), lo, hi)
    k, p = X.shape
    n = n_components(recs)
    h = 1e-6 * np.maximum(1.0, np.abs(X))

    def jac_batch(Xt, hh):
        """Residuals at the rows of Xt, their forward-difference Jacobians (matches held), the matches."""
        m = len(Xt)
        shifted = np.vstack([Xt + np.eye(p)[q] * hh[:, q:q + 1] for q in range(p)])
        # one solver call for the points and their neighbours (a neighbour 1e-6 away is matched alike
        # except at a crossing of two modes, where the step is then refused)
        R, matches = batch_residuals(recs, effect, np.vstack([Xt, shifted]), n_modes)
        R0, Rs = R[:m], R[m:]
        J = np.stack([(Rs[q * m:(q + 1) * m] - R0) / hh[:, q:q + 1] for q in range(p)], axis=2)
        J[~np.isfinite(J)] = 0.0
        return R0, J, matches[:m]

    R, J, M = jac_batch(X, h)
    chi2 = np.sum(R**2, axis=1)
    chi2[~np.isfinite(chi2)] = np.inf
    mu = np.full(k, 1e-3)
    active = np.isfinite(chi2)
    for _ in range(max_iter):
        if not active.any():
            break
        Xt = X.copy()
        for i in np.flatnonzero(active).tolist():
            A = J[i].T @ J[i]
            g = J[i].T @ R[i]
            D = np.diag(np.maximum(np.diag(A), 1e-30))
            try:
                d = -np.linalg.solve(A + mu[i] * D, g)
            except np.linalg.LinAlgError:
                d = -g / np.maximum(np.diag(D), 1e-30)
            Xt[i] = np.clip(X[i] + d, lo[i], hi[i])
        idx = np.flatnonzero(active)
        Rt, Jt, Mt = jac_batch(Xt[idx], h[idx])
        ct = np.sum(Rt**2, axis=1)
        ct[~np.isfinite(ct)] = np.inf
        for a, i in enumerate(idx.tolist()):
            if ct[a] < chi2[i]:
                converged = chi2[i] - ct[a] <= 1e-10 * max(chi2[i], 1e-300)
                X[i], R[i], J[i], M[i], chi2[i] = Xt[i], Rt[a], Jt[a], Mt[a], ct[a]
                mu[i] = max(mu[i] / 3.0, 1e-12)
                if converged:
                    active[i] = False
            else:
                mu[i] *= 4.0
                if mu[i] > 1e8:
                    active[i] = False
    # a located effect ended at the hub, where it does nothing: its amplitude named at its lower bound (the kind
    # absent) instead of where roundoff left it, and the residuals remade there (the same to roundoff)
    canonical = absent_at_root(effect, X, effect.bounds(recs)[0])
    moved = np.flatnonzero(np.any(canonical != X, axis=1) & np.isfinite(chi2))
    if moved.size:
        Rc, Jc, Mc = jac_batch(canonical[moved], h[moved])
        for a, i in enumerate(moved.tolist()):
            X[i], R[i], J[i], M[i] = canonical[i], Rc[a], Jc[a], Mc[a]
            chi2[i] = float(np.sum(Rc[a] ** 2)) if np.all(np.isfinite(Rc[a])) else math.inf
    fits = []
    for i in range(k):
        phys = effect.to_phys(X[i], recs)
        if not np.isfinite(chi2[i]):
            fits.append(Fit.failed(effect, n, p, "diverged", X[i], phys))
            continue
        model = [frequencies_many([effect.apply(r.rig, phys, r)], nm)[0] for r, nm in zip(recs, n_modes)]
        unc = parameter_uncertainty(effect, phys, J[i], chi2[i], n, p)
        fits.append(Fit(effect.name, effect.params, phys, X[i].copy(), float(chi2[i]), n, p, model, M[i], unc,
                        note=bound_note(effect, X[i], recs), effect=effect))
    return fits
