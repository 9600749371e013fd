"""The frequency equation's determinant, count and sub-element stiffness against independent results.

The determinant is written once (solver/beam_column.py, for floats and arrays alike): its roots are
checked against the boundary conditions written again here in the classical sin/cos/sinh/cosh basis.
The Wittrick-Williams count and its sub-element stiffness are written once too (solver/wittrick_williams.py,
one elimination for floats and arrays): the count is checked against the determinant's roots, the
stiffness against the textbook cubic element (stiffness, geometric stiffness, consistent mass) to second
order. The root refinement is one method written once (Anderson-Bjorck, :func:`refine_roots`) for floats (one
configuration) and arrays (sweeps, batches): both paths are checked against the root of the classical boundary
matrix solved in 30 digits, and against classical roots (``n pi`` of ``lam^6 sin(lam)``), not against each other.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import cablelink.solver.frequency_equation as feq
from cablelink.solver.buckling import buckling_pretension
from cablelink.solver.errors import SolverError
from cablelink.solver.frequency_equation import Groups, scalar_groups
from cablelink.solver.parameters import PAPER_RIG
from cablelink.solver.wittrick_williams import _FEW_POINTS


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


def _boundary_matrix(lam, p, Kt, kh, Mp, Gamma, eps):
    """The four boundary conditions (Eqs. 23-25 with the effects) on ``A sin(a x) + B cos(a x) + C sinh(g x) +
    E cosh(g x)``, written here from the conventions in the classical basis the solver does not use, with ``a^2,
    g^2`` the roots of their characteristic polynomials ``z^2 -+ p z - lam^4`` (numpy's polynomial roots)."""
    lam4 = lam**4
    a = math.sqrt(max(np.roots([1.0, -p, -lam4]).real))
    g = math.sqrt(max(np.roots([1.0, p, -lam4]).real))
    s, c, S, C = math.sin(a), math.cos(a), math.sinh(g), math.cosh(g)
    d = [[s, c, S, C], [a * c, -a * s, g * C, g * S], [-a * a * s, -a * a * c, g * g * S, g * g * C],
         [-a**3 * c, a**3 * s, g**3 * C, g**3 * S]]                       # derivatives 0..3 at x = 1
    root_moment = [0.0, -a * a, 0.0, g * g]                                 # psi''(0)
    root_slope = [a, 0.0, g, 0.0]                                           # psi'(0)
    rows = [[0.0, 1.0, 0.0, 1.0],                                           # psi(0) = 0
            root_slope if math.isinf(kh) else [m - kh * r for m, r in zip(root_moment, root_slope)],
            [d[3][j] + p * d[1][j] + lam4 * Mp * (d[0][j] + eps * d[1][j]) - Kt * d[0][j] for j in range(4)],
            [d[2][j] - lam4 * (Mp * eps * d[0][j] + (Mp * eps * eps + Gamma) * d[1][j]) for j in range(4)]]
    A = np.array(rows)
    return A / np.linalg.norm(A, axis=1, keepdims=True)


def _singularity(lam, groups):
    """Smallest over largest singular value of the (row-scaled) boundary matrix: 0 at a natural frequency."""
    sv = np.linalg.svd(_boundary_matrix(lam, *groups), compute_uv=False)
    return sv[-1] / sv[0]


@pytest.mark.parametrize("seed", [1, 2])
def test_the_one_determinant_vanishes_where_the_classical_boundary_matrix_is_singular(seed):
    """The determinant (solver.beam_column, one transcription for floats and arrays) against the boundary
    conditions written again in the classical sin/cos/sinh/cosh basis: its roots, by the single-configuration
    path (floats) and the array path, make that matrix singular; half-way between two roots it is not."""
    for (p, Kt, kh, Mp, Gamma, eps, _), G, rng in _random_configurations(seed):
        groups = (p, Kt, kh, Mp, Gamma, eps)
        scalar = np.array(feq.eigenvalues_scalar(*groups, 4))
        vector = feq.eigenvalues(G, 4)[0]
        for lam in np.concatenate([scalar, vector]):
            assert _singularity(float(lam), groups) < 1e-12
        for lam in 0.5 * (scalar[:-1] + scalar[1:]):
            assert _singularity(float(lam), groups) > 1e-7
        # one determinant: a float evaluation and an array evaluation are the same function of lam
        lam = np.sort(rng.uniform(0.05, 12.0, 20))
        c1, c2 = feq._hub_weights(kh)
        floats = np.array([feq.determinant_scalar(float(x), p, Kt, c1, c2, Mp, Gamma, eps) for x in lam])
        arrays = feq.determinant(lam, G)
        scale = np.maximum(np.abs(arrays), 1e-3 * np.max(np.abs(arrays)))
        np.testing.assert_array_less(np.abs(floats - arrays) / scale, 1e-11)


@pytest.mark.parametrize("seed", [3, 4])
def test_the_count_below_lam_is_the_number_of_determinant_roots_below_it(seed):
    """The Wittrick-Williams count (the sub-element stiffness and Sylvester's law, solver.wittrick_williams)
    against the zeros of the determinant (solver.beam_column, checked against the classical boundary matrix
    above): at random points and 1e-4 either side of each root, by the one-point path (floats) and the array
    path alike, the count is the number of roots below the point."""
    for (p, Kt, kh, Mp, Gamma, eps, _), G, rng in _random_configurations(seed):
        roots = feq.eigenvalues(G, 18)[0]
        lam = rng.uniform(0.0, 40.0, 30)
        lam = lam[np.min(np.abs(lam[:, None] - roots[None, :]), axis=1) > 1e-6 * lam]   # off the roots
        lam = np.concatenate([lam, roots[:12] * (1 - 1e-4), roots[:12] * (1 + 1e-4)])   # and close either side
        assert lam.max() < roots[-1]
        expected = np.searchsorted(roots, lam)
        assert lam.size > _FEW_POINTS
        assert feq.eigen_count(lam, G).tolist() == expected.tolist()
        assert feq.eigen_count(lam[:5], G).tolist() == expected[:5].tolist()              # a few points
        assert [int(feq.eigen_count(float(x), G)[0]) for x in lam] == expected.tolist()   # the one-point path
        assert expected.max() >= 3                                                          # above several roots


def _classical_element(h):
    """The Euler-Bernoulli cubic element of length h (EI = rho = 1; DOFs psi(0), psi'(0), psi(h), psi'(h)):
    its stiffness, its geometric stiffness for a unit axial tension and its consistent mass (textbook)."""
    KE = np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                   [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]]) / h**3
    KG = np.array([[36, 3 * h, -36, 3 * h], [3 * h, 4 * h * h, -3 * h, -h * h],
                   [-36, -3 * h, 36, -3 * h], [3 * h, -h * h, -3 * h, 4 * h * h]]) / (30 * h)
    M = np.array([[156, 22 * h, 54, -13 * h], [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                  [54, 13 * h, 156, -22 * h], [-13 * h, -3 * h * h, -22 * h, 4 * h * h]]) * h / 420
    return KE, KG, M


@pytest.mark.parametrize("h", [1.0, 0.25])
@pytest.mark.parametrize("lam4_h4, p_h2", [(1.0, 0.0), (0.0, 1.0), (1.0, 1.0), (2.0, -1.0)])
def test_sub_element_stiffness_tends_to_the_classical_element_at_second_order(h, lam4_h4, p_h2):
    """The exact dynamic stiffness of a sub-element (one elimination, floats and arrays) against the textbook
    cubic element: ``K(lam, p) = KE - p KG - lam^4 M + O(t^2)`` as ``lam^4, p ~ t -> 0``, so the residual
    falls fourfold each time t halves (twofold, were the mass or geometric stiffness wrong)."""
    KE, KG, M = _classical_element(h)
    residuals = {"floats": [], "arrays": []}
    for t in (0.4, 0.2, 0.1, 0.05):
        lam4, p = t * lam4_h4 / h**4, t * p_h2 / h**2
        lam = lam4**0.25
        classical = KE - p * KG - lam4 * M
        floats = np.array(feq._element_stiffness_scalar(lam, p, h))
        arrays = feq._element_stiffness(np.full(20, lam), np.full(20, p), h)[0]     # (more than _FEW_POINTS)
        assert _FEW_POINTS < 20
        for path, K in (("floats", floats), ("arrays", arrays)):
            residuals[path].append(np.max(np.abs(K - classical)) / np.max(np.abs(KE)))
    for path, r in residuals.items():
        rates = np.array(r[:-1]) / np.array(r[1:])
        assert np.all((rates > 3.6) & (rates < 4.4)), (path, rates)
        assert r[0] < 0.01 * t_first_order(lam4_h4, p_h2), (path, r)


def t_first_order(lam4_h4, p_h2):
    """The size of the first-order terms at t = 0.4 relative to KE (about t (lam^4 h^4/420*156/12 + p h^2/10))."""
    return 0.4 * (lam4_h4 * 156 / 420 / 12 + abs(p_h2) * 36 / 30 / 12)


def _classical_root(lam0, p, Kt, kh, Mp, Gamma, eps, digits=30):
    """The root near ``lam0`` of the classical boundary matrix's determinant (:func:`_boundary_matrix`'s rows,
    sin/cos/sinh/cosh) in ``digits`` digits (mpmath), with ``a^2, g^2 = (sqrt(p^2 + 4 lam^4) +- p)/2``."""
    import mpmath as mp

    mp.mp.dps = digits
    p, Kt, Mp, Gamma, eps = (mp.mpf(x) for x in (p, Kt, Mp, Gamma, eps))

    def det(lam):
        lam4 = lam**4
        root = mp.sqrt(p * p + 4 * lam4)
        a, g = mp.sqrt((root + p) / 2), mp.sqrt((root - p) / 2)
        s, c, S, C = mp.sin(a), mp.cos(a), mp.sinh(g), mp.cosh(g)
        d = [[s, c, S, C], [a * c, -a * s, g * C, g * S], [-a * a * s, -a * a * c, g * g * S, g * g * C],
             [-a**3 * c, a**3 * s, g**3 * C, g**3 * S]]
        slope, moment = [a, 0, g, 0], [0, -a * a, 0, g * g]
        rows = [[0, 1, 0, 1], slope if math.isinf(kh) else [m - kh * r for m, r in zip(moment, slope)],
                [d[3][j] + p * d[1][j] + lam4 * Mp * (d[0][j] + eps * d[1][j]) - Kt * d[0][j] for j in range(4)],
                [d[2][j] - lam4 * (Mp * eps * d[0][j] + (Mp * eps * eps + Gamma) * d[1][j]) for j in range(4)]]
        return mp.det(mp.matrix(rows))

    # bisection on a bracket 1e-10 either side of the float root (which must therefore be that close)
    lo, hi = mp.mpf(lam0) * (1 - mp.mpf("1e-10")), mp.mpf(lam0) * (1 + mp.mpf("1e-10"))
    f_lo = det(lo)
    assert f_lo * det(hi) < 0
    for _ in range(64):                      # 2e-10 / 2^64 ~ 1e-29: far below an ulp
        mid = (lo + hi) / 2
        f_mid = det(mid)
        lo, hi, f_lo = (mid, hi, f_mid) if f_mid * f_lo > 0 else (lo, mid, f_lo)
    return float((lo + hi) / 2)


@pytest.mark.parametrize("seed", [6, 7])
def test_the_root_refinement_reaches_the_30_digit_root_in_floats_and_arrays(seed):
    """The one root refinement on both paths (floats for one configuration, arrays for a sweep), against the
    root of the classical boundary matrix solved in 30 digits: within 64 ulps (the refinement stops at a bracket
    4 eps lam wide; the rest is the determinant's rounding near the root), not against each other."""
    worst = {"floats": 0.0, "arrays": 0.0}
    for (p, Kt, kh, Mp, Gamma, eps, _), G, _ in _random_configurations(seed, n=5):
        floats = feq.eigenvalues_scalar(p, Kt, kh, Mp, Gamma, eps, 4)
        arrays = feq.eigenvalues(G, 4)[0]
        for k in range(4):
            exact = _classical_root(floats[k], p, Kt, kh, Mp, Gamma, eps)
            for path, lam in (("floats", floats[k]), ("arrays", float(arrays[k]))):
                worst[path] = max(worst[path], abs(lam - exact) / exact)
    assert worst["floats"] < 64 * np.finfo(float).eps, worst
    assert worst["arrays"] < 64 * np.finfo(float).eps, worst


@pytest.mark.parametrize("path", ["floats", "arrays"])
def test_the_root_refinement_closes_on_known_roots_and_refuses_lost_digits(path):
    """:func:`refine_roots` on ``lam^6 (e^lam - e^r)`` (the growth the method divides out, times a convex
    function whose root is ``r``) from brackets of the grid's width around ``r = n pi``: each root within 4 eps
    (the stopping rule) in at most 7 evaluations (Anderson-Bjorck is superlinear: 6 here; regula falsi without its
    scaling keeps the convex side's end and needs 22-23); a root at a bracket's end is that end; a bracket without
    a sign change and a NaN value are a SolverError (never a silent number)."""
    evaluations = []

    def value(x, r):
        evaluations.append(np.size(x))
        return x**6 * (np.exp(x) - np.exp(r))

    exact = np.pi * np.arange(1, 6)
    lo = exact - 0.3
    hi = lo + 0.7707
    if path == "floats":
        def refine(lo, hi, r, det=value):
            return np.array([feq.refine_roots(lambda x, rk=rk: float(det(x, rk)), a, float(det(a, rk)), b,
                                              float(det(b, rk)), math)
                             for a, b, rk in zip(lo.tolist(), hi.tolist(), r.tolist())])
    else:
        def refine(lo, hi, r, det=value):
            return feq.refine_roots(lambda x, index: det(x, r[index]), lo, det(lo, r), hi, det(hi, r))
    roots = refine(lo, hi, exact)
    assert np.max(np.abs(roots / exact - 1)) <= 4 * np.finfo(float).eps
    assert sum(evaluations) - 2 * exact.size <= 7 * exact.size          # (the brackets' ends: two per root)
    assert refine(exact[:1], exact[:1] + 0.5, exact[:1])[0] == exact[0]
    with pytest.raises(SolverError):
        refine(lo[:1], lo[:1] + 0.1, exact[:1])                                   # no sign change
    with pytest.raises(SolverError):
        refine(lo[:1], hi[:1], exact[:1], det=lambda x, r: np.where(np.abs(x - r) < 0.2, np.nan, value(x, r)))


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


@pytest.mark.parametrize("kh", [math.inf, 5.0, 0.8])
def test_stability_rule_on_both_paths_against_the_classical_buckling_load(kh):
    """The stability rule (one for floats and arrays) against the classical buckling load of a column clamped
    in a rotational spring ``kh`` at the root and free at the tip: ``sqrt(p) tan(sqrt(p)) = kh`` (``p_cr = pi^2/4``
    clamped), solved here by bisection. Just below it the single configuration solves and the arrays say
    stable; just above (still far below the clamped-pinned bound that needs no count) the single configuration
    raises BucklingError and the arrays say unstable."""
    lo, hi = 1e-9, (math.pi / 2) ** 2 * (1 - 1e-12)
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if math.sqrt(mid) * math.tan(math.sqrt(mid)) < kh else (lo, mid)
    p_cr = 0.5 * (lo + hi)
    assert p_cr < 0.2 * feq.P_CLAMPED_PINNED
    for p in (p_cr * (1 - 1e-6), p_cr * (1 + 1e-6), 3.0 * p_cr):
        below = p < p_cr
        G = Groups(*(np.array([x]) for x in (p, 0.0, kh, 0.0, 0.0, 0.0, 1.0)))
        assert feq.check_stable(G).tolist() == [below]
        if below:
            assert len(feq.eigenvalues_scalar(p, 0.0, kh, 0.0, 0.0, 0.0, 2)) == 2
        else:
            with pytest.raises(feq.BucklingError):
                feq.eigenvalues_scalar(p, 0.0, kh, 0.0, 0.0, 0.0, 2)
