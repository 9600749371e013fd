"""POST /api/frequencies: the ``cablelink freq`` answer of any rig (Tables 2 and 4, Eq. 37, Eq. 39)."""
from __future__ import annotations

import json
import threading
from collections import OrderedDict

from fastapi import APIRouter
from fastapi.responses import Response

from solver.frequencies import analyse
from solver.parameters import Rig

from ..json_safe import json_safe
from .deps import off_loop, require_finite, rig_of
from .schemas import ERRORS, FrequenciesAnswer, FrequenciesRequest

router = APIRouter(tags=["frequencies"])

CACHE_SIZE = 4096


class AnswerCache:
    """The encoded answers of the last CACHE_SIZE rigs: a class asks the same rigs again and again,
    and a Rig is frozen and hashable. Hits are answered on the event loop, misses in the threadpool."""

    def __init__(self, size: int = CACHE_SIZE):
        self.size, self._data, self._lock = size, OrderedDict(), threading.Lock()

    def get(self, key):
        with self._lock:
            body = self._data.get(key)
            if body is not None:
                self._data.move_to_end(key)
            return body

    def put(self, key, body: bytes):
        with self._lock:
            self._data[key] = body
            self._data.move_to_end(key)
            while len(self._data) > self.size:
                self._data.popitem(last=False)


cache = AnswerCache()


def encode(rig: Rig, modes: int) -> bytes:
    raw = analyse(rig, modes)
    require_finite("frequency answer", raw.without_cables_hz, raw.with_cables_hz)
    answer = json_safe(raw.to_json())
    FrequenciesAnswer.model_validate(answer)          # the answer keeps its documented shape
    return json.dumps(answer, allow_nan=False, separators=(",", ":")).encode()


def answer_of(rig: Rig, modes: int) -> bytes:
    """The encoded answer (cached by rig and modes)."""
    key = (rig, modes)
    body = cache.get(key)
    if body is None:
        body = encode(rig, modes)
        cache.put(key, body)
    return body


@router.post("/frequencies", response_model=FrequenciesAnswer, responses=ERRORS,
             summary="Natural frequencies with and without cables, chi, buckling")
async def frequencies(req: FrequenciesRequest) -> Response:
    """Frequencies [Hz] of the first `modes` modes with and without cables (Eq. 35 and the effects),
    chi (Eq. 37), Mp, Gamma_p, K (Eq. 39) and the buckling pretension. Past buckling: 422 on `T0`."""
    rig = rig_of(req.scenario, req.params.overrides())     # microseconds: on the loop (its errors are 422s)
    body = cache.get((rig, req.modes))                     # a class asks the same rigs: answered here
    if body is None:
        body = await off_loop(answer_of, rig, req.modes)   # the solver, in the solver thread
    return Response(content=body, media_type="application/json")
