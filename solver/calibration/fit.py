r"""A fit of an effect to all records at once: its chi2, information criteria, parameters and their uncertainty.

The residuals are weighted, ``r = (f_model - f)/sigma`` (:mod:`.observations`), so
``chi^2 = r^T r`` and the Jacobian ``J`` of ``r`` is already ``W^(1/2)`` times
that of the frequencies: the covariance of the internal coordinates is
``s^2 (J^T J)^-1 = s^2 (J^T W J)^-1`` with the variance factor
``s^2 = max(1, chi^2/(n - p))`` (the data's scatter when it exceeds the noise,
never below the stated errors). A parameter fitted in log space has the
standard error ``|value| sd(ln value)`` (first order). Candidates are ranked by
``BIC = chi^2 + p ln n`` (AICc reported too).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..frequencies import natural_frequencies

__all__ = ["Fit", "model_frequencies", "residual", "errors_pct", "parameter_uncertainty", "bound_note",
           "absent_at_root"]


def model_frequencies(recs, effect, phys, n_modes) -> list[np.ndarray]:
    """Every record's first ``n_modes`` frequencies [Hz] with ``effect`` at ``phys`` (None: the declared model)."""
    out = []
    for rec, n in zip(recs, n_modes):
        rig = effect.apply(rec.rig, phys, rec) if effect is not None else rec.rig
        out.append(natural_frequencies(rig, n))
    return out


def residual(recs, model, matches) -> np.ndarray:
    """The weighted residuals ``(f_model - f)/sigma`` of every record's matched components, concatenated."""
    return np.concatenate([(m[j] - r.freqs) / r.sigma for r, m, j in zip(recs, model, matches)])


def errors_pct(recs, model, matches) -> np.ndarray:
    """The errors ``100 (f_model - f)/f`` [%] of every record's matched components, concatenated."""
    return np.concatenate([100.0 * (m[j] - r.freqs) / r.freqs for r, m, j in zip(recs, model, matches)])


@dataclass
class Fit:
    """One candidate's solution: parameters (``phys`` named, ``x`` internal), ``chi2`` over ``n`` components with
    ``p`` parameters, every record's model frequencies and matches; ``ok`` False with a ``note`` when it failed."""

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
    implausible: str = ""               # why its parameters leave the physical ranges (.plausibility), or ""

    @property
    def eligible(self) -> bool:
        """Can be chosen, be the best candidate or be compared: no bound note and physically plausible."""
        return not self.note and not self.implausible

    @classmethod
    def failed(cls, effect, n: int, p: int, note: str, x, phys=None, profile=None) -> Fit:
        """A fit that found no solution (``chi2`` infinite), with the reason ``note``."""
        return cls(effect.name, effect.params, {} if phys is None else phys, x, math.inf, n, p, [], [], {}, ok=False,
                   note=note, profile=profile, effect=effect)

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
        """The variance factor of :func:`.verdict.significant` and of the uncertainties: max(1, chi2/dof)."""
        return max(1.0, self.chi2 / max(self.dof, 1))

    def errors(self, recs):
        return errors_pct(recs, self.model, self.matches)


def parameter_uncertainty(effect, phys: dict, J: np.ndarray, chi2: float, n: int, p: int) -> dict:
    """Standard errors of the named parameters from the Jacobian ``J`` (n x p) of the weighted residuals at the
    solution: ``sqrt(diag(s^2 (J^T J)^-1))`` in internal coordinates, times ``|value|`` for a log parameter
    (infinite when ``J^T J`` is singular)."""
    s2 = max(1.0, chi2 / max(n - p, 1))
    try:
        sd = np.sqrt(np.maximum(np.diag(s2 * np.linalg.inv(J.T @ J)), 0.0))
    except np.linalg.LinAlgError:
        sd = np.full(p, math.inf)
    return {name: float(abs(phys[name]) * si) if name in effect.log_params else float(si)
            for name, si in zip(effect.params, sd)}


def _at_bound(effect, x, lo, hi) -> bool:
    """A parameter pinned at a bound of its physical range (a station at the hub or the tip is not: it is
    a place on the link like any other)."""
    stations = {e.station for e in getattr(effect, "effects", (effect,)) if getattr(e, "station", None)}
    amp = np.array([name not in stations for name in effect.params], bool)
    pinned = (np.abs(x - lo) < 1e-9 * np.maximum(1, np.abs(lo))) | (np.abs(x - hi) < 1e-9 * np.maximum(1, np.abs(hi)))
    return bool(np.any(pinned & amp))


def bound_note(effect, x, recs) -> str:
    """A fit's note: "at a bound of its range" when a parameter is pinned at a bound of the effect's range (such a
    fit is listed, never chosen), else empty."""
    lo, hi = effect.bounds(recs)
    return "at a bound of its range" if _at_bound(effect, x, lo, hi) else ""


def absent_at_root(effect, X, lo) -> np.ndarray:
    """The rows ``X`` of internal parameters with the amplitude of every located effect that ends at the hub,
    where it does nothing (``absent_at_root``: a point mass, a spring to ground, on the deflection the hub holds
    at zero), set to its lower bound ``lo``: the kind absent.

    There the amplitude is not determined by any data (chi2 is the same for every value, to roundoff), so a fit
    would report wherever the roundoff of its last steps left it (the paper's experiment: m at the lower bound
    on one CPU, at the upper on another, with chi2 equal to 13 digits), and a plausibility check would then
    judge that accident. The lower bound names the one model all those values are. ``X`` is ``(k, p)`` (or one
    row), ``lo`` the effect's lower bounds; the station counts as at the hub within 1e-9 m.
    """
    X = np.array(X, float)
    rows = X.reshape(-1, X.shape[-1])
    offset = 0
    for e in getattr(effect, "effects", (effect,)):
        if getattr(e, "absent_at_root", False):
            amp, station = offset + e.params.index(next(n for n in e.params if n != e.station)), \
                offset + e.params.index(e.station)
            at_hub = np.abs(rows[:, station] - lo[station]) < 1e-9
            rows[at_hub, amp] = lo[amp]
        offset += len(e.params)
    return rows.reshape(X.shape)
