"""Waiting for a state, not for a clock: the budget of every wait in the tests, and the wait itself.

A test that needs a state (a page ready, a framing applied, a server started, a worker busy) polls for it
and goes on as soon as it holds; it fails only after ``BUDGET_S``, naming what it waited for and the last
value it saw. The budget holds on a machine loaded 2-3 times over its cores (docs/validation.md, "Tests
under load"): a state that comes does so within seconds on a quiet machine, so the budget is spent only on
a failure. ``CABLELINK_WAIT_S`` sets it (seconds).
"""
from __future__ import annotations

import asyncio
import os
import time

#: how long a test waits for a state it needs [s]
BUDGET_S = float(os.environ.get("CABLELINK_WAIT_S", "90"))


def load_factor() -> float:
    """How many times over its cores the machine is loaded (1-minute load average over the cores), at least 1:
    a goal in seconds of a quiet machine (a restart within 5 s) is that many times longer on this one now."""
    return max(1.0, os.getloadavg()[0] / (os.cpu_count() or 1))


def wait_until(what: str, probe, done=bool, budget: float = BUDGET_S, every: float = 0.05):
    """Poll ``probe()`` until ``done(value)`` holds and return the value; else fail after ``budget`` seconds
    with an AssertionError naming the condition (``what``) and the last value seen."""
    end = time.monotonic() + budget
    while True:
        value = probe()
        if done(value):
            return value
        if time.monotonic() > end:
            raise AssertionError(f"waited {budget:g} s for {what}; last seen: {value!r}")
        time.sleep(every)


async def await_until(what: str, probe, done=bool, budget: float = BUDGET_S, every: float = 0.05):
    """:func:`wait_until` inside an event loop (``probe`` a plain function, the loop kept running meanwhile)."""
    end = time.monotonic() + budget
    while True:
        value = probe()
        if done(value):
            return value
        if time.monotonic() > end:
            raise AssertionError(f"waited {budget:g} s for {what}; last seen: {value!r}")
        await asyncio.sleep(every)
