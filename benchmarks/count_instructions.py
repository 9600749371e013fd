"""Benchmark: machine instructions per frequency solve, this checkout against an older one (valgrind callgrind).

    git worktree add --detach /tmp/base <rev>
    .venv/bin/python benchmarks/count_instructions.py --base /tmp/base [--solves 30] [--cases table1,point_mass,sweep]

On a machine shared with other work, wall-clock A/B of a 0.1 ms solve drifts by more than a few per cent
between minutes (docs/performance.md); the count of instructions does not (with 30 solves a process it repeats within 0.01 %).
For each case and each checkout a child process imports the solver, solves once (warm-up), then ``--solves``
times; the same process with no solves is subtracted, the difference divided by ``--solves``. BLAS on one
thread (its idle threads would add their spinning) and ``PYTHONHASHSEED=0``. Needs ``valgrind`` on PATH.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

CASES = {"table1": {}, "T0": {"T0": 1.0}, "k_hub": {"k_hub": 40.0}, "payload": {"mp": 0.05, "e": 0.02},
         "point_mass": {"m_s": 0.007, "s_m": 0.3}}      # Table 1's rig; T0 = 1 N; k_hub = 40; 50 g at 2 cm; 7 g at 0.3 m

CHILD = """
import sys
sys.path.insert(0, {bench!r})
n, case = int(sys.argv[1]), sys.argv[2]
import numpy as np
from solver.parameters import PAPER_RIG
from solver.frequencies import natural_frequencies
import solver.frequency_equation as fe
if case == "sweep":
    from bench_frequencies import configurations
    G = fe.Groups.from_arrays(**configurations(20000))
    fe.eigenvalues(G.take(np.arange(100)), 5)
    for _ in range(n):
        fe.eigenvalues(G, 5)
else:
    rig = PAPER_RIG.replace(**{cases!r}[case])
    natural_frequencies(rig, 5)
    for _ in range(n):
        natural_frequencies(rig, 5)
"""


def _instructions(checkout: Path, case: str, solves: int, script: Path) -> int:
    env = dict(os.environ, PYTHONPATH=str(checkout), PYTHONHASHSEED="0", OPENBLAS_NUM_THREADS="1",
               OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", PYTHONDONTWRITEBYTECODE="1")
    with tempfile.TemporaryDirectory() as tmp:
        out = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={tmp}/cg.out", sys.executable,
                              str(script), str(solves), case], env=env, capture_output=True, text=True, check=True)
    found = re.search(r"Collected : (\d+)", out.stderr)
    if found is None:
        raise SystemExit(f"valgrind gave no count:\n{out.stderr[-2000:]}")
    return int(found.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, type=Path, help="an older checkout (a git worktree)")
    ap.add_argument("--solves", type=int, default=30, help="solves per process (the sweep: 1); fewer leave the process's own scatter (about 1e5 instructions) in the quotient")
    ap.add_argument("--cases", default=",".join([*CASES, "sweep"]), help="comma-separated: " + ", ".join([*CASES, "sweep"]))
    args = ap.parse_args()
    if shutil.which("valgrind") is None:
        raise SystemExit("count_instructions: valgrind is not on PATH")
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write(CHILD.format(bench=str(HERE), cases=CASES))
        script = Path(f.name)
    try:
        print(f"base {args.base}  new {ROOT}")
        for case in args.cases.split(","):
            n = 1 if case == "sweep" else args.solves
            per = {}
            for name, checkout in (("base", args.base), ("new", ROOT)):
                per[name] = (_instructions(checkout, case, n, script) - _instructions(checkout, case, 0, script)) / n
            print(f"{case:22s} base {per['base']:>15,.0f}  new {per['new']:>15,.0f}  new/base {per['new'] / per['base']:.3f}",
                  flush=True)
    finally:
        script.unlink()


if __name__ == "__main__":
    main()
