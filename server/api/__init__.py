"""The REST API of CONVENTIONS.md, one router per resource, mounted under ``/api``."""
from __future__ import annotations

from fastapi import APIRouter

from . import calibrate, calibrate_record, frequencies, health, scenarios, shape, simulate, sweep

router = APIRouter(prefix="/api")
for _module in (health, scenarios, frequencies, sweep, simulate, shape, calibrate, calibrate_record):
    router.include_router(_module.router)

__all__ = ["router"]
