"""The model's range of validity: the small-deflection limit of the linear Euler-Bernoulli link.

The link's equations (the paper's Eqs. 3-11) linearise the curvature and the cables' geometry in the
deflection v(s, t); beyond about a tenth of the link's length the neglected terms (v'^2 against 1, the
foreshortening's own second order) are no longer small, so a run that deflects more is outside the model.
One owner of the limit: the explorer and the API import it.
"""
from __future__ import annotations

import math

#: the largest real deflection |v| [fraction of L] the small-deflection model is trusted for
SMALL_DEFLECTION_LIMIT = 0.10


def small_deflection_exceeded(max_deflection_m: float, L: float, limit: float = SMALL_DEFLECTION_LIMIT) -> bool:
    """True when the largest real deflection ``max_deflection_m`` [m] of a link of length ``L`` [m] is beyond
    ``limit`` L (a non-finite deflection is beyond it too)."""
    v = abs(float(max_deflection_m))
    return not math.isfinite(v) or v > limit * float(L)
