"""The one place that calls the time simulator (``solver.simulation``) for the API and the 3D scene."""
from __future__ import annotations

import inspect
from dataclasses import dataclass

import numpy as np

from cablelink.solver.errors import check_known
from cablelink.solver.parameters import Rig
from cablelink.solver.scenario import load_scenario
from cablelink.solver.simulation import CSV_COLUMNS, SimulationResult, scenario_settings
from cablelink.solver.simulation import simulate as _simulate
from cablelink.solver.simulation.options import SimulationOptions

#: the simulator's CSV columns (docs/conventions.md), the API answer's series
COLUMNS = CSV_COLUMNS
#: simulate()'s keywords a request may set as options: the typed SimulationOptions' fields
OPTIONS = SimulationOptions.names()
#: the simulated time when a request gives none [s] (the simulator's own default)
DEFAULT_DURATION_S = inspect.signature(_simulate).parameters["duration"].default
#: the modes of the simulator's modal model when a request gives none (the simulator's own default)
DEFAULT_MODES = inspect.signature(_simulate).parameters["modes"].default


@dataclass(frozen=True)
class Run:
    """A simulation as the explorer uses it: the simulator's result, its link-shape frames as arrays."""

    result: SimulationResult
    frame_t: np.ndarray
    frame_theta: np.ndarray
    frame_s: np.ndarray
    frame_v: np.ndarray          # (frames, len(frame_s)) deflection v(s, t) in the rotating frame [m]
    frame_T1: np.ndarray
    frame_T2: np.ndarray

    def series(self) -> dict:
        """The CSV columns as lists, the summary, the compression and the options (the API answer)."""
        r = self.result
        return {**{n: getattr(r, n).tolist() for n in COLUMNS}, "summary": r.summary(),
                "axial_load_N": np.asarray(r.axial_load_N, float).tolist(), "options": r.options}


def scenario_zeta(scenario: str | None):
    """The scenario's [damping] zeta, or the simulator's default (``scenario`` None: the default alone)."""
    tables = load_scenario(scenario, allow_path=False).tables if scenario else {}
    return scenario_settings(tables)[1]


def simulate(rig: Rig, *, scenario=None, duration=None, fs=None, zeta=None, frame_fps=30.0, **options) -> Run:
    typed = SimulationOptions.from_mapping({"frame_fps": frame_fps, **options})     # checked once, every name
    tables = load_scenario(scenario, allow_path=False).tables if scenario else {}
    manoeuvre, scenario_zeta_ = scenario_settings(tables)
    kwargs = dict(typed.keywords(), manoeuvre=manoeuvre, zeta=scenario_zeta_ if zeta is None else zeta)
    if duration is not None:
        kwargs["duration"] = duration
    if fs is not None:
        kwargs["fs"] = fs
    return _run_of(_simulate(rig, **kwargs))


def _run_of(res: SimulationResult) -> Run:
    fr = res.frames
    return Run(result=res, frame_t=np.asarray(fr["time_s"], float), frame_theta=np.asarray(fr["theta_rad"], float),
               frame_s=np.asarray(fr["s_m"], float), frame_v=np.asarray(fr["v_m"], float),
               frame_T1=np.asarray(fr["tension1_N"], float), frame_T2=np.asarray(fr["tension2_N"], float))


# ----------------------------------------------------------------------------- input shaping (issue 12)
@dataclass(frozen=True)
class ShapedRuns:
    """A shaped move and the unshaped one on the same rig (for the explorer's side-by-side links).

    ``shaper``: the impulses and design (``solver.shaping.Shaper.to_dict``); ``residual``:
    ``shaped``, ``unshaped`` and ``ratio`` of the residual measures after each move's end."""

    shaped: Run
    unshaped: Run
    shaper: dict
    residual: dict
    time_penalty_s: float


def _shaping_settings(scenario, zeta):
    tables = load_scenario(scenario, allow_path=False).tables if scenario else {}
    manoeuvre, scenario_zeta_ = scenario_settings(tables)
    return manoeuvre, scenario_zeta_ if zeta is None else zeta


def shaped_runs(rig: Rig, *, scenario=None, shaper: str = "zvd", shaper_modes: int = 2,
                shaper_tolerance_pct: float | None = None, duration=None, fs=None, zeta=None, frame_fps=30.0,
                **options) -> ShapedRuns:
    """Design a shaper from ``rig`` (its frequencies, the scenario's or the given damping) and run the
    scenario's manoeuvre shaped and unshaped through the simulator (``options`` as :func:`simulate`'s).
    A ParameterError names the field at fault (``shaper``, ``shaper_modes``, ``shaper_tolerance``,
    ``duration`` when the shaped move does not end inside the simulated time)."""
    from cablelink.solver.shaping import compare, design_shaper

    SimulationOptions.from_mapping({"frame_fps": frame_fps, **options})       # checked once, every name
    manoeuvre, zeta = _shaping_settings(scenario, zeta)
    modes = options.get("modes", DEFAULT_MODES)
    tol = None if shaper_tolerance_pct is None else shaper_tolerance_pct / 100.0
    design = design_shaper(rig, shaper, shaper_modes, zeta=zeta, tolerance=tol, model_modes=modes)
    kwargs = dict(options, zeta=zeta, frame_fps=frame_fps, duration=DEFAULT_DURATION_S if duration is None else duration)
    if fs is not None:
        kwargs["fs"] = fs
    cmp = compare(rig, design, manoeuvre=manoeuvre, **kwargs)
    d = cmp.to_dict()
    return ShapedRuns(shaped=_run_of(cmp.shaped), unshaped=_run_of(cmp.unshaped), shaper=d["shaper"],
                      residual=d["residual"], time_penalty_s=d["time_penalty_s"])


def shaped_sensitivity(rig: Rig, *, scenario=None, shaper: str = "zvd", shaper_modes: int = 2,
                       shaper_tolerance_pct: float | None = None, zeta=None, deltas=None, **model_options) -> dict:
    """The sensitivity curve of one shaper for the explorer's panel (:func:`solver.shaping.sensitivity`:
    ``delta``, ``residual_pct``, ``peak_pct``, ``closed_form_pct``); about 61 short simulations (~1 s)."""
    from cablelink.solver.shaping import DEFAULT_DELTAS, sensitivity

    manoeuvre, zeta = _shaping_settings(scenario, zeta)
    tol = None if shaper_tolerance_pct is None else shaper_tolerance_pct / 100.0
    check_known(model_options, ("sim_modes", "axial_softening", "rotating_frame", "max_step"), what="option")
    return sensitivity(rig, shaper, shaper_modes, deltas=DEFAULT_DELTAS if deltas is None else deltas, zeta=zeta,
                       tolerance=tol, manoeuvre=manoeuvre, **model_options)
