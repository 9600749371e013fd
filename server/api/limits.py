"""Limits of the REST API, documented in the OpenAPI schema and enforced there.

They keep one request from holding a classroom server: every bound is a
field constraint (answered by a 422 naming the field) except the body size,
answered by 413, and the number of heavy jobs running at once, answered by
429 with ``Retry-After``.
"""
from __future__ import annotations

import threading
from contextlib import contextmanager

from fastapi import HTTPException

from cablelink.solver.limits import LIMITS

#: the caps the API shares with the solver and the CLI are solver.limits.LIMITS' (one settings object, read from
#: the environment once); these names keep the API's own words for them
MAX_MODES = LIMITS.request_modes                 #: modes of /api/frequencies, /api/sweep, a simulation's options
MAX_SWEEP_POINTS = 2000          #: values of one sweep
MAX_STATIONS = 20                #: further stations of one rig in a request (``params.stations``)
MAX_SWEEP_CELLS = 20000          #: values x modes of one sweep
MAX_SIM_DURATION_S = 60.0        #: simulated time of /api/simulate
MAX_SIM_FS_HZ = 5000.0           #: output sample rate of /api/simulate
MAX_SIM_SAMPLES = LIMITS.request_samples         #: duration x fs
MIN_SIM_STEP_S = LIMITS.request_min_step_s       #: the smallest integration step a request may ask for (options.max_step)
MAX_SIM_STEPS = LIMITS.request_steps             #: duration / max_step: one request's integration steps
MAX_FRAME_FPS = LIMITS.request_frame_fps         #: options.frame_fps
MAX_BODY_BYTES = 1_000_000       #: any JSON request body
MAX_UPLOAD_BYTES = 20_000_000    #: the whole multipart body of /api/calibrate
MAX_UPLOAD_FILES = 50            #: files of one calibration
HEAVY_JOBS = 2                   #: sweeps, simulations, calibrations running at once
RETRY_AFTER_S = 2

_heavy = threading.BoundedSemaphore(HEAVY_JOBS)


@contextmanager
def heavy_job():
    """Hold one of the HEAVY_JOBS slots, or answer 429 with Retry-After at once."""
    if not _heavy.acquire(blocking=False):
        raise HTTPException(status_code=429, detail=f"the server is busy with {HEAVY_JOBS} heavy jobs; retry shortly",
                            headers={"Retry-After": str(RETRY_AFTER_S)})
    try:
        yield
    finally:
        _heavy.release()
