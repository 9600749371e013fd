"""Backbone curve: the first mode's free-vibration frequency against its amplitude (hub held, no damping).

With ``T0 > 0`` both cables are taut for small motion (the frequency solver's pretensioned
frequency) and one goes slack each half cycle once the tip amplitude exceeds the slack threshold
``T0 l0/(k D)`` [m] (where ``g_i = T0 + k (l_i - l0)`` reaches 0, ``l_i - l0 ~ -+ D v(L)/l0``,
:mod:`.cables`); the frequency then falls towards the one-cable value.
"""
from __future__ import annotations

import numpy as np

from ..manoeuvre import Manoeuvre
from ..parameters import ParameterError, Rig
from .model import ModalModel
from .result import free_vibration_frequency
from .run import simulate


def backbone(rig: Rig, amplitudes, *, modes: int = 8, periods: int = 20, axial_softening: bool = True,
             foreshortening: bool = False, max_step: float | None = None) -> dict:
    """Frequency of the first mode's free vibration against its tip amplitude (hub held, no damping).

    Each amplitude [m] starts mode 1 alone at that tip deflection and runs ``periods`` periods of
    the linear frequency, sampled at 200 a period, at the default step of a hold
    (:func:`.step_choice.choose_hold_step`) unless ``max_step`` is given. Returns ``amplitude_m``
    (peak |v(L)|), ``frequency_hz`` (:func:`.result.free_vibration_frequency`), ``energy_gain`` (the
    largest rise of the energy over its initial value, a fraction: without damping 0 to the step's
    error unless the compression ``P G q``, not a potential force, feeds the vibration; then the
    amplitude and frequency are those of a growing motion, not of a backbone), ``linear_hz`` and
    ``slack_threshold_m``. A ParameterError where the free vibration diverges (the compression's
    flutter, e.g. T0 = 0.3 N, 3 mm, 4 modes: at 1.05 s, also in the FE integration).
    """
    amps = np.atleast_1d(np.asarray(amplitudes, float))
    if amps.size == 0 or not np.all(np.isfinite(amps)) or np.any(amps <= 0):
        raise ParameterError("amplitudes", "must be finite and > 0")
    model = ModalModel(rig, modes, zeta=0.0, axial_softening=axial_softening, foreshortening=foreshortening)
    f_lin = model.omega[0] / (2 * np.pi)
    duration = periods / f_lin
    out_a, out_f, out_e = [], [], []
    for A in amps:
        res = simulate(rig, duration=duration, fs=200 * f_lin, manoeuvre=Manoeuvre(profile="hold"),
                       initial_tip=float(A), model=model, max_step=max_step, frame_fps=1.0, frame_points=2)
        out_a.append(float(np.max(np.abs(res.tip_m))))
        out_f.append(free_vibration_frequency(res.time_s, res.tip_m))
        out_e.append(res.options["energy_gain"])
    return {"amplitude_m": out_a, "frequency_hz": out_f, "energy_gain": out_e, "linear_hz": float(f_lin),
            "slack_threshold_m": float(rig.T0 * model.l0 / (rig.k * rig.D)) if rig.k * rig.D > 0 else None}
