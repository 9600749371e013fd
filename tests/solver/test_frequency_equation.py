"""The frequency equation's vector and scalar twins (solver/frequency_equation.py) against each other.

Each quantity has an array form (sweeps, batches) and a plain-float form written out for speed (one
configuration): the determinant, the Wittrick-Williams count, a sub-element's dynamic stiffness and
the roots. Nothing else checks that the two forms agree, so they are compared here on random rigs
(with hub springs, pretension, payload offset) and random points: the floats within a few ulps of
the determinant's scale, the counts exactly.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import cablelink.solver.frequency_equation as feq
from cablelink.solver.buckling import buckling_pretension
from cablelink.solver.frequency_equation import Groups, scalar_groups
from cablelink.solver.parameters import PAPER_RIG


def _random_configurations(seed, n=12):
    """(groups as floats, Groups of one) of random rigs: every effect on or off, pretension below buckling."""
    rng = np.random.default_rng(seed)
    for i in range(n):
        rig = PAPER_RIG.replace(
            EI=0.1775 * rng.uniform(0.3, 3.0), rho=0.164 * rng.uniform(0.5, 2.0), L=rng.uniform(0.3, 1.2),
            mp=rng.choice([0.0, rng.uniform(0.0, 0.5)]), Jp=rng.choice([0.0, rng.uniform(0.0, 5e-3)]),
            D=rng.uniform(0.0, 0.2), k=rng.uniform(0, 8000), cables=bool(i % 4 != 3),
            k_hub=rng.choice([math.inf, rng.uniform(0.5, 200.0)]), e=rng.choice([0.0, rng.uniform(-0.05, 0.1)]))
        if rig.cables and i % 2:
            rig = rig.replace(T0=rng.uniform(0.05, 0.9) * buckling_pretension(rig)[0])
        groups = scalar_groups(rig)
        yield groups, Groups(*(np.array([x]) for x in groups)), rng


@pytest.mark.parametrize("seed", [1, 2])
def test_determinant_vector_and_scalar_forms_agree(seed):
    for (p, Kt, kh, Mp, Gamma, eps, _), G, rng in _random_configurations(seed):
        c1, c2 = feq._hub_weights(kh)
        lam = np.sort(rng.uniform(0.05, 30.0, 40))
        vector = feq.determinant(lam, G)
        scalar = np.array([feq.determinant_scalar(x, p, Kt, c1, c2, Mp, Gamma, eps) for x in lam])
        bound = feq._scalar_determinant(p, Kt, c1, c2, Mp, Gamma, eps)
        inlined = np.array([bound(x) for x in lam])
        # the determinant is O(1) by construction (bounded basis); near a root its value is all rounding
        scale = np.maximum(np.abs(vector), 1e-3 * np.max(np.abs(vector)))
        np.testing.assert_array_less(np.abs(scalar - vector) / scale, 1e-11)
        np.testing.assert_array_less(np.abs(inlined - vector) / scale, 1e-11)


@pytest.mark.parametrize("seed", [3, 4])
def test_count_vector_and_scalar_forms_agree(seed):
    for (p, Kt, kh, Mp, Gamma, eps, _), G, rng in _random_configurations(seed):
        lam = rng.uniform(0.0, 40.0, 30)
        vector = feq.eigen_count(lam, G)
        scalar = [feq._count_point(float(x), p, Kt, kh, Mp, Gamma, eps) for x in lam]
        assert vector.tolist() == scalar
        assert int(feq.eigen_count(float(lam[0]), G)[0]) == scalar[0]       # the one-point path of eigen_count
        assert max(scalar) >= 3                                              # probes above several roots


@pytest.mark.parametrize("seed", [5])
def test_element_stiffness_vector_and_scalar_forms_agree(seed):
    rng = np.random.default_rng(seed)
    lam = rng.uniform(0.0, 3.0, 50)
    p = rng.choice([0.0, 1.0], 50) * rng.uniform(0.0, 19.0, 50)
    h = rng.choice([1.0, 0.5, 0.25, 0.1], 50)
    vector = feq._element_stiffness(lam, p, h)
    for i in range(lam.size):
        scalar = np.array(feq._element_stiffness_scalar(float(lam[i]), float(p[i]), float(h[i])))
        np.testing.assert_allclose(scalar, vector[i], rtol=0, atol=1e-11 * np.max(np.abs(vector[i])))


@pytest.mark.parametrize("seed", [6, 7])
def test_eigenvalues_vector_and_scalar_forms_agree(seed):
    for (p, Kt, kh, Mp, Gamma, eps, _), G, _ in _random_configurations(seed):
        vector = feq.eigenvalues(G, 8)[0]
        scalar = np.array(feq.eigenvalues_scalar(p, Kt, kh, Mp, Gamma, eps, 8))
        np.testing.assert_allclose(scalar, vector, rtol=1e-13)


@pytest.mark.parametrize("param, lo, hi", [("k", 0.0, 9e3), ("D", 0.01, 0.3), ("T0", 0.0, 0.8), ("K", 1.0, 60.0)])
def test_a_cable_sweep_solves_the_cable_free_link_once_and_gives_each_row_as_solved_alone(param, lo, hi):
    """A sweep over what only the cables feel solves the link without cables once (solver.frequencies):
    every row equals the batch solve of all the sweep's configurations, to the last bit."""
    from cablelink.solver.frequencies import _GROUP_PARAMS, _physical_values, sweep

    rig = PAPER_RIG.replace(mp=0.07, Jp=1e-3, k_hub=80.0, e=0.02)
    values = np.linspace(lo, hi, 257)
    answer = sweep(rig, param, values, 4, chunk=100)
    phys = _physical_values(rig, param, values)
    G = Groups.from_arrays(cables=0.0, **{n: v for n, v in phys.items() if n in _GROUP_PARAMS})
    batch = feq.eigenvalues(G, 4) ** 2 * G.omega_scale[:, None] / (2 * math.pi)
    assert np.array_equal(np.array(answer.without_cables_hz), batch)
    assert np.ptp(np.array(answer.with_cables_hz)[:, 0]) > 0          # (the cables' side does vary)
