r"""The observations a fit sees: every record's matched components, their weights and the model-error floor.

Weights and the model-error floor
---------------------------------
Every residual is ``(f_model - f)/sigma`` with ``sigma = sqrt(se^2 + (floor
f)^2)``: the identification's standard error ``se`` and a relative
**model-error floor** (``--model-floor-pct``, manifest ``model_floor_pct``,
default :data:`DEFAULT_MODEL_FLOOR_PCT` = 0.05 %, defined with its check in
:mod:`solver.model_floor`, below the manifest reader that reads it). Why 0.05 %: the exact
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

The components a record's declared model cannot match (:func:`.matching.assign`: an
order-preserving assignment at the record's common ratio, outliers by the others'
spread) are left out here, once, at the declared model.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..frequencies import natural_frequencies
from ..model_floor import DEFAULT_MODEL_FLOOR_PCT, check_model_floor
from ..parameters import ParameterError
from .matching import Assignment, assign
from .measured import MeasuredRecord

__all__ = ["DEFAULT_MODEL_FLOOR_PCT", "check_model_floor", "Obs", "observations", "n_model_modes", "n_components"]


@dataclass
class Obs:
    """The components of one record the model can explain (matched at the declared model)."""

    rec: MeasuredRecord
    keep: np.ndarray            # indices into rec.freqs
    freqs: np.ndarray
    sigma: np.ndarray           # sqrt(se^2 + (floor f)^2) [Hz]
    match0: np.ndarray | None = None        # the declared model's mode of each kept component (None: no model)
    assignment: Assignment | None = None    # the declared model's matching (None: no model)
    model0: np.ndarray = field(default_factory=lambda: np.zeros(0))   # the declared model's modes [Hz]

    @property
    def rig(self):
        return self.rec.rig

    @property
    def material(self):
        return self.rec.material


def _model_modes(rec: MeasuredRecord) -> int:
    """Model modes to compute for a record: three beyond its components."""
    return int(rec.freqs.size + 3)


def n_model_modes(obs: list[Obs]) -> list[int]:
    """Model modes to compute for every record's observations."""
    return [_model_modes(o.rec) for o in obs]


def observations(recs: list[MeasuredRecord], floor_pct: float) -> list[Obs]:
    """Split every record's components into matched ones (fitted) and unmatched ones (not explained by the
    model): :func:`.matching.assign` at the declared model."""
    obs = []
    for r in recs:
        n = _model_modes(r)
        try:
            model = natural_frequencies(r.rig, n)
        except ParameterError:
            model = None
        if model is None:
            keep, match0, assignment, model = np.arange(r.freqs.size), None, None, np.zeros(0)
        else:
            assignment = assign(r.freqs, model)
            keep = np.flatnonzero(assignment.modes >= 0)
            match0 = assignment.modes[keep]
        f, se = r.freqs[keep], r.se[keep]
        obs.append(Obs(rec=r, keep=keep, freqs=f, sigma=np.sqrt(se**2 + (floor_pct / 100.0 * f) ** 2),
                       match0=match0, assignment=assignment, model0=model))
    return obs


def n_components(obs: list[Obs]) -> int:
    """The number of matched components of all records: the ``n`` of chi2, BIC and the degrees of freedom."""
    return int(sum(o.freqs.size for o in obs))
