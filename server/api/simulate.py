"""POST /api/simulate: the time simulation (issue 3's solver.simulation) as JSON time series."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import HTMLResponse

from .. import sim_adapter
from ..reports.simulation import simulation_report
from ..json_safe import json_safe
from .deps import documented, off_process, require_finite, rig_of
from .limits import MAX_MODES, MAX_SIM_SAMPLES, MAX_SIM_STEPS, MIN_SIM_STEP_S, heavy_job
from .schemas import ERRORS, PAGE_ERRORS, SimulateAnswer, SimulateRequest
from cablelink.solver.parameters import ParameterError

router = APIRouter(tags=["simulate"])


def _run(req: SimulateRequest):
    rig = rig_of(req.scenario, req.params.overrides())
    if req.duration is not None and req.duration * req.fs > MAX_SIM_SAMPLES:
        raise ParameterError("fs", f"duration x fs = {req.duration * req.fs:.0f} samples is over the limit {MAX_SIM_SAMPLES}")
    for key, value in req.options.items():
        if not isinstance(value, (int, float, str, bool)) or value is None:
            raise ParameterError(key, "options must be numbers, strings or booleans")
    if "modes" in req.options and not (isinstance(req.options["modes"], int) and 1 <= req.options["modes"] <= MAX_MODES):
        raise ParameterError("modes", f"must be an integer from 1 to {MAX_MODES}")
    if "max_step" in req.options and not (isinstance(req.options["max_step"], (int, float)) and req.options["max_step"] >= MIN_SIM_STEP_S):
        raise ParameterError("max_step", f"must be >= {MIN_SIM_STEP_S:g} s")
    if "max_step" in req.options and (req.duration or sim_adapter.DEFAULT_DURATION_S) / req.options["max_step"] > MAX_SIM_STEPS:
        raise ParameterError("max_step", f"duration / max_step is over the limit of {MAX_SIM_STEPS} steps")
    if "frame_fps" in req.options and not (isinstance(req.options["frame_fps"], (int, float)) and 0 < req.options["frame_fps"] <= 120):
        raise ParameterError("frame_fps", "must be from 0 to 120")
    run = sim_adapter.simulate(rig, scenario=req.scenario, duration=req.duration, fs=req.fs, zeta=req.zeta, **req.options)
    r = run.result
    if r.time_s.size > MAX_SIM_SAMPLES:
        raise ParameterError("duration", f"{r.time_s.size} samples is over the limit {MAX_SIM_SAMPLES}")
    require_finite("simulation", r.time_s, r.theta_rad, r.tip_m, r.d_rtp_m, r.tension1_N, r.tension2_N)
    return run


def compute(req: SimulateRequest) -> dict:
    run = _run(req)
    hints = run.result.hints()
    return json_safe({"params": run.result.rig.to_dict(), **run.series(), **({"hints": documented(hints)} if hints else {})})


def report(req: SimulateRequest) -> str:
    run = _run(req)
    return simulation_report(run.result, title=f"cablelink simulate: {req.scenario or 'Table 1 rig'}")


@router.post("/simulate", operation_id="simulate", response_model=SimulateAnswer, responses=ERRORS,
             summary="Time simulation: theta, tip deflection, d_rtp, cable tensions")
async def simulate(req: SimulateRequest) -> dict:
    """The columns of `cablelink simulate --csv`, as lists. Limits: duration, fs and duration x fs."""
    with heavy_job():
        return await off_process(compute, req)


@router.post("/simulate/report", operation_id="simulate_report", response_model=None, response_class=HTMLResponse,
             responses={200: {"description": "a self-contained HTML page"}, **PAGE_ERRORS},
             summary="The same simulation as a self-contained HTML report (tip response, tensions, spectrum)")
async def simulate_report(req: SimulateRequest) -> HTMLResponse:
    with heavy_job():
        return HTMLResponse(await off_process(report, req))
