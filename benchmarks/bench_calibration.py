"""Calibration benchmark (issue 11): one calibration of a 4-record set with the located effects.

The set is :func:`solver.synthetic.generate_set` (steel and copper, with and
without cables, FE truth, 12 s at 200 Hz, 35 dB): a hidden 7 g point mass
at 0.5 L (in the library: found, no pairs tried) and a tapered link (outside
the library: not explained, so pairs are tried too). The records are
identified once, outside the timing; the time is the median of ``--repeat``
runs of :func:`solver.calibration.calibrate` with every effect of the
library (``auto``: ten singles, two of them located, scanned at
STATION_GRID stations x AMPLITUDE_GRID amplitudes). Also timed: the located
effects alone and the eight effects without them, the cost that the
located scan adds. Goal: at most 5 s for the set with located effects on
2 cores. Run: ``python benchmarks/bench_calibration.py [--repeat N]``.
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

from cablelink.solver.calibration import EFFECT_NAMES, calibrate, measured_records  # noqa: E402
from cablelink.solver.records import load_manifest  # noqa: E402
from cablelink.solver.synthetic import generate_set  # noqa: E402

LOCATED = ("point_mass", "hinge")


def timed(recs, effects, repeat):
    times, answer = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        answer = calibrate(recs, effects)
        times.append(time.perf_counter() - t)
    return statistics.median(times), answer


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; median of {args.repeat} runs")
    cases = [("point mass 7 g at 0.5 L (in the library)", "point_mass", None),
             ("tapered link (outside the library)", "tapered_link", {"taper": 0.4})]
    with tempfile.TemporaryDirectory() as tmp:
        for title, effect, value in cases:
            folder = Path(tmp) / effect
            s = generate_set(folder, effect, seed=3,
                             value=value if value is not None else {"m_s": 0.007, "s_m": 0.3})
            recs = measured_records(load_manifest(s.manifest))
            print(f"\n{title}: {sum(r.freqs.size for r in recs)} modes in {len(recs)} records")
            rows = [("auto (all ten effects)", "auto"), ("located only", list(LOCATED)),
                    ("without the located", [e for e in EFFECT_NAMES if e not in LOCATED])]
            for label, effects in rows:
                t, a = timed(recs, effects, args.repeat)
                print(f"  {label:26s} {t:6.2f} s   {a['headline']}")


if __name__ == "__main__":
    main()
