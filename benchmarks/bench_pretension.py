"""Issue 21 benchmark: a tapped record answered at its amplitude, within 60 s on 2 cores.

The records are free decays of the paper's steel rig tapped at the tip (4 mN s, the laser at the tip, 30 s
at 200 Hz, 2 um noise) from the FE time model (:func:`solver.fe_transient.fe_free_decay`, made outside the
timing), with T0 = 0, 0.3, 0.6 and 1.0 N and the declared rig of Table 1 (T0 = 0). Timed (CPU and wall):
the identification and :func:`solver.calibration.calibrate` with the whole library (``auto``), which with
an amplitude-regime record runs twice (the second pass at the chosen candidate's shift). Goal: every answer
within 60 s. Run: ``python benchmarks/bench_pretension.py``.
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


def main() -> int:
    worst = 0.0
    print(f"load {os.getloadavg()[0]:.1f}")
    for T0 in (0.0, 0.3, 0.6, 1.0):
        r = fe_free_decay(Rig().replace(T0=T0), duration=30.0, fs=200.0, zeta=0.01)
        y = 0.05 + r.tip_m + np.random.default_rng(1).normal(0.0, 2e-6, r.tip_m.size)
        rec = Record(name="tap", rig=Rig(), source="tap.csv", time_s=r.time_s, tip_m=y)
        wall, cpu = time.perf_counter(), time.process_time()
        answer = calibrate(measured_records(Manifest(path=None, title="tap", scenario=None, records=(rec,))))
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        worst = max(worst, wall)
        print(f"T0 = {T0:.1f} N: {wall:6.2f} s wall, {cpu:6.2f} s CPU, regime {answer.get('amplitude_regime', '-')}: "
              f"{answer['headline'][:110]}")
    print(f"worst {worst:.2f} s (goal {GOAL_S:.0f} s): {'met' if worst <= GOAL_S else 'MISSED'}")
    return 0 if worst <= GOAL_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
