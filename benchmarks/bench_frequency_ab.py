"""Benchmark: the frequency solver of this checkout against an older one, interleaved in one process (A/B).

    git archive <rev> | tar -x -C /tmp/ab/cablelink_base      # the older checkout as the package cablelink_base
    .venv/bin/python benchmarks/bench_frequency_ab.py --base /tmp/ab [--pairs 21] [--configs 20000]

On a machine shared with other work, wall-clock timings of separate runs drift with the load (a factor
of 2-3 between minutes); here both versions run in the same process, batch after batch in turn, timed
by the process's CPU time (``time.process_time``: what the other processes take is not counted), and
each pair gives a ratio new/old, so the medians of the ratios compare the two at the same moments.
Prints per configuration the median time of each version and the median (min, max) of the ratios:
``natural_frequencies`` of single configurations (5 modes: Table 1's rig, with pretension, a hub spring,
a heavy offset payload, a point mass) and the vectorised sweep (``eigenvalues`` of ``--configs``
configurations of ``bench_frequencies.configurations``), and the largest relative difference of the
sweep's roots between the two.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_frequencies import configurations  # noqa: E402

CASES = {"Table 1": {}, "T0 = 1 N": {"T0": 1.0}, "k_hub = 40": {"k_hub": 40.0},
         "mp = 50 g, e = 2 cm": {"mp": 0.05, "e": 0.02}, "7 g at 0.5 L": {"m_s": 0.007, "s_m": 0.3}}


def _batch(natural_frequencies, rig, reps: int) -> float:
    t = time.process_time()
    for _ in range(reps):
        natural_frequencies(rig, 5)
    return (time.process_time() - t) / reps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--base", required=True, help="directory holding the older checkout as the package cablelink_base")
    ap.add_argument("--pairs", type=int, default=21, help="interleaved batches of each version per case")
    ap.add_argument("--reps", type=int, default=200, help="solves per batch")
    ap.add_argument("--configs", type=int, default=20_000, help="configurations of the sweep")
    args = ap.parse_args()
    sys.path.insert(0, args.base)
    versions = {}
    for name, package in (("old", "cablelink_base"), ("new", "cablelink")):
        versions[name] = (importlib.import_module(f"{package}.solver.frequencies"),
                          importlib.import_module(f"{package}.solver.frequency_equation"),
                          importlib.import_module(f"{package}.solver.parameters"))
    print(f"old: {versions['old'][0].__file__}\nnew: {versions['new'][0].__file__}")
    for case, changes in CASES.items():
        rigs = {v: m[2].PAPER_RIG.replace(**changes) for v, m in versions.items()}
        for v, m in versions.items():
            _batch(m[0].natural_frequencies, rigs[v], 20)             # warm-up
        times = {"old": [], "new": []}
        for _ in range(args.pairs):
            for v, m in versions.items():
                times[v].append(_batch(m[0].natural_frequencies, rigs[v], args.reps))
        ratio = np.array(times["new"]) / np.array(times["old"])
        print(f"one configuration, {case:20s} old {np.median(times['old']) * 1e3:.4f} ms  new "
              f"{np.median(times['new']) * 1e3:.4f} ms  new/old {np.median(ratio):.3f} ({ratio.min():.3f}-{ratio.max():.3f})")
    cfg = configurations(args.configs)
    G = {v: m[1].Groups.from_arrays(**cfg) for v, m in versions.items()}
    for v, m in versions.items():
        m[1].eigenvalues(G[v].take(np.arange(100)), 5)
    times, lam = {"old": [], "new": []}, {}
    for _ in range(max(3, args.pairs // 4)):
        for v, m in versions.items():
            t = time.process_time()
            lam[v] = m[1].eigenvalues(G[v], 5)
            times[v].append((time.process_time() - t) / args.configs)
    ratio = np.array(times["new"]) / np.array(times["old"])
    print(f"sweep of {args.configs} x 5 modes, per configuration: old {np.median(times['old']) * 1e6:.2f} us  new "
          f"{np.median(times['new']) * 1e6:.2f} us  new/old {np.median(ratio):.3f} ({ratio.min():.3f}-{ratio.max():.3f}); "
          f"roots differ by at most {np.max(np.abs(lam['new'] / lam['old'] - 1)):.1e} (relative)")


if __name__ == "__main__":
    main()
