"""POST /api/simulate: the time simulation (issue 3's solver.simulation) as JSON time series."""
from __future__ import annotations

from fastapi import APIRouter
from fastapi.responses import HTMLResponse

from .. import sim_adapter
from ..reports.simulation import simulation_report
from ..json_safe import json_safe
from .deps import documented, off_process, require_finite, rig_of
from .limits import MAX_SIM_SAMPLES, MAX_SIM_STEPS, MIN_SIM_STEP_S, heavy_job
from .schemas import ERRORS, PAGE_ERRORS, SimulateAnswer, SimulateRequest, option_overrides
from cablelink.solver.limits import check_samples, check_steps
from cablelink.solver.parameters import ParameterError

router = APIRouter(tags=["simulate"])


def _run(req: SimulateRequest):
    rig = rig_of(req.scenario, req.params.overrides())
    options = option_overrides(req.options)        # typed and bounded by the schema (SimulationOptions' fields)
    duration = sim_adapter.DEFAULT_DURATION_S if req.duration is None else req.duration
    check_samples(duration, req.fs, MAX_SIM_SAMPLES)
    if "max_step" in options:
        check_steps(duration, options["max_step"], MAX_SIM_STEPS, MIN_SIM_STEP_S)
    run = sim_adapter.simulate(rig, scenario=req.scenario, duration=req.duration, fs=req.fs, zeta=req.zeta, **options)
    r = run.result
    if r.time_s.size > MAX_SIM_SAMPLES:      # (duration x fs rounds; the samples themselves are the cap)
        raise ParameterError("duration", f"{r.time_s.size} samples is over the limit of {MAX_SIM_SAMPLES:.3g}")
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
