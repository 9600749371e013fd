"""Whole-process time of the command line (issue 13): what a student or a script waits for.

    .venv/bin/python benchmarks/bench_cli_start.py [--runs 15]

Times, as whole processes (interpreter start, imports, the answer written): ``cablelink --help``,
``cablelink freq --scenario tang2021-steel`` and ``cablelink sweep --num 20000 --json out.json``,
beside the peer every command needs anyway, a bare ``python -c "import numpy"``. Medians of
``--runs`` runs, interleaved so that all see the same load; next to each figure the machine's
1-minute load average over its runs (/proc/loadavg: on 2 cores, above 2 the figures are
inflated by other work). Goals: 0.3 s for the first two, 1 s for the sweep.
"""
from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=15)
    args = ap.parse_args(argv)
    cli = [str(Path(sys.executable).with_name("cablelink"))]
    out = Path(tempfile.mkdtemp()) / "out.json"
    cases = {
        'python -c "import numpy" (peer)': [sys.executable, "-c", "import numpy"],
        "cablelink --help": cli + ["--help"],
        "cablelink freq --scenario tang2021-steel": cli + ["freq", "--scenario", "tang2021-steel"],
        "cablelink sweep --num 20000 --json out.json": cli + ["sweep", "--param", "k", "--start", "0", "--stop", "1e4",
                                                              "--num", "20000", "--json", str(out)],
    }
    times = {name: [] for name in cases}
    loads = {name: [] for name in cases}
    for _ in range(args.runs):
        for name, cmd in cases.items():
            t0 = time.perf_counter()
            subprocess.run(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, check=True)
            times[name].append(time.perf_counter() - t0)
            loads[name].append(load_average())
    peer = statistics.median(times['python -c "import numpy" (peer)'])
    for name, ts in times.items():
        med = statistics.median(ts)
        print(f"{name:48s} median {med:6.3f} s  (min {min(ts):.3f})  {med / peer:4.1f}x the bare numpy import"
              f"  [load {statistics.mean(loads[name]):.2f}]")
    return 0


def load_average() -> float:
    """The 1-minute load average (nan where /proc/loadavg is missing)."""
    try:
        return float(Path("/proc/loadavg").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return float("nan")


if __name__ == "__main__":
    sys.exit(main())
