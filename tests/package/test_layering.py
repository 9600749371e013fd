"""Layering (issue 13): the solver imports no front end, and the command line starts without the heavy parts."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _loaded_after(code: str) -> set:
    probe = code + "\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    r = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=120, check=True)
    return set(json.loads(r.stdout.strip().splitlines()[-1]))


def test_the_solver_imports_no_front_end():
    mods = _loaded_after("import cablelink.solver.frequencies, cablelink.solver.simulation, cablelink.solver.calibration, "
                         "cablelink.solver.shaping, cablelink.solver.records, cablelink.solver.identification, "
                         "cablelink.solver.segmented, cablelink.solver.fem, cablelink.solver.synthetic")
    for front in ("fastapi", "viser", "plotly", "uvicorn", "starlette", "cablelink.server"):
        assert not any(m == front or m.startswith(front + ".") for m in mods), front


def test_the_command_line_parser_loads_no_scipy_optimize_stats_or_server_frameworks():
    """`cablelink --help` builds every command's parser: none of them may pull in what only running needs."""
    mods = _loaded_after("import cablelink.server.cli as cli; cli.build_parser()")
    for heavy in ("scipy.optimize", "scipy.stats", "fastapi", "viser", "plotly", "uvicorn"):
        assert heavy not in mods, heavy
