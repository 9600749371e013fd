"""The free decay read cycle by cycle (solver/simulation/cycles.py), the explorer's tap view's backbone.

Checked against what it did not compute: a signal whose frequency and decay are known, and, on the
simulator's decay of the paper's rig through the cables' slack transition, the frequencies of the
equivalent-linearised cables (solver/cable_averaging.py, harmonic balance and the exact frequency solver)
at the cycles' own amplitudes, and the frequency solver's linear frequency once both cables stay taut.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from cablelink.solver.cable_averaging import amplitude_frequencies, slack_amplitude
from cablelink.solver.frequencies import analyse
from cablelink.solver.manoeuvre import Manoeuvre
from cablelink.solver.parameters import ParameterError
from cablelink.solver.scenario import load_scenario
from cablelink.solver.simulation import simulate
from cablelink.solver.simulation.cycles import cycle_backbone, first_mode_cutoff


def test_known_decaying_tone_under_a_faster_mode_is_read_cycle_by_cycle():
    fs, f1, f2, zeta = 100.0, 2.6, 8.4, 0.01
    t = np.arange(0.0, 8.0, 1.0 / fs)
    sigma = zeta * 2 * math.pi * f1
    fd = f1 * math.sqrt(1 - zeta**2)
    y = 2e-3 * np.exp(-sigma * t) * np.cos(2 * math.pi * fd * t) + 0.6e-3 * np.exp(-0.03 * 2 * math.pi * f2 * t) \
        * np.sin(2 * math.pi * f2 * t)
    bb = cycle_backbone(t, y, first_mode_cutoff([f1, f2]))
    f, A, tc = (np.array(bb[k]) for k in ("frequency_hz", "amplitude_m", "t_s"))
    assert f.size >= 16
    # the period of a decaying cosine between upward zero crossings is exactly 1/fd; linear interpolation
    # between samples 38 to a period errs by the curvature, (pi fd / fs)^2 / 6 ~ 1e-3 of the crossing step
    assert np.max(np.abs(f / fd - 1)) < 2e-4
    # the cycle's half peak-to-peak: the envelope within the cycle, between its start and its end
    start = tc - 1.0 / fd
    env_hi, env_lo = 2e-3 * np.exp(-sigma * start), 2e-3 * np.exp(-sigma * tc)
    assert np.all(A <= env_hi * 1.002) and np.all(A >= env_lo * 0.998)


def test_bad_records_are_refused_by_name():
    with pytest.raises(ParameterError, match="tip_m"):
        cycle_backbone(np.arange(5.0), np.zeros(5), 1.0)
    with pytest.raises(ParameterError, match="cutoff_hz"):
        cycle_backbone(np.arange(100) / 100.0, np.zeros(100), 60.0)


def test_simulated_decay_through_the_slack_transition_follows_the_averaged_cables():
    """T0 = 0.5 N: the slack amplitude is 0.82 mm; mode 1 released at 2 mm rings below it within 8 s."""
    rig = load_scenario("tang2021-steel", allow_path=False).rig.replace(T0=0.5)
    res = simulate(rig, duration=8.0, fs=100.0, manoeuvre=Manoeuvre(profile="hold"), initial_tip=2e-3, zeta=0.01,
                   frame_fps=1.0, frame_points=2)
    bb = cycle_backbone(res.time_s, res.tip_m, first_mode_cutoff(res.modal_frequencies_hz))
    f, A = np.array(bb["frequency_hz"]), np.array(bb["amplitude_m"])
    y_s = slack_amplitude(rig)
    above, below = A > 1.5 * y_s, A < 0.8 * y_s
    assert above.sum() >= 3 and below.sum() >= 2
    averaged = np.array([amplitude_frequencies(rig, [a], modes=1)[0] for a in A])
    # the averaging is first order in the decay per cycle and in the other modes' share: 1 % (seen: 0.75 %)
    assert np.max(np.abs(f / averaged - 1)) < 0.01
    linear = analyse(rig, 1).to_json()["with_cables_hz"][0]
    assert np.max(np.abs(f[below] / linear - 1)) < 0.003          # both taut: the linear rig's frequency
    assert f[np.argmax(A)] < (1 - 0.03) * linear          # at 2.5 mm a cable is slack most of each half cycle: softer
