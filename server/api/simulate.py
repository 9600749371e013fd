"""POST /api/simulate: the time simulation (issue 3's solver.simulation) as JSON time series."""
from __future__ import annotations

from fastapi import APIRouter, HTTPException

from .. import sim_adapter
from .deps import clean, off_loop, rig_of
from .limits import MAX_SIM_SAMPLES, heavy_job
from .schemas import ERRORS, SimulateAnswer, SimulateRequest
from solver.parameters import ParameterError

router = APIRouter(tags=["simulate"])


def compute(req: SimulateRequest) -> dict:
    rig = rig_of(req.scenario, req.params.overrides())
    if req.duration is not None and req.duration * req.fs > MAX_SIM_SAMPLES:
        raise ParameterError("fs", f"duration x fs = {req.duration * req.fs:.0f} samples is over the limit {MAX_SIM_SAMPLES}")
    for key, value in req.options.items():
        if not isinstance(value, (int, float, str, bool)) or value is None:
            raise ParameterError(key, "options must be numbers, strings or booleans")
    run = sim_adapter.simulate(rig, scenario=req.scenario, duration=req.duration, fs=req.fs, zeta=req.zeta, **req.options)
    if run.time_s.size > MAX_SIM_SAMPLES:
        raise ParameterError("duration", f"{run.time_s.size} samples is over the limit {MAX_SIM_SAMPLES}")
    return clean({"params": rig.to_dict(), **run.series(), **run.extra})


@router.post("/simulate", response_model=SimulateAnswer, responses={**ERRORS, 503: {"description": "simulator not installed"}},
             summary="Time simulation: theta, tip deflection, d_rtp, cable tensions")
async def simulate(req: SimulateRequest) -> dict:
    """The columns of `cablelink simulate --csv`, as lists. Limits: duration, fs and duration x fs."""
    if not sim_adapter.available():
        raise HTTPException(status_code=503, detail="the time simulator (solver.simulation) is not available yet")
    with heavy_job():
        return await off_loop(compute, req)
