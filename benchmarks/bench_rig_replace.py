"""Rig.replace benchmark (issue 24 item 2): the CPU time of two calibrations and of one Rig.replace.

The two sets are :func:`solver.synthetic.generate_set` (``weak_band``, seed 7; ``payload_offset``, seed 13),
written once outside the timing; each is calibrated by :func:`solver.calibration.calibrate_manifest`
``--repeat`` times and the median process CPU time is printed (``time.process_time``: this process's
user + system, not the wall clock, so a busy machine changes it less), with the number of ``Rig.replace``
calls in one calibration and the CPU time of one ``Rig.replace(k_hub=...)`` of Table 1's rig.
Run: ``nice python benchmarks/bench_rig_replace.py [--repeat N]``.
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cablelink.solver.calibration import calibrate_manifest  # noqa: E402
from cablelink.solver.parameters import Rig  # noqa: E402
from cablelink.solver.synthetic import generate_set  # noqa: E402

CASES = (("weak_band", 7), ("payload_offset", 13))


def replace_calls(manifest) -> int:
    """How many times one calibration of ``manifest`` calls :meth:`Rig.replace`."""
    count = 0
    original = Rig.replace

    def counted(self, **changes):
        nonlocal count
        count += 1
        return original(self, **changes)

    Rig.replace = counted
    try:
        calibrate_manifest(manifest)
    finally:
        Rig.replace = original
    return count


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; median CPU of {args.repeat} runs")
    rig, n = Rig(), 20000
    t = time.process_time()
    for i in range(n):
        rig.replace(k_hub=1e3 + i)
    print(f"Rig.replace(k_hub=...): {(time.process_time() - t) / n * 1e6:.1f} us CPU each")
    with tempfile.TemporaryDirectory() as tmp:
        for effect, seed in CASES:
            s = generate_set(Path(tmp) / effect, effect, seed=seed)
            times = []
            for _ in range(args.repeat):
                t = time.process_time()
                calibrate_manifest(s.manifest)
                times.append(time.process_time() - t)
            print(f"{effect} (seed {seed}): {statistics.median(times):.2f} s CPU "
                  f"(runs {', '.join(f'{x:.2f}' for x in times)}); {replace_calls(s.manifest)} Rig.replace calls")


if __name__ == "__main__":
    main()
