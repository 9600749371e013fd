"""The rule "cables on with k = 0 or D = 0 (and no pretension) are no cables" and the small-deflection limit:
the rule against the frequency solver with the cables off (what it did not compute), the limit at its edge."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.frequencies import natural_frequencies
from cablelink.solver.parameters import Rig, cables_inert, without_inert_cables
from cablelink.solver.simulation import SMALL_DEFLECTION_LIMIT, small_deflection_exceeded


@pytest.mark.parametrize("change", [dict(k=0.0), dict(D=0.0), dict(k=0.0, D=0.0)])
def test_inert_cables_have_the_frequencies_of_no_cables(change):
    rig = Rig().replace(**change)
    assert cables_inert(rig)
    off = natural_frequencies(Rig().replace(cables=False), 3)
    np.testing.assert_allclose(natural_frequencies(rig, 3), off, rtol=1e-9)
    assert without_inert_cables(rig).cables is False


@pytest.mark.parametrize("change", [dict(), dict(k=0.0, T0=1.0), dict(D=0.01), dict(cables=False)])
def test_cables_that_act_are_not_inert(change):
    rig = Rig().replace(**change)
    assert not cables_inert(rig)
    assert without_inert_cables(rig) == rig
    if rig.cables:              # they act: the frequencies move from the cables-off ones
        off = natural_frequencies(rig.replace(cables=False), 1)[0]
        assert abs(natural_frequencies(rig, 1)[0] / off - 1) > 1e-3


def test_small_deflection_limit_is_a_tenth_of_L():
    L = 0.6
    assert SMALL_DEFLECTION_LIMIT == 0.10
    assert not small_deflection_exceeded(0.0599, L)
    assert small_deflection_exceeded(0.0601, L) and small_deflection_exceeded(-0.0601, L)
    assert small_deflection_exceeded(math.nan, L)
