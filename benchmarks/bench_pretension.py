"""Issue 21 benchmark: a tapped record answered at its amplitude, within 60 s on 2 cores.

The records are free decays of the paper's steel rig tapped at the tip (4 mN s, the laser at the tip, 30 s
at 200 Hz, 2 um noise) from the FE time model (:func:`solver.fe_transient.fe_free_decay`, made outside the
timing), with T0 = 0, 0.3, 0.6 and 1.0 N, and the target sweep's crossing records T0 = 0.2 N with k x 0.7 and
0.3 N with k x 1.3, the declared rig Table 1's (T0 = 0). Timed (CPU and wall):
the identification and :func:`solver.calibration.calibrate` with the whole library (``auto``), which with
an amplitude-regime record runs twice (the second pass at the chosen candidate's shift). Goal: every answer
within 60 s. Run: ``python benchmarks/bench_pretension.py [T0 ...]`` (only the cases of those T0).
"""
from __future__ import annotations

import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from cablelink.solver.calibration import calibrate, measured_records  # noqa: E402
from cablelink.solver.fe_transient import fe_free_decay  # noqa: E402
from cablelink.solver.parameters import Rig  # noqa: E402
from cablelink.solver.records import Manifest, Record  # noqa: E402

GOAL_S = 60.0
#: (T0 [N], k / k of Table 1, noise seed): the tapped decays of the issue, and the two records of its target sweep
#: that cross the slack amplitude and took 68 and 114 s before the transition was read directly
CASES = [(0.0, 1.0, 1), (0.3, 1.0, 1), (0.6, 1.0, 1), (1.0, 1.0, 1), (0.2, 0.7, 5), (0.3, 1.3, 5)]


def main() -> int:
    worst = 0.0
    print(f"load {os.getloadavg()[0]:.1f}")
    only = {float(a) for a in sys.argv[1:]}
    for T0, k_factor, seed in CASES:
        if only and T0 not in only:
            continue
        r = fe_free_decay(Rig().replace(T0=T0, k=k_factor * Rig().k), duration=30.0, fs=200.0, zeta=0.01)
        y = 0.05 + r.tip_m + np.random.default_rng(seed).normal(0.0, 2e-6, r.tip_m.size)
        rec = Record(name="tap", rig=Rig(), source="tap.csv", time_s=r.time_s, tip_m=y)
        wall, cpu = time.perf_counter(), time.process_time()
        answer = calibrate(measured_records(Manifest(path=None, title="tap", scenario=None, records=(rec,))))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        worst = max(worst, wall)
        tr = answer.get("slack_transition") or {}
        read = f", transition T0 {tr['T0_N']:.3f} N k {tr['k_N_per_m']:.0f}" if tr else ""
        print(f"T0 = {T0:.1f} N, k x {k_factor:g}: {wall:6.2f} s wall, {cpu:6.2f} s CPU, regime {answer.get('amplitude_regime', '-')}: "
              f"{answer['headline'][:110]}{read}")
    print(f"worst {worst:.2f} s (goal {GOAL_S:.0f} s): {'met' if worst <= GOAL_S else 'MISSED'}")
    return 0 if worst <= GOAL_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
