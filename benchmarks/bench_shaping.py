"""Benchmark of input shaping (issue 12), and what calibration buys a shaper.

1. Design a shaper and simulate the shaped manoeuvre with 10 s of free vibration (goal: at most
   50 ms): the paper's quintic on the steel rig with cables, default damping, 1 kHz output and
   30 frames/s, the modal model reused (as the explorer does) and built each time; ZV on one mode,
   ZVD and EI on two. The unshaped run is timed beside it (the machine's state).
2. The robustness sweep, 61 design errors from -30 % to +30 % (goal: at most 2 s), per shaper.
3. ``--calibration``: (a) rigs with an undeclared effect from solver/synthetic.py (its hidden
   ``hub_compliance`` and ``payload_offset``, drawn by its ``_hidden``): the residual of a shaper
   designed from the declared model, from the calibrated one (cablelink's calibration of the
   synthetic records) and from the truth, all run on the truth; (b) the paper's experiment
   (scenarios/tang2021-experiment.toml): the residual its model's frequency errors would leave,
   the shaper designed from the model and run on a rig whose frequencies are the measured ones
   (the model rig with the design frequencies scaled by model/measured, mode by mode).

4. ``--explorer``: the 3D explorer's shaper picker, one shaped pair and its sensitivity curve.

    OPENBLAS_NUM_THREADS=1 .venv/bin/python benchmarks/bench_shaping.py [--repeat 15] [--calibration] [--explorer]
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

import numpy as np  # noqa: E402

from cablelink.solver.frequencies import natural_frequencies  # noqa: E402
from cablelink.solver.manoeuvre import Manoeuvre  # noqa: E402
from cablelink.solver.parameters import Rig  # noqa: E402
from cablelink.solver.shaping import ShapedManoeuvre, compare, design_shaper, sensitivity  # noqa: E402
from cablelink.solver.simulation import DEFAULT_ZETA, ModalModel, simulate  # noqa: E402

SHAPERS = (("zv", 2), ("zvd", 2), ("ei", 2))


def _median_ms(xs):
    return 1e3 * statistics.median(xs)


def bench_design_and_run(rig, repeat):
    model = ModalModel(rig, 8, zeta=DEFAULT_ZETA)
    simulate(rig, duration=11.0, model=model)                        # warm up imports and caches
    print("1. design + shaped manoeuvre + 10 s of free vibration (1 kHz, 30 frames/s), median of", repeat)
    plain = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        simulate(rig, duration=11.0, model=model)
        plain.append(time.perf_counter() - t0)
    print(f"   unshaped, model reused: {_median_ms(plain):.1f} ms")
    for kind, modes in SHAPERS:
        sh = design_shaper(rig, kind, modes, zeta=DEFAULT_ZETA)
        simulate(rig, duration=sh.duration_s + 11.0, manoeuvre=ShapedManoeuvre(Manoeuvre(), sh), model=model)
        reused, built, design, cpu = [], [], [], []
        for _ in range(repeat):
            c0 = time.process_time()
            t0 = time.perf_counter()
            sh = design_shaper(rig, kind, modes, zeta=DEFAULT_ZETA)
            man = ShapedManoeuvre(Manoeuvre(), sh)
            t1 = time.perf_counter()
            simulate(rig, duration=man.end + 10.0, manoeuvre=man, model=model)
            t2 = time.perf_counter()
            cpu.append(time.process_time() - c0)
            m2 = ModalModel(rig, 8, zeta=DEFAULT_ZETA)
            simulate(rig, duration=man.end + 10.0, manoeuvre=man, model=m2)
            t3 = time.perf_counter()
            design.append(t1 - t0)
            reused.append(t2 - t0)
            built.append(t3 - t2 + (t1 - t0))
        print(f"   {kind.upper():3s} {modes} mode(s), {len(sh.times_s)} impulses: design {_median_ms(design):.2f} ms, "
              f"design + run {_median_ms(reused):.1f} ms (CPU {_median_ms(cpu):.1f} ms), with the model built "
              f"{_median_ms(built):.1f} ms  [goal 50 ms]")


def bench_sweep(rig):
    model = ModalModel(rig, 8, zeta=DEFAULT_ZETA)
    print("2. robustness sweep, 61 values of delta (-30 % .. +30 %), model reused")
    for kind, modes in SHAPERS:
        c0 = time.process_time()
        t0 = time.perf_counter()
        s = sensitivity(rig, kind, modes, zeta=DEFAULT_ZETA, model=model)
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        r = np.asarray(s["residual_pct"])
        d = 100 * np.asarray(s["delta"])
        band = d[r <= 5.0]
        print(f"   {kind.upper():3s} {modes} mode(s): {wall:.2f} s (CPU {cpu:.2f} s) [goal 2 s]; residual at delta = 0: "
              f"{r[30]:.2f} %, <= 5 % for delta in "
              + (f"[{band.min():+.0f}, {band.max():+.0f}] %" if band.size else "none"))


def bench_explorer(repeat):
    """The 3D explorer's shaper picker: one shaped pair (server.sim_adapter.shaped_runs at the explorer's
    RUN_DURATION_S, RUN_FS and FPS: design, shaped and unshaped runs, residuals) and its sensitivity curve,
    on the scenario tang2021-steel with its own damping (the picker's default rig)."""
    from cablelink.server import scene, sim_adapter

    zeta = scene._default_zeta("tang2021-steel")
    rig = scene.load_scenario("tang2021-steel", allow_path=False).rig
    kw = dict(scenario="tang2021-steel", zeta=zeta, fs=scene.RUN_FS, duration=scene.RUN_DURATION_S,
              frame_fps=scene.FPS)
    print(f"4. the explorer's shaper picker (tang2021-steel, zeta {zeta:g}, {scene.RUN_DURATION_S:g} s at "
          f"{scene.RUN_FS:g} Hz, {scene.FPS:g} frames/s), median of {repeat}")
    for kind, modes in SHAPERS:
        sim_adapter.shaped_runs(rig, shaper=kind, shaper_modes=modes, **kw)          # the EI design's cache
        wall, cpu = [], []
        for _ in range(repeat):
            c0, t0 = time.process_time(), time.perf_counter()
            pair = sim_adapter.shaped_runs(rig, shaper=kind, shaper_modes=modes, **kw)
            wall.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        print(f"   {kind.upper():3s} {modes} modes: shaped pair {_median_ms(wall):.0f} ms (CPU {_median_ms(cpu):.0f} ms); "
              f"residual tip peak {100 * pair.residual['ratio']['tip_peak']:.2f} % of the unshaped")
        c0, t0 = time.process_time(), time.perf_counter()
        sim_adapter.shaped_sensitivity(rig, scenario="tang2021-steel", shaper=kind, shaper_modes=modes, zeta=zeta)
        print(f"       sensitivity curve (61 deltas): {time.perf_counter() - t0:.2f} s (CPU {time.process_time() - c0:.2f} s)")


def _ratio_row(truth, shapers, **kw):
    return [100 * compare(truth, sh, **kw).ratios["tip_amplitude"] for sh in shapers]


def calibration_figures(seeds=(1, 2, 3)):
    from cablelink.solver.calibration import calibrate_manifest
    from cablelink.solver.synthetic import generate_set

    kw_sets = {"no pull": dict(zeta=0.02, axial_softening=False, duration=8.0),
               "pull (default)": dict(zeta=0.02, duration=8.0)}
    print("3a. undeclared effect (solver/synthetic.py), steel rig with cables; residual tip envelope shaped/unshaped [%]")
    print("    columns: ZV, ZVD, EI, each on 2 modes; designed from the declared / calibrated / true model")
    for effect in ("hub_compliance", "payload_offset"):
        for seed in seeds:
            with tempfile.TemporaryDirectory() as tmp:
                st = generate_set(tmp, effect, seed=seed)
                answer = calibrate_manifest(st.manifest)
            name, declared, truth, _ = next(r for r in st.records if r[0] == "steel-cable")
            calibrated = declared.replace(**answer["parameters"]) if answer["effect"] != "none" else declared
            f_d, f_t = natural_frequencies(declared, 2), natural_frequencies(truth, 2)
            print(f"   {effect} {st.parameters} (seed {seed}): calibration says {answer['effect']} "
                  f"{answer['parameters']}; declared model off by "
                  + ", ".join(f"{100 * (a / b - 1):+.1f}" for a, b in zip(f_d, f_t)) + " % (modes 1, 2)")
            for label, kw in kw_sets.items():
                rows = []
                for design in (declared, calibrated, truth):
                    shapers = [design_shaper(design, k, m, zeta=0.02) for k, m in SHAPERS]
                    rows.append(_ratio_row(truth, shapers, **kw))
                print(f"     {label:15s} " + "  |  ".join(
                    f"{src}: " + " ".join(f"{v:5.2f}" for v in row)
                    for src, row in zip(("declared", "calibrated", "true"), rows)))
    print("3b. the paper's experiment (Sect. 6): the model's errors, residual tip envelope shaped/unshaped [%]")
    cases = (("steel-cable", Rig(), (2.42, 8.60)), ("copper-cable", Rig(EI=0.09432367149758454), (1.71, 6.06)),
             ("steel-nocable", Rig(cables=False), (1.28,)), ("copper-nocable", Rig(EI=0.09432367149758454, cables=False), (0.87,)))
    for name, rig, measured in cases:
        modes = len(measured)
        f_model = natural_frequencies(rig, modes)
        scale = f_model / np.asarray(measured)         # design / truth, mode by mode
        for label, kw in {"no pull": dict(axial_softening=False), "pull (default)": {}}.items():
            if label == "pull (default)" and not rig.cables:
                continue
            out = []
            for kind in ("zv", "zvd", "ei"):
                exact = design_shaper(rig, kind, modes, zeta=DEFAULT_ZETA)
                wrong = design_shaper(rig, kind, modes, zeta=DEFAULT_ZETA, design_scale=scale)
                a = compare(rig, exact, zeta=DEFAULT_ZETA, duration=8.0, **kw).ratios["tip_amplitude"]
                b = compare(rig, wrong, zeta=DEFAULT_ZETA, duration=8.0, **kw).ratios["tip_amplitude"]
                out.append(f"{kind.upper()} {100 * b:.1f} (exact model {100 * a:.1f})")
            print(f"   {name:14s} model off by " + ", ".join(f"{100 * (s - 1):+.1f}" for s in scale)
                  + f" %, {modes} mode(s), zeta {DEFAULT_ZETA}, {label}: " + "; ".join(out))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    ap.add_argument("--calibration", action="store_true", help="also the figures of what calibration buys (slow)")
    ap.add_argument("--no-timing", action="store_true", help="only the calibration figures")
    ap.add_argument("--explorer", action="store_true", help="only the 3D explorer's shaper picker (pair and curve)")
    a = ap.parse_args(argv)
    rig = Rig()
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    if a.explorer:
        bench_explorer(a.repeat)
    elif not a.no_timing:
        bench_design_and_run(rig, a.repeat)
        bench_sweep(rig)
    if a.calibration:
        calibration_figures()
    print(f"load average {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    main()
