"""Typed dependency aliases and helpers shared by the routers."""
from __future__ import annotations

import importlib
import importlib.util
import math
from typing import Annotated, Any, Callable

from fastapi import Depends, Request
from starlette.concurrency import run_in_threadpool

from solver.parameters import Rig
from solver.scenario import rig_from


class ExplorerState:
    """What the routers may know of the running process (the app's ``state.explorer``)."""

    def __init__(self):
        self.viser_port: int | None = None
        self.scene = None


def explorer_state(request: Request) -> ExplorerState:
    state = getattr(request.app.state, "explorer", None)
    return state if state is not None else ExplorerState()


State = Annotated[ExplorerState, Depends(explorer_state)]


def rig_of(scenario: str | None, overrides: dict) -> Rig:
    """The request's rig: never a path (API scenarios are names only)."""
    return rig_from(scenario, overrides, allow_path=False)


def clean(obj: Any) -> Any:
    """JSON cannot hold inf/NaN: both become null (k_hub = inf is 'clamped')."""
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    if isinstance(obj, dict):
        return {k: clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [clean(v) for v in obj]
    if hasattr(obj, "tolist"):
        return clean(obj.tolist())
    return obj


def require_finite(what: str, *arrays) -> None:
    """A solver answer with inf/NaN is the input's fault (a rig outside what the model can compute): a 422."""
    import numpy as np
    from solver.parameters import ParameterError
    for a in arrays:
        if not np.all(np.isfinite(np.asarray(a, float))):
            raise ParameterError("params", f"the {what} is not finite for these parameters (outside what the model can compute)")


async def off_loop(fn: Callable, *args, **kwargs):
    """Solver work in the threadpool, so one long request never stalls the event loop."""
    return await run_in_threadpool(fn, *args, **kwargs)


def optional_module(name: str):
    """A module built by another issue (solver.simulation, solver.calibration), or None until it lands."""
    try:
        if importlib.util.find_spec(name) is None:
            return None
        return importlib.import_module(name)
    except ImportError:
        return None
