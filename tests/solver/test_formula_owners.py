"""The formulas with one owner (issue 22 item 2) against what they are derived from.

- the linearised cable spring and compression (solver.parameters.taut_cables_spring, used by the
  frequency solver, the buckling search and the simulator) against the cable law itself, differentiated
  numerically about the straight link (solver.simulation.cables.cables_at: lengths and tensions, no
  linearisation);
- the beam-column wavenumbers (solver.beam_column.beam_column_wavenumbers, used by the uniform and the
  segmented link) against their characteristic polynomials, also where the compression dwarfs the
  frequency (the cancellation the formula avoids);
- the tip's terms (solver.beam_column.tip_determinant, called by the uniform and the segmented link's
  determinants, read off by tip_rows, tip_conditions and tip_block) against the cables' spring and the
  payload's kinetic energy (payload_mass_form) and the shear and moment rows they make;
- the root pair's states at the tip (the one twin kept, for the single configuration's speed: the uniform
  closure's and segmented._root_pair_state) against the general basis combined by the root conditions;
each on floats and on arrays, which are one formula (the root pair: floats).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.beam_column import (beam_column_wavenumbers, payload_inertia, payload_mass_form, tip_block,
                                          tip_conditions, tip_determinant)
from cablelink.solver.parameters import cables_taut_count, taut_cables_spring, tip_spring_and_axial_load
from cablelink.solver.simulation.cables import cables_at, compression, rest_length, transverse_pull


def _pull(y, L, D, T0, k):
    """The cables' transverse pull on the tip at v(L) = y [N] and their compression of the link [N], by the law."""
    l0 = rest_length(L, D)
    d1, d2, l1, l2, _, _, T1, T2 = cables_at(L, y, D, T0, k, l0)
    return transverse_pull(T1, T2, d1, d2, l1, l2), compression(T1, T2, l1, l2, L)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_the_cable_spring_is_the_derivative_of_the_cable_law(seed):
    rng = np.random.default_rng(seed)
    for _ in range(20):
        L, D, k = rng.uniform(0.2, 1.5), rng.uniform(0.01, 0.3), rng.uniform(10.0, 1e4)
        T0 = float(rng.choice([0.0, rng.uniform(0.01, 5.0)]))
        count = cables_taut_count(True, T0)
        K_tip, P = taut_cables_spring(count, k, D, L, T0)
        # central differences of the pull, extrapolated (Richardson): with T0 = 0 the pull's curvature jumps at
        # y = 0 (the other cable takes over), an O(h) term that 2 s(h) - s(2h) removes; the pull varies on the
        # scale D, so h = 1e-4 D leaves O(1e-8) of truncation and eps (l0/D)^2 D/h < 1e-7 of rounding
        h = 1e-4 * D

        def central(step):
            return (_pull(step, L, D, T0, k)[0] - _pull(-step, L, D, T0, k)[0]) / (2 * step)

        assert K_tip == pytest.approx(2 * central(h) - central(2 * h), rel=1e-6)
        # (the law's lengths at rest round to an ulp of l0: a tension of k ulp(l0) is its floor)
        assert P == pytest.approx(_pull(0.0, L, D, T0, k)[1], rel=1e-12, abs=8 * k * np.spacing(rest_length(L, D)))
        # the frequency solver's cables: this law with one cable taut at T0 = 0 (Eq. 6) and both with T0 > 0
        assert count == (2 if T0 > 0 else 1)
        assert tip_spring_and_axial_load(True, k, D, L, T0) == (K_tip, P)
        assert tip_spring_and_axial_load(False, k, D, L, T0) == (0.0, 0.0)
        if T0 == 0:
            assert K_tip == pytest.approx(k * D * D / (D * D + L * L), rel=1e-15)


def test_the_cable_spring_of_a_sweep_is_the_same_formula_as_of_one_rig():
    rng = np.random.default_rng(4)
    n = 200
    cables = rng.uniform(size=n) < 0.8
    k, D, L = rng.uniform(0, 1e4, n), rng.uniform(0, 0.3, n), rng.uniform(0.2, 1.5, n)
    T0 = np.where(rng.uniform(size=n) < 0.5, 0.0, rng.uniform(0, 5, n))
    K_tip, P = tip_spring_and_axial_load(cables.astype(float), k, D, L, T0)
    for i in range(n):
        one = tip_spring_and_axial_load(bool(cables[i]), float(k[i]), float(D[i]), float(L[i]), float(T0[i]))
        np.testing.assert_allclose([K_tip[i], P[i]], one, rtol=4e-16, atol=0.0)


@pytest.mark.parametrize("p_scale", [0.0, 1.0, 1e3, 1e8])
def test_the_wavenumbers_solve_their_characteristic_polynomials(p_scale):
    """``sin(a x)`` and ``exp(-g x)`` solve ``psi'''' + p psi'' - lam^4 psi = 0`` when ``a^4 - p a^2 = lam^4`` and
    ``g^4 + p g^2 = lam^4``: each residual within a few ulps of the terms' size, on floats and on arrays."""
    rng = np.random.default_rng(5)
    lam = np.concatenate([rng.uniform(1e-3, 1.0, 30), rng.uniform(1.0, 200.0, 30)])
    p = p_scale * rng.uniform(0.0, 1.0, lam.size)
    lam4 = lam**4
    a, g = beam_column_wavenumbers(lam4, p, np)
    floats = [beam_column_wavenumbers(float(x4), float(pp), math) for x4, pp in zip(lam4, p)]
    np.testing.assert_allclose(np.array(floats), np.array([a, g]).T, rtol=4e-16, atol=0.0)
    for z, sign in ((a * a, -1.0), (g * g, 1.0)):
        residual = z * z + sign * p * z - lam4
        size = z * z + p * z + lam4
        np.testing.assert_array_less(np.abs(residual), 1e-14 * size)
        assert np.all(z > 0)


@pytest.mark.parametrize("path", ["floats", "arrays"])
def test_the_tip_terms_are_the_cable_spring_less_the_payload_inertia(path):
    """The tip's terms, written once (solver.beam_column.tip_determinant) and read off it by tip_rows and
    tip_block, against what they are derived from: the block ``(b11, b12, b22)`` is the cables' tip spring Kt on
    the deflection less ``lam^4`` times the Hessian of half the payload's mass form (``payload_mass_form``, the
    kinetic energy the mode shapes normalise with: ``Mp (v + eps r)^2 + Gamma r^2``; central differences, exact
    for a quadratic) to 1e-14; the rows are the tip shear with the axial load's share, ``T1 = d3 + p d1 -
    (b11 d0 + b12 d1)``, and the moment, ``T2 = d2 + b12 d0 + b22 d1`` (Eqs. 23-24 with the effects), to 1e-13;
    and the determinant is ``T1(f) T2(h) - T1(h) T2(f)`` of those rows exactly (the read-off is exact: the terms
    with the unit solutions' zeros vanish)."""
    rng = np.random.default_rng(11)
    n = 200
    lam4, p, Kt = rng.uniform(0, 1e4, n), rng.uniform(-5, 5, n), rng.uniform(0, 300, n)
    Mp, Gamma, eps = rng.uniform(0, 3, n), rng.uniform(0, 0.5, n), rng.uniform(-0.3, 0.3, n)
    f, h = rng.normal(size=(4, n)), rng.normal(size=(4, n))
    if path == "floats":
        def each(fun, *args):
            out = [fun(*(float(a[i]) for a in args)) for i in range(n)]
            return np.array(out, float).T
    else:
        def each(fun, *args):
            return np.array(fun(*args), float)
    Q = payload_mass_form
    hessian = [(Q(1.0, 0.0, Mp, Gamma, eps) + Q(-1.0, 0.0, Mp, Gamma, eps)) / 2,
               (Q(1.0, 1.0, Mp, Gamma, eps) - Q(1.0, -1.0, Mp, Gamma, eps) - Q(-1.0, 1.0, Mp, Gamma, eps)
                + Q(-1.0, -1.0, Mp, Gamma, eps)) / 8,
               (Q(0.0, 1.0, Mp, Gamma, eps) + Q(0.0, -1.0, Mp, Gamma, eps)) / 2]
    expected = [Kt - lam4 * hessian[0], -lam4 * hessian[1], -lam4 * hessian[2]]
    block = each(tip_block, lam4, Kt, Mp, Gamma, eps)
    scale = np.abs(Kt) + lam4 * (Mp + Gamma + 1)
    assert np.max(np.abs(block - np.array(expected)) / scale) < 1e-14
    b11, b12, b22 = expected
    rows = [each(tip_conditions, *d, lam4, p, Kt, Mp, Gamma, eps) for d in (f, h)]
    for d, (T1, T2) in zip((f, h), rows):
        size = np.abs(d).max(axis=0) * (1 + np.abs(p) + scale)
        assert np.max(np.abs(T1 - (d[3] + p * d[1] - (b11 * d[0] + b12 * d[1]))) / size) < 1e-13
        assert np.max(np.abs(T2 - (d[2] + b12 * d[0] + b22 * d[1])) / size) < 1e-13
    m11, m12, m22 = payload_inertia(Mp, Gamma, eps)
    D = each(tip_determinant, *f, *h, lam4, p, Kt, m11, m12, m22)
    (T1f, T2f), (T1h, T2h) = rows
    assert np.array_equal(D, T1f * T2h - T1h * T2f)


def test_the_root_pair_states_are_the_basis_combined_by_the_root_conditions(monkeypatch):
    """The root pair's values and derivatives at the tip, in the factored form both determinants write (the uniform
    link's closure at xi = 1, the segmented link's ``_root_pair_state`` at any h; docs/performance.md says why the
    closure keeps its own copy), against the general basis (``_basis``: the four functions and their derivatives)
    combined by the root conditions' coefficients (``_root_coefficients``): each state within 16 eps of the sum of
    its terms' magnitudes, and the two copies the same operations (equal exactly)."""
    from cablelink.solver import beam_column
    from cablelink.solver.beam_column import _basis, _hub_weights, _root_coefficients
    from cablelink.solver.segmented import _root_pair_state

    seen = []
    monkeypatch.setattr(beam_column, "tip_determinant", lambda *args: seen.append(args[:8]) or 0.0)
    rng = np.random.default_rng(4)
    for _ in range(300):
        lam = rng.uniform(0.05, 40.0)
        p = float(rng.choice([0.0, rng.uniform(0.0, 2.0)]))
        kh = float(rng.choice([math.inf, 10.0 ** rng.uniform(-1.0, 3.0)]))
        c1, c2 = _hub_weights(kh)
        beam_column.determinant_function(p, 1.0, c1, c2, 0.1, 0.01, 0.0, math)(lam)
        lam2 = lam * lam
        a, g = (lam, lam) if p == 0 else beam_column_wavenumbers(lam2 * lam2, p, math)
        uniform = seen[-1]
        segmented = tuple(d for state in _root_pair_state(a, g, 1.0, c1, c2, math) for d in state)
        assert uniform == segmented
        basis = _basis(1.0, a, g)                                     # (derivative, function)
        for coefficients, states in zip(_root_coefficients(np.array(a), np.array(g), kh), (uniform[:4], uniform[4:])):
            reference = basis @ coefficients
            scale = np.abs(basis) @ np.abs(coefficients)
            assert np.all(np.abs(np.array(states) - reference) <= 16 * np.finfo(float).eps * scale), (lam, p, kh)
