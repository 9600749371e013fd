"""Issue 3: the modal time simulator, checked against independent things.

* the Hermite FE model integrated by Newmark (solver.fe_transient), same manoeuvre, same nonlinear cables;
* the exact frequency solver (solver.frequencies, the determinant of Eq. 35);
* energy conservation with the hub held and no damping;
* the geometry of the cables (which one is taut when);
* the number of modes (convergence);
* the command line (exit status 2 and one line on bad input).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cablelink.solver.fe_transient import fe_simulate
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.frequencies import natural_frequencies
from cablelink.solver.manoeuvre import Manoeuvre
from cablelink.solver.parameters import ParameterError, Rig, with_material
from cablelink.solver.simulation import CSV_COLUMNS, ModalModel, backbone, simulate

STEEL = Rig()


def peak_frequency(t, y, fmax):
    """Independent identification: Hann window, x32 zero padding, parabolic peak on log|Y| below fmax."""
    y = np.asarray(y, float) - np.mean(y)
    w = np.hanning(y.size)
    nfft = 1 << int(np.ceil(np.log2(32 * y.size)))
    A = np.abs(np.fft.rfft(y * w, nfft))
    f = np.fft.rfftfreq(nfft, t[1] - t[0])
    A[f > fmax] = 0.0
    i = int(np.argmax(A[1:])) + 1
    a, b, c = np.log(A[i - 1:i + 2])
    return (i + 0.5 * (a - c) / (a - 2 * b + c)) / (nfft * (t[1] - t[0]))


# ------------------------------------------------------------------------------------------- FE
@pytest.mark.parametrize("softening", [True, False])
def test_modal_agrees_with_fe_newmark(softening):
    """40-element FE + Newmark (dt 0.5 ms) vs 8 modes: manoeuvre + 5 s of free vibration."""
    zeta = 0.02
    fe = fe_simulate(STEEL, duration=6.0, dt=5e-4, n_elements=40, zeta=zeta, axial_softening=softening)
    mo = simulate(STEEL, duration=6.0, fs=2000.0, zeta=zeta, axial_softening=softening)
    assert np.allclose(mo.time_s, fe.time_s)
    peak_tip = np.max(np.abs(fe.tip_m))
    peak_T = max(fe.tension1_N.max(), fe.tension2_N.max())
    assert peak_tip > 1e-3 and peak_T > 1.0            # a real manoeuvre, not a trivial one
    assert np.max(np.abs(mo.tip_m - fe.tip_m)) < 0.01 * peak_tip
    assert np.max(np.abs(mo.tension1_N - fe.tension1_N)) < 0.02 * peak_T
    assert np.max(np.abs(mo.tension2_N - fe.tension2_N)) < 0.02 * peak_T


def test_axial_softening_changes_peak_by_about_three_percent():
    """CONVENTIONS.md: on the paper's manoeuvre the compression changes the peak tip deflection by ~3 %."""
    on = simulate(STEEL, duration=2.0, zeta=0.052)
    off = simulate(STEEL, duration=2.0, zeta=0.052, axial_softening=False)
    change = np.max(np.abs(on.tip_m)) / np.max(np.abs(off.tip_m)) - 1
    assert 0.01 < change < 0.05


# ------------------------------------------------------------------------------------ frequencies
def test_free_vibration_rings_at_solver_frequency_with_cables():
    """Paper's model (no compression), no damping: the first mode of the free vibration is 2.724 Hz."""
    res = simulate(STEEL, duration=11.0, fs=500.0, zeta=0.0, axial_softening=False)
    free = res.time_s >= 1.0
    f_solver = natural_frequencies(STEEL, modes=2)
    f = peak_frequency(res.time_s[free], res.d_rtp_m[free], fmax=0.5 * (f_solver[0] + f_solver[1]))
    assert abs(f - 2.724224) / 2.724224 < 1e-3
    assert abs(f - f_solver[0]) / f_solver[0] < 1e-3


@pytest.mark.parametrize("material", ["steel", "copper", "aluminium"])
def test_free_vibration_without_cables(material):
    rig = with_material(Rig(cables=False), material)
    res = simulate(rig, duration=11.0, fs=400.0, zeta=0.0)
    free = res.time_s >= 1.0
    f_solver = natural_frequencies(rig, modes=2)
    f = peak_frequency(res.time_s[free], res.d_rtp_m[free], fmax=0.5 * (f_solver[0] + f_solver[1]))
    assert abs(f - f_solver[0]) / f_solver[0] < 1e-3


def test_small_amplitude_with_softening_rings_at_solver_frequency():
    """With the compression on, the frequency depends on the amplitude; its small-amplitude limit is the solver's."""
    bb = backbone(STEEL, [1e-7, 2e-4, 1e-3], periods=12)
    f = np.array(bb["frequency_hz"])
    assert abs(f[0] - 2.724224) / 2.724224 < 1e-3
    assert f[2] < f[1] < f[0]                # compression grows with amplitude: softening


def test_backbone_with_pretension():
    """T0 > 0: both taut at small amplitude (the solver's pretensioned frequency); one slack at large: lower."""
    rig = STEEL.replace(T0=0.5)
    # with the compression: small amplitude = the solver's pretensioned frequency (P = 2 T0 L / l)
    f_lin = natural_frequencies(rig, modes=1)[0]
    assert abs(backbone(rig, [1e-6], periods=10)["frequency_hz"][0] - f_lin) / f_lin < 1e-3
    # the paper's model (no compression): the FE model with the pretensioned tip spring and no axial load;
    # past the slack threshold one cable goes slack every half cycle and the frequency falls
    bb = backbone(rig, [1e-6, 3e-3], axial_softening=False, periods=10)
    f_paper = fe_frequencies(rig, modes=1, axial_load=0.0)[0]
    f_small, f_large = bb["frequency_hz"]
    assert abs(f_small - f_paper) / f_paper < 1e-3
    assert bb["amplitude_m"][1] > 2 * bb["slack_threshold_m"]
    assert f_large < 0.998 * f_small
    assert bb["slack_threshold_m"] == pytest.approx(0.5 * math.hypot(0.6, 0.1) / (3700 * 0.1))


# ----------------------------------------------------------------------------------- the cables
def test_one_cable_taut_at_a_time_and_which():
    res = simulate(STEEL, duration=6.0, fs=2000.0)
    t, T1, T2 = res.time_s, res.tension1_N, res.tension2_N
    both = (T1 > 0) & (T2 > 0)
    assert not np.any(both)
    deflected = np.abs(res.tip_m) > 1e-9
    assert np.all(((T1 > 0) ^ (T2 > 0))[deflected])
    # acceleration: the link lags (v(L) < 0), cable 1 (anchor +D) pulls; deceleration: cable 2
    acc = (t > 0.05) & (t < 0.45)
    dec = (t > 0.55) & (t < 0.95)
    assert np.mean(T1[acc] > 0) > 0.9
    assert np.mean(T2[dec] > 0) > 0.9
    assert T1[t < 0.5].max() == pytest.approx(T1.max())
    assert T2[(t > 0.5) & (t < 1.0)].max() == pytest.approx(T2.max())
    # free vibration: they alternate, about twice per period of the ringing
    free = t > 1.0
    swaps = np.count_nonzero(np.diff((T1[free] > 0).astype(int)) != 0)
    assert swaps > 10


# ------------------------------------------------------------------------------------- energy
@pytest.mark.parametrize("T0,amp,h", [(0.0, 1e-3, 1e-3), (0.5, 2e-3, 5e-4)])
def test_energy_conserved_over_100_periods(T0, amp, h):
    """Hub held, no damping, initial deflection: link + payload + cables energy, across the switches."""
    rig = STEEL.replace(T0=T0)
    model = ModalModel(rig, 6, zeta=0.0, axial_softening=False)
    periods = 100
    res = simulate(rig, duration=periods / (model.omega[0] / (2 * np.pi)), fs=100.0, model=model,
                   manoeuvre=Manoeuvre(profile="hold"), initial_tip=amp, max_step=h, frame_fps=1.0)
    E = res.energy_J
    assert len(res.events) >= 2 * periods
    if T0 > 0:                              # slack episodes really happen
        both = np.mean((res.tension1_N > 0) & (res.tension2_N > 0))
        assert 0.02 < both < 0.98
    else:
        swaps = np.count_nonzero(np.diff((res.tension1_N > 0).astype(int)) != 0)
        assert swaps > 150
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-6


# -------------------------------------------------------------------------------- convergence
def test_modal_convergence():
    ref = simulate(STEEL, duration=3.0, modes=14, max_step=2e-3)
    peak = np.max(np.abs(ref.tip_m))
    err = {m: np.max(np.abs(simulate(STEEL, duration=3.0, modes=m, max_step=2e-3).tip_m - ref.tip_m)) / peak
           for m in (2, 4, 8)}
    assert err[8] < err[4] < err[2]
    assert err[8] < 1e-3


def test_step_convergence():
    ref = simulate(STEEL, duration=3.0, max_step=5e-4)
    peak = np.max(np.abs(ref.tip_m))
    e1 = np.max(np.abs(simulate(STEEL, duration=3.0, max_step=0.01).tip_m - ref.tip_m)) / peak
    e2 = np.max(np.abs(simulate(STEEL, duration=3.0, max_step=0.005).tip_m - ref.tip_m)) / peak
    assert e2 < e1 < 3e-3


@pytest.mark.parametrize("rig, man", [
    (STEEL, Manoeuvre(move_time=0.5)),
    (STEEL, Manoeuvre(move_time=0.6)),
    (STEEL, Manoeuvre(move_time=0.8)),
    (STEEL, Manoeuvre(move_time=2.0)),
    (STEEL, Manoeuvre(profile="cycloidal", move_time=0.6)),
    (STEEL.replace(T0=0.5), Manoeuvre(move_time=0.6)),
    (with_material(STEEL, "aluminium"), Manoeuvre(move_time=1.0)),
])
def test_default_step_is_accurate_for_fast_manoeuvres(rig, man):
    """The default step (20 ms, finer from the start of the motion where step doubling asks for it)
    against 0.5 ms steps: within 0.2 % of the peak tip deflection and tension (20 ms throughout:
    36 % for the 0.5 s quintic, 3.6 % for 0.6 s, 2.1 % for aluminium in 1 s)."""
    ref = simulate(rig, duration=3.0, manoeuvre=man, max_step=5e-4)
    res = simulate(rig, duration=3.0, manoeuvre=man)
    peak = np.max(np.abs(ref.tip_m))
    assert np.max(np.abs(res.tip_m - ref.tip_m)) < 2e-3 * peak
    for a, b in ((res.tension1_N, ref.tension1_N), (res.tension2_N, ref.tension2_N)):
        assert np.max(np.abs(a - b)) < 2e-3 * max(np.max(ref.tension1_N), np.max(ref.tension2_N))
    assert res.options["step_error_estimate"] <= 2e-3


def test_default_step_keeps_20_ms_for_the_paper_and_max_step_its_meaning():
    res = simulate(STEEL, duration=3.0)
    fixed = simulate(STEEL, duration=3.0, max_step=0.02)
    assert res.options["move_step"] == 0.02 and res.steps == fixed.steps
    assert np.array_equal(res.tip_m, fixed.tip_m)
    fast = simulate(STEEL, duration=2.0, manoeuvre=Manoeuvre(move_time=0.6), max_step=0.02)
    assert fast.options["move_step"] == 0.02 and fast.steps <= 100 + len(fast.events)    # (cut at the switches)


# ------------------------------------------------------------------------------- outputs, options
def test_outputs_and_frames():
    res = simulate(STEEL, duration=2.0, fs=100.0, frame_fps=30.0)
    assert res.time_s.size == 201
    assert res.theta_rad[-1] == pytest.approx(math.pi / 2)
    fr = res.frames
    assert len(fr["time_s"]) >= 60
    assert np.asarray(fr["v_m"]).shape == (len(fr["time_s"]), len(fr["s_m"]))
    # inertial positions: the root at the hub, the tip at the rotated (L, v(L))
    X, Y = np.asarray(fr["x_m"]), np.asarray(fr["y_m"])
    assert np.allclose(X[:, 0], 0) and np.allclose(Y[:, 0], 0)
    th = np.asarray(fr["theta_rad"])
    vL = np.asarray(fr["v_m"])[:, -1]
    assert np.allclose(X[:, -1], 0.6 * np.cos(th) - vL * np.sin(th))
    header, rows = res.to_csv_rows()
    assert tuple(header) == CSV_COLUMNS
    js = res.to_json()
    json.dumps(js, allow_nan=False)
    assert js["columns"] == list(CSV_COLUMNS)


def test_torque_drive_tracks_the_profile_as_its_servo_law_says():
    """The torque drive's tracking error e = theta_r - theta is what its control law makes of the link's pull.

    With the feed-forward J theta_r'' and the PD servo (kp, kd) on the rigid inertia J (solver/simulation/
    torque.py), the hub's equation J theta'' + b.q'' = tau_m gives  J e'' + kd e' + kp e = b.q''  (up to the
    spin terms q^T Sc q / J ~ (tip/L)^2 ~ 1e-4): the error is the link's coupling b.q'' through the servo's
    second-order filter 1/(J s^2 + kd s + kp), integrated here by scipy's lsim. Measured on the drive's own
    q'' (a centred difference at 2 kHz: a relative error (omega h)^2/6 < 1e-3 on the modes that carry b.q''),
    and, to first order, on the angle drive's q'': there the error's peak is the same within the change the
    error itself makes to the link's motion (a few per cent: the tip moves by 5 % of its peak between the two
    drives)."""
    from scipy.signal import lsim

    from cablelink.solver.simulation.torque import servo_gains

    fs, duration = 2000.0, 2.0
    res = simulate(STEEL, duration=duration, drive="torque", fs=fs, modes=6)
    ang = simulate(STEEL, duration=duration, fs=fs, modes=6)
    t = res.time_s
    error = Manoeuvre().theta(t) - res.theta_rad
    kp, kd, J = servo_gains(res.model, None, None)
    b = res.model.b

    def servo_error(qd):
        coupling = np.gradient(qd, t, axis=0) @ b
        return lsim(([1.0], [J, kd, kp]), coupling, t)[1]

    own = servo_error(res.qd)
    assert np.max(np.abs(error - own)) < 5e-3 * np.max(np.abs(own))
    first_order = servo_error(ang.qd)
    assert np.max(np.abs(error)) == pytest.approx(np.max(np.abs(first_order)), rel=0.05)


def test_torque_drive_without_the_rotating_frame_term_tracks_the_angle_drive():
    """The spin matrix has one owner (ModalModel.spin_matrix): the torque drive took ``0.0 @ q`` without the
    rotating-frame term (a ValueError) before the split. With a stiff servo the hub follows the profile and
    the tip the angle drive's (measured 0.42 % of the peak apart; the term itself is 0.24 % here, so this
    checks the drive runs and tracks, not the term's absence)."""
    servo = (4e3, 60.0)
    res = simulate(STEEL, duration=1.5, drive="torque", servo=servo, fs=200.0, modes=4, rotating_frame=False)
    ang = simulate(STEEL, duration=1.5, fs=200.0, modes=4, rotating_frame=False)
    assert np.max(np.abs(res.theta_rad - ang.theta_rad)) < 1e-2 * math.pi / 2
    assert np.max(np.abs(res.tip_m - ang.tip_m)) < 0.02 * np.max(np.abs(ang.tip_m))


def test_centrifugal_stiffening_is_the_southwell_coefficients():
    """``centrifugal=True``'s matrix G_c (the axial tension N(s) = theta'^2 rho (L^2 - s^2)/2 through v'^2) on
    the bare uniform cantilever: omega^2 = omega_0^2 + K_n Omega^2 to first order, K_n = G_c[n, n] in the
    mass-normalised modes, the Southwell coefficients of the rotating cantilever with no hub radius: 1.1933
    for mode 1 (the classical value, e.g. Wright, Smith, Thompson and Worley 1982), and for modes 1-3 the
    integral on the closed-form modes (cosh - cos) by adaptive quadrature, not the model's shapes and rule."""
    from scipy.integrate import quad

    rig = Rig(cables=False, mp=0.0, Jp=0.0, e=0.0)
    Gc = ModalModel(rig, 3, centrifugal=True).Gc
    assert Gc[0, 0] == pytest.approx(1.1933, abs=5e-5)
    L = rig.L
    for n, beta_L in enumerate((1.8751040687119611, 4.6940911329741745, 7.8547574382376126)):
        beta = beta_L / L
        sigma = (math.cosh(beta_L) + math.cos(beta_L)) / (math.sinh(beta_L) + math.sin(beta_L))

        def shape(s, d=0):        # the clamped-free mode and its slope (d = 1)
            if d == 0:
                return math.cosh(beta * s) - math.cos(beta * s) - sigma * (math.sinh(beta * s) - math.sin(beta * s))
            return beta * (math.sinh(beta * s) + math.sin(beta * s) - sigma * (math.cosh(beta * s) - math.cos(beta * s)))

        mass = quad(lambda s: rig.rho * shape(s) ** 2, 0, L, epsabs=0, epsrel=1e-12)[0]
        tension = quad(lambda s: rig.rho * (L**2 - s**2) / 2 * shape(s, 1) ** 2, 0, L, epsabs=0, epsrel=1e-12)[0]
        assert Gc[n, n] == pytest.approx(tension / mass, rel=1e-8), n


def test_centrifugal_option_is_small_for_this_manoeuvre():
    """On the paper's manoeuvre the stiffening changes the tip by less than its quasi-static size, the largest
    G_c[0, 0] theta'^2 / omega_1^2 of the move (1 %: the spin is slow against the first mode), and by something."""
    a = simulate(STEEL, duration=2.0)
    b = simulate(STEEL, duration=2.0, centrifugal=True)
    change = np.max(np.abs(b.tip_m - a.tip_m)) / np.max(np.abs(a.tip_m))
    rate = np.array([Manoeuvre().rate(float(x)) for x in a.time_s])
    omega_1 = 2 * math.pi * b.modal_frequencies_hz[0]
    quasi_static = float(np.max(b.model.Gc[0, 0] * rate**2)) / omega_1**2
    assert 1e-2 * quasi_static < change < quasi_static, (change, quasi_static)


@pytest.mark.parametrize("kw,name", [
    (dict(duration=-1.0), "duration"), (dict(modes=0), "modes"), (dict(profile="bogus"), "profile"),
    (dict(zeta=1.0), "zeta"), (dict(fs=float("nan")), "fs"), (dict(duration=float("inf")), "duration"),
])
def test_bad_input_raises_parameter_error(kw, name):
    with pytest.raises(ParameterError) as err:
        simulate(STEEL, **kw)
    assert err.value.name == name


# ------------------------------------------------------------------------------- fast integrator
@pytest.mark.parametrize("kw", [
    dict(duration=3.0),
    dict(duration=2.0, rig=STEEL.replace(T0=0.5), fs=333.0, frame_fps=24.0),
    dict(duration=2.0, manoeuvre=Manoeuvre(profile="cycloidal", start=0.013, move_time=0.777), centrifugal=True),
    dict(duration=1.0, rig=STEEL.replace(T0=0.5), manoeuvre=Manoeuvre(profile="hold"), initial_tip=2e-3,
         max_step=5e-4, zeta=0.0, axial_softening=False),
])
def test_fast_integrator_is_the_general_one(kw, monkeypatch):
    """The real-coordinate integrator (regular steps as one fused product) = the general eigenbasis one.

    With the swaps of T0 = 0 cut like the general integrator does (``_KINK`` off) the steps are the same;
    taken through (the default) the answer moves by far less than the error of the 20 ms step (~1e-3)."""
    import cablelink.solver.simulation.run as sim

    kw = dict(kw)
    rig = kw.pop("rig", STEEL)
    through = simulate(rig, **kw)
    monkeypatch.setattr(sim, "_KINK", False)
    fast = simulate(rig, **kw)
    monkeypatch.setattr(sim, "_REFERENCE", True)
    ref = simulate(rig, **kw)
    peak = np.max(np.abs(ref.tip_m))
    assert fast.steps == ref.steps and len(fast.events) == len(ref.events)
    assert np.max(np.abs(fast.tip_m - ref.tip_m)) < 1e-9 * peak
    assert np.max(np.abs(fast.qd - ref.qd)) < 1e-9 * np.max(np.abs(ref.qd))
    assert np.max(np.abs(np.asarray(fast.frames["v_m"]) - np.asarray(ref.frames["v_m"]))) < 1e-9 * peak
    assert max(abs(a[0] - b[0]) for a, b in zip(fast.events, ref.events)) < 1e-7
    # (where the tip grazes v(L) = 0 the two may differ in a pair of swaps: not compared)
    assert np.max(np.abs(through.tip_m - ref.tip_m)) < 1e-4 * peak
    assert np.max(np.abs(through.tension1_N - ref.tension1_N)) < 1e-4 * np.max(ref.tension1_N)
