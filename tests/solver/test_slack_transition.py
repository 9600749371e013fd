"""Issue 21 item 3: the slack transition read directly from a measured backbone (solver/calibration/transition.py).

Against what the code did not compute: free decays of the independent FE time model
(solver/fe_transient.fe_free_decay: FE modes, the cables' switches as events, the axial pull) of the paper's steel
rig tapped at the tip (4 mN s, the laser at the tip, 30 s at 200 Hz, 2 um noise), with the pretension and the
cable stiffness hidden (declared: Table 1, T0 = 0). The issue's targets where the record crosses the slack
amplitude: T0 within 15 %, k within 10 %.
"""
from __future__ import annotations

import numpy as np
import pytest

from cablelink.solver.cable_averaging import slack_amplitude
from cablelink.solver.parameters import Rig

NOISE_M = 2e-6


def _transition(T0, k_factor=1.0, seed=5, **kw):
    from cablelink.solver.calibration import measured_records
    from cablelink.solver.calibration.amplitude import amplitude_state
    from cablelink.solver.calibration.observations import DEFAULT_MODEL_FLOOR_PCT
    from cablelink.solver.calibration.transition import read_transition
    from cablelink.solver.fe_transient import fe_free_decay
    from cablelink.solver.records import Manifest, Record

    truth = Rig().replace(T0=T0, k=Rig().k * k_factor)
    r = fe_free_decay(truth, duration=30.0, fs=200.0, zeta=0.01, **kw)
    y = 0.05 + r.tip_m + np.random.default_rng(seed).normal(0.0, NOISE_M, r.tip_m.size)
    rec = Record(name="tap", rig=Rig(), source="tap.csv", time_s=r.time_s, tip_m=y)
    [measured] = measured_records(Manifest(path=None, title="tap", scenario=None, records=(rec,)))
    state = amplitude_state(measured)
    assert state is not None and state["regime"] == "amplitude"
    return truth, read_transition(measured, state, DEFAULT_MODEL_FLOOR_PCT)


def test_crossing_record_reads_T0_and_k():
    """T0 = 0.3 N, k nominal: the cables go slack in the first 1.5 s (60 switches at 0.49 mm)."""
    truth, tr = _transition(0.3)
    assert tr["crossed"] and tr["side"] == "crossed" and tr["consistent"]
    assert tr["T0_N"] == pytest.approx(truth.T0, rel=0.15)
    assert tr["k_N_per_m"] == pytest.approx(truth.k, rel=0.10)
    # the amplitude at which the cable went slack, y_s = T0 l0/(k D) of the hidden rig, within its 3 se
    assert abs(tr["slack_amplitude_m"] - slack_amplitude(truth)) < max(3 * tr["slack_amplitude_se_m"],
                                                                        0.15 * slack_amplitude(truth))
    assert tr["slack_at_s"] is not None and 0.0 < tr["slack_at_s"] < 30.0
    # the estimate carries its uncertainty, and the truth is within a few of them
    assert abs(tr["T0_N"] - truth.T0) < 4 * tr["T0_se_N"] + 0.02 * truth.T0


@pytest.mark.slow                      # an FE decay identified and read: about 8 s
@pytest.mark.parametrize("T0, k_factor", [(0.2, 0.7), (0.6, 1.0), (0.45, 1.3)])
def test_crossing_records_of_the_target_sweep(T0, k_factor):
    truth, tr = _transition(T0, k_factor)
    assert tr["crossed"] and tr["consistent"]
    assert tr["T0_N"] == pytest.approx(truth.T0, rel=0.15)
    assert tr["k_N_per_m"] == pytest.approx(truth.k, rel=0.10)


@pytest.mark.slow
def test_taut_throughout_bounds_T0_from_below():
    """T0 = 1 N, k x 1.3: y_s = 1.27 mm above the tap's 1.2 mm, no switch: 'both cables stayed taut: T0 > x N',
    x below the truth (it is the T0 whose slack amplitude is the record's largest)."""
    truth, tr = _transition(1.0, 1.3)
    assert not tr["crossed"] and tr["side"] == "taut" and tr["consistent"]
    assert tr["T0_upper_bound_N"] is None
    assert 0.5 * truth.T0 < tr["T0_lower_bound_N"] < truth.T0
    assert "both cables stayed taut" in tr["excludes"] and f"T0 > {tr['T0_lower_bound_N']:.3g} N" in tr["excludes"]


@pytest.mark.slow          # an FE decay identified and read: 8.4 s at load 1-2 (the Jacobian's own T0 step), 2026-12-24
def test_slack_throughout_bounds_T0_from_above():
    """T0 = 0: one cable slack at any motion: 'one cable slack throughout: T0 < y N', k still read. The fit starts
    at the bound T0 = 0 and ends a fraction of its standard error inside it (1.5e-5 +- 2.0e-4 N: chi2 is flat
    to 0.04 over 2e-6-5e-5 N); the truth must be within two of them."""
    truth, tr = _transition(0.0)
    assert not tr["crossed"] and tr["side"] == "slack" and tr["consistent"]
    assert tr["T0_se_N"] is not None and 0.0 <= tr["T0_N"] < 2 * tr["T0_se_N"] and tr["T0_lower_bound_N"] is None
    # y is the pretension whose slack amplitude is the record's smallest tip amplitude (micrometres here)
    assert 0.0 < tr["T0_upper_bound_N"] < 0.05
    assert tr["k_N_per_m"] == pytest.approx(truth.k, rel=0.10)
    assert "one cable slack throughout" in tr["excludes"]


@pytest.mark.slow          # an FE decay identified and read: 13 s of CPU, load 5.5 on 2 cores, 2026-12-24
def test_small_pretension_is_read_from_the_bound_T0_0():
    """T0 = 0.015 N (slack amplitude 25 um, below the tap's smallest tip amplitude, 0.13 mm: one cable slack
    throughout): the start's grid of linear rigs finds T0 = 0 best, and the fit must leave it. With scipy's
    ``diff_step`` (relative to |x|) it could not: trf moves the start to T0 = 1e-10, the step was 1e-14 N, below
    the model cache's 1e-12 rounding, the T0 column of the Jacobian was exactly zero, and the fit stayed at
    T0 = 0 (no se) with k = 4201 N/m, 13.5 % high and 'consistent'. The Jacobian of
    :func:`.least_squares.forward_difference_jacobian` (its T0 step ``transition._T0_step``, 8.6 mN here) reads
    the truth within three of its standard errors and k within the issue's 10 %."""
    truth, tr = _transition(0.015)
    assert tr["consistent"] and tr["T0_se_N"] is not None
    assert abs(tr["T0_N"] - truth.T0) < 3 * tr["T0_se_N"]
    assert tr["k_N_per_m"] == pytest.approx(truth.k, rel=0.10)
    assert abs(tr["k_N_per_m"] - truth.k) < 3 * tr["k_se_N_per_m"]

@pytest.mark.slow          # an FE decay identified and read: 14 s of CPU, load 5 on 2 cores, 2026-12-24
def test_T0_standard_error_is_the_models_slope_over_it(monkeypatch):
    """T0 = 0.04 N (slack amplitude 66 um, crossed at 5.6 s): the averaged model is piecewise smooth in T0 (the
    cables switch at the points of the averaging's phase grid), so a Jacobian of 1e-7 N measures one grid cell's
    slope; on this decay 0.8-0.85 of the model's slope over +- one standard error, and on the averaged model's own
    backbones with noise the se it gave ranged over 0.45-1.8 times the fits' scatter (docs/validation.md). The T0
    standard error must be the Gauss-Newton one of the secant over +- itself (central differences of the fit's
    residual at its solution, the chi2 scale max(1, chi2/dof) as the fit's) within 5 %."""
    import scipy.optimize

    fits = []
    least_squares = scipy.optimize.least_squares

    def spy(fun, x0, **kw):
        sol = least_squares(fun, x0, **kw)
        fits.append((fun, sol))
        return sol

    monkeypatch.setattr(scipy.optimize, "least_squares", spy)
    truth, tr = _transition(0.04)
    assert tr["crossed"] and tr["consistent"] and tr["T0_se_N"] is not None
    fun, sol = fits[-1]                             # the transition's (the identification's come first)
    r0, se = fun(sol.x), tr["T0_se_N"]
    J = np.empty((r0.size, 2))
    for j, h in enumerate((se, tr["k_se_N_per_m"] / Rig().k)):
        e = np.zeros(2)
        e[j] = h
        J[:, j] = (fun(sol.x + e) - fun(sol.x - e)) / (2 * h)
    scale = max(1.0, tr["chi2"] / tr["dof"])
    se_secant = float(np.sqrt(np.linalg.inv(J.T @ J)[0, 0] * scale))
    assert se == pytest.approx(se_secant, rel=0.05)
    assert abs(tr["T0_N"] - truth.T0) < 3 * se

def test_tap_advice_of_the_papers_experiment_against_the_fe_time_model():
    """'What to measure next' of the paper's Sect. 6 measurements (not explained, the best candidates pretensioned):
    a tapped record of the steel rig past the amplitude to reach. The FE time model of each candidate's rig (its own
    cable law, switches as events) switches its cables when tapped past the candidate's slack amplitude and does not
    below it; the frequencies after the transition are below the ones before (a cable lost)."""
    from cablelink.solver.calibration import calibrate_manifest
    from cablelink.solver.fe_transient import fe_free_decay

    answer = calibrate_manifest("scenarios/tang2021-experiment.toml")
    assert not answer["explained"]
    [steel] = [t for t in answer["measure_next_tap"] if t["record"] == "steel-cable"]
    reach = steel["amplitude_to_reach_m"]
    assert len(steel["rigs"]) >= 2 and steel["separation_mm"] > 0
    for cand in steel["rigs"][:2]:
        ys = cand["slack_amplitude_m"]
        assert 0 < ys < reach
        assert all(a < b for a, b in zip(cand["after_hz"], cand["before_hz"]))
        rig = Rig().replace(T0=cand["T0_N"], k=cand["k_N_per_m"])
        probe = fe_free_decay(rig, duration=0.6, fs=400.0, tap_Ns=1e-3)
        per_Ns = np.abs(probe.tip_m).max() / 1e-3           # the peak is linear in the tap while both are taut
        below = fe_free_decay(rig, duration=0.6, fs=400.0, tap_Ns=0.7 * ys / per_Ns)
        past = fe_free_decay(rig, duration=0.6, fs=400.0, tap_Ns=1.0 * reach / per_Ns)
        assert below.switches == 0 and below.tension1_N.min() > 0
        assert past.switches > 0 and past.tension1_N.min() == 0.0


@pytest.mark.slow          # 5.8 s of CPU on 2 quiet cores, 2026-12-24 (three FE free decays)
def test_time_check_tells_the_rig_that_made_the_decay():
    """solver/calibration/time_check.py on the T0 = 0.3 N decay: the FE free decay of the rig that made it, tapped
    with the impulse fitted to the record's first 0.25 s, lies on the record within a few times the laser's noise
    (the impulse within 2 % of the 4 mN s); the declared rig's (T0 = 0) does not (its residual is the signal's size)."""
    from cablelink.solver.calibration import measured_records
    from cablelink.solver.calibration.time_check import time_check
    from cablelink.solver.fe_transient import fe_free_decay
    from cablelink.solver.records import Manifest, Record

    truth = Rig().replace(T0=0.3)
    r = fe_free_decay(truth, duration=30.0, fs=200.0, zeta=0.01)
    y = 0.05 + r.tip_m + np.random.default_rng(5).normal(0.0, NOISE_M, r.tip_m.size)
    rec = Record(name="tap", rig=Rig(), source="tap.csv", time_s=r.time_s, tip_m=y)
    [measured] = measured_records(Manifest(path=None, title="tap", scenario=None, records=(rec,)))
    right = time_check(measured, truth)
    wrong = time_check(measured, Rig(), "declared")
    assert right["tap_Ns"] == pytest.approx(4e-3, rel=0.02)
    assert right["rms_residual_m"] < 5 * NOISE_M and right["rms_residual_pct"] < 10
    assert wrong["rms_residual_pct"] > 50 and wrong["rig"] == "declared"
    assert len(right["time_s"]) == len(right["measured_m"]) == len(right["model_m"]) <= 1500
