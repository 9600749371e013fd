"""POST /api/shape: input shapers designed from the model, their residual vibration and robustness (issue 12)."""
from __future__ import annotations

import math

import numpy as np
from fastapi import APIRouter

from cablelink.solver.parameters import ParameterError
from cablelink.solver.scenario import load_scenario
from cablelink.solver.shaping import study
from cablelink.solver.simulation import scenario_settings

from ..json_safe import json_safe
from .deps import off_process, require_finite, rig_of
from .limits import MAX_SIM_SAMPLES, heavy_job
from cablelink.solver.limits import check_samples
from .schemas import ERRORS
from .schemas_shape import ShapeAnswer, ShapeRequest

router = APIRouter(tags=["shape"])

#: simulations one request may ask for: per shaper the shaped and unshaped runs and one per delta, the
#: unshaped reference of the sweep, and with ``shortest_tolerance_mm`` about 75 more per shaper and unshaped
MAX_SHAPE_RUNS = 400
_SHORTEST_RUNS = 75


def runs_of(req: ShapeRequest) -> int:
    n = len(set(req.shapers))
    return n * (2 + req.delta_num) + 1 + ((n + 1) * _SHORTEST_RUNS if req.shortest_tolerance_mm is not None else 0)


def compute(req: ShapeRequest) -> dict:
    if runs_of(req) > MAX_SHAPE_RUNS:
        raise ParameterError("delta_num", f"{runs_of(req)} simulations (shapers x (2 + delta_num), and 75 per shaper and "
                                          f"the unshaped move for shortest_tolerance_mm) is over the limit {MAX_SHAPE_RUNS}")
    rig = rig_of(req.scenario, req.params.overrides())
    check_samples(req.duration, req.fs, MAX_SIM_SAMPLES)
    tables = load_scenario(req.scenario, allow_path=False).tables if req.scenario else {}
    man, zeta = scenario_settings(tables, profile=req.profile, move_time=req.move_time,
                                  angle=None if req.angle_deg is None else math.radians(req.angle_deg))
    deltas = np.linspace(-req.delta_max_pct, req.delta_max_pct, req.delta_num) / 100.0 if req.delta_num > 1 else np.zeros(1)
    answer = study(rig, list(dict.fromkeys(req.shapers)), req.shaper_modes,
                   tolerance=None if req.shaper_tolerance is None else req.shaper_tolerance / 100.0,
                   manoeuvre=man, zeta=zeta if req.zeta is None else req.zeta, sim_modes=req.modes,
                   axial_softening=req.axial_softening, duration=req.duration, fs=req.fs, deltas=deltas,
                   shortest_tolerance_m=None if req.shortest_tolerance_mm is None else req.shortest_tolerance_mm / 1e3)
    require_finite("shaping study", answer["series"]["unshaped"]["tip_m"], *answer["sensitivity"]["residual_pct"].values())
    return json_safe(answer)


@router.post("/shape", response_model=ShapeAnswer, responses=ERRORS, operation_id="shape",
             summary="Input shapers (ZV, ZVD, EI) from the model: design, residual vibration, robustness")
async def shape(req: ShapeRequest) -> dict:
    """Each shaper designed from the rig's frequencies and damping, the shaped and the unshaped move
    through the simulator with their residual vibration after each move's end, the sensitivity to the
    design-frequency error, optionally the shortest moves (the `cablelink shape` JSON)."""
    with heavy_job():
        return await off_process(compute, req)
