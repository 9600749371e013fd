"""The one place that calls the time simulator (``solver.simulation``, issue 3) for the API and the 3D scene.

If the simulator is missing, :func:`available` is False, the API answers 503
and the scene animates mode shapes only.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np

from solver.parameters import ParameterError, Rig

from .api.deps import optional_module

COLUMNS = ("time_s", "theta_rad", "tip_m", "d_rtp_m", "tension1_N", "tension2_N")


def module():
    return optional_module("solver.simulation")


def available() -> bool:
    m = module()
    return m is not None and hasattr(m, "simulate")


@dataclass
class Run:
    """A simulation as the explorer uses it: output samples, and link-shape frames for the scene."""

    time_s: np.ndarray
    theta_rad: np.ndarray
    tip_m: np.ndarray
    d_rtp_m: np.ndarray
    tension1_N: np.ndarray
    tension2_N: np.ndarray
    frame_t: np.ndarray
    frame_theta: np.ndarray
    frame_s: np.ndarray
    frame_v: np.ndarray          # (frames, len(frame_s)) deflection v(s, t) in the rotating frame [m]
    frame_T1: np.ndarray
    frame_T2: np.ndarray
    extra: dict
    raw: object = None           # the simulator's own result (for its HTML report)

    def series(self) -> dict:
        return {n: getattr(self, n).tolist() for n in COLUMNS}


def _scenario_manoeuvre(scenario: str | None):
    """The scenario's [manoeuvre] table as a Manoeuvre (None: the simulator's default)."""
    if not scenario:
        return None
    from solver.scenario import load_scenario
    table = load_scenario(scenario, allow_path=False).tables.get("manoeuvre")
    if not table:
        return None
    from solver.manoeuvre import manoeuvre_from_table
    return manoeuvre_from_table(table)


def _scenario_zeta(scenario: str | None):
    if not scenario:
        return None
    from solver.scenario import load_scenario
    tables = load_scenario(scenario, allow_path=False).tables
    damping = tables.get("damping") or {}
    for key in ("zeta", "zeta_modes", "ratios"):
        if key in damping:
            return damping[key]
    return None


def scenario_zeta(scenario: str | None):
    """The scenario's [damping] zeta, or the simulator's default."""
    z = _scenario_zeta(scenario)
    if z is None:
        m = module()
        z = getattr(m, "DEFAULT_ZETA", 0.02) if m is not None else 0.02
    return z


def simulate(rig: Rig, *, scenario=None, duration=None, fs=None, zeta=None, frame_fps=30.0, **options) -> Run:
    fn = module().simulate
    sig = inspect.signature(fn)
    kwargs = {k: v for k, v in options.items()}
    for k in kwargs:
        if k not in sig.parameters or k in ("rig", "model", "manoeuvre", "q0", "qd0"):
            raise ParameterError(k, f"unknown simulation option (known: {', '.join(p for p in sig.parameters if p not in ('rig', 'model', 'manoeuvre', 'q0', 'qd0'))})")
    if duration is not None:
        kwargs["duration"] = duration
    if fs is not None:
        kwargs["fs"] = fs
    z = zeta if zeta is not None else _scenario_zeta(scenario)
    if z is not None:
        kwargs["zeta"] = z
    man = _scenario_manoeuvre(scenario)
    if man is not None:
        kwargs["manoeuvre"] = man
    if "frame_fps" in sig.parameters:
        kwargs.setdefault("frame_fps", frame_fps)
    res = fn(rig, **kwargs)
    fr = getattr(res, "frames", None) or {}
    t = np.asarray(res.time_s, float)
    if "v_m" in fr and "s_m" in fr:
        ft, fs_, fv = np.asarray(fr["time_s"], float), np.asarray(fr["s_m"], float), np.asarray(fr["v_m"], float)
        fth = np.asarray(fr.get("theta_rad", np.interp(ft, t, res.theta_rad)), float)
        f1 = np.asarray(fr.get("tension1_N", np.interp(ft, t, res.tension1_N)), float)
        f2 = np.asarray(fr.get("tension2_N", np.interp(ft, t, res.tension2_N)), float)
    else:   # no frames: the tip only, the link drawn in the first mode's shape by the caller
        ft, fs_, fv = t, np.array([0.0, rig.L]), np.column_stack([np.zeros_like(t), res.tip_m])
        fth, f1, f2 = np.asarray(res.theta_rad, float), np.asarray(res.tension1_N, float), np.asarray(res.tension2_N, float)
    extra = {}
    if hasattr(res, "summary"):
        try:
            extra["summary"] = res.summary()
        except Exception:
            pass
    if hasattr(res, "axial_load_N"):
        extra["axial_load_N"] = np.asarray(res.axial_load_N, float).tolist()
    if hasattr(res, "options"):
        extra["options"] = res.options
    return Run(time_s=t, theta_rad=np.asarray(res.theta_rad, float), tip_m=np.asarray(res.tip_m, float),
               d_rtp_m=np.asarray(res.d_rtp_m, float), tension1_N=np.asarray(res.tension1_N, float),
               tension2_N=np.asarray(res.tension2_N, float), frame_t=ft, frame_theta=fth, frame_s=fs_, frame_v=fv,
               frame_T1=f1, frame_T2=f2, extra=extra, raw=res)
