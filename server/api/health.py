"""GET /api/health: liveness, the explorer's real port, the limits."""
from __future__ import annotations

from fastapi import APIRouter

from ... import __version__
from . import limits
from .deps import State
from .schemas import HealthAnswer

router = APIRouter(tags=["health"])


@router.get("/health", operation_id="health", response_model=HealthAnswer, summary="Liveness and the 3D explorer's port")
def health(state: State) -> HealthAnswer:
    reason = state.degraded_reason
    return HealthAnswer(
        status="degraded" if reason else "ok", reason=reason,
        scene_restarts=getattr(state.scene, "restarts", None),
        version=__version__, viser_port=state.viser_port,
        limits={n.lower(): float(getattr(limits, n)) for n in dir(limits) if n.startswith("MAX_") or n == "HEAVY_JOBS"},
    )
