"""POST /api/frequencies: the ``cablelink freq`` answer of any rig (Tables 2 and 4, Eq. 37, Eq. 39)."""
from __future__ import annotations

from fastapi import APIRouter

from solver.frequencies import analyse

from .deps import clean, off_loop, rig_of
from .schemas import ERRORS, FrequenciesAnswer, FrequenciesRequest

router = APIRouter(tags=["frequencies"])


def compute(req: FrequenciesRequest) -> dict:
    rig = rig_of(req.scenario, req.params.overrides())
    return clean(analyse(rig, req.modes).to_json())


@router.post("/frequencies", response_model=FrequenciesAnswer, responses=ERRORS,
             summary="Natural frequencies with and without cables, chi, buckling")
async def frequencies(req: FrequenciesRequest) -> dict:
    """Frequencies [Hz] of the first `modes` modes with and without cables (Eq. 35 and the effects),
    chi (Eq. 37), Mp, Gamma_p, K (Eq. 39) and the buckling pretension. Past buckling: 422 on `T0`."""
    return await off_loop(compute, req)
