"""The shaped move against the unshaped one through the full simulator: the residual vibration, the
comparison, the sensitivity to a design-frequency error, the shortest move (issue 12).

What the full model adds
------------------------
The simulator (:mod:`solver.simulation`) is not one linear mode: several modes, the cables' force
(one-sided, geometric), their pull along the link (the frequency depends on the tension during
the move), pretension (both cables taut at small amplitude, one slack at large: an
amplitude-dependent frequency), the rotating-frame term ``- rho v theta'^2``. :func:`compare`
runs the shaped and the unshaped move through it and measures the residual after each move ends;
:func:`sensitivity` sweeps the design-frequency error. In the linear single-mode limit (one mode,
no cables, no rotating-frame term) the ratio of the residual amplitudes is exactly (S2).

Residual measures (:func:`residual`)
-----------------------------------
After a move ends the hub is held: the residual is measured in a window of the same length after
each move's end. ``tip_amplitude_m`` is the envelope of the free tip vibration at the end of the
move, ``sum_i |Psi_i(L)| A_i`` with the modal amplitudes
``A_i = sqrt(q_i^2 + ((q_i' + zeta_i w_i q_i)/w_d,i)^2)`` (a damped mode ``A e^(-zeta w t)
cos(w_d t - phi)`` gives exactly ``A e^(-zeta w t)``; taken at the first output sample after the
end and carried back by ``e^(zeta_i w_i dt)``), the bound the tip deflection can reach; the peak
and rms of ``v(L, t)`` and of the tension changes ``T_i - T0`` over the window are measured from
the simulated time series.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..frequencies import natural_frequencies
from ..manoeuvre import HubMotion, Manoeuvre
from ..parameters import ParameterError, Rig
from ..simulation import DEFAULT_ZETA, ModalModel, SimulationResult, simulate
from .impulses import DEFAULT_DELTAS, DEFAULT_EI_TOLERANCE, Shaper, check_shaper_modes, design_shaper
from .shaped import ShapedManoeuvre, base_profile


# ---------------------------------------------------------------------------------------- residual
def _modal_amplitudes(model: ModalModel, q, qd):
    """A_i = sqrt(q_i^2 + ((q_i' + zeta_i w_i q_i)/w_d,i)^2) of each row of q, qd."""
    w, z = model.omega, model.zeta
    wd = w * np.sqrt(1.0 - z * z)
    return np.sqrt(q * q + ((qd + z * w * q) / wd) ** 2)


def residual(res: SimulationResult, end: float, window: float) -> dict:
    """The residual vibration of a run after ``end`` (the move's end) over ``window`` seconds.

    ``tip_amplitude_m``: the free tip vibration's envelope at ``end`` (module docstring);
    ``tip_peak_m``, ``tip_rms_m``: of v(L, t) over [end, end + window]; ``tension_peak_N``,
    ``tension_rms_N``: of T_i - T0 over the window (both cables; zero without cables)."""
    t = res.time_s
    i0 = int(np.searchsorted(t, end - 1e-9))
    if i0 >= t.size:
        raise ParameterError("duration", f"the run ({t[-1]:g} s) ends before the move's end {end:g} s")
    sel = slice(i0, max(i0 + 1, int(np.searchsorted(t, end + window + 1e-9))))     # at least the first sample
    model = res.model
    dt = max(0.0, float(t[i0]) - end)
    amp = _modal_amplitudes(model, res.q[i0], res.qd[i0]) * np.exp(model.zeta * model.omega * dt)
    tip = res.tip_m[sel]
    T0 = res.rig.T0 if res.rig.cables else 0.0
    dT = np.concatenate([res.tension1_N[sel] - T0, res.tension2_N[sel] - T0]) if res.rig.cables else np.zeros(1)
    return {"end_s": float(end), "window_s": float(window),
            "tip_amplitude_m": float(np.abs(model.a) @ amp),
            "modal_amplitudes_m": (np.abs(model.a) * amp).tolist(),
            "tip_peak_m": float(np.max(np.abs(tip))) if tip.size else 0.0,
            "tip_rms_m": float(np.sqrt(np.mean(tip * tip))) if tip.size else 0.0,
            "tension_peak_N": float(np.max(np.abs(dT))),
            "tension_rms_N": float(np.sqrt(np.mean(dT * dT)))}


def _ratio(a: float, b: float):
    return None if b == 0.0 else a / b


@dataclass
class Comparison:
    """A shaped move and the unshaped one through the simulator, with their residuals."""

    shaper: Shaper
    manoeuvre: ShapedManoeuvre
    shaped: SimulationResult
    unshaped: SimulationResult
    residual_shaped: dict
    residual_unshaped: dict

    @property
    def ratios(self) -> dict:
        """shaped / unshaped of each residual measure (None where the unshaped one is 0)."""
        keys = ("tip_amplitude_m", "tip_peak_m", "tip_rms_m", "tension_peak_N", "tension_rms_N")
        return {k.rsplit("_", 1)[0]: _ratio(self.residual_shaped[k], self.residual_unshaped[k]) for k in keys}

    def to_dict(self) -> dict:
        """The JSON of the shaper and the residuals (``shaper``, ``time_penalty_s``, ``residual``)."""
        return {"shaper": self.shaper.to_dict(), "time_penalty_s": self.shaper.duration_s,
                "residual": {"shaped": self.residual_shaped, "unshaped": self.residual_unshaped,
                             "ratio": self.ratios}}


def check_fits(man: ShapedManoeuvre, duration: float) -> None:
    """A shaped move must end inside the simulated time: else a ParameterError naming ``duration``."""
    if not man.end < duration:
        raise ParameterError("duration", f"the shaped move ends at {man.end:.4g} s (the {man.shaper.kind} shaper adds "
                                         f"{man.shaper.duration_s:.4g} s), not inside the simulated {duration:g} s: "
                                         "give a longer duration")


def compare(rig: Rig, shaper: Shaper, *, manoeuvre: Manoeuvre | None = None, duration: float = 6.0,
            window: float | None = None, model: ModalModel | None = None, **sim) -> Comparison:
    """Simulate ``manoeuvre`` (default: the paper's) shaped by ``shaper`` and alone, on ``rig``.

    ``sim`` are :func:`solver.simulation.simulate`'s keywords (``modes``, ``zeta``,
    ``axial_softening``, ``fs``, ...). The residuals are measured over ``window`` seconds (default:
    from the shaped move's end to ``duration``) after each move's end, the same length for both.
    """
    base = base_profile(manoeuvre)
    man = ShapedManoeuvre(base, shaper)
    check_fits(man, duration)
    if model is None:
        model = ModalModel(rig, sim.pop("modes", 8), zeta=sim.pop("zeta", DEFAULT_ZETA),
                           axial_softening=sim.pop("axial_softening", True),
                           centrifugal=sim.pop("centrifugal", False), rotating_frame=sim.pop("rotating_frame", True),
                           foreshortening=sim.pop("foreshortening", False))
    else:
        for key in ("modes", "zeta", "axial_softening", "centrifugal", "rotating_frame", "foreshortening"):
            sim.pop(key, None)
    check_shaper_modes(shaper.modes, model.n)
    window = duration - man.end if window is None else float(window)
    shaped = simulate(rig, duration=duration, manoeuvre=man, model=model, **sim)
    unshaped = simulate(rig, duration=duration, manoeuvre=base, model=model, **sim)
    return Comparison(shaper=shaper, manoeuvre=man, shaped=shaped, unshaped=unshaped,
                      residual_shaped=residual(shaped, man.end, window),
                      residual_unshaped=residual(unshaped, base.end, window))


def sensitivity(rig: Rig, kind: str = "zvd", modes: int = 1, *, deltas=DEFAULT_DELTAS, zeta=DEFAULT_ZETA,
                tolerance: float | None = None, manoeuvre: Manoeuvre | None = None, sim_modes: int = 8,
                axial_softening: bool = True, rotating_frame: bool = True, window: float | None = None,
                fs: float = 200.0, max_step: float | None = None, model: ModalModel | None = None) -> dict:
    """Residual vibration against the design-frequency error, through the simulator (robustness).

    For each ``delta`` the shaper is designed from the rig's frequencies scaled by ``1 + delta``
    and the shaped move simulated on the rig itself; the residual (the tip envelope, and the
    peak of v(L) over ``window``, default one period of the first mode) is divided by the
    unshaped move's. Returns ``delta``, ``residual_pct`` (envelope), ``peak_pct`` and
    ``closed_form_pct``: (S2) of the first mode alone (the linear single-mode limit), for comparison.
    """
    deltas = np.asarray(deltas, float).ravel()
    if deltas.size == 0 or not np.all(np.isfinite(deltas)) or np.any(deltas <= -1):
        raise ParameterError("deltas", "must be finite numbers above -1")
    if model is None:
        model = ModalModel(rig, sim_modes, zeta=zeta, axial_softening=axial_softening, rotating_frame=rotating_frame)
    check_shaper_modes(modes, model.n)
    base = base_profile(manoeuvre)
    f = natural_frequencies(rig, modes)
    z = model.zeta
    w1 = float(model.omega[0])
    window = 2 * math.pi / w1 if window is None else float(window)

    def run_through(man: HubMotion) -> SimulationResult:
        """The run of ``man`` and the window after its end (no frames: only the records are read)."""
        return simulate(rig, duration=man.end + window + 1.0 / fs, manoeuvre=man, fs=fs, model=model,
                        max_step=max_step, frame_fps=1.0, frame_points=2)

    ref = run_through(base)
    r0 = residual(ref, base.end, window)
    if not (r0["tip_amplitude_m"] > 0 and r0["tip_peak_m"] > 0):     # the percentages below would be 0/0
        raise ParameterError("angle", "the unshaped move leaves no residual vibration to compare a shaped one with "
                                      f"(a rotation of {math.degrees(base.angle):g} degrees); give the move an angle")
    out_amp, out_peak, out_cf = [], [], []
    for d in deltas:
        sh = design_shaper(rig, kind, modes, zeta=z[:modes], tolerance=tolerance, frequencies_hz=f, design_scale=1 + d)
        man = ShapedManoeuvre(base, sh)
        r = residual(run_through(man), man.end, window)
        out_amp.append(100 * r["tip_amplitude_m"] / r0["tip_amplitude_m"])
        out_peak.append(100 * r["tip_peak_m"] / r0["tip_peak_m"])
        out_cf.append(100 * float(sh.vibration(w1 / (2 * math.pi), z[0])))
    return {"kind": kind, "modes": modes, "tolerance_pct": None if kind != "ei" else
            100 * (DEFAULT_EI_TOLERANCE if tolerance is None else tolerance),
            "delta": deltas.tolist(), "residual_pct": out_amp, "peak_pct": out_peak, "closed_form_pct": out_cf,
            "unshaped": r0, "window_s": window}


def shortest_move(rig: Rig, tolerance_m: float, *, shaper: Shaper | None = None, manoeuvre: Manoeuvre | None = None,
                  move_times=None, model: ModalModel | None = None, fs: float = 200.0, **sim) -> dict:
    """The shortest move of the profile that keeps the residual tip envelope at most ``tolerance_m``.

    The profile (``manoeuvre``'s, its angle) is run with move times ``move_times`` (default: 60
    values from 0.1 to 10 periods of the first mode), shaped by ``shaper`` if given (fixed: its
    penalty is added), through the simulator; the answer is the smallest move time from which on
    every longer one on the grid stays within the tolerance, refined by bisection against the next
    shorter one. A move the simulator cannot run (the cables' compression near buckling) counts
    as over the tolerance. Returns ``move_time_s`` (the profile's), ``total_time_s`` (with the
    shaper), ``residual_m`` there, and the scan (``move_times_s``, ``residual_m_scan``)."""
    tol = float(tolerance_m)
    if not (math.isfinite(tol) and tol > 0):
        raise ParameterError("residual_tolerance", f"must be > 0, got {tolerance_m!r}")
    if model is None:
        model = ModalModel(rig, sim.pop("modes", 8), zeta=sim.pop("zeta", DEFAULT_ZETA),
                           axial_softening=sim.pop("axial_softening", True))
    base = base_profile(manoeuvre)
    period = 2 * math.pi / float(model.omega[0])
    grid = np.geomspace(0.1 * period, 10 * period, 60) if move_times is None else np.sort(np.asarray(move_times, float))
    penalty = shaper.duration_s if shaper is not None else 0.0

    def resid(T):
        b = Manoeuvre(**{**base.to_dict(), "move_time": float(T)})
        man = ShapedManoeuvre(b, shaper) if shaper is not None else b
        try:
            run = simulate(rig, duration=man.end + 1.0 / fs, manoeuvre=man, model=model, fs=fs, frame_fps=1.0,
                           frame_points=2, **sim)
        except ParameterError:
            return math.inf
        return residual(run, man.end, 0.0)["tip_amplitude_m"]

    vals = [resid(T) for T in grid]
    ok = np.array([v <= tol for v in vals])
    if not ok[-1]:
        return {"move_time_s": None, "total_time_s": None, "residual_m": None, "tolerance_m": tol,
                "move_times_s": grid.tolist(), "residual_m_scan": vals,
                "note": f"no move up to {grid[-1]:.3g} s keeps the residual within the tolerance"}
    bad = np.flatnonzero(~ok)
    if bad.size == 0:
        T, r = float(grid[0]), vals[0]
    else:
        lo, hi = float(grid[bad[-1]]), float(grid[bad[-1] + 1])
        r = vals[bad[-1] + 1]
        for _ in range(30):                     # bisection on the last crossing, to 1e-4 of the move time
            mid = 0.5 * (lo + hi)
            rm = resid(mid)
            if rm <= tol:
                hi, r = mid, rm
            else:
                lo = mid
            if hi - lo < 1e-4 * hi:
                break
        T = hi
    return {"move_time_s": T, "total_time_s": T + penalty, "residual_m": r, "tolerance_m": tol,
            "move_times_s": grid.tolist(), "residual_m_scan": vals}

