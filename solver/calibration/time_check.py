r"""The time-domain check of an answer (issue 21 item 4): the calibrated rig's free decay laid over the measured one.

For a tapped record compared at its amplitude (regime ``amplitude``), the FE time model of the answered rig
(:func:`solver.fe_transient.fe_free_decay`: the cables as they are, their switches as events, the axial pull;
nothing shared with the frequency fit) is tapped at the tip at the record's analysed start, with the
damping ratio of the identified component nearest each of its modes, and the tap's impulse fitted to the
record: a probe decay of :data:`PROBE_S` seconds scaled to the measured signal's rms over that time (signed by
their correlation), repeated from the scaled impulse while the scale moves by more than 1 % (past the slack
amplitude the peak is not linear in the impulse), then the whole record's decay from it.
The answer per record: ``time_check`` with the time [s, the record's times], the measured signal (its mean
removed) and the model's [m], decimated to at most :data:`MAX_POINTS`; ``rms_residual_m`` over the whole
window and ``rms_residual_pct`` of the measured signal's rms; ``rig`` (``answered`` or ``slack_transition``:
the transition's T0 and k when the answer is not explained but the record's transition was read).
"""
from __future__ import annotations

import math

import numpy as np

from ..parameters import ParameterError, Rig

__all__ = ["time_check", "PROBE_S", "MAX_POINTS"]

#: the probe decay fitting the tap's impulse [s] (a few periods of mode 2 of the tapped steel rig), and how many
#: times it is repeated at most (the impulse is refined while the cables' switching makes the peak non-linear in it)
PROBE_S = 0.25
PROBE_ITERATIONS = 4
#: points of each curve in the answer
MAX_POINTS = 1500
#: the FE decay's relative tolerance (DOP853): the check compares with the noise, a few % of the signal
RTOL = 1e-8
#: modes of the FE free decay (the record's structural band of a tapped steel rig: 5 modes below 100 Hz)
FE_MODES = 6


def _scale(y_meas: np.ndarray, y_model: np.ndarray) -> float:
    """The ratio of the rms values, signed by the correlation: the impulse's scale (a phase that drifts across the
    transition within the probe would make a least-squares scale too small)."""
    d = float(y_model @ y_model)
    if d <= 0:
        return 0.0
    return math.copysign(math.sqrt(float(y_meas @ y_meas) / d), float(y_meas @ y_model))


def _damping_near(components, f_hz: float, default: float = 0.01) -> float:
    """The damping ratio of the identified component nearest ``f_hz`` within 10 % (``default`` if none): the
    nearest, not the strongest, since a transition spreads a mode into short-lived neighbours of large damping."""
    near = [m for m in components if abs(math.log(m.frequency_hz / f_hz)) < 0.1]
    if not near:
        return default
    best = min(near, key=lambda m: abs(math.log(m.frequency_hz / f_hz)))
    return float(min(max(best.damping_ratio, 1e-4), 0.2))


def time_check(rec, rig: Rig, which: str = "answered") -> dict | None:
    """The measured free decay of one sampled displacement record against the FE free decay of ``rig``
    (module docstring); None for a record without samples or outside the displacement kind."""
    ident = rec.identification
    if ident is None or rec.time_s is None or getattr(ident, "quantity", "displacement") != "displacement":
        return None
    t_all, y_all = np.asarray(rec.time_s, float), np.asarray(rec.tip_m, float)
    t_start = float(ident.tap_s) if ident.tap_s is not None else float(ident.window_s[0])
    sel = (t_all >= t_start) & (t_all <= float(ident.window_s[1]))
    t, y = t_all[sel] - t_start, y_all[sel]
    if t.size < 16:
        return None
    y = y - float(np.mean(y))
    # the FE time model (scipy.integrate, and through it scipy.optimize) loaded when a check runs: the command
    # line's parser imports the calibration package and must stay light (tests/package/test_layering.py)
    from ..fe_transient import fe_free_decay

    fs = 1.0 / float(np.median(np.diff(t)))
    n_probe = int(min(t.size, round(PROBE_S * fs) + 1))
    try:
        # the first probe gives the rig's modes too: each then takes the damping of the identified component nearest
        zeta: list[float] | float = 0.01
        tap = 1e-3
        for i in range(PROBE_ITERATIONS):
            run = fe_free_decay(rig, duration=float(t[n_probe - 1]), fs=fs, tap_Ns=tap, zeta=zeta, n_modes=FE_MODES,
                                rtol=RTOL)
            if i == 0:
                zeta = [_damping_near(ident.structural, f) for f in run.frequencies_hz]
            model = np.interp(t[:n_probe], run.time_s, run.tip_m - run.tip_m[0])
            gain = _scale(y[:n_probe], model)
            if not math.isfinite(gain) or gain == 0.0:
                return None
            tap *= gain
            if i > 0 and abs(abs(gain) - 1.0) < 0.01:
                break
        run = fe_free_decay(rig, duration=float(t[-1]), fs=fs, tap_Ns=tap, zeta=zeta, n_modes=FE_MODES, rtol=RTOL)
    except (ParameterError, ValueError, np.linalg.LinAlgError):
        return None
    model = np.interp(t, run.time_s, run.tip_m - run.tip_m[0])
    res = y - model
    rms = float(math.sqrt(np.mean(res**2)))
    step = max(1, -(-t.size // MAX_POINTS))          # ceil: at most MAX_POINTS
    return {"rig": which, "T0_N": float(rig.T0), "k_N_per_m": float(rig.k), "tap_Ns": float(tap),
            "time_s": (t[::step] + t_start).tolist(), "measured_m": y[::step].tolist(),
            "model_m": model[::step].tolist(), "rms_residual_m": rms,
            "rms_residual_pct": 100.0 * rms / max(float(math.sqrt(np.mean(y**2))), 1e-300),
            "model": "FE free decay (solver/fe_transient.fe_free_decay), tapped at the tip at the record's start"}
