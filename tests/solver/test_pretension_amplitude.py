"""Issue 21: the calibration at the record's amplitude, against what the code did not compute.

* the averaging (solver/cable_averaging.py) against the classical describing function of a saturation
  (Gelb and Vander Velde) and against the modal simulator's backbone (solver/simulation/backbone.py);
* the calibration on free decays of the independent FE time model (solver/fe_transient.fe_free_decay:
  FE modes, the cables' switches as events, the axial pull) of the paper's steel rig tapped at the tip
  (4 mN s, the laser at the tip, 30 s at 200 Hz).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.cable_averaging import amplitude_frequencies, equivalent_cables, mode_frequencies_at, slack_amplitude
from cablelink.solver.frequencies import natural_frequencies
from cablelink.solver.parameters import Rig, tip_spring_and_axial_load

NOISE_M = 2e-6          # the laser's noise [m]


def test_equivalent_spring_is_the_saturations_describing_function():
    """Eq. 2: a bilinear spring with preload; the geometry's own terms are of order A/l0 and T0/(k_t l0)."""
    rig = Rig().replace(T0=1.0)
    l0 = math.hypot(rig.L, rig.D)
    k_t = rig.k * rig.D**2 / l0**2
    ys = slack_amplitude(rig)
    K_lin, P_lin = tip_spring_and_axial_load(True, rig.k, rig.D, rig.L, rig.T0)
    K, P = equivalent_cables(rig, [0.5 * ys])
    assert K[0] == pytest.approx(K_lin, rel=2e-3) and P[0] == pytest.approx(P_lin, rel=2e-3)
    for ratio in (1.5, 3.0, 8.0):
        A = ratio * ys
        r = ys / A
        classical = k_t + 2 * k_t / math.pi * (math.asin(r) + r * math.sqrt(1 - r * r))
        K, _ = equivalent_cables(rig, [A])
        string = rig.T0 * rig.L**2 / l0**3          # the pretension's string stiffness, not in Eq. 2
        eps = rig.L**2 * A / (l0**2 * rig.D)        # the cable length's quadratic term against its linear one
        assert abs(K[0] - classical) < 2 * string + 2 * eps * k_t


def test_pull_of_a_slack_free_rig_is_the_absolute_values_average():
    """T0 = 0: the taut cable's tension k D |y|/l0 compresses the link by (8/3 pi) k D A L/l0^2 on average."""
    rig = Rig()
    l0 = math.hypot(rig.L, rig.D)
    for A in (0.5e-3, 2e-3):
        _, P = equivalent_cables(rig, [A])
        assert P[0] == pytest.approx(8 / (3 * math.pi) * rig.k * rig.D * A * rig.L / l0**2, rel=5 * A / rig.D)


def _first_harmonic(t, y, f):
    """Amplitude of y's component at f over the whole periods of the record."""
    n = int(math.floor((t[-1] - t[0]) * f)) / f
    sel = t - t[0] <= n
    return 2 * abs(np.mean(y[sel] * np.exp(-2j * math.pi * f * t[sel])))


@pytest.mark.parametrize("T0, amplitude", [(0.0, 0.5e-3), (1.0, 0.5e-3), (1.0, 1.6e-3)])
def test_averaging_against_the_simulators_backbone(T0, amplitude):
    """Mode 1 alone, hub held: the averaging's shift within SHIFT_MODEL_ERROR of the simulator's."""
    from cablelink.solver.calibration.amplitude import SHIFT_MODEL_ERROR
    from cablelink.solver.manoeuvre import Manoeuvre
    from cablelink.solver.simulation import simulate
    from cablelink.solver.simulation.result import free_vibration_frequency

    rig = Rig().replace(T0=T0)
    f_lin = natural_frequencies(rig, 1)[0]
    res = simulate(rig, duration=10 / f_lin, fs=200 * f_lin, manoeuvre=Manoeuvre(profile="hold"),
                   initial_tip=amplitude, zeta=0.0, modes=2, frame_fps=1.0, frame_points=2)
    f_sim = free_vibration_frequency(res.time_s, res.tip_m)
    A1 = _first_harmonic(res.time_s, res.tip_m, f_sim)
    f_avg = amplitude_frequencies(rig, [A1], modes=1)[0]
    # the per-mode, batched form the calibration's segments use (one solver call for all rows)
    f_rows = mode_frequencies_at(rig, [[A1, 0.0], [A1, 0.0]], [0, 0])
    assert abs(f_sim - f_lin) > 5e-5 * f_lin                         # the amplitude matters here
    # the simulator's side: a Hann-windowed FFT peak over 10 periods, interpolated, good to about 1e-5 f
    for f in (f_avg, *f_rows):
        assert abs(f - f_sim) < max(SHIFT_MODEL_ERROR * abs(f_sim - f_lin), 1e-5 * f_sim)


def test_small_amplitudes_give_the_linear_frequencies():
    for rig in (Rig(), Rig().replace(T0=0.6), Rig().replace(cables=False)):
        lin = natural_frequencies(rig, 3)
        assert np.allclose(amplitude_frequencies(rig, np.zeros(3)), lin, rtol=1e-12)
    rig = Rig().replace(T0=0.6)
    assert np.allclose(amplitude_frequencies(rig, [1e-5 * slack_amplitude(rig), 0, 0]),
                       natural_frequencies(rig, 3), rtol=1e-6)


def test_fe_free_decay_modes_and_switches():
    """The FE time model's linearised modes are the exact solver's (FE convergence), cables switch as events."""
    from cablelink.solver.fe_transient import fe_free_decay

    for T0, slack in ((0.0, True), (1.0, False)):
        rig = Rig().replace(T0=T0)
        r = fe_free_decay(rig, duration=3.0, fs=200, zeta=0.01)
        assert np.allclose(r.frequencies_hz[:3], natural_frequencies(rig, 3), rtol=1e-5)
        assert (r.switches > 0) == slack
        assert (r.tension1_N.min() == 0.0) == slack
        assert 1e-3 < np.abs(r.tip_m).max() < 3e-3                    # the issue's ~1.6 mm at the tip


def _tapped_answer(T0, seed=1, **kw):
    from cablelink.solver.calibration import calibrate, measured_records
    from cablelink.solver.fe_transient import fe_free_decay
    from cablelink.solver.records import Manifest, Record

    r = fe_free_decay(Rig().replace(T0=T0), duration=30.0, fs=200.0, zeta=0.01, **kw)
    y = 0.05 + r.tip_m + np.random.default_rng(seed).normal(0.0, NOISE_M, r.tip_m.size)
    rec = Record(name="tap", rig=Rig(), source="tap.csv", time_s=r.time_s, tip_m=y)
    return calibrate(measured_records(Manifest(path=None, title="tap", scenario=None, records=(rec,))))


@pytest.mark.slow          # 6.3 s (6.2 s of CPU) on 2 quiet cores, 2026-12-24
def test_declared_rig_ringing_at_its_amplitude_is_the_declared_rig():
    """The bug: T0 = 0 at ~1.6 mm was answered 'hinge', explained (the pull's shift taken for an effect)."""
    a = _tapped_answer(0.0)
    assert a["amplitude_regime"] == "amplitude"
    assert a["effect"] == "none" and a["explained"]
    assert a["backbone_check"]["consistent"]


@pytest.mark.slow                      # a 30 s FE free decay identified and calibrated: 13 s
def test_pretension_taut_throughout_still_found():
    a = _tapped_answer(0.6)
    assert a["effect"] == "cable_pretension" and a["explained"]
    assert a["parameters"]["T0"] == pytest.approx(0.6, rel=0.05)


@pytest.mark.slow
@pytest.mark.parametrize("seed", [1, 2])
def test_cables_going_slack_mid_record_read_at_the_amplitude(seed):
    """T0 = 0.3 N: the cables go slack in the first half (was payload_inertia, explained): the pretension, read
    where the record crosses the slack amplitude (the issue's 15 %), or not explained; never another effect."""
    a = _tapped_answer(0.3, seed)
    assert a["amplitude_regime"] == "amplitude"
    if a["explained"]:
        assert a["effect"] == "cable_pretension"
        assert a["parameters"]["T0"] == pytest.approx(0.3, rel=0.15)
        assert a["backbone_check"]["consistent"]


@pytest.mark.slow
@pytest.mark.parametrize("kw, T0", [({"T0_rate": 0.02}, 1.0), ({"T0_cables": (0.6, 0.2)}, 0.4)])
def test_undeclared_cable_effects_never_a_confident_answer(kw, T0):
    """A cable creeping (1 N falling 0.02 N/s) or unequal pretensions of which one goes slack: the frequencies
    alone are fitted by some candidate, the way they move along the record is not the model's."""
    a = _tapped_answer(T0, **kw)
    assert not a["explained"]
    if "T0_rate" in kw:
        # the creep moves the frequencies along the record the way no fixed-T0 rig does
        assert not a["backbone_check"]["consistent"]
    else:
        # 0.6 / 0.2 N: the fitted mean T0 is left "not explained" by the frequencies' chi2 (2 times the noise),
        # while the backbone of this record cannot tell the cables apart (its check passes): what is answered is a
        # partial explanation at the mean, flagged as not the explanation
        assert a["effect"] == "none" and a["partial_explanation"]["effect"] == "cable_pretension"
        assert a["headline"].startswith("not explained")


def test_mode_backbone_follows_the_duffing_backbone():
    """solver/identification_backbone.py on a cubic spring's decay: each segment's frequency against its amplitude
    on the classical backbone omega_0 (1 + 3 k3 A^2/8 omega_0^2) within its standard errors (and the flag)."""
    from types import SimpleNamespace

    from cablelink.solver.identification import identify
    from cablelink.solver.identification_backbone import mode_backbones
    from cablelink.solver.synthetic import nonlinear_decay

    t, y, truth = nonlinear_decay(2.5, 0.01, shift_pct=0.6, amplitude_m=1e-3, duration=30.0, fs=200.0,
                                  higher_modes=((9.0, 0.01, 2e-4),), rng=3)
    ident = identify(t, y)
    comps = ident.structural
    rec = SimpleNamespace(identification=ident, time_s=t, tip_m=y, freqs=np.array([m.frequency_hz for m in comps]))
    bbs = {b["component"]: b for b in mode_backbones(rec)}
    j = int(np.argmin(np.abs(rec.freqs - 2.5)))
    bb = bbs[j]
    A = np.asarray(bb["amplitude_m"])
    f = np.asarray(bb["frequency_hz"])
    se = np.asarray(bb["frequency_se_hz"])
    w0 = 2 * math.pi * truth["f0_hz"]
    classical = truth["f0_hz"] * (1 + 3 * truth["k3"] * A**2 / (8 * w0**2))
    assert len(A) >= 5 and A[0] > 3 * A[-1]                    # the decay is followed down
    chi2 = float(np.sum(((f - classical) / se) ** 2))
    assert chi2 < 3 * len(A)
    assert abs(f[0] - f[-1]) > 3 * math.hypot(se[0], se[-1])   # it moves, and beyond its errors
