"""Typed dependency aliases and helpers shared by the routers."""
from __future__ import annotations

import asyncio
import functools
import multiprocessing
import os
import signal
import threading
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from typing import Annotated, Callable

from fastapi import Depends, HTTPException, Request

from cablelink.solver.parameters import Rig
from cablelink.solver.scenario import rig_from

from ..memory import return_memory_to_os



class ExplorerState:
    """What the routers may know of the running process (the app's ``state.explorer``)."""

    def __init__(self):
        self.scene = None           # a server.scene_process.SupervisedScene while the explorer is served

    @property
    def degraded_reason(self) -> str | None:
        """Why the explorer is not serving although it should (None: serving, or not asked for)."""
        scene = self.scene
        if scene is None or scene.alive:
            return None
        return getattr(scene, "reason", None) or "the 3D explorer's process is not running"

    @property
    def viser_port(self) -> int | None:
        """The explorer's real port, None if it is not running (not started, or its process died)."""
        scene = self.scene
        return scene.port if scene is not None and scene.alive else None


def explorer_state(request: Request) -> ExplorerState:
    state = getattr(request.app.state, "explorer", None)
    return state if state is not None else ExplorerState()


State = Annotated[ExplorerState, Depends(explorer_state)]


def rig_of(scenario: str | None, overrides: dict) -> Rig:
    """The request's rig: never a path (API scenarios are names only)."""
    return rig_from(scenario, overrides, allow_path=False)


#: where the equations behind a hint or a refusal are (docs/conventions.md, "Hints and refusals", rendered)
HINTS_DOC = "/doc/conventions.html#hints-and-refusals"


def documented(hints: list[dict]) -> list[dict]:
    """The solver's hints (``id``, ``cause``, ``what_to_do``) with the link to their equations (``docs``)."""
    return [{**h, "docs": HINTS_DOC} for h in hints]


def require_finite(what: str, *arrays) -> None:
    """A solver answer with inf/NaN is the input's fault (a rig outside what the model can compute): a 422."""
    import numpy as np
    from cablelink.solver.parameters import ParameterError
    for a in arrays:
        if not np.all(np.isfinite(np.asarray(a, float))):
            raise ParameterError("params", f"the {what} is not finite for these parameters (outside what the model can compute)")


# Short solver work (a frequency answer, about 1 ms) runs off the event loop in ONE thread, first come
# first served. In the shared threadpool (40 threads) a burst of 30 requests ran 30 threads at once,
# which the interpreter lock time-slices: each then took 30 times as long and the backlog lasted, so a
# 0.2 s hiccup cost a p99 of 100-190 ms at 220 new rigs per second (benchmarks/bench_load.py).
# More threads would not add throughput: they share one interpreter lock.
_solver_thread = ThreadPoolExecutor(max_workers=1, thread_name_prefix="cablelink-solver")


async def off_loop(fn: Callable, *args, **kwargs):
    """Short solver work in the solver thread (FIFO), so it never stalls the event loop."""
    return await asyncio.get_running_loop().run_in_executor(_solver_thread, functools.partial(fn, *args, **kwargs))


# Heavy jobs (sweeps, simulations, calibrations) run in worker processes: in a thread they would
# hold the GIL and the frequency queries of a class would wait behind them (p99 of 300+ ms under
# mixed load, measured by benchmarks/soak.py). The workers run at a lower priority, so the
# interactive path keeps its core, and ignore SIGINT: Ctrl-C reaches uvicorn, which shuts them down.
_pool = None
_pool_lock = threading.Lock()


def _worker_init():
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    return_memory_to_os()
    try:
        os.nice(10)
    except OSError:
        pass


def _process_pool() -> ProcessPoolExecutor:
    global _pool
    with _pool_lock:
        if _pool is None:
            from .limits import HEAVY_JOBS
            _pool = ProcessPoolExecutor(max_workers=HEAVY_JOBS, mp_context=multiprocessing.get_context("spawn"),
                                        initializer=_worker_init)
        return _pool


def shutdown_workers() -> None:
    """Stop the worker processes (app shutdown)."""
    global _pool
    with _pool_lock:
        pool, _pool = _pool, None
    if pool is not None:
        pool.shutdown(wait=True, cancel_futures=True)


async def off_process(fn: Callable, *args):
    """A heavy job in a worker process; ``fn`` and its arguments must pickle (module-level functions,
    pydantic requests, paths). Its ParameterError comes back as itself (a 422)."""
    global _pool
    loop = asyncio.get_running_loop()
    try:
        return await loop.run_in_executor(_process_pool(), functools.partial(fn, *args))
    except BrokenProcessPool:
        with _pool_lock:
            _pool = None                       # a worker died (killed, out of memory): start afresh
        raise HTTPException(status_code=503, detail="a worker process failed; retry the request",
                            headers={"Retry-After": "1"}) from None
