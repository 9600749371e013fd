"""Benchmark of the modal simulator against the FE Newmark integration, same work, one run.

The work: the paper's manoeuvre (quintic, 0 -> 90 deg in 1 s) plus 10 s of
free vibration, steel rig with cables (Table 1), default damping, outputs at
1000 Hz (CSV columns) and link-shape frames at 30 per second.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_simulation.py [--repeat N] [--fe-elements 40]
        [--stations none|point-mass|hinge]

``--stations``: the same work on the rig with located effects (issue 22), simulated on the segmented
link's modes: ``point-mass`` 10 g at 0.5 L (the issue's case), ``hinge`` k_s = 0.05 N m/rad at 0.3 L.

Prints the wall time and the speed against real time of each, and their ratio.
Small matrices: a single BLAS thread is faster (and steadier on a shared machine).
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

from cablelink.solver.fe_transient import fe_simulate  # noqa: E402
from cablelink.solver.parameters import Rig  # noqa: E402
from cablelink.solver.simulation import DEFAULT_ZETA, ModalModel, simulate  # noqa: E402


#: the located effects of ``--stations`` (Rig fields; the steel link is L = 0.6 m)
STATIONS = {"none": {}, "point-mass": {"m_s": 0.010, "s_m": 0.3}, "hinge": {"k_s": 0.05, "s_k": 0.18}}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--fe-elements", type=int, default=40)
    ap.add_argument("--fe-dt", type=float, default=5e-4)
    ap.add_argument("--modes", type=int, default=8)
    ap.add_argument("--stations", choices=tuple(STATIONS), default="none")
    a = ap.parse_args(argv)
    rig = Rig().replace(**STATIONS[a.stations])
    duration = 11.0
    simulate(rig, duration=duration)                        # warm up imports and caches
    total, run_only, cpu = [], [], []
    for _ in range(a.repeat):
        c0 = time.process_time()
        t0 = time.perf_counter()
        model = ModalModel(rig, a.modes, zeta=DEFAULT_ZETA)
        t1 = time.perf_counter()
        res = simulate(rig, duration=duration, model=model)
        t2 = time.perf_counter()
        cpu.append(time.process_time() - c0)
        total.append(t2 - t0)
        run_only.append(t2 - t1)
    t_mod = statistics.median(total)
    t_run = statistics.median(run_only)
    t_cpu = statistics.median(cpu)
    c0 = time.process_time()
    t0 = time.perf_counter()
    fe = fe_simulate(rig, duration=duration, dt=a.fe_dt, n_elements=a.fe_elements, zeta=DEFAULT_ZETA)
    t_fe = time.perf_counter() - t0
    c_fe = time.process_time() - c0
    # the same answer? (FE at its own step, modal resampled onto it)
    tip_mod = np.interp(fe.time_s, res.time_s, res.tip_m)
    agree = np.max(np.abs(tip_mod - fe.tip_m)) / np.max(np.abs(fe.tip_m))
    print(f"work: manoeuvre 1 s + 10 s free vibration, steel with cables, stations: {a.stations}, zeta {DEFAULT_ZETA}, "
          f"{res.time_s.size} output samples, {len(res.frames['time_s'])} frames")
    print(f"modal ({a.modes} modes, {res.steps} steps), model build + run: {1e3 * t_mod:8.2f} ms   "
          f"{duration / t_mod:8.0f}x real time   (min {duration / min(total):.0f}x)")
    print(f"modal, run only (model reused, as the scene does):  {1e3 * t_run:8.2f} ms   "
          f"{duration / t_run:8.0f}x real time   (min {duration / min(run_only):.0f}x)")
    print(f"FE Newmark ({a.fe_elements} elements, dt {a.fe_dt:g} s, {fe.iterations} Newton iterations): "
          f"{1e3 * t_fe:8.1f} ms   {duration / t_fe:8.2f}x real time")
    print(f"CPU time (steadier on a shared machine): modal {1e3 * t_cpu:.2f} ms = {duration / t_cpu:.0f}x real time, "
          f"FE {1e3 * c_fe:.0f} ms = {duration / c_fe:.2f}x; ratio {c_fe / t_cpu:.0f}x")
    print(f"ratio FE / modal (wall): {t_fe / t_mod:.0f}x (run only: {t_fe / t_run:.0f}x)")
    try:
        print(f"load average: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    except OSError:
        pass
    print(f"agreement of the tip deflection: max |modal - FE| = {100 * agree:.3f} % of the peak")


if __name__ == "__main__":
    main()
