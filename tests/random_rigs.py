"""Random rigs around the paper's (Table 1), shared by the solver tests that compare with the FE model
(tests/solver/test_frequencies.py, tests/solver/test_segmented.py)."""
from __future__ import annotations

import numpy as np

from cablelink.solver.parameters import PAPER_RIG


def random_rigs(seed, n):
    """``n`` pairs ``(rig, rng)``: the rig's EI, rho, L, mp, Jp, D, k drawn around Table 1, and the
    generator left for the caller's own draws (an effect's value)."""
    rng = np.random.default_rng(seed)
    for _ in range(n):
        r = PAPER_RIG.replace(
            EI=0.1775 * rng.uniform(0.3, 2.0), rho=0.164 * rng.uniform(0.5, 2.0), L=rng.uniform(0.3, 1.0),
            mp=rng.uniform(0.0, 0.2), Jp=rng.uniform(0.0, 5e-3), D=rng.uniform(0.0, 0.2), k=rng.uniform(0, 8000))
        yield r, rng
