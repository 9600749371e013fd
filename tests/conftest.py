"""Fixtures shared by the test files: the project root, a free local port, the app's TestClient.

``client`` is the REST app without the 3D scene (``viser_port=None``), one per test module as the
files had it, so state a module leaves in it (the response cache, the job limits) stays in that module.
"""
from __future__ import annotations

import socket
from pathlib import Path

import pytest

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


def pytest_terminal_summary(terminalreporter):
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
