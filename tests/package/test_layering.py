"""Layering (issue 13): the solver imports no front end, and the command line starts without the heavy parts."""
from __future__ import annotations

import json
import os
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


def test_help_imports_no_command_and_freq_no_scipy():
    """`cablelink --help` imports no command's module, nor numpy; `cablelink freq` loads no scipy at all (its one
    root, the buckling pretension, is solver/roots.py's) and none of the other commands' solvers."""
    run = "import cablelink.server.cli as cli, contextlib, io\nwith contextlib.redirect_stdout(io.StringIO()):\n    {}"
    helped = _loaded_after(run.format("try:\n        cli.main(['--help'])\n    except SystemExit:\n        pass"))
    assert not any(m.startswith("cablelink.server.commands.") for m in helped)
    assert "cablelink.solver.frequencies" not in helped and "numpy" not in helped
    freq = _loaded_after(run.format("assert cli.main(['freq', '--scenario', 'tang2021-steel']) == 0"))
    assert "cablelink.solver.frequencies" in freq          # (the probe did run the command)
    for heavy in ("scipy", "cablelink.solver.simulation", "cablelink.solver.shaping", "cablelink.solver.calibration",
                  "cablelink.solver.records", "cablelink.server.commands.simulate", "tqdm"):
        assert not any(m == heavy or m.startswith(heavy + ".") for m in freq), heavy


def _blas_variable_after(argv: list, env: dict) -> str:
    probe = ("import contextlib, io, os, sys\nimport cablelink.server.cli as cli\n"
             "with contextlib.redirect_stdout(io.StringIO()):\n"
             f"    cli.main({argv!r})\n"
             "print(os.environ.get('OPENBLAS_NUM_THREADS'), 'numpy' in sys.modules)")
    clean = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    r = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=120, check=True,
                       env={**clean, **env})
    return r.stdout.split()[-2:]


def test_freq_pins_one_blas_thread_unless_the_user_chose():
    """`freq` sets one BLAS thread before numpy loads; a user's setting wins; `calibrate` keeps the threads."""
    assert _blas_variable_after(["freq"], {}) == ["1", "True"]
    assert _blas_variable_after(["freq"], {"OMP_NUM_THREADS": "2"}) == ["None", "True"]      # the user's choice kept
    assert _blas_variable_after(["calibrate", "/nonexistent.toml"], {}) == ["None", "True"]
