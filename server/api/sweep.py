"""POST /api/sweep: frequencies against one parameter (Fig. 12 for Mp, Gamma_p, K)."""
from __future__ import annotations

import numpy as np
from fastapi import APIRouter

from cablelink.solver.frequencies import sweep as solver_sweep
from cablelink.solver.parameters import ParameterError

from ..json_safe import json_safe
from .deps import off_process, require_finite, rig_of
from .limits import MAX_SWEEP_CELLS, heavy_job
from .schemas import ERRORS, SweepAnswer, SweepRequest

router = APIRouter(tags=["sweep"])


def values_of(req: SweepRequest) -> np.ndarray:
    if req.values is not None:
        values = np.asarray(req.values, float)
    else:
        if req.start is None or req.stop is None:
            raise ParameterError("values", "give values, or start, stop and num")
        values = np.linspace(req.start, req.stop, req.num)
    if not np.all(np.isfinite(values)):
        raise ParameterError("values", "must be finite numbers")
    if values.size * req.modes > MAX_SWEEP_CELLS:
        raise ParameterError("num", f"values x modes = {values.size * req.modes} is over the limit {MAX_SWEEP_CELLS}")
    return values


def compute(req: SweepRequest) -> dict:
    rig = rig_of(req.scenario, req.params.overrides())
    answer = solver_sweep(rig, req.param, values_of(req), req.modes)
    require_finite("sweep", answer.without_cables_hz, answer.with_cables_hz)
    return json_safe(answer.to_json())


@router.post("/sweep", operation_id="sweep", response_model=SweepAnswer, responses=ERRORS, summary="Frequencies against one parameter")
async def sweep(req: SweepRequest) -> dict:
    """Rows of frequencies with and without cables and chi, one per value of `param`.
    `param` may be a Rig parameter or Mp, Gamma_p, K (the others held), as in Fig. 12."""
    with heavy_job():
        return await off_process(compute, req)
