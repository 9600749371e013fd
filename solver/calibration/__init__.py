r"""Calibration: trace the residual of measured frequencies to the effect the model lacks, and say when
nothing explains it.

Matching
--------
For every record the structural components (identified from its samples by
:func:`solver.identification.identify`, or listed in the manifest) are
assigned one-to-one to the declared model's modes, minimising the sum of
``|ln(f_measured/f_model)|``; a component may instead stay **unmatched** at
the cost :data:`MATCH_TOL` = ln 1.5 (a dummy column per component), so no
component is matched to a model mode more than a factor 1.5 away. Unmatched
components are decided at the declared model, left out of every fit and
listed as "not explained by the model" (``model_hz`` null, the record's
``unmatched_hz``). Why 1.5: the declared model must still be matched where it
is far off (the largest declared-model error of the generated sets is 38 %,
cables 0.4 times as stiff as declared; the paper's experiment 19.4 %), and
a component a factor 1.5 from every model mode is no bending mode of it (the
model's modes 1-6 are more than a factor 1.6 apart: 1.04, 3.12, 13.1, 32.2,
60.1, 98 Hz for Table 1). Model modes are never demanded: a mode a record
did not identify (outside its band, ``record_band``, or too weak) costs
nothing; the matching is redone at each candidate's solution among the
matched components. The error of a mode is ``100 (model - measured)/measured``.

Weights and the model-error floor
---------------------------------
Every residual is ``(f_model - f)/sigma`` with ``sigma = sqrt(se^2 + (floor
f)^2)``: the identification's standard error ``se`` and a relative
**model-error floor** (``--model-floor-pct``, manifest ``model_floor_pct``,
default :data:`DEFAULT_MODEL_FLOOR_PCT` = 0.05 %). Why 0.05 %: the exact
solver agrees with the FE model that makes the synthetic data to about 1e-7
(and to 8.5e-7 on mode 5 with 60 elements), so the solver needs no floor;
the identification's standard errors are honest (on six generated 4-record
sets, one per in-library effect, the true effect's chi2 with ``se`` alone
was 22.5, 7.1, 26.1, 19.7, 13.4, 13.7 for 15-18 dof; the relative ``se`` is
0.007-0.014 % median, 0.08-0.16 % at worst), so the floor is not for the
noise; it is for what a linear Euler-Bernoulli model of a real rig misses
even when the right effect is in it: a slack-prone (bilinear) cable biases
a one-mode fit by -0.045 % (reference figures), so 0.05 %. Effects outside
the library leave 1.4-2.6 % rms (the issue's FE sets) and 2.3-5.9 % in the
tests here, 40-120 times this floor plus the noise.

Effects and fits
----------------
Each candidate effect of :data:`EFFECTS` changes every record's rig through a
few parameters shared by all records (one physical rig, one payload, one pair
of cables). Its parameters are fitted to all records at once by weighted
least squares with the exact solver; the uncertainty is ``s^2 (J^T W J)^-1``
with ``s^2 = max(1, chi^2/(n - p))``. Positive parameters are fitted in log
space from the best point of a grid.

**Located effects** (``point_mass``: ``m_s`` at ``s_m``; ``hinge``: ``k_s`` at
``s_k``) are scanned: :data:`STATION_GRID` stations along the link, at each
the amplitude from a log grid (:data:`AMPLITUDE_GRID` points) refined by
Gauss-Newton, all stations in one call of the vectorised solver. The profile
``chi2(s)`` (amplitude fitted at each station) is reported (``profile``);
each of its local minima (at most four) is refined by a batched
Levenberg-Marquardt inside its own neighbourhood of the scan, and every
refined minimum whose chi2 is within ``s^2 chi2_1(1 - ALPHA)`` of the best
is kept (``minima``). Frequencies alone often cannot tell a station from its
mirror across a mode's node: when several minima are kept the answer says so
(``mirror_note``, ``station_ambiguous``) and names none of them silently;
``measure_next`` then lists the measurements that separate them.

Decision
--------
Candidates are ranked by BIC (``chi^2 + p ln n``; AICc reported too). One
rule, :func:`_significant`, serves both each candidate's ``significant``
flag and the decision: a fit is significantly better than a nested
reference when ``(chi2_ref - chi2)/s^2`` exceeds the chi2(p - p_ref) quantile
at ``1 - ALPHA/m``, with ``m`` **one** candidate count, the number of
candidates fitted (singles and pairs; Bonferroni, ALPHA = 0.01). The chosen
effect is the best eligible single by BIC if significant over ``none``; a fit
pinned at a bound of its range is listed, never chosen. Pairs are tried only
when the best single is not explained (below): every pair of the effects
without a station, and each located effect with each of the best
:data:`PAIR_POOL` = 4 singles, started from the singles' solutions; the best
eligible pair replaces the choice when its BIC is lower and it is
significant over ``none`` and over the chosen single (when that single has
fewer parameters; a located single has as many, and the lower BIC decides).

Verdict
-------
The answer is **explained** when the chosen fit's chi2 is not above its
``1 - ALPHA`` quantile for ``n - p`` degrees of freedom (``goodness_of_fit``:
``chi2``, ``dof``, ``p_value``, ``floor_pct``); with ``none`` chosen that is
the declared model explaining the data. When it is not, ``effect`` is
``none`` (the declared model kept), the chosen effect appears only as the
``partial_explanation`` (significant but not the explanation), and the
``headline`` reads "not explained: the best candidate X leaves Y % rms, Z
times the noise" (``Z = sqrt(chi2/dof)``), with the best candidate's
residual per record and mode (``residual_sigma``, ``best_candidate_hz``).

What to measure next
--------------------
:func:`measure_next`: when not explained, when the two best candidates are
within :data:`SEPARATED_BIC` in BIC, or when the best has mirror minima, the
model modes a record did not identify and the configurations the manifest
does not have (cables off or on, the payload off), each with every compared
candidate's prediction and their smallest difference in expected standard
errors.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from itertools import combinations
from typing import Callable

import numpy as np

from ..frequencies import natural_frequencies, natural_frequencies_many
from ..parameters import ParameterError
from .effects import EFFECT_NAMES, EFFECTS, Effect, is_located, parse_effects
from .matching import MATCH_TOL, match_all, match_modes
from .measured import MeasuredRecord, measured_records, record_band
from .observations import DEFAULT_MODEL_FLOOR_PCT, Obs, check_model_floor, n_model_modes, observations
from .pairs import Combined, pair_combinations, pair_starts

__all__ = ["Effect", "EFFECTS", "EFFECT_NAMES", "MeasuredRecord", "calibrate", "calibrate_manifest",
           "measured_records", "match_modes", "ALPHA", "DEFAULT_MODEL_FLOOR_PCT", "MATCH_TOL", "check_model_floor",
           "goodness_of_fit", "measure_next", "record_band"]

ALPHA = 0.01
_PENALTY = 1e6


# --------------------------------------------------------------------------
# fitting


def _model(recs, effect, phys, n_modes):
    out = []
    for rec, n in zip(recs, n_modes):
        rig = effect.apply(rec.rig, phys, rec) if effect is not None else rec.rig
        out.append(natural_frequencies(rig, n))
    return out


def _residual(recs, model, matches):
    return np.concatenate([(m[j] - r.freqs) / r.sigma for r, m, j in zip(recs, model, matches)])


def _errors_pct(recs, model, matches):
    return np.concatenate([100.0 * (m[j] - r.freqs) / r.freqs for r, m, j in zip(recs, model, matches)])


@dataclass
class Fit:
    name: str
    params: tuple
    phys: dict
    x: np.ndarray
    chi2: float
    n: int
    p: int
    model: list
    matches: list
    uncertainty: dict
    ok: bool = True
    note: str = ""
    profile: dict | None = None         # located effects: chi2 over the station
    minima: list = field(default_factory=list)   # located effects: every separate minimum within the noise
    effect: object = None

    @property
    def bic(self):
        return self.chi2 + self.p * math.log(self.n)

    @property
    def aicc(self):
        denom = self.n - self.p - 1
        return self.chi2 + 2 * self.p + (2 * self.p * (self.p + 1) / denom if denom > 0 else math.inf)

    @property
    def dof(self):
        return self.n - self.p

    @property
    def s2(self):
        """The variance factor of :func:`_significant` and of the uncertainties: max(1, chi2/dof)."""
        return max(1.0, self.chi2 / max(self.dof, 1))

    def errors(self, recs):
        return _errors_pct(recs, self.model, self.matches)


def _evaluator(recs, effect, n_modes):
    n = int(sum(r.freqs.size for r in recs))

    def evaluate(x, matches=None):
        phys = effect.to_phys(x, recs)
        try:
            model = _model(recs, effect, phys, n_modes)
        except ParameterError:
            return None, None, phys
        if matches is None:
            matches = match_all(recs, model)
        return _residual(recs, model, matches), (model, matches), phys

    return evaluate, n


def _refine(recs, effect, n_modes, x, lo, hi) -> Fit:
    """Bounded least squares from ``x`` (matching redone at the solution, up to three times)."""
    evaluate, n = _evaluator(recs, effect, n_modes)
    p = lo.size
    res = None
    for _ in range(3):
        r, mm, phys = evaluate(x)
        if r is None:
            return Fit(effect.name, effect.params, phys, x, math.inf, n, p, [], [], {}, ok=False, note="diverged",
                       effect=effect)
        matches = mm[1]

        def fun(xx, matches=matches):
            r, _, _ = evaluate(xx, matches)
            return r if r is not None else np.full(n, _PENALTY)

        span = hi - lo
        from scipy.optimize import least_squares

        res = least_squares(fun, x, bounds=(lo, hi), method="trf", x_scale=np.where(np.isfinite(span), span, 1.0),
                            xtol=1e-12, ftol=1e-12, gtol=1e-12, diff_step=1e-7, max_nfev=200)
        x = res.x
        r, mm, phys = evaluate(x)
        if r is None:
            return Fit(effect.name, effect.params, phys, x, math.inf, n, p, [], [], {}, ok=False, note="diverged",
                       effect=effect)
        if all(np.array_equal(a, b) for a, b in zip(mm[1], matches)):
            break
    chi2 = float(r @ r)
    J = res.jac
    s2 = max(1.0, chi2 / max(n - p, 1))
    try:
        cov = s2 * np.linalg.inv(J.T @ J)
        sd = np.sqrt(np.maximum(np.diag(cov), 0.0))
    except np.linalg.LinAlgError:
        sd = np.full(p, math.inf)
    unc = {}
    for name, xi, si in zip(effect.params, x, sd):
        value = phys[name]
        unc[name] = float(abs(value) * si) if name in effect.log_params else float(si)
    glo, ghi = effect.bounds(recs)
    at_bound = _at_bound(effect, x, glo, ghi)
    return Fit(effect.name, effect.params, phys, x, chi2, n, p, mm[0], mm[1], unc,
               note="at a bound of its range" if at_bound else "", effect=effect)


def _fit(recs, effect, n_modes, starts=None) -> Fit:
    if getattr(effect, "station", None):
        return _fit_located(recs, effect, n_modes)
    evaluate, n = _evaluator(recs, effect, n_modes)
    lo, hi = effect.bounds(recs)
    p = lo.size
    if p == 0:
        r, mm, phys = evaluate(np.zeros(0))
        if r is None:
            return Fit(effect.name, effect.params, phys, np.zeros(0), math.inf, n, 0, [], [], {}, ok=False,
                       note="not computable", effect=effect)
        return Fit(effect.name, effect.params, phys, np.zeros(0), float(r @ r), n, 0, mm[0], mm[1], {}, effect=effect)
    if is_located(effect):
        # a pair with a located effect: every start at once on the vectorised solver, the best refined
        X0 = np.clip(np.array(list(starts if starts is not None else effect.grid(recs)), float), lo, hi)
        R, _ = _batch_residuals(recs, effect, X0, n_modes)
        c = np.sum(R**2, axis=1)
        c[~np.isfinite(c)] = np.inf
        order = np.argsort(c)[:2]
        order = order[np.isfinite(c[order])]
        if order.size == 0:
            return Fit(effect.name, effect.params, {}, lo, math.inf, n, p, [], [], {}, ok=False,
                       note="no valid start", effect=effect)
        fits = _refine_batch(recs, effect, n_modes, X0[order], np.tile(lo, (order.size, 1)),
                             np.tile(hi, (order.size, 1)))
        return min(fits, key=lambda f: f.chi2)
    # global start: the grid
    best = None
    for x0 in starts if starts is not None else effect.grid(recs):
        x0 = np.clip(x0, lo, hi)
        r, mm, _ = evaluate(x0)
        if r is not None and (best is None or r @ r < best[0]):
            best = (float(r @ r), x0)
    if best is None:
        return Fit(effect.name, effect.params, {}, lo, math.inf, n, p, [], [], {}, ok=False, note="no valid start",
                   effect=effect)
    return _refine(recs, effect, n_modes, best[1], lo, hi)


# --------------------------------------------------------------------------
# located effects: the station scanned along the link, every minimum within the noise kept

#: stations of the scan, as fractions of the link (then refined by least squares)
STATION_GRID = 31
#: amplitudes of the scan per station (log-spaced over the effect's range, then refined per station)
AMPLITUDE_GRID = 9


def _frequencies_many(rigs, n_modes: int) -> np.ndarray:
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
    out[:half] = _frequencies_many(rigs[:half], n_modes)
    out[half:] = _frequencies_many(rigs[half:], n_modes)
    return out


def _batch_residuals(recs, effect, X, n_modes, matches=None):
    """Residual vectors (k, n) of the parameter rows ``X`` (inf where not computable), and the matches.

    Every record's rigs go to the solver in one call (the vectorised path's cost is mostly per call)."""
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
    F_all = _frequencies_many(rigs, top).reshape(len(recs), k, top)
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


def _at_bound(effect, x, lo, hi) -> bool:
    """A parameter pinned at a bound of its physical range (a station at the hub or the tip is not: it is
    a place on the link like any other)."""
    stations = {e.station for e in getattr(effect, "effects", (effect,)) if getattr(e, "station", None)}
    amp = np.array([name not in stations for name in effect.params], bool)
    pinned = (np.abs(x - lo) < 1e-9 * np.maximum(1, np.abs(lo))) | (np.abs(x - hi) < 1e-9 * np.maximum(1, np.abs(hi)))
    return bool(np.any(pinned & amp))


def _refine_batch(recs, effect, n_modes, X0, lo, hi, max_iter: int = 40) -> list[Fit]:
    """Levenberg-Marquardt from every row of ``X0`` at once, on the vectorised solver.

    Each iteration evaluates, in one batch, every trial point and its
    forward-difference neighbours (so an accepted step brings its Jacobian);
    Marquardt's diagonal scaling, steps clipped to the box ``[lo, hi]`` (rows
    of bounds, one per start); the matching is redone at every trial point.
    The uncertainty is ``s^2 (J^T J)^-1`` as in :func:`_refine`.
    """
    X = np.clip(np.array(X0, float), lo, hi)
    k, p = X.shape
    n = int(sum(r.freqs.size for r in recs))
    h = 1e-6 * np.maximum(1.0, np.abs(X))

    def jac_batch(Xt, hh):
        """Residuals at the rows of Xt, their forward-difference Jacobians (matches held), the matches."""
        m = len(Xt)
        shifted = np.vstack([Xt + np.eye(p)[q] * hh[:, q:q + 1] for q in range(p)])
        # one solver call for the points and their neighbours (a neighbour 1e-6 away is matched alike
        # except at a crossing of two modes, where the step is then refused)
        R, matches = _batch_residuals(recs, effect, np.vstack([Xt, shifted]), n_modes)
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
        for i in np.flatnonzero(active):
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
        for a, i in enumerate(idx):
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
    fits = []
    glo, ghi = effect.bounds(recs)
    for i in range(k):
        phys = effect.to_phys(X[i], recs)
        if not np.isfinite(chi2[i]):
            fits.append(Fit(effect.name, effect.params, phys, X[i], math.inf, n, p, [], [], {}, ok=False,
                            note="diverged", effect=effect))
            continue
        model = _model(recs, effect, phys, n_modes) if not is_located(effect) else None
        if model is None:
            F = [_frequencies_many([effect.apply(r.rig, phys, r)], nm)[0] for r, nm in zip(recs, n_modes)]
            model = F
        s2 = max(1.0, chi2[i] / max(n - p, 1))
        try:
            sd = np.sqrt(np.maximum(np.diag(s2 * np.linalg.inv(J[i].T @ J[i])), 0.0))
        except np.linalg.LinAlgError:
            sd = np.full(p, math.inf)
        unc = {nm: float(abs(phys[nm]) * si) if nm in effect.log_params else float(si)
               for nm, si in zip(effect.params, sd)}
        at_bound = _at_bound(effect, X[i], glo, ghi)
        fits.append(Fit(effect.name, effect.params, phys, X[i].copy(), float(chi2[i]), n, p, model, M[i], unc,
                        note="at a bound of its range" if at_bound else "", effect=effect))
    return fits


def _profile(recs, effect, n_modes):
    """chi2 minimised over the amplitude at each station of the scan: (stations, amplitudes x[0], chi2)."""
    lo, hi = effect.bounds(recs)
    L = hi[1]
    stations = np.linspace(0.0, L, STATION_GRID)
    if effect.name == "point_mass":
        stations = stations[1:]          # a mass at the clamped root moves nothing
    amps = np.linspace(lo[0], hi[0], AMPLITUDE_GRID)
    X = np.array([[a, s] for s in stations for a in amps])
    R, _ = _batch_residuals(recs, effect, X, n_modes)
    chi2 = np.sum(R**2, axis=1).reshape(stations.size, amps.size)
    chi2[~np.isfinite(chi2)] = np.inf
    x = amps[np.argmin(chi2, axis=1)]
    best = np.min(chi2, axis=1)
    # Gauss-Newton in the amplitude at every station at once (forward differences)
    h = 1e-4
    for _ in range(2):
        X0 = np.column_stack([x, stations])
        R0, m0 = _batch_residuals(recs, effect, X0, n_modes)
        R1, _ = _batch_residuals(recs, effect, X0 + np.array([h, 0.0]), n_modes, matches=m0)
        J = (R1 - R0) / h
        ok = np.all(np.isfinite(R0), axis=1) & np.all(np.isfinite(J), axis=1)
        step = np.where(ok, -np.sum(np.where(ok[:, None], J * R0, 0.0), axis=1) /
                        np.maximum(np.sum(np.where(ok[:, None], J * J, 0.0), axis=1), 1e-300), 0.0)
        x_new = np.clip(x + np.clip(step, -2.0, 2.0), lo[0], hi[0])
        Rn, _ = _batch_residuals(recs, effect, np.column_stack([x_new, stations]), n_modes)
        cn = np.sum(Rn**2, axis=1)
        cn[~np.isfinite(cn)] = np.inf
        better = cn < best
        x = np.where(better, x_new, x)
        best = np.where(better, cn, best)
    return stations, x, best


def _local_minima(values):
    v = np.asarray(values, float)
    idx = []
    for i in range(v.size):
        left = v[i - 1] if i > 0 else math.inf
        right = v[i + 1] if i + 1 < v.size else math.inf
        if np.isfinite(v[i]) and v[i] <= left and v[i] <= right and not (v[i] == left and i > 0):
            idx.append(i)
    return idx


def _within_noise(best: Fit, other_chi2: float) -> bool:
    """Two solutions are not told apart by the data when their chi2 differ by less than the chi2(1) quantile
    at 1 - ALPHA, scaled by the variance factor s^2 of the better."""
    return other_chi2 - best.chi2 <= best.s2 * _chi2_dist().ppf(1.0 - ALPHA, 1)


def _fit_located(recs, effect, n_modes) -> Fit:
    n = int(sum(r.freqs.size for r in recs))
    stations, amps, prof = _profile(recs, effect, n_modes)
    lo, hi = effect.bounds(recs)
    profile = {"stations_m": stations.tolist(), "chi2": [float(c) if math.isfinite(c) else None for c in prof]}
    idx = sorted(_local_minima(prof), key=lambda i: prof[i])[:4]
    if not idx:
        return Fit(effect.name, effect.params, {}, lo, math.inf, n, lo.size, [], [], {}, ok=False,
                   note="no valid start", profile=profile, effect=effect)
    step = stations[1] - stations[0]
    # each minimum refined in its own neighbourhood of the scan (so two minima stay two)
    X0 = np.array([[amps[i], stations[i]] for i in idx])
    LO = np.array([[lo[0], max(lo[1], stations[i] - step)] for i in idx])
    HI = np.array([[hi[0], min(hi[1], stations[i] + step)] for i in idx])
    fits = []
    for f in _refine_batch(recs, effect, n_modes, X0, LO, HI):
        if f.ok:
            fits.append(f)
    if not fits:
        return Fit(effect.name, effect.params, {}, lo, math.inf, n, lo.size, [], [], {}, ok=False, note="diverged",
                   profile=profile, effect=effect)
    fits.sort(key=lambda f: f.chi2)
    kept = []
    for f in fits:
        if _within_noise(fits[0], f.chi2) and all(abs(f.x[1] - g.x[1]) > 0.5 * step for g in kept):
            kept.append(f)
    best = kept[0]
    best.profile = profile
    best.minima = kept
    return best


# --------------------------------------------------------------------------
# decision and verdict


def _significant(reference: Fit, fit: Fit, m: int) -> bool:
    """The one significance rule of the flag and of the decision.

    ``fit`` (p parameters) is significantly better than ``reference``
    (fewer parameters, nested) when ``(chi2_ref - chi2) / s^2`` exceeds the
    chi2(p - p_ref) quantile at ``1 - ALPHA/m``, ``m`` the number of
    candidates fitted (Bonferroni) and ``s^2 = max(1, chi2/(n - p))``.
    """
    dp = fit.p - reference.p
    if not fit.ok or dp <= 0 or not math.isfinite(fit.chi2):
        return False
    q = _chi2_dist().ppf(1.0 - ALPHA / max(m, 1), dp)
    return (reference.chi2 - fit.chi2) / fit.s2 > q


def goodness_of_fit(fit: Fit, floor_pct: float) -> dict:
    dof = fit.dof
    p_value = float(_chi2_dist().sf(fit.chi2, dof)) if dof > 0 and math.isfinite(fit.chi2) else None
    return {"chi2": fit.chi2, "dof": dof, "p_value": p_value, "floor_pct": floor_pct}


def _explained(fit: Fit) -> bool:
    """Consistent with the noise: the chi2 of the fit is not above its (1 - ALPHA) quantile for n - p dof."""
    return fit.ok and fit.dof > 0 and math.isfinite(fit.chi2) and float(_chi2_dist().sf(fit.chi2, fit.dof)) >= ALPHA


def _noise_ratio(fit: Fit) -> float:
    """How many times the noise the residual is: sqrt(chi2/dof) (1 when consistent)."""
    return math.sqrt(fit.chi2 / max(fit.dof, 1))


def calibrate(recs: list[MeasuredRecord], effects="auto", *, progress: Callable | None = None,
              pairs: bool = True, model_floor_pct: float | None = None) -> dict:
    """The calibration answer (docs/conventions.md, ``cablelink calibrate`` JSON) for measured records.

    ``model_floor_pct``: the relative model-error floor [%] added to every
    standard error (default :data:`DEFAULT_MODEL_FLOOR_PCT`).
    """
    if not recs:
        raise ParameterError("records", "no records")
    floor = check_model_floor(DEFAULT_MODEL_FLOOR_PCT if model_floor_pct is None else model_floor_pct)
    names = parse_effects(effects)
    obs = observations(recs, floor)
    n_modes = n_model_modes(obs)
    n = int(sum(o.freqs.size for o in obs))
    if n == 0:
        raise ParameterError("records", "no identified component is within a factor "
                                        f"{math.exp(MATCH_TOL):.2g} of a model mode")
    model0 = _model(obs, None, {}, n_modes)
    matches0 = match_all(obs, model0)
    r0 = _residual(obs, model0, matches0)
    none = Fit("none", (), {}, np.zeros(0), float(r0 @ r0), n, 0, model0, matches0, {})
    candidates = [EFFECTS[nm] for nm in names if EFFECTS[nm].applies(obs)]
    skipped = [nm for nm in names if not EFFECTS[nm].applies(obs)]
    fits = []
    for i, eff in enumerate(candidates):
        if progress:
            progress(f"fitting {eff.name}", 0.3 + 0.5 * i / max(len(candidates), 1))
        fits.append(_fit(obs, eff, n_modes))
    ok = sorted([f for f in fits if f.ok and f.p < n], key=lambda f: f.bic)
    pair_fits = []
    if pairs and len(ok) > 1 and not _explained(ok[0]):
        # one effect is not enough: every pair of the effects without a station, and each located effect
        # with the best PAIR_POOL others; started from the singles' solutions
        combos = pair_combinations(ok, n)
        for j, (a, b) in enumerate(combos):
            c = Combined([a.effect, b.effect])
            if not c.applies(obs):
                continue
            if progress:
                progress(f"fitting {c.name}", 0.8 + 0.15 * j / max(len(combos), 1))
            pair_fits.append(_fit(obs, c, n_modes, starts=pair_starts(obs, a, b)))
    ok_pairs = sorted([f for f in pair_fits if f.ok and f.p < n], key=lambda f: f.bic)
    m = len(ok) + len(ok_pairs)             # the one candidate count of the flag and the decision
    eligible = [f for f in ok if not f.note]
    chosen = none
    if eligible and _significant(none, eligible[0], m):
        chosen = eligible[0]
    eligible_pairs = [f for f in ok_pairs if not f.note]
    if eligible_pairs:
        bp = eligible_pairs[0]
        # over a single with fewer parameters the pair must be significantly better; with as many (a located
        # single has two) the lower BIC is the lower chi2 and suffices
        beats_single = chosen is none or bp.p <= chosen.p or _significant(chosen, bp, m)
        if bp.bic < chosen.bic and _significant(none, bp, m) and beats_single:
            chosen = bp
    if progress:
        progress("done", 1.0)
    ranked = sorted(ok + ok_pairs, key=lambda f: f.bic)
    failed = [f for f in fits + pair_fits if not f.ok]
    return _answer(obs, none, chosen, ranked, failed, skipped, m, floor)


def _stats(err):
    if err.size == 0:
        return {"rms_pct": math.nan, "max_pct": math.nan}
    return {"rms_pct": float(np.sqrt(np.mean(err**2))), "max_pct": float(np.max(np.abs(err)))}


def _describe(fit: Fit) -> str:
    ps = ", ".join(f"{k} = {v:.4g}" for k, v in fit.phys.items())
    return f"{fit.name} ({ps})" if ps else fit.name


def _headline(explained, chosen: Fit, best: Fit, rms_best, floor) -> str:
    if explained:
        what = "the declared model" if chosen.name == "none" else _describe(chosen)
        gof = goodness_of_fit(chosen, floor)
        return (f"explained: {what} leaves {rms_best:.3g} % rms, consistent with the noise "
                f"(chi2 = {gof['chi2']:.3g} for {gof['dof']} dof, p = {gof['p_value']:.2g})")
    who = "the declared model" if best.name == "none" else f"the best candidate {_describe(best)}"
    return f"not explained: {who} leaves {rms_best:.3g} % rms, {_noise_ratio(best):.3g} times the noise"


def _full(rec_obs: Obs, values, size):
    """Per-component list (all components of the record), None where unmatched."""
    out = [None] * size
    for i, v in zip(rec_obs.keep, values):
        out[int(i)] = float(v)
    return out


#: docs/conventions.md names the located effects' parameters m, s (point_mass) and k_s, s (hinge); the Rig's
#: fields are m_s, s_m, k_s, s_k. An answer uses the conventions' names, except for a pair of both located
#: effects, whose two stations keep the Rig's names (two keys "s" cannot stand in one table).
_CONVENTION_NAMES = {"point_mass": {"m_s": "m", "s_m": "s"}, "hinge": {"k_s": "k_s", "s_k": "s"}}


def public_parameters(effect: str, values: dict) -> dict:
    """``values`` (parameters or uncertainties of ``effect``) under the names of docs/conventions.md."""
    located = [e for e in effect.split("+") if e in _CONVENTION_NAMES]
    if len(located) != 1:
        return dict(values)
    names = _CONVENTION_NAMES[located[0]]
    return {names.get(k, k): v for k, v in values.items()}


def _named(f) -> dict:
    return {"parameters": public_parameters(f.name, f.phys), "uncertainty": public_parameters(f.name, f.uncertainty)}


def _minimum_json(recs, f: Fit):
    return {**_named(f), "chi2": f.chi2, "rms_pct": _stats(f.errors(recs))["rms_pct"]}


MIRROR_NOTE = ("frequencies alone do not tell these stations apart (a station and its mirror across a mode's node "
               "change the frequencies alike); a mode shape, or a configuration from measure_next, separates them")


def _answer(recs, none, chosen, ranked, failed, skipped, m, floor):
    explained = _explained(chosen)
    if explained:
        best = chosen
    else:
        pool = [f for f in ranked if not f.note] or ranked
        best = chosen if chosen is not none else (pool[0] if pool else none)
    reported = chosen if explained else none          # never the explanation when not explained
    e0 = none.errors(recs)
    e1 = reported.errors(recs)
    eb = best.errors(recs)
    records = []
    for i, o in enumerate(recs):
        r = o.rec
        size = r.freqs.size
        j0, j1, jb = none.matches[i], reported.matches[i], best.matches[i]
        m0, m1, mb = none.model[i][j0], reported.model[i][j1], best.model[i][jb]
        unmatched = [float(r.freqs[k]) for k in range(size) if k not in set(o.keep.tolist())]
        ident = r.identification
        records.append({
            "name": r.name, "source": r.source,
            "measured_hz": r.freqs.tolist(), "frequency_se_hz": r.se.tolist(),
            "sigma_hz": _full(o, o.sigma, size),
            "damping_ratio": [None if not math.isfinite(z) else float(z) for z in r.zeta],
            "model_hz": _full(o, m0, size), "calibrated_hz": _full(o, m1, size),
            "model_mode": [None if v is None else int(v) for v in _full(o, j0 + 1, size)],
            "calibrated_mode": [None if v is None else int(v) for v in _full(o, j1 + 1, size)],
            "error_before_pct": _full(o, 100 * (m0 - o.freqs) / o.freqs, size),
            "error_after_pct": _full(o, 100 * (m1 - o.freqs) / o.freqs, size),
            "best_candidate_hz": _full(o, mb, size),
            "best_candidate_error_pct": _full(o, 100 * (mb - o.freqs) / o.freqs, size),
            "residual_sigma": _full(o, (mb - o.freqs) / o.sigma, size),
            "unmatched_hz": unmatched,
            "band_hz": [x if math.isfinite(x) else None for x in record_band(r)],
            "harmonics_hz": list(r.harmonics_hz),
            "identification": ident.to_json() if ident is not None else None,
            "rig": r.rig.to_dict(), "material": r.material,
        })
    n = none.n

    def cand(f):
        c = {"effect": f.name, **_named(f),
             "rms_pct": _stats(f.errors(recs))["rms_pct"], "score": f.bic, "bic": f.bic, "aicc": f.aicc,
             "chi2": f.chi2, "n_parameters": f.p, "p_value": goodness_of_fit(f, floor)["p_value"],
             "explained": _explained(f), "significant": _significant(none, f, m), "note": f.note}
        if f.profile is not None:
            c["profile"] = f.profile
            c["minima"] = [_minimum_json(recs, g) for g in f.minima]
            if len(f.minima) > 1:
                c["mirror_note"] = MIRROR_NOTE
        return c

    physics = None
    if reported.name != "none":
        physics = "; ".join(EFFECTS[nm].physics for nm in reported.name.split("+"))
    partial = None
    if not explained and chosen is not none:
        partial = {"effect": chosen.name, **_named(chosen),
                   "rms_pct": _stats(chosen.errors(recs))["rms_pct"], "noise_ratio": _noise_ratio(chosen)}
    not_explained_by_model = [{"record": o.rec.name, "frequency_hz": f} for o, rj in zip(recs, records)
                              for f in rj["unmatched_hz"]]
    answer = {
        "effect": reported.name,
        **_named(reported),
        "explained": bool(explained),
        "headline": _headline(explained, chosen, best, _stats(eb)["rms_pct"], floor),
        "goodness_of_fit": goodness_of_fit(reported if explained else best, floor),
        "best_candidate": {"effect": best.name, **_named(best),
                           "rms_pct": _stats(eb)["rms_pct"], "noise_ratio": _noise_ratio(best),
                           "significant": _significant(none, best, m)},
        "partial_explanation": partial,
        "error_before": _stats(e0),
        "error_after": _stats(e1),
        "records": records,
        "not_explained_by_model": not_explained_by_model,
        "candidates": [cand(none)] + [cand(f) for f in ranked],
        "physics": physics,
        "chi2_before": none.chi2, "chi2_after": reported.chi2, "n_modes": n,
        "model_floor_pct": floor,
        "criterion": f"BIC = chi2 + p ln n, residuals over sqrt(se^2 + ({floor:g} % f)^2); an effect is chosen when "
                     f"its chi2 drops by more than the chi2(p) quantile at 1 - {ALPHA}/{m} ({m} candidates, "
                     f"Bonferroni) and is explained when chi2 is below its {1 - ALPHA:.0%} quantile for n - p dof",
        "not_applicable": skipped,
        "failed": [{"effect": f.name, "note": f.note} for f in failed],
    }
    if best.minima:
        answer["minima"] = [_minimum_json(recs, g) for g in best.minima]
        answer["station_ambiguous"] = len(best.minima) > 1
        if len(best.minima) > 1:
            answer["mirror_note"] = MIRROR_NOTE
    answer["measure_next"] = measure_next(recs, none, ranked, explained, floor)
    return answer


# --------------------------------------------------------------------------
# what to measure next

#: two candidates are "not separated" when their BIC differ by less than this (Kass & Raftery: > 10 is
#: very strong evidence)
SEPARATED_BIC = 10.0
MEASURE_NEXT_COUNT = 6


def _compared(ranked):
    """The alternatives a next measurement should tell apart: the two best candidates and the best single
    effect besides them (each of the best's mirror minima when it is located)."""
    pool = [f for f in ranked if not f.note]
    chosen = pool[:2]
    singles = [f for f in pool if "+" not in f.name and f not in chosen]
    chosen += singles[:1]
    out = []
    for f in chosen:
        if f.minima and len(f.minima) > 1:
            out += [(f"{f.name} at {g.phys[f.effect.station]:.3g} m", g) for g in f.minima]
        else:
            out.append((_describe(f), f))
    return out


def measure_next(recs, none: Fit, ranked, explained: bool, floor: float) -> list[dict]:
    """Measurements that would separate the best candidates, best first (empty when nothing needs separating).

    Asked for when the verdict is "not explained", when the two best
    candidates differ by less than :data:`SEPARATED_BIC` in BIC, or when the
    best is located with several minima. Two kinds: a model mode a record
    did not identify, and a configuration the manifest does not have (the
    cables off or on, the payload off). Each gives every candidate's
    prediction and ``separation_sigma``, the smallest difference between two
    candidates over the expected standard error ``f sqrt(se_rel^2 +
    floor^2)``, ``se_rel`` the median relative standard error of the records.
    """
    pool = [f for f in ranked if not f.note]
    ambiguous = bool(pool and len(pool[0].minima) > 1)
    close = len(pool) > 1 and pool[1].bic - pool[0].bic < SEPARATED_BIC
    if explained and not close and not ambiguous:
        return []
    compared = _compared(ranked)
    if len(compared) < 2:
        compared = compared + [("the declared model", none)]
    if len(compared) < 2:
        return []
    rel_se = float(np.median(np.concatenate([o.rec.se / o.rec.freqs for o in recs])))
    rel_sigma = math.sqrt(rel_se**2 + (floor / 100.0) ** 2)
    items = []

    def add(kind, what, rec_name, rig_change, mode, preds):
        vals = [v for v in preds.values() if v is not None]
        if len(vals) < len(preds) or not vals:
            return
        sigma = rel_sigma * float(np.mean(vals))
        diffs = [abs(a - b) for a, b in combinations(vals, 2)]
        items.append({"kind": kind, "what": what, "record": rec_name, "change": rig_change, "mode": mode,
                      "predictions_hz": preds, "expected_se_hz": sigma,
                      "separation_sigma": float(min(diffs) / sigma)})

    # modes a record did not identify (numbered as each candidate's modes)
    for i, o in enumerate(recs):
        matched = set()
        for _, f in compared:
            matched |= set(int(j) for j in f.matches[i])
        top = min(len(none.model[i]), max(matched) + 3 if matched else 3)
        lo_band, hi_band = record_band(o.rec)
        for j in range(top):
            if j in matched:
                continue
            preds = {label: float(f.model[i][j]) if j < len(f.model[i]) else None for label, f in compared}
            if not math.isfinite(hi_band):
                where = "not identified"
            elif any(v is not None and not lo_band <= v <= hi_band for v in preds.values()):
                where = f"outside the record's band {lo_band:.4g}-{hi_band:.4g} Hz"
            else:
                where = "in the record's band but not identified"
            add("mode", f"mode {j + 1} of {o.rec.name} ({where})", o.rec.name, {}, j + 1, preds)
    # configurations not in the manifest
    have = {json.dumps(o.rig.to_dict(), sort_keys=True) for o in recs}
    seen = set()
    for o in recs:
        variants = [("cables on" if not o.rig.cables else "cables off", {"cables": not o.rig.cables})]
        if o.rig.mp > 0 or o.rig.Jp > 0:
            variants.append(("payload off", {"mp": 0.0, "Jp": 0.0, "e": 0.0}))
        for label, change in variants:
            try:
                rig = o.rig.replace(**change)
            except ParameterError:
                continue
            key = json.dumps(rig.to_dict(), sort_keys=True)
            if key in have or key in seen:
                continue
            seen.add(key)
            preds_modes = {}
            for name, f in compared:
                try:
                    # the candidate's rig, then the change (the payload off takes a payload effect with it)
                    eff = f.effect
                    r2 = (eff.apply(o.rig, f.phys, o) if eff is not None else o.rig).replace(**change)
                    preds_modes[name] = natural_frequencies(r2, 3)
                except ParameterError:
                    preds_modes[name] = None
            for j in range(3):
                preds = {k: (None if v is None else float(v[j])) for k, v in preds_modes.items()}
                add("configuration", f"{o.rec.name} with {label}, mode {j + 1}", o.rec.name,
                    {k: v for k, v in change.items()}, j + 1, preds)
    # the best-separating mode of each record or configuration, best first
    best_of = {}
    for it in items:
        key = (it["kind"], it["record"], json.dumps(it["change"], sort_keys=True))
        if key not in best_of or it["separation_sigma"] > best_of[key]["separation_sigma"]:
            best_of[key] = it
    return sorted(best_of.values(), key=lambda d: -d["separation_sigma"])[:MEASURE_NEXT_COUNT]


def calibrate_manifest(path, effects="auto", *, confine: bool = True, progress: Callable | None = None,
                       return_records: bool = False, list_se_pct: float | None = None,
                       model_floor_pct: float | None = None):
    """Read, identify and calibrate the manifest at ``path`` (see :func:`solver.records.load_manifest`).

    ``model_floor_pct`` (given here) wins over the manifest's ``model_floor_pct``, which wins over
    :data:`DEFAULT_MODEL_FLOOR_PCT`. Returns the JSON-ready answer, or ``(answer, measured_records)``
    with ``return_records``.
    """
    from ..records import DEFAULT_LIST_SE_PCT, load_manifest

    manifest = load_manifest(path, confine=confine, list_se_pct=list_se_pct or DEFAULT_LIST_SE_PCT)
    recs = measured_records(manifest, progress)
    if model_floor_pct is None:
        model_floor_pct = getattr(manifest, "model_floor_pct", None)
    answer = calibrate(recs, effects, progress=progress, model_floor_pct=model_floor_pct)
    answer["manifest"] = manifest.title
    return (answer, recs) if return_records else answer


def _chi2_dist():
    """scipy.stats.chi2, imported when first needed (scipy.stats alone takes ~0.5 s to import)."""
    from scipy.stats import chi2

    return chi2
