"""Parts of the time simulator (solver/simulation/) tested alone, against what they did not compute.

* the exponential integrator's phi functions against ``scipy.linalg.expm`` of the augmented matrix;
* the event locator's cubic Hermite root against cubics whose root is known (Hermite reproduces them);
* the cable scalars (lengths, tensions, energy and its Hessian) against the geometry of the anchors,
  the integral of the tension along the cable and finite differences;
* the time step's order (2: the error falls by 4 when the step halves, on a smooth manoeuvre without
  cable switches) and the energy drift's (2 as well, hub held, both cables taut throughout).
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.linalg import expm

from cablelink.solver.manoeuvre import Manoeuvre
from cablelink.solver.parameters import Rig, rig_tip_spring_and_axial_load
from cablelink.solver.simulation import ModalModel, simulate
from cablelink.solver.simulation.events import hermite_root as _hermite_root
from cablelink.solver.simulation.phi import phis as _phis

STEEL = Rig()


# ------------------------------------------------------------------------------------- phi functions
def _phis_by_expm(x: complex, k_max: int = 4) -> np.ndarray:
    """phi_0..phi_k_max of x: the first row of expm([[x, e_1^T], [0, J]]), J the (k_max x k_max) shift
    (Al-Mohy and Higham's augmented matrix; phi_k(x) = int_0^1 e^{(1-s)x} s^{k-1}/(k-1)! ds)."""
    A = np.zeros((k_max + 1, k_max + 1), dtype=complex)
    A[0, 0] = x
    A[np.arange(k_max), np.arange(1, k_max + 1)] = 1.0
    return expm(A)[0]


def test_phi_functions_match_expm_of_the_augmented_matrix():
    rng = np.random.default_rng(11)
    # both branches (|x| < 0.6: series and backward recurrence; above: forward recurrence), their
    # seam, the damped oscillators of a step (Re x < 0, large Im x), and 0 itself
    radii = np.concatenate([[0.0, 1e-12, 1e-6, 0.01, 0.3, 0.5999, 0.6001, 0.61, 1.0, 3.0, 20.0, 300.0],
                            10 ** rng.uniform(-4, 2.5, 60)])
    angles = np.concatenate([rng.uniform(0, 2 * np.pi, radii.size - 8), [np.pi / 2, np.pi, 0.0, -np.pi / 2] * 2])
    x = radii * np.exp(1j * angles)
    x = x[np.real(x) < 50]                      # (e^x beyond overflows nothing, but is not a step's)
    ours = _phis(x)
    assert ours.shape == (5, x.size)
    for i, xi in enumerate(x):
        ref = _phis_by_expm(complex(xi))
        np.testing.assert_allclose(ours[:, i], ref, rtol=2e-12, atol=1e-15, err_msg=f"x = {xi}")
    # an array of any shape: the same values element by element
    grid = x[:12].reshape(3, 4)
    np.testing.assert_array_equal(_phis(grid), ours[:, :12].reshape(5, 3, 4))


# ------------------------------------------------------------------------------------ Hermite root
def test_hermite_root_finds_the_root_of_a_cubic_it_reproduces():
    """A cubic g with exactly one root t* in (0, tau): its Hermite data (values and slopes at 0 and tau)
    define g itself, so the root must be t* to rounding."""
    rng = np.random.default_rng(12)
    checked = 0
    for _ in range(400):
        tau = 10 ** rng.uniform(-4, -1)
        t_star = rng.uniform(0.02, 0.98) * tau
        # g(t) = c (t - t*) (t^2 + b t + d): the quadratic factor without roots in [0, tau]
        b, d, c = rng.uniform(-3, 3) * tau, rng.uniform(0.3, 3) * tau**2, rng.choice([-1.0, 1.0]) * 10 ** rng.uniform(-3, 3)
        other = np.roots([1.0, b, d])
        if np.any((np.abs(other.imag) < 1e-14) & (other.real >= 0) & (other.real <= tau)):
            continue
        g = lambda t: c * (t - t_star) * (t * t + b * t + d)
        dg = lambda t: c * ((t * t + b * t + d) + (t - t_star) * (2 * t + b))
        root = _hermite_root(g(0.0), g(tau), dg(0.0), dg(tau), tau)
        # to rounding: the cubic's values (size max|g| on the step) are known to ~1e-15 of it, so its
        # root to that over the slope at the root (a root near another one is ill-conditioned)
        condition = max(abs(g(0.0)), abs(g(tau))) / abs(dg(t_star))
        assert abs(root - t_star) <= 1e-13 * condition + 1e-14 * tau, (tau, t_star, root, condition)
        checked += 1
    assert checked > 200


def test_hermite_root_of_a_switching_function_sampled_at_a_step():
    """A smooth g (a tension changing sign mid-step): the cubic's root is within O(tau^4) of g's."""
    errors = []
    for tau in (0.04, 0.02, 0.01):
        t0 = 0.3
        g = lambda t: np.cos(7 * (t0 + t)) - 0.2
        dg = lambda t: -7 * np.sin(7 * (t0 + t))
        exact = (np.arccos(0.2) / 7 - t0)
        lo = exact - 0.37 * tau                         # the step [lo, lo + tau] brackets the root
        h_g = lambda t: g(lo + t)
        h_dg = lambda t: dg(lo + t)
        errors.append(abs(lo + _hermite_root(h_g(0.0), h_g(tau), h_dg(0.0), h_dg(tau), tau) - exact))
    rates = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(rates > 3.5), (errors, rates)


# ---------------------------------------------------------------------------------- cable scalars
@pytest.mark.parametrize("T0", [0.0, 0.7])
def test_cable_state_is_the_geometry_of_the_anchors(T0):
    """Tip at (L, sum q_i psi_i(L)), anchors at (0, +D) (cable 1) and (0, -D) (cable 2): the lengths
    by Pythagoras, the tensions max(0, T0 + k (l - l0)), the energy the integral of the tension."""
    rig = STEEL.replace(T0=T0)
    model = ModalModel(rig, 6)
    rng = np.random.default_rng(13)
    q = rng.normal(0.0, 1.0, (20, 6)) * 2e-3 / (1 + np.arange(6)) ** 2
    x, y, l1, l2, g1, g2, T1, T2 = model.cable_state(q)
    y_ref = q @ model.shapes(np.array([rig.L]))[:, 0]          # the mode shapes at the tip, not the model's a
    l0 = math.hypot(rig.L, rig.D)
    l1_ref, l2_ref = np.hypot(rig.L, y_ref - rig.D), np.hypot(rig.L, y_ref + rig.D)
    np.testing.assert_allclose(y, y_ref, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(x, rig.L)
    np.testing.assert_allclose(l1, l1_ref, rtol=1e-14)
    np.testing.assert_allclose(l2, l2_ref, rtol=1e-14)
    np.testing.assert_allclose(T1, np.maximum(0.0, T0 + rig.k * (l1_ref - l0)), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(T2, np.maximum(0.0, T0 + rig.k * (l2_ref - l0)), rtol=1e-9, atol=1e-12)
    assert np.any(T1 == 0) or T0 > 0                              # (slack cables occur without pretension)

    def work(l):           # the work stored in one cable stretched from l0 to l
        tension = lambda s: max(0.0, T0 + rig.k * (s - l0))
        return quad(tension, l0, l, points=[l0 - T0 / rig.k], epsabs=1e-16)[0]
    E_ref = np.array([work(a) + work(b) for a, b in zip(l1_ref, l2_ref)])
    np.testing.assert_allclose(model.cable_energy(q), E_ref, rtol=1e-7, atol=1e-14)


@pytest.mark.parametrize("foreshortening", [False, True])
def test_linearised_cable_spring_is_the_hessian_of_the_cable_energy(foreshortening):
    """With T0 > 0 both cables are taut near q = 0: the regime's stiffness (both taut) is the Hessian of
    the cables' energy by central differences, and (without foreshortening) the frequency solver's
    tip spring K_tip a a^T (one owner of Eq. 6 and its pretensioned form)."""
    rig = STEEL.replace(T0=0.8)
    model = ModalModel(rig, 4, axial_softening=foreshortening, foreshortening=foreshortening)
    n = model.n
    E = lambda q: float(model.cable_energy(q[None])[0])

    def hessian(h):
        H = np.empty((n, n))
        for i in range(n):
            for j in range(n):
                ei, ej = np.eye(n)[i] * h, np.eye(n)[j] * h
                H[i, j] = (E(ei + ej) - E(ei - ej) - E(-ei + ej) + E(-ei - ej)) / (4 * h * h)
        return H
    H = (4 * hessian(5e-6) - hessian(1e-5)) / 3          # Richardson: the O(h^2) of the differences removed
    K = model.cable_hessian(2)
    np.testing.assert_allclose(K, H, rtol=1e-5, atol=1e-6 * np.max(np.abs(K)))
    if not foreshortening:
        K_tip, _ = rig_tip_spring_and_axial_load(rig)
        np.testing.assert_allclose(K, K_tip * np.outer(model.a, model.a), rtol=1e-12)


# ------------------------------------------------------------------------------------------ rates
def test_time_step_is_second_order_without_cable_switches():
    """No cables (no switches), the paper's quintic manoeuvre: the tip's error against a 16x finer step
    falls by 4 each time the step halves."""
    rig = STEEL.replace(cables=False)
    ref = simulate(rig, duration=2.0, fs=200.0, max_step=3.125e-4)
    peak = np.max(np.abs(ref.tip_m))
    errors = [np.max(np.abs(simulate(rig, duration=2.0, fs=200.0, max_step=h).tip_m - ref.tip_m)) / peak
              for h in (0.02, 0.01, 0.005)]
    rates = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all((rates > 1.8) & (rates < 2.3)), (errors, rates)


def test_energy_drift_is_second_order_in_the_step():
    """Hub held, no damping, pretension high enough that both cables stay taut (no switches), 20 periods:
    the largest energy error falls by 4 when the step halves."""
    rig = STEEL.replace(T0=2.0)
    model = ModalModel(rig, 6, zeta=0.0, axial_softening=False)
    duration = 20 * 2 * np.pi / model.omega[0]
    drifts = []
    for h in (2e-3, 1e-3, 5e-4):
        res = simulate(rig, duration=duration, fs=100.0, model=model, manoeuvre=Manoeuvre(profile="hold"),
                       initial_tip=5e-4, max_step=h, frame_fps=1.0)
        assert not res.events and np.all((res.tension1_N > 0) & (res.tension2_N > 0))
        E = res.energy_J
        drifts.append(np.max(np.abs(E - E[0])) / E[0])
    rates = np.log2(np.array(drifts[:-1]) / drifts[1:])
    assert np.all((rates > 1.8) & (rates < 2.3)), (drifts, rates)
    assert drifts[0] < 1e-7


# ------------------------------------------------------------------------- the integrators alone
def _duhamel(t, omega, zeta, b, man):
    """Closed form of ``q'' + 2 zeta omega q' + omega^2 q = -b theta''(t)`` from rest: the convolution with the
    impulse response ``exp(-zeta omega t) sin(omega_d t)/omega_d`` (and its rate), by adaptive quadrature."""
    wd = omega * math.sqrt(1 - zeta**2)
    acc = lambda s: float(man(s)[2])
    q, qd = [], []
    for ti in t:
        hi = min(ti, man.end)
        if hi <= man.start:
            q.append(0.0), qd.append(0.0)
            continue
        g = lambda s: math.exp(-zeta * omega * (ti - s)) * math.sin(wd * (ti - s)) / wd * acc(s)
        gd = lambda s: math.exp(-zeta * omega * (ti - s)) * (math.cos(wd * (ti - s))
                                                            - zeta * omega / wd * math.sin(wd * (ti - s))) * acc(s)
        q.append(-b * quad(g, man.start, hi, epsabs=0.0, epsrel=1e-11, limit=200)[0])
        qd.append(-b * quad(gd, man.start, hi, epsabs=0.0, epsrel=1e-11, limit=200)[0])
    return np.array(q), np.array(qd)


@pytest.mark.parametrize("zeta", [0.0, 0.05])
@pytest.mark.parametrize("integrator", ["fast", "etd"])
def test_integrator_alone_is_exact_for_one_mode_driven_by_the_quintic(integrator, zeta):
    """One mode, no cables, no rotating-frame terms: ``q'' + 2 zeta omega q' + omega^2 q = -b theta''``, the
    remainder is 0 and the quintic's theta'' is cubic, so ETD2RK (the linear part by the phi functions, the
    forcing from its Taylor polynomial) is exact at any step: records and dense output equal the Duhamel
    integral to rounding, at a coarse 50 ms step through the motion and the free vibration after it."""
    from cablelink.solver.simulation.dense import dense_eigen, dense_real
    from cablelink.solver.simulation.etd import EigenbasisETD2
    from cablelink.solver.simulation.fast import RealETD2

    rig = STEEL.replace(cables=False)
    model = ModalModel(rig, 1, zeta=zeta, rotating_frame=False)
    man = Manoeuvre(move_time=0.8, start=0.13)              # (starts and ends off the step grid)
    omega, b = float(model.omega[0]), float(model.b[0])
    t_end, h = 2.0, 0.05
    z0 = np.zeros(2)
    t_query = np.linspace(0.0, t_end, 57)
    if integrator == "fast":
        rec, events = RealETD2(model, man).run(z0, t_end, h)
        t_rec, Z_rec = rec["t"], rec["X"][:, :2]
        Z = dense_real(model, rec, t_query)
    else:
        rec, events = EigenbasisETD2(model, man).run(z0, t_end, h)
        t_rec = rec[0]
        Z_rec = np.array([(rec[3][int(key)].V @ eta).real for key, eta in zip(rec[2], rec[4])])
        Z = dense_eigen(model, rec, t_query)
    assert not events and t_rec[-1] == pytest.approx(t_end)
    assert np.any(np.isclose(t_rec, man.start)) and np.any(np.isclose(t_rec, man.end))   # steps cut there
    q_ref, qd_ref = _duhamel(t_rec, omega, zeta, b, man)
    scale_q, scale_qd = np.max(np.abs(q_ref)), np.max(np.abs(qd_ref))
    np.testing.assert_allclose(Z_rec[:, 0], q_ref, rtol=0, atol=1e-9 * scale_q)
    np.testing.assert_allclose(Z_rec[:, 1], qd_ref, rtol=0, atol=1e-9 * scale_qd)
    q_ref, qd_ref = _duhamel(t_query, omega, zeta, b, man)
    np.testing.assert_allclose(Z[:, 0], q_ref, rtol=0, atol=1e-9 * scale_q)
    np.testing.assert_allclose(Z[:, 1], qd_ref, rtol=0, atol=1e-9 * scale_qd)


def test_a_model_passed_in_answers_as_a_fresh_one():
    """No state of a run is left on the caller's model: reused for a default-step run, again, then a fixed
    step, it answers bit for bit what a new model answers, and it gains no attribute."""
    rig = STEEL.replace(T0=0.3)
    model = ModalModel(rig, 6)
    attributes = set(vars(model))
    runs = [dict(duration=2.0), dict(duration=2.0), dict(duration=2.0, max_step=0.01),
            dict(duration=1.0, manoeuvre=Manoeuvre(profile="hold"), initial_tip=1e-3)]
    for kw in runs:
        reused, fresh = simulate(rig, modes=6, model=model, **kw), simulate(rig, modes=6, **kw)
        for name in ("tip_m", "tension1_N", "tension2_N", "q", "qd"):
            assert np.array_equal(getattr(reused, name), getattr(fresh, name)), (kw, name)
        assert reused.steps == fresh.steps and reused.events == fresh.events
    assert set(vars(model)) == attributes


# ------------------------------------------------------------------------------- the step schedule
@pytest.mark.parametrize("h_move", [0.02, 0.02 / 8])
def test_steps_stay_on_their_grid_and_never_straddle_a_boundary(h_move):
    """Walking the schedule from 0 to t_end: every step ends on its phase's grid (j h, or j h_move while the
    hub moves until t_fine) or on a boundary, none crosses the motion's start, end, t_fine or t_end."""
    from cablelink.solver.simulation.schedule import next_step, step_phases

    man = Manoeuvre(move_time=0.77, start=0.013)
    h, t_end = 0.02, 1.5
    hm, t_fine, boundaries = step_phases(man, t_end, h, h_move, 1.1)
    assert boundaries == [man.start, man.end, 1.1, t_end]
    t, bi, taus = 0.0, 0, []
    while t < t_end - 1e-12:
        while boundaries[bi] <= t + 1e-12:
            bi += 1
        hs, tau = next_step(man, t, boundaries[bi], h, hm, t_fine)
        assert hs == (hm if man.start <= t < t_fine - 1e-12 else h)
        assert 0 < tau <= hs + 1e-15
        end = t + tau
        assert not any(t + 1e-12 < b < end - 1e-12 for b in boundaries), (t, end)
        on_grid = abs(end / hs - round(end / hs)) < 1e-7
        assert on_grid or min(abs(end - b) for b in boundaries) < 1e-12, (t, end)
        taus.append(tau)
        t = end
    assert t == pytest.approx(t_end, abs=1e-12)
    assert taus.count(hm) > 0.9 * (t_fine - man.start) / hm      # the fine phase is taken at h_move


# ---------------------------------------------------------------------------------- cable scalars
@pytest.mark.parametrize("k", [3700.0, 0.0])
def test_cable_pull_and_compression_are_the_gradient_of_the_cable_energy(k):
    """The transverse pull and the compression (the forces the integrators apply) are the derivatives of the
    cables' energy ``sum (T_i^2 - T0^2)/(2k)`` (``T0 (l1 + l2 - 2 l0)`` at k = 0) along y and x: central
    differences of the energy, with one cable slack, both taut, and the tip foreshortened."""
    from cablelink.solver.simulation.cables import cable_energy, cables_at, compression, rest_length, transverse_pull

    L, D, T0 = 0.6, 0.1, 0.5
    l0 = rest_length(L, D)

    def energy(x, y):
        d1, d2, l1, l2, g1, g2, T1, T2 = cables_at(x, y, D, T0, k, l0)
        return cable_energy(T1, T2, l1, l2, k, T0, l0)

    checked = 0
    for x in (L, L - 2e-4):
        for y in (-3e-2, -4e-3, -1e-5, 0.0, 2e-5, 6e-3, 5e-2):
            d1, d2, l1, l2, g1, g2, T1, T2 = cables_at(x, y, D, T0, k, l0)
            e = 1e-7
            if min(abs(g1), abs(g2)) < 2 * k * e + 1e-9:        # a cable's kink inside the difference
                continue
            dVdy = (energy(x, y + e) - energy(x, y - e)) / (2 * e)
            dVdx = (energy(x + e, y) - energy(x - e, y)) / (2 * e)
            scale = max(T1 + T2, 1e-3)
            assert transverse_pull(T1, T2, d1, d2, l1, l2) == pytest.approx(dVdy, abs=1e-6 * scale)
            assert compression(T1, T2, l1, l2, x) == pytest.approx(dVdx, abs=1e-6 * scale)
            checked += 1
    assert checked >= 10


def test_cable_scalars_and_their_array_twin_agree_bit_for_bit():
    from cablelink.solver.simulation.cables import cable_arrays, cables_at, rest_length

    L, D, T0, k = 0.6, 0.1, 0.3, 3700.0
    l0 = rest_length(L, D)
    rng = np.random.default_rng(5)
    y = np.concatenate([rng.normal(0, 0.01, 40), [0.0, -D, D, 1e-12]])
    x = L - np.abs(rng.normal(0, 1e-4, y.size))
    arrays = cable_arrays(x, y, D, T0, k, l0)
    for i in range(y.size):
        scalars = cables_at(float(x[i]), float(y[i]), D, T0, k, l0)
        assert [float(a[i]) for a in arrays] == list(scalars), i


@pytest.mark.parametrize("T0", [0.0, 0.7])
def test_linearised_cable_spring_is_the_frequency_solvers(T0):
    """kappa, mu of the simulator's regimes against the frequency solver's tip spring and compression
    (parameters.tip_spring_and_axial_load; with T0 = 0 one cable taut, Eq. 6 and no compression)."""
    from cablelink.solver.parameters import paper_cable_spring
    from cablelink.solver.simulation.cables import linearised_spring, rest_length

    rig = STEEL.replace(T0=T0)
    count = 2 if T0 > 0 else 1
    kappa, mu = linearised_spring(True, rig.k, rig.D, rig.L, rig.T0, rest_length(rig.L, rig.D), count)
    K_tip, P0 = rig_tip_spring_and_axial_load(rig)
    assert kappa == pytest.approx(K_tip, rel=1e-13) and mu == pytest.approx(P0, rel=1e-13, abs=0.0)
    if T0 == 0:
        assert kappa == pytest.approx(paper_cable_spring(rig), rel=1e-13)
    assert linearised_spring(True, rig.k, rig.D, rig.L, rig.T0, rest_length(rig.L, rig.D), count,
                             axial_softening=False)[1] == 0.0
    assert linearised_spring(False, rig.k, rig.D, rig.L, rig.T0, rest_length(rig.L, rig.D), count) == (0.0, 0.0)
