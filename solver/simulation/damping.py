"""Modal damping of the simulator: the default ratio and the check of a given one.

The damping is modal, in the modes of the rig as given (with cables: the frequency solver's
modes): ``C = diag(2 zeta_i omega_i)`` [1/s] in the mass-normalised coordinates q
(:class:`~cablelink.solver.simulation.model.ModalModel`).

The default 0.052 reproduces Fig. 8's decay: crest-to-trough of d_rtp over windows of one period
(1/2.724 s) from t = 1 s, the fifth is 0.128 of the first (paper: 0.038/0.297 mm). A single-mode
log decrement would say 0.0815; the second mode, which decays faster, makes the early windows fall
faster, so the fit on the simulated record is lower.
"""
from __future__ import annotations

import numpy as np

from ..parameters import ParameterError

#: Fig. 8's decay (see the module docstring), the modal damping ratio of every mode [-]
DEFAULT_ZETA = 0.052


def zeta_array(zeta, modes: int) -> np.ndarray:
    """Damping ratios [-] of ``modes`` modes: one value, or one per mode with the last repeated.

    Raises
    ------
    ParameterError
        ``zeta`` empty, not finite, or outside [0, 1).
    """
    z = np.atleast_1d(np.asarray(zeta, dtype=float)).ravel()
    if z.size == 0:
        raise ParameterError("zeta", "needs at least one value")
    if not np.all(np.isfinite(z)):
        raise ParameterError("zeta", "must be finite")
    if np.any(z < 0) or np.any(z >= 1):
        raise ParameterError("zeta", f"must be in [0, 1), got {z.tolist()}")
    if z.size < modes:
        z = np.concatenate([z, np.full(modes - z.size, z[-1])])
    return z[:modes]
