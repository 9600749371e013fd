"""The one place that calls the time simulator (solver.simulation, issue 3) for the API and the 3D scene.

The simulator lands separately; until it does, :func:`available` is False, the
API answers 503 and the scene animates mode shapes only.
"""
from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np

from solver.parameters import Rig

from .api.deps import optional_module

_ALIASES = {
    "time_s": ("time_s", "time", "t"),
    "theta_rad": ("theta_rad", "theta"),
    "tip_m": ("tip_m", "tip", "v_tip", "tip_v", "v_L"),
    "d_rtp_m": ("d_rtp_m", "d_rtp"),
    "tension1_N": ("tension1_N", "tension1", "T1"),
    "tension2_N": ("tension2_N", "tension2", "T2"),
}


def module():
    return optional_module("solver.simulation")


def available() -> bool:
    m = module()
    return m is not None and hasattr(m, "simulate")


@dataclass
class Run:
    """A simulation as the explorer uses it."""

    time_s: np.ndarray
    theta_rad: np.ndarray
    tip_m: np.ndarray
    d_rtp_m: np.ndarray
    tension1_N: np.ndarray
    tension2_N: np.ndarray
    s: np.ndarray | None = None        # positions along the link [m] of the frames
    frames: np.ndarray | None = None   # (samples, len(s)) deflection v(s, t) [m]
    raw: object = None

    def series(self) -> dict:
        return {n: getattr(self, n).tolist() for n in _ALIASES}


def _get(obj, names):
    for n in names:
        if isinstance(obj, dict) and n in obj:
            return obj[n]
        if hasattr(obj, n):
            return getattr(obj, n)
    return None


def simulate(rig: Rig, *, scenario=None, duration=None, fs=None, zeta=None, frames=False, **options) -> Run:
    m = module()
    fn = m.simulate
    sig = inspect.signature(fn)
    want = dict(options)
    for key, value in (("scenario", scenario), ("duration", duration), ("fs", fs), ("zeta", zeta)):
        if value is not None:
            want[key] = value
    if frames:
        want.setdefault("frames", True)
    accepts_any = any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())
    kwargs = {k: v for k, v in want.items() if accepts_any or k in sig.parameters}
    result = fn(rig, **kwargs)
    cols = {}
    for name, aliases in _ALIASES.items():
        v = _get(result, aliases)
        cols[name] = np.asarray(v, float) if v is not None else None
    t = cols["time_s"]
    for name, v in cols.items():
        if v is None:
            cols[name] = np.zeros_like(t)
    s = _get(result, ("s", "s_m", "frame_s", "positions"))
    fr = _get(result, ("frames", "link_frames", "shape", "v_frames", "link_shape"))
    return Run(**cols, s=None if s is None else np.asarray(s, float),
               frames=None if fr is None else np.asarray(fr, float), raw=result)
