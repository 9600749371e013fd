"""The default step choice never lets an inaccurate or growing free vibration through unflagged.

Found while splitting the simulator: with the hub held (an initial deflection, :func:`backbone`) the
default step was 20 ms with no error estimate at all, and step doubling elsewhere was blind to a cable
slack for less than a step (both the run and the run at twice its step miss it). Each default-step run
here is checked against what the step choice did not compute: the same run at a fixed 0.25 ms step
(its own error is below 1e-4 of the peak: second order, 16x below the 1 ms run's), the Hermite FE
model integrated by Newmark (:mod:`cablelink.solver.fe_transient`), and closed forms.
"""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from cablelink.solver.fe_transient import fe_simulate
from cablelink.solver.fem import assemble
from cablelink.solver.manoeuvre import Manoeuvre
from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.simulation import DEFAULT_ZETA, ModalModel, backbone, simulate
from cablelink.solver.simulation.events import hermite_excursions
from cablelink.solver.simulation.step_choice import STEP_TOL

HOLD = Manoeuvre(profile="hold")
REFERENCE_STEP = 2.5e-4
#: a default-step run's largest tip error against the reference, as a fraction of the peak: the step
#: choice aims at an estimated STEP_TOL (0.2 %); measured on this grid at most 0.203 % (T0 = 2 N, 3 mm,
#: 2 modes, hold at 20 ms, estimated 0.176 %). Before: up to 108 % in the hold at 20 ms.
ALLOWED = 1.5 * STEP_TOL


def _run(rig, man, amp, modes, zeta, max_step, duration=3.0):
    try:
        return simulate(rig, duration=duration, fs=200.0, modes=modes, manoeuvre=man, initial_tip=amp, zeta=zeta,
                        max_step=max_step, frame_fps=1.0, frame_points=2)
    except ParameterError as exc:
        return exc


def _grid():
    """Cables off, or on with T0 in 0..2 N; the hub held from 1, 3, 10 mm, or the paper's manoeuvre from
    rest; 2, 4, 8 modes; no damping and the default."""
    for cables, T0, modes, zeta in itertools.product((True, False), (0.0, 0.5, 1.0, 2.0), (2, 4, 8),
                                                     (0.0, DEFAULT_ZETA)):
        if not cables and T0 > 0:
            continue
        for man, amp in ((HOLD, 1e-3), (HOLD, 3e-3), (HOLD, 1e-2), (Manoeuvre(), None)):
            yield Rig(T0=T0, cables=cables), man, amp, modes, zeta


def test_default_step_agrees_with_small_steps_or_refuses_on_a_grid():
    """Each case: the default step's tip deflection within ``ALLOWED`` of the 0.25 ms run's peak, or a
    refusal: the divergence where the 0.25 ms run diverges too (the model's flutter, not the step's), or
    a ``max_step`` error saying the default step cannot resolve it. Never a run where the reference diverges."""
    wrong, agreed, refused = [], 0, 0
    for rig, man, amp, modes, zeta in _grid():
        case = f"T0={rig.T0} cables={rig.cables} {man.profile} tip={amp} modes={modes} zeta={zeta}"
        got = _run(rig, man, amp, modes, zeta, None)
        ref = _run(rig, man, amp, modes, zeta, REFERENCE_STEP)
        if isinstance(got, ParameterError):
            refused += 1
            if not (isinstance(ref, ParameterError) or got.name == "max_step"):
                wrong.append(f"{case}: refused ({got}) but the 0.25 ms run runs")
            continue
        if isinstance(ref, ParameterError):
            wrong.append(f"{case}: answered (peak {np.max(np.abs(got.tip_m)):.3g} m) but the 0.25 ms run: {ref}")
            continue
        err = np.max(np.abs(got.tip_m - ref.tip_m)) / np.max(np.abs(ref.tip_m))
        agreed += 1
        if not err <= ALLOWED:
            wrong.append(f"{case}: error {100 * err:.3g} % of the peak at step {got.options['max_step']:g} s "
                         f"(estimated {got.options.get('step_error_estimate')})")
    assert not wrong, "\n".join(wrong)
    assert agreed > 90 and refused > 10         # the grid has both kinds (120 cases: 102 and 18)


def test_hold_has_an_error_estimate_and_refines_its_step():
    """Hub held, T0 = 0.3 N, 2 mm, 4 modes: 20 ms throughout was 39 % off the 0.25 ms run in 1 s; the
    default step is now chosen (an estimate reported, within the tolerance) and the run agrees."""
    rig = Rig(T0=0.3)
    got = _run(rig, HOLD, 2e-3, 4, 0.0, None, duration=1.0)
    ref = _run(rig, HOLD, 2e-3, 4, 0.0, REFERENCE_STEP, duration=1.0)
    old = _run(rig, HOLD, 2e-3, 4, 0.0, 0.02, duration=1.0)
    peak = np.max(np.abs(ref.tip_m))
    assert np.max(np.abs(old.tip_m - ref.tip_m)) / peak > 0.2           # what the check is for
    assert got.options["max_step"] < 0.02 and 0 < got.options["step_error_estimate"] <= STEP_TOL
    assert np.max(np.abs(got.tip_m - ref.tip_m)) / peak <= ALLOWED


def test_a_slack_excursion_shorter_than_the_step_is_located():
    """T0 = 1 N, 4 modes, no damping, the paper's manoeuvre: cable 2 is slack from 0.202 to 0.221 s. The
    20 and 40 ms runs both miss it (and agree: step doubling estimated 0.05 %, the error was 0.37 %); the
    default step now sees the excursion in the records and refines until the switches are located."""
    rig = Rig(T0=1.0)
    got = _run(rig, Manoeuvre(), None, 4, 0.0, None)
    ref = _run(rig, Manoeuvre(), None, 4, 0.0, REFERENCE_STEP)
    assert [c for _, c, _ in ref.events] == [2, 2]
    assert [c for _, c, _ in got.events] == [2, 2]
    np.testing.assert_allclose([t for t, _, _ in got.events], [t for t, _, _ in ref.events], atol=2e-4)
    assert np.max(np.abs(got.tip_m - ref.tip_m)) / np.max(np.abs(ref.tip_m)) <= 1e-3


def test_hermite_excursions_against_a_quadratic():
    """A quadratic is its own cubic Hermite interpolant: g = (u - 0.3)(u - 0.6) + c on [0, 1] dips below 0
    inside (and is positive at both ends) for c < 0.0225, not for c > 0.0225; the mirror image likewise."""
    c = np.array([0.0, 0.02, 0.025, 0.1])
    ga, gb = 0.18 + c, 0.28 + c            # g(0), g(1)
    va, vb = np.full(4, -0.9), np.full(4, 1.1)
    tau = np.ones(4)
    assert hermite_excursions(ga, gb, va, vb, tau).tolist() == [True, True, False, False]
    assert hermite_excursions(-ga, -gb, -va, -vb, tau).tolist() == [True, True, False, False]
    # a step of 2 s: the same curve stretched, rates halved
    assert hermite_excursions(ga, gb, va / 2, vb / 2, 2 * tau).tolist() == [True, True, False, False]
    # a monotone step and a sign change are not excursions
    assert not hermite_excursions([1.0, 1.0], [2.0, -1.0], [1.0, -2.0], [1.0, -2.0], [1.0, 1.0]).any()


def _fe_hold(rig, modes, amp, duration, zeta=0.0):
    """The FE model from the modal model's initial state (mode 1 at tip ``amp``), the hub held."""
    model = ModalModel(rig, modes, zeta=zeta)
    fe_model = assemble(rig, 40, cables=False)
    s = fe_model.nodes
    q0 = np.zeros(modes)
    q0[0] = amp / model.a[0]
    u = np.zeros(2 * s.size)
    u[0::2], u[1::2] = q0 @ model.shapes(s), q0 @ model.shapes(s, 1)
    return fe_simulate(rig, duration=duration, dt=5e-4, n_elements=40, manoeuvre=HOLD, u0=u[fe_model.dofs],
                       zeta=zeta)


def test_backbone_refuses_the_compressions_flutter_which_the_fe_integration_shows_too():
    """``backbone(Rig(T0=0.3), [3e-3], modes=4)``: the free vibration from 3 mm grows (the compression
    ``P G q`` is not a potential force) and diverges at 1.05 s at any step down to 0.25 ms; the default
    step now refuses it naming the cause (at 20 ms it diverged at 2.6 s, later runs of the split at
    20 ms reported amplitudes of 24 mm). The FE integration of the same equations grows alike (4x in
    1 s); the paper's model (no compression) keeps the energy, and the compression model's energy_gain
    reports the growth before it diverges."""
    rig = Rig(T0=0.3)
    with pytest.raises(ParameterError, match=r"grows without bound \(the tip passes the link.s length at t = 1.05 s\).*buckle or flutter"):
        backbone(rig, [3e-3], modes=4)
    mod = _run(rig, HOLD, 3e-3, 4, 0.0, None, duration=1.0)
    fe = _fe_hold(rig, 4, 3e-3, 1.0)
    t = fe.time_s
    first, last = (t < 0.1), (t >= 0.9)
    growth_fe = np.max(np.abs(fe.tip_m[last])) / np.max(np.abs(fe.tip_m[first]))
    growth_mod = (np.max(np.abs(mod.tip_m[mod.time_s >= 0.9])) / np.max(np.abs(mod.tip_m[mod.time_s < 0.1])))
    assert growth_fe > 3.5 and growth_mod == pytest.approx(growth_fe, rel=0.1)
    assert mod.options["energy_gain"] > 1.0
    paper = simulate(rig, duration=1.0, fs=200.0, modes=4, manoeuvre=HOLD, initial_tip=3e-3, zeta=0.0,
                     axial_softening=False, frame_fps=1.0, frame_points=2)
    assert paper.options["energy_gain"] < 1e-5


def test_energy_gain_with_damping_is_the_compressions_work():
    """Damped (0.052), hub held, T0 = 0, 10 mm: the energy rises by about half before it decays, which no
    damped rig can do; the paper's model (no compression) only loses energy. After the paper's
    manoeuvre with damping the energy only falls (gain 0)."""
    rig = Rig()
    soft = simulate(rig, duration=1.5, fs=200.0, modes=8, manoeuvre=HOLD, initial_tip=1e-2, frame_fps=1.0)
    paper = simulate(rig, duration=1.5, fs=200.0, modes=8, manoeuvre=HOLD, initial_tip=1e-2, frame_fps=1.0,
                     axial_softening=False)
    assert soft.options["energy_gain"] > 0.3
    assert paper.options["energy_gain"] < 1e-6
    assert simulate(rig, duration=3.0, fs=100.0).options["energy_gain"] == 0.0
