"""Benchmark: the exact solver against a 60-element FE eigen-solve, same configurations, one run.

    .venv/bin/python benchmarks/bench_frequencies.py [--configs 10000] [--fe-configs 10000]

Prints the cost per configuration (5 modes) of the vectorised exact sweep, of
one configuration alone, and of the FE model (the paper's ANSYS mesh, 60
Hermite elements, scipy eigh), their ratio, and the exact solver's error
against the paper's determinant solved in 30 digits (mpmath).

Located effects (issue 11, :mod:`solver.segmented`): one configuration with one
junction (a 7 g point mass at 0.5 L; a hinge at 0.3 L) against today's single
configuration, timed interleaved (the median of ``--repeat`` batches each), and
the vectorised station scan (``natural_frequencies_many`` over ``--stations``
stations of the point mass). ``--located-only`` runs this part alone.
"""
from __future__ import annotations

import argparse
import platform
import time

import mpmath as mp
import numpy as np

from cablelink.solver.fem import fe_frequencies
from cablelink.solver.frequencies import natural_frequencies, natural_frequencies_many
from cablelink.solver.frequency_equation import Groups, eigenvalues
from cablelink.solver.parameters import PAPER_RIG, Rig


def configurations(n, seed=1):
    rng = np.random.default_rng(seed)
    return dict(
        EI=0.1775 * rng.uniform(0.3, 1.2, n), rho=np.full(n, 0.164), L=np.full(n, 0.6),
        mp=rng.uniform(0.0, 0.05, n), Jp=rng.uniform(0.0, 5e-3, n), D=rng.uniform(0.02, 0.2, n),
        k=rng.uniform(0.0, 10000.0, n), cables=1.0, k_hub=np.inf, T0=0.0, e=0.0,
    )


def mp_root(cfg, i, guess):
    """The paper's Eqs. 31-34 (sinh/cosh basis) solved in 30 digits."""
    mp.mp.dps = 30
    rho, EI, L, Jp, m = (mp.mpf(float(np.broadcast_to(cfg[k], cfg["EI"].shape)[i])) for k in ("rho", "EI", "L", "Jp", "mp"))
    D, k = mp.mpf(float(cfg["D"][i])), mp.mpf(float(cfg["k"][i]))
    kc = k * D**2 / (D**2 + L**2)

    def det(b):
        w2 = b**4 * EI / rho
        s, c, S, C = mp.sin(b * L), mp.cos(b * L), mp.sinh(b * L), mp.cosh(b * L)
        b3 = b**3
        H11, H12 = -rho * s - Jp * b3 * c, Jp * b3 * s - rho * c
        H13, H14 = rho * S - Jp * b3 * C, rho * C - Jp * b3 * S
        H21, H22 = -m * w2 * s + EI * b3 * c + kc * s, -m * w2 * c - EI * b3 * s + kc * c
        H23, H24 = -m * w2 * S - EI * b3 * C + kc * S, -m * w2 * C - EI * b3 * S + kc * C
        # B = -D, A = -C (Eqs. 33-34): the 2x2 determinant of Eq. 35
        return (H13 - H11) * (H24 - H22) - (H14 - H12) * (H23 - H21)

    lo, hi = (mp.mpf(guess) * (1 + d) / L for d in (-1e-7, 1e-7))
    return float(mp.findroot(det, (lo, hi), solver="illinois", verify=False) * L)


def located(repeat: int, stations: int):
    """One configuration with one junction against today's, and the vectorised station scan."""
    def batch(rig, reps=200):
        t = time.perf_counter()
        for _ in range(reps):
            natural_frequencies(rig, 5)
        return (time.perf_counter() - t) / reps

    plain = PAPER_RIG
    mass = PAPER_RIG.replace(m_s=0.007, s_m=0.3)
    hinge = PAPER_RIG.replace(k_s=30.0, s_k=0.18)
    for rig in (plain, mass, hinge):
        batch(rig, 20)                       # warm-up
    times = {"plain": [], "mass": [], "hinge": []}
    for _ in range(repeat):                  # interleaved: the machine's load hits all three alike
        times["plain"].append(batch(plain))
        times["mass"].append(batch(mass))
        times["hinge"].append(batch(hinge))
    med = {k: float(np.median(v)) for k, v in times.items()}
    rigs = [PAPER_RIG.replace(m_s=0.007, s_m=s) for s in np.linspace(0.0, PAPER_RIG.L, stations)]
    natural_frequencies_many(rigs[:10], 5)
    scans = []
    for _ in range(max(1, repeat // 2)):
        t = time.perf_counter()
        natural_frequencies_many(rigs, 5)
        scans.append(time.perf_counter() - t)
    t_scan = float(np.median(scans))
    print(f"located effects, one configuration (median of {repeat} interleaved batches of 200):")
    print(f"  today's single configuration:         {med['plain'] * 1e3:8.3f} ms")
    print(f"  one junction, point mass at 0.5 L:    {med['mass'] * 1e3:8.3f} ms  ({med['mass'] / med['plain']:.2f} x)")
    print(f"  one junction, hinge at 0.3 L:         {med['hinge'] * 1e3:8.3f} ms  ({med['hinge'] / med['plain']:.2f} x)")
    print(f"station scan, natural_frequencies_many over {stations} stations (vectorised): "
          f"{t_scan / stations * 1e6:8.1f} us per station, {t_scan * 1e3:.1f} ms in all")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--configs", type=int, default=10_000)
    ap.add_argument("--fe-configs", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=7, help="sweeps timed (the median is printed)")
    ap.add_argument("--stations", type=int, default=201, help="stations of the located scan")
    ap.add_argument("--located-only", action="store_true", help="only the located-effects part")
    args = ap.parse_args()
    if args.located_only:
        located(args.repeat, args.stations)
        return
    n = args.configs
    cfg = configurations(n)
    G = Groups.from_arrays(**cfg)

    eigenvalues(G.take(np.arange(100)), 5)  # warm-up
    sweeps = []
    for _ in range(args.repeat):             # one sweep is 0.1 s: a single timing is at the machine's mercy
        t = time.perf_counter()
        lam = eigenvalues(G, 5)
        sweeps.append(time.perf_counter() - t)
    t_sweep = float(np.median(sweeps))
    hz = lam**2 * G.omega_scale[:, None] / (2 * np.pi)

    rigs = [Rig(EI=float(cfg["EI"][i]), mp=float(cfg["mp"][i]), Jp=float(cfg["Jp"][i]), D=float(cfg["D"][i]),
                k=float(cfg["k"][i])) for i in range(min(n, args.fe_configs))]
    t = time.perf_counter()
    fe = np.array([fe_frequencies(r, 5, 60) for r in rigs])
    t_fe = (time.perf_counter() - t) / len(rigs)

    reps = 2000
    t = time.perf_counter()
    for _ in range(reps):
        natural_frequencies(PAPER_RIG, 5)
    t_single = (time.perf_counter() - t) / reps

    rng = np.random.default_rng(2)
    picks = rng.choice(n, 20, replace=False)
    rel = max(abs(mp_root(cfg, i, x) - x) / x for i in picks for x in lam[i])
    fe_dev = np.max(np.abs(hz[: len(rigs)] - fe) / fe)

    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_implementation()} "
          f"{platform.python_version()}, numpy {np.__version__}")
    print(f"configurations: {n} (5 modes each), FE peer on {len(rigs)} of them")
    print(f"exact sweep (vectorised, W-W verified): {t_sweep / n * 1e6:8.2f} us per configuration (median of {len(sweeps)} sweeps)")
    print(f"exact, one configuration alone:        {t_single * 1e3:8.3f} ms")
    print(f"FE 60 elements, eigh(M, K):             {t_fe * 1e3:8.3f} ms per configuration")
    print(f"ratio FE / exact sweep:                 {t_fe / (t_sweep / n):8.1f} x")
    print(f"exact vs paper's determinant in 30 digits (20 configurations x 5 modes): max rel. error {rel:.1e}")
    print(f"FE-60 vs exact (FE discretisation error): max rel. {fe_dev:.1e}")
    located(args.repeat, args.stations)


if __name__ == "__main__":
    main()
