"""Issue 12: input shaping designed from the model, checked against what the code did not compute.

* the literature's closed forms of the percentage residual vibration V(omega, zeta) of the ZV,
  ZVD and EI shapers (Singer and Seering 1990; Singhose et al.), written here again from the
  papers' formulas, against the simulator's residual in the linear single-mode limit;
* zero residual of a ZV shaper on one undamped or damped mode, to integration accuracy;
* the paper's rig with cables: a two-mode ZVD shaper through the full simulator;
* bad input: one line, exit status 2 (CLI) or 422 naming the field (API).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.frequencies import natural_frequencies
from cablelink.solver.manoeuvre import Manoeuvre
from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.shaping import (ShapedManoeuvre, compare, convolve, design_shaper, sensitivity, shortest_move)
from cablelink.solver.simulation import ModalModel, simulate

STEEL = Rig()
BARE = Rig(cables=False)           # one linear mode: no cables, no rotating-frame term (below)


# ------------------------------------------------------------------ the literature's closed forms
def closed_form_V(kind: str, r, zeta: float, vtol: float = 0.05):
    """V of a shaper designed for (w_m, zeta) on a mode (r w_m, zeta), r = w/w_m.

    From the papers, not from cablelink.solver.shaping: Singer and Seering (1990),
    V = exp(-zeta w t_N) sqrt(C^2 + S^2), C, S = sum A_j exp(zeta w t_j) cos, sin(w_d t_j), with
    ZV: A = (1, K)/(1 + K), t = (0, T_d/2); ZVD: A = (1, 2K, K^2)/(1 + K)^2, t = (0, T_d/2, T_d),
    K = exp(-zeta pi/sqrt(1 - zeta^2)); undamped EI (Singhose, Seering and Singer 1994):
    A = ((1 + V)/4, (1 - V)/2, (1 + V)/4), t = (0, T/2, T), whose V is |(1 - V)/2 + (1 + V)/2 cos(pi r)|.
    Times in units of 1/w_m.
    """
    r = np.asarray(r, float)
    if kind == "ei":
        assert zeta == 0.0
        return np.abs((1 - vtol) / 2 + (1 + vtol) / 2 * np.cos(np.pi * r))
    s = math.sqrt(1 - zeta**2)
    K = math.exp(-zeta * math.pi / s)
    Td = 2 * math.pi / s
    if kind == "zv":
        A, t = np.array([1, K]) / (1 + K), np.array([0, Td / 2])
    else:
        A, t = np.array([1, 2 * K, K * K]) / (1 + K) ** 2, np.array([0, Td / 2, Td])
    w = r[:, None]
    C = np.sum(A * np.exp(zeta * w * t) * np.cos(w * s * t), axis=1)
    S = np.sum(A * np.exp(zeta * w * t) * np.sin(w * s * t), axis=1)
    return np.exp(-zeta * w[:, 0] * t[-1]) * np.hypot(C, S)


@pytest.mark.parametrize("kind, zeta", [("zv", 0.0), ("zv", 0.05), ("zvd", 0.0), ("zvd", 0.05), ("ei", 0.0)])
def test_sensitivity_curve_equals_the_closed_form_in_the_linear_single_mode_limit(kind, zeta):
    """61 design errors from -30 % to +30 %: the simulator's residual ratio equals V(1/(1 + delta), zeta)."""
    model = ModalModel(BARE, 1, zeta=zeta, rotating_frame=False)
    sweep = sensitivity(BARE, kind, 1, zeta=zeta, model=model)
    delta = np.asarray(sweep["delta"])
    assert delta.size == 61 and delta[0] == pytest.approx(-0.3) and delta[-1] == pytest.approx(0.3)
    expected = 100 * closed_form_V(kind, 1 / (1 + delta), zeta)
    assert np.max(np.abs(np.asarray(sweep["residual_pct"]) - expected)) < 1e-6
    assert np.max(expected) > 10.0             # a real curve: up to 13-48 % at the ends of the range


def test_damped_ei_meets_its_defining_conditions():
    """Damped EI (no closed form): V = V_tol with zero slope at the model frequency and two zeros either side,
    in the simulator's linear single-mode limit (residual measured, not the design's formula)."""
    zeta, vtol = 0.05, 0.05
    model = ModalModel(BARE, 1, zeta=zeta, rotating_frame=False)
    deltas = np.linspace(-0.3, 0.3, 241)
    V = np.asarray(sensitivity(BARE, "ei", 1, zeta=zeta, model=model, deltas=deltas)["residual_pct"]) / 100
    i0 = int(np.argmin(np.abs(deltas)))
    assert V[i0] == pytest.approx(vtol, abs=1e-6)
    slope = (V[i0 + 1] - V[i0 - 1]) / (deltas[i0 + 1] - deltas[i0 - 1])
    assert abs(slope) < 2e-3                     # (the slope of ZV here is about 1.6)
    lows = [i for i in range(1, deltas.size - 1) if V[i] < V[i - 1] and V[i] < V[i + 1]]
    assert len(lows) == 2 and deltas[lows[0]] < 0 < deltas[lows[1]]
    assert max(V[i] for i in lows) < 2e-3       # zero to the 0.25 % grid
    band = deltas[V <= vtol + 1e-9]
    zvd = np.asarray(sensitivity(BARE, "zvd", 1, zeta=zeta, model=model, deltas=deltas)["residual_pct"]) / 100
    assert np.ptp(band) > 1.3 * np.ptp(deltas[zvd <= vtol])   # EI's 5 % band is wider than ZVD's


@pytest.mark.parametrize("zeta", [0.0, 0.05])
def test_zv_leaves_zero_residual_on_one_mode(zeta):
    """One mode, undamped or damped: after the ZV-shaped quintic the residual is zero to integration accuracy."""
    model = ModalModel(BARE, 1, zeta=zeta, rotating_frame=False)
    sh = design_shaper(BARE, "zv", 1, zeta=zeta)
    cmp = compare(BARE, sh, model=model, duration=6.0, fs=1000.0)
    unshaped = cmp.residual_unshaped
    assert unshaped["tip_amplitude_m"] > 1e-2 and unshaped["tip_peak_m"] > 1e-2     # a real residual (cm)
    assert cmp.residual_shaped["tip_amplitude_m"] < 1e-10 * unshaped["tip_amplitude_m"]
    assert cmp.residual_shaped["tip_peak_m"] < 1e-10 * unshaped["tip_peak_m"]
    # the measured time series after the move, not only the envelope: no vibration left
    after = cmp.shaped.time_s >= cmp.manoeuvre.end
    assert np.max(np.abs(cmp.shaped.tip_m[after])) < 1e-12


def test_shaped_command_is_the_convolution_and_stays_smooth():
    """theta_s = sum A_j theta(t - t_j): same end angle, t_N later, theta' and theta'' continuous."""
    sh = design_shaper(STEEL, "zvd", 2, zeta=0.02)
    base = Manoeuvre()
    man = ShapedManoeuvre(base, sh)
    assert man.end == pytest.approx(base.end + sh.duration_s)
    assert sum(sh.amplitudes) == pytest.approx(1.0, abs=1e-14) and min(sh.amplitudes) > 0
    t = np.linspace(-0.5, man.end + 0.5, 20001)
    th, w, a = man(t)
    direct = sum(A * base.theta(t - tj) for A, tj in zip(sh.amplitudes, sh.times_s))
    assert np.max(np.abs(th - direct)) < 1e-14
    assert th[-1] == pytest.approx(math.pi / 2) and th[0] == 0.0
    dt = t[1] - t[0]
    assert np.max(np.abs(np.diff(w))) < 10 * dt * np.max(np.abs(a))        # no jump in theta'
    assert np.max(np.abs(np.diff(a))) < 1e-2 * np.max(np.abs(a))            # nor in theta''
    # theta' from finite differences of theta; theta'' from theta'
    assert np.max(np.abs(np.gradient(th, dt) - w)) < 1e-5 * np.max(np.abs(w))
    # the number of impulses of two convolved three-impulse shapers
    assert len(sh.times_s) == 9
    t2, A2 = convolve(([0.0, 1.0], [0.5, 0.5]), ([0.0, 1.0], [0.5, 0.5]))
    assert t2.tolist() == [0.0, 1.0, 2.0] and A2.tolist() == [0.25, 0.5, 0.25]


def test_time_penalty_is_the_damped_period_of_each_mode():
    f = natural_frequencies(STEEL, 2)
    zeta = 0.02
    wd = 2 * np.pi * f * math.sqrt(1 - zeta**2)
    assert design_shaper(STEEL, "zv", 1, zeta=zeta).duration_s == pytest.approx(np.pi / wd[0], rel=1e-12)
    assert design_shaper(STEEL, "zvd", 2, zeta=zeta).duration_s == pytest.approx(np.sum(2 * np.pi / wd), rel=1e-12)


# ------------------------------------------------------------------ the full model
def test_two_mode_zvd_on_the_paper_rig_without_the_axial_pull():
    """Paper's rig with cables, T0 = 0, zeta = 0.02, no axial pull: at most 2 % of the unshaped residual."""
    cmp = compare(STEEL, design_shaper(STEEL, "zvd", 2, zeta=0.02), zeta=0.02, axial_softening=False,
                  duration=8.0)
    ru, rs = cmp.residual_unshaped, cmp.residual_shaped
    assert ru["tip_peak_m"] > 5e-4                       # the paper's manoeuvre leaves about 1 mm
    assert rs["tip_peak_m"] <= 0.02 * ru["tip_peak_m"]
    assert rs["tip_amplitude_m"] <= 0.02 * ru["tip_amplitude_m"]
    assert rs["tension_peak_N"] <= 0.02 * ru["tension_peak_N"]
    # a one-mode ZV alone does worse on the full model (the second mode is left)
    zv1 = compare(STEEL, design_shaper(STEEL, "zv", 1, zeta=0.02), zeta=0.02, axial_softening=False, duration=8.0)
    assert zv1.residual_shaped["tip_amplitude_m"] > rs["tip_amplitude_m"]


def test_what_limits_the_shaper_with_the_pull_and_with_pretension():
    """The pull and the slackening cables are nonlinearities, not frequency errors: the residual they leave
    grows with the amplitude of the move, and at small amplitude it falls to the linear floor.

    * the pull (default): 90 deg leaves several times what 0.9 deg leaves, and at 0.9 deg it is the
      no-pull residual within 10 %;
    * T0 = 0.5 N: at 0.9 deg both cables stay taut (linear; a 3-mode ZVD takes the third mode too) and
      almost nothing is left; at 90 deg a cable slackens during the move and much more is left."""
    sh2 = design_shaper(STEEL, "zvd", 2, zeta=0.02)

    def ratio(rig, shaper, deg, **kw):
        return compare(rig, shaper, manoeuvre=Manoeuvre(angle=math.radians(deg)), zeta=0.02, duration=8.0,
                       **kw).ratios["tip_amplitude"]

    big, small = ratio(STEEL, sh2, 90.0), ratio(STEEL, sh2, 0.9)
    assert big > 5 * small
    assert small == pytest.approx(ratio(STEEL, sh2, 0.9, axial_softening=False), rel=0.1)
    pre = STEEL.replace(T0=0.5)
    sh3 = design_shaper(pre, "zvd", 3, zeta=0.02)
    assert ratio(pre, sh3, 0.9) < 2e-3
    assert ratio(pre, sh3, 90.0) > 0.05


@pytest.mark.parametrize("kind, hidden", [("zv", {"k_hub": 3.6}), ("zvd", {"k": 2100.0})])
def test_a_shaper_designed_from_the_true_rig_beats_the_declared_one(kind, hidden):
    """An undeclared effect (synthetic.py's ranges: a hub spring 6 EI/L, cables 43 % softer): the shaper designed
    from the true model leaves less than half of what the one from the declared model leaves."""
    truth = STEEL.replace(**hidden)
    declared = design_shaper(STEEL, kind, 2, zeta=0.02)
    true = design_shaper(truth, kind, 2, zeta=0.02)
    a = compare(truth, declared, zeta=0.02, axial_softening=False, duration=8.0)
    b = compare(truth, true, zeta=0.02, axial_softening=False, duration=8.0)
    assert b.residual_shaped["tip_amplitude_m"] < 0.5 * a.residual_shaped["tip_amplitude_m"]


def test_shortest_move_meets_the_tolerance_and_the_shaper_shortens_it():
    model = ModalModel(STEEL, 4, zeta=0.02, axial_softening=False)
    tol = 1e-4
    plain = shortest_move(STEEL, tol, model=model)
    zvd = shortest_move(STEEL, tol, model=model, shaper=design_shaper(STEEL, "zvd", 2, zeta=0.02))
    assert plain["move_time_s"] is not None and zvd["move_time_s"] is not None
    assert plain["residual_m"] <= tol and zvd["residual_m"] <= tol
    assert zvd["total_time_s"] < plain["total_time_s"]
    # just shorter than the answer, the unshaped move leaves more than the tolerance
    run = simulate(STEEL, duration=plain["move_time_s"] + 0.5, manoeuvre=Manoeuvre(move_time=0.95 * plain["move_time_s"]),
                   model=model)
    from cablelink.solver.shaping import residual
    assert residual(run, 0.95 * plain["move_time_s"], 0.0)["tip_amplitude_m"] > tol


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("kw, name", [
    (dict(kind="ei", tolerance=-0.05), "shaper_tolerance"),
    (dict(kind="zvd", modes=9), "shaper_modes"),
    (dict(kind="zvd", modes=3, model_modes=2), "shaper_modes"),
    (dict(kind="zz"), "shaper"),
])
def test_bad_design_raises_parameter_error(kw, name):
    with pytest.raises(ParameterError) as err:
        design_shaper(STEEL, **kw)
    assert err.value.name == name


def test_shaper_longer_than_the_simulated_time():
    with pytest.raises(ParameterError) as err:
        compare(STEEL, design_shaper(STEEL, "zvd", 2), duration=1.2)
    assert err.value.name == "duration"
