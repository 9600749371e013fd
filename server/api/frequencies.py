"""POST /api/frequencies: the ``cablelink freq`` answer of any rig (Tables 2 and 4, Eq. 37, Eq. 39)."""
from __future__ import annotations

import json

from fastapi import APIRouter
from fastapi.responses import Response

from solver.frequencies import analyse
from solver.parameters import Rig

from ..json_safe import json_safe
from .deps import off_loop, require_finite, rig_of
from .schemas import ERRORS, FrequenciesAnswer, FrequenciesRequest

router = APIRouter(tags=["frequencies"])


def encode(rig: Rig, modes: int) -> bytes:
    """The answer's JSON bytes (repeated bodies are answered by :mod:`.response_cache`)."""
    raw = analyse(rig, modes)
    require_finite("frequency answer", raw.without_cables_hz, raw.with_cables_hz)
    answer = json_safe(raw.to_json())
    FrequenciesAnswer.model_validate(answer)          # the answer keeps its documented shape
    return json.dumps(answer, allow_nan=False, separators=(",", ":")).encode()


@router.post("/frequencies", response_model=FrequenciesAnswer, responses=ERRORS,
             summary="Natural frequencies with and without cables, chi, buckling")
async def frequencies(req: FrequenciesRequest) -> Response:
    """Frequencies [Hz] of the first `modes` modes with and without cables (Eq. 35 and the effects),
    chi (Eq. 37), Mp, Gamma_p, K (Eq. 39) and the buckling pretension. Past buckling: 422 on `T0`."""
    rig = rig_of(req.scenario, req.params.overrides())     # microseconds: on the loop (its errors are 422s)
    body = await off_loop(encode, rig, req.modes)          # the solver, in the solver thread
    return Response(content=body, media_type="application/json")
