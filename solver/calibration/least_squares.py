"""The fit of an effect without a station: the best of its grid of starts, refined by bounded least squares.

Its parameters are fitted to all records at once by weighted least squares
with the exact solver (scipy's trust-region reflective method inside the
effect's range, positive parameters in log space); the matching of components
to model modes is held during a solve and redone at its solution, and the
solve repeated (at most three times) until the matching stays. The
uncertainty is :func:`.fit.parameter_uncertainty`.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..parameters import ParameterError
from .fit import Fit, bound_note, model_frequencies, parameter_uncertainty, residual
from .matching import match_all
from .observations import n_components

__all__ = ["fit_least_squares"]

#: the residual of a point the solver refuses (outside the solver's domain inside the box): large, finite
_PENALTY = 1e6
#: the forward-difference step of the Jacobian, relative to ``max(1, |x|)`` of the internal coordinate
DIFF_STEP = 1e-7


def forward_difference_jacobian(fun, lo, hi, step: float | Sequence[float] = DIFF_STEP):
    """``jac(x)`` for scipy's ``least_squares``: forward differences of ``fun`` with the step
    ``h = step max(1, |x_j|)``, taken inward at an upper bound, and ``fun(x)`` reused from the solver's last call
    at ``x``. ``step``: one for all coordinates, or one per coordinate (a residual rough on a known scale in one of
    them: the slack transition's T0, :mod:`.transition`).

    Why not scipy's own ``diff_step``: its step is ``diff_step |x_j|``, relative to the coordinate. The positive
    parameters are fitted in log space, where a factor of 1 (``EI_factor = 1``: the declared value) is ``x = 0``;
    a fit passing within 1e-17 of it took a step of 1e-25, below the residuals' roundoff, found a Jacobian of
    zeros and stopped there with an infinite standard error (``link_stiffness+material_density`` on the paper's
    experiment, with OpenBLAS's SkylakeX kernels; issue 24). ``max(1, |x|)`` keeps the step at the model's
    scale (a log factor's 1e-7 changes a frequency by 5e-8 of itself, far above the solver's 1e-12).
    """
    last: dict = {}

    def remembered(x):
        r = fun(x)
        last["x"], last["r"] = np.array(x, dtype=float), r
        return r

    def jac(x):
        x = np.asarray(x, dtype=float)
        f0 = last["r"] if "x" in last and np.array_equal(last["x"], x) else fun(x)
        J = np.empty((f0.size, x.size))
        steps = np.broadcast_to(np.asarray(step, dtype=float), x.shape)
        for j in range(x.size):
            h = float(steps[j]) * max(1.0, abs(x[j]))
            if x[j] + h > hi[j]:
                h = -h
            xh = x.copy()
            xh[j] += h
            J[:, j] = (fun(xh) - f0) / (xh[j] - x[j])
        return J

    return remembered, jac


def _evaluator(recs, effect, n_modes):
    """``evaluate(x, matches=None)`` -> (residuals or None where not computable, (model, matches), phys)."""
    def evaluate(x, matches=None):
        phys = effect.to_phys(x, recs)
        try:
            model = model_frequencies(recs, effect, phys, n_modes)
        except ParameterError:
            return None, None, phys
        if matches is None:
            matches = match_all(recs, model)
        return residual(recs, model, matches), (model, matches), phys

    return evaluate


def _refine(recs, effect, n_modes, x, lo, hi) -> Fit:
    """Bounded least squares from ``x`` (matching redone at the solution, up to three times)."""
    from scipy.optimize import least_squares

    evaluate, n = _evaluator(recs, effect, n_modes), n_components(recs)
    p = lo.size
    for _ in range(3):
        r, mm, phys = evaluate(x)
        if r is None:
            return Fit.failed(effect, n, p, "diverged", x, phys)
        matches = mm[1]

        def fun(xx, matches=matches):
            r, _, _ = evaluate(xx, matches)
            return r if r is not None else np.full(n, _PENALTY)

        span = hi - lo
        remembered, jac = forward_difference_jacobian(fun, lo, hi)
        res = least_squares(remembered, x, jac=jac, bounds=(lo, hi), method="trf",
                            x_scale=np.where(np.isfinite(span), span, 1.0),
                            xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=200)
        x = res.x
        r, mm, phys = evaluate(x)
        if r is None:
            return Fit.failed(effect, n, p, "diverged", x, phys)
        if all(np.array_equal(a, b) for a, b in zip(mm[1], matches)):
            break
    chi2 = float(r @ r)
    unc = parameter_uncertainty(effect, phys, res.jac, chi2, n, p)
    return Fit(effect.name, effect.params, phys, x, chi2, n, p, mm[0], mm[1], unc, note=bound_note(effect, x, recs),
               effect=effect)


def fit_least_squares(recs, effect, n_modes, starts=None) -> Fit:
    """The fit of an effect without a station (or a pair of them): an effect without parameters evaluated, else
    the best of ``starts`` (default the effect's grid) refined by :func:`_refine`."""
    evaluate, n = _evaluator(recs, effect, n_modes), n_components(recs)
    lo, hi = effect.bounds(recs)
    p = lo.size
    if p == 0:
        r, mm, phys = evaluate(np.zeros(0))
        if r is None:
            return Fit.failed(effect, n, 0, "not computable", np.zeros(0), phys)
        return Fit(effect.name, effect.params, phys, np.zeros(0), float(r @ r), n, 0, mm[0], mm[1], {}, effect=effect)
    best = None
    for x0 in starts if starts is not None else effect.grid(recs):
        x0 = np.clip(x0, lo, hi)
        r, mm, _ = evaluate(x0)
        if r is not None and (best is None or r @ r < best[0]):
            best = (float(r @ r), x0)
    if best is None:
        return Fit.failed(effect, n, p, "no valid start", lo)
    return _refine(recs, effect, n_modes, best[1], lo, hi)
