"""The fit of one candidate: a located effect scanned, a pair holding one from a batch of starts, any other by
least squares from its grid."""
from __future__ import annotations

from .effects import is_located
from .fit import Fit
from .least_squares import fit_least_squares
from .located import fit_located, fit_located_pair

__all__ = ["fit_candidate"]


def fit_candidate(recs, effect, n_modes, starts=None) -> Fit:
    """Fit ``effect`` (an :class:`.effects.Effect` or a :class:`.pairs.Combined`) to the observations ``recs``,
    every record's first ``n_modes`` model modes; ``starts`` (a pair's) replaces the effect's grid."""
    if effect.station:
        return fit_located(recs, effect, n_modes)
    if is_located(effect):
        return fit_located_pair(recs, effect, n_modes, starts)
    return fit_least_squares(recs, effect, n_modes, starts)
