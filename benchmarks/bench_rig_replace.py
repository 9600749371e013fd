"""Rig.replace benchmark (issue 24 item 2): the CPU time of two calibrations and of one Rig.replace.

The two sets are :func:`solver.synthetic.generate_set` (``weak_band``, seed 7; ``payload_offset``, seed 13),
written once outside the timing; each is calibrated by :func:`solver.calibration.calibrate_manifest`
``--repeat`` times and the median process CPU time is printed (``time.process_time``: this process's
user + system, not the wall clock, so a busy machine changes it less), with the number of ``Rig.replace``
calls in one calibration and the CPU time of one ``Rig.replace(k_hub=...)`` of Table 1's rig, of one
``Rig.replace(m_s=..., s_m=...)`` (a flat name: the station it views is written, issue 22 item 3) and of reading
three flat names (best of ``--repeat`` runs of 20 000 each). ``--no-calibration``: the per-call lines only.
Run: ``nice python benchmarks/bench_rig_replace.py [--repeat N] [--no-calibration]``.
"""
from __future__ import annotations

import argparse
import math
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
    ap.add_argument("--no-calibration", action="store_true", help="only the per-call lines")
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; median CPU of {args.repeat} runs")
    rig, n = Rig(), 20000
    t = time.process_time()
    for i in range(n):
        rig.replace(k_hub=1e3 + i)
    print(f"Rig.replace(k_hub=...): {(time.process_time() - t) / n * 1e6:.1f} us CPU each")
    hinged, both = Rig(k_s=5.0, s_k=0.2), Rig(m_s=0.01, s_m=0.3, k_s=5.0, s_k=0.2)
    per_call = {"Rig.replace(m_s=..., s_m=...) of a rig with a hinge":
                lambda i: hinged.replace(m_s=1e-3 + 1e-9 * i, s_m=0.3),
                "reading m_s, s_m and k_s": lambda i: (both.m_s, both.s_m, both.k_s)}
    for label, call in per_call.items():
        best = math.inf
        for _ in range(args.repeat):
            t = time.process_time()
            for i in range(n):
                call(i)
            best = min(best, (time.process_time() - t) / n)
        print(f"{label}: {best * 1e6:.2f} us CPU each (best of {args.repeat})")
    if args.no_calibration:
        return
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
