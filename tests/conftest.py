"""Fixtures shared by the test files: the project root, a free local port, the app's TestClient.

``client`` is the REST app without the 3D scene (``viser_port=None``), one per test module as the
files had it, so state a module leaves in it (the response cache, the job limits) stays in that module.
"""
from __future__ import annotations

import json
import os
import resource
import socket
import time
from pathlib import Path

import pytest

from cablelink.server.cli import BLAS_THREAD_VARIABLES

# One BLAS thread for the tests and the processes they start, unless the caller set one (as the CLI's light
# commands do, server/cli.py): their linear algebra is many small matrices, where OpenBLAS's threads only
# contend. On the shared 2 cores (load 20) the calibration tests took 4 times the CPU and 5 times the wall
# time with them (docs/performance.md, "The test lanes"). Set before numpy loads: nothing has loaded it yet
# when pytest imports this file.
if not any(name in os.environ for name in BLAS_THREAD_VARIABLES):
    os.environ.update({name: "1" for name in BLAS_THREAD_VARIABLES})

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def root() -> Path:
    """The project's root folder (where pyproject.toml, scenarios/ and the Dockerfile are)."""
    return ROOT


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def free_port():
    """A function giving a port of 127.0.0.1 that was free when asked: ``port, vport = free_port(), free_port()``."""
    return _free_port


@pytest.fixture(scope="module")
def client():
    """A TestClient of the app without the scene, its lifespan entered once per module."""
    from fastapi.testclient import TestClient

    from cablelink.server.app import create_app

    with TestClient(create_app(viser_port=None)) as c:
        yield c


def _golden_skips_summary(terminalreporter):
    """A skipped golden guard is not a pass: say so in the summary, whatever ``-r`` asks for. The guards skip only
    where numpy's or scipy's major version differs from the one their file records."""
    skipped = [r for r in terminalreporter.stats.get("skipped", []) if "_golden.py" in r.nodeid]
    if not skipped:
        return
    terminalreporter.section("golden guards SKIPPED, not passed", sep="=", yellow=True, bold=True)
    reasons = {}
    for report in skipped:
        reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
        reasons.setdefault(reason, []).append(report.nodeid)
    for reason, nodeids in reasons.items():
        terminalreporter.line(f"{len(nodeids)} tests ({nodeids[0].split('::')[0]}): {reason}", yellow=True)


# ----------------------------------------------------------------------------- the lanes' markers, measured
# `CABLELINK_TEST_TIMES=file pytest ...` appends one JSON line per test to ``file`` (its wall time; the CPU time
# of the test process and of the children it waited for; setup, call and teardown together, so a module
# fixture counts for the test that built it; its markers; the load average) and ends with the tests whose
# `slow` marker disagrees with their time (README, "Tests"). Wall time grows with the machine's load, CPU time
# hardly: a test is called slow when both are above SLOW_S, and not slow when its wall time is below it.
SLOW_S = 5.0          # a test slower than this is marked `slow` (and only such a test)
_TIMES = os.environ.get("CABLELINK_TEST_TIMES")
_disagree: list[str] = []


def _clock() -> tuple[float, float]:
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.perf_counter(), own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


if _TIMES:
    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(item, nextitem):
        wall0, cpu0 = _clock()
        yield
        wall1, cpu1 = _clock()
        wall, cpu = wall1 - wall0, cpu1 - cpu0
        markers = sorted({m.name for m in item.iter_markers()} & {"slow", "browser"})
        line = {"nodeid": item.nodeid, "wall_s": round(wall, 3), "cpu_s": round(cpu, 3), "markers": markers,
                "load": round(os.getloadavg()[0], 2)}
        with open(_TIMES, "a") as fh:
            fh.write(json.dumps(line) + "\n")
        if "slow" in markers and wall < SLOW_S:
            _disagree.append(f"marked slow, took {wall:.1f} s: {item.nodeid}")
        elif not markers and min(wall, cpu) > SLOW_S:
            _disagree.append(f"not marked slow, took {wall:.1f} s ({cpu:.1f} s of CPU): {item.nodeid}")


def pytest_terminal_summary(terminalreporter):
    _golden_skips_summary(terminalreporter)
    if _TIMES:
        terminalreporter.section("slow markers against the times (CABLELINK_TEST_TIMES)")
        for line in _disagree or [f"every test agrees with its marker (slow: above {SLOW_S:g} s)"]:
            terminalreporter.write_line(line)
