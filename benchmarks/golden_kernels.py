"""The golden guards under other numerical kernels (issue 24): they must pass on every CPU and fail on a change.

    .venv/bin/python benchmarks/golden_kernels.py [--only LABEL ...]

Runs tests/solver/test_simulation_golden.py and tests/solver/test_calibration_golden.py, each combination in
its own pytest process, with numpy's SIMD dispatch narrowed by ``NPY_DISABLE_CPU_FEATURES`` (AVX-512 -> AVX2
-> SSE4.2, as far as this CPU has them) and OpenBLAS's kernels chosen by ``OPENBLAS_CORETYPE`` (Haswell,
SkylakeX, Sandybridge, Nehalem; the core OpenBLAS actually took is read back from the library), then two
planted changes that must FAIL:

* ``plant: damping +0.1 %``: the simulator's damping ratios 0.1 % higher (zeta 0.052 -> 0.052052);
* ``plant: frequencies +5e-5``: every measured frequency the calibration reads 5e-5 higher (half the standard
  error of a listed frequency, 1e-4 f).

The plants are a ``sitecustomize`` module on PYTHONPATH of the pytest process and its subprocesses: the code
under test is patched, nothing in the repository. Per combination it prints pytest's verdict, how many arrays
stayed bit-identical, and the largest drift as a fraction of the tolerance (1 = at the tolerance; the
simulator's arrays and the calibration's floats). Exit status 0 when every kernel combination passed and
every plant failed. The environment may set OPENBLAS_CORETYPE itself (this VM: Haswell); every combination
here sets it explicitly, "auto" removes it.
"""
from __future__ import annotations

import argparse
import importlib.util
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TESTS = ["tests/solver/test_simulation_golden.py", "tests/solver/test_calibration_golden.py"]

PLANTS = {
    "plant: damping +0.1 %": '''
import cablelink.solver.simulation.model as _model
_zeta_array = _model.zeta_array
_model.zeta_array = lambda zeta, n: _zeta_array(zeta, n) * 1.001
''',
    "plant: frequencies +5e-5": '''
import cablelink.solver.calibration.run as _run
_measured_records = _run.measured_records
def _planted(*args, **kwargs):
    recs = _measured_records(*args, **kwargs)
    for rec in recs:
        rec.freqs = rec.freqs * (1 + 5e-5)
    return recs
_run.measured_records = _planted
''',
}


def _module(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "tests" / "solver" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def cpu_flags() -> set[str]:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("flags"):
            return set(line.split(":", 1)[1].split())
    return set()


def combinations() -> list[tuple[str, dict]]:
    """(label, environment) pairs this CPU can run: numpy's dispatch as found, then narrowed."""
    from numpy._core._multiarray_umath import __cpu_features__ as features

    npy = [("numpy as found", None)]
    if features.get("X86_V4"):
        npy.append(("numpy AVX2 (no AVX-512)", "X86_V4 AVX512_ICL AVX512_SPR"))
    if features.get("X86_V3"):
        npy.append(("numpy SSE4.2 (no AVX2)", "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"))
    flags = cpu_flags()
    cores = ["Haswell", "SkylakeX", "Sandybridge", "Nehalem"] if "avx512f" in flags else \
        ["Haswell", "Sandybridge", "Nehalem"] if "avx2" in flags else ["Nehalem"]
    out = []
    for core in cores:
        for label, disabled in npy:
            env = {"OPENBLAS_CORETYPE": core}
            if disabled:
                env["NPY_DISABLE_CPU_FEATURES"] = disabled
            out.append((f"{label}, OpenBLAS {core}", env))
    out.append(("numpy as found, OpenBLAS auto", {"OPENBLAS_CORETYPE": None}))
    return out


def _environment(extra: dict) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in ("NPY_DISABLE_CPU_FEATURES", "CABLELINK_GOLDEN_OUTPUT_DIR")}
    for k, v in extra.items():
        if v is None:
            env.pop(k, None)
        else:
            env[k] = v
    return env


def probe(env: dict) -> str:
    """What numpy dispatches to and which OpenBLAS core both libraries took, under ``env``."""
    code = r'''
import ctypes, glob, os, numpy, scipy.linalg
from numpy._core._multiarray_umath import __cpu_dispatch__ as d, __cpu_features__ as f
top = [x for x in ("AVX512_SPR", "AVX512_ICL", "X86_V4", "X86_V3", "X86_V2") if f.get(x)]
names = []
for pattern, fn in (("numpy.libs/libscipy_openblas64_*.so", "scipy_openblas_get_corename64_"),
                    ("scipy.libs/libscipy_openblas-*.so", "scipy_openblas_get_corename")):
    for lib in glob.glob(os.path.join(os.path.dirname(os.path.dirname(numpy.__file__)), pattern)):
        get = getattr(ctypes.CDLL(lib), fn)
        get.restype = ctypes.c_char_p
        names.append(get().decode())
print(f"numpy {top[0] if top else '?'}, OpenBLAS {'/'.join(names) or '?'}")
'''
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
    return r.stdout.strip() or r.stderr.strip().splitlines()[-1]


def run(label: str, extra: dict, plant: str | None = None) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        env = _environment(extra)
        env["CABLELINK_GOLDEN_OUTPUT_DIR"] = tmp
        if plant:
            Path(tmp, "sitecustomize.py").write_text(plant)
            env["PYTHONPATH"] = os.pathsep.join([tmp, *filter(None, [env.get("PYTHONPATH")])])
        seen = probe(env)
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *TESTS], cwd=ROOT,
                           env=env, capture_output=True, text=True, timeout=1800)
        wall = time.perf_counter() - t0
        summary = (r.stdout.strip().splitlines() or ["(no output)"])[-1]
        sim, cal = Path(tmp, "simulation.npz"), Path(tmp, "calibration.json")
        out = {"label": label, "seen": seen, "rc": r.returncode, "summary": summary, "wall_s": wall,
               "failed": sorted(set(re.findall(r"FAILED (\S+)", r.stdout)))}
        if sim.exists() and cal.exists():
            out.update(_drift(sim, cal))
        return out


def _drift(sim: Path, cal: Path) -> dict:
    simg, calg = _module("test_simulation_golden"), _module("test_calibration_golden")
    with np.load(simg.DATA) as f:
        golden = {k: f[k] for k in f.files if k != "fingerprint"}
    with np.load(sim) as f:
        now = {k: f[k] for k in f.files}
    drift: list = []
    for case in [*simg.CASES, "backbone"]:
        simg.differences(golden, now, case, drift)
    identical = sum(np.array_equal(now[k], golden[k], equal_nan=True) for k in golden)
    ref, ans = json.loads(calg.DATA.read_text())["answers"], json.loads(cal.read_text())
    cdrift: list = []
    for case in calg.CASES:
        calg.differences(ans[case], ref[case], case, None, cdrift)
    return {"identical": f"{identical}/{len(golden)}", "sim_drift": max(drift, default=(0.0, "-")),
            "cal_drift": max(cdrift, default=(0.0, "-"))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", nargs="*", help="run only the combinations whose label contains one of these")
    args = ap.parse_args(argv)
    jobs = [(label, env, None) for label, env in combinations()]
    jobs += [(label, {}, code) for label, code in PLANTS.items()]
    if args.only:
        jobs = [j for j in jobs if any(o in j[0] for o in args.only)]
    print(f"golden guards under kernel variants, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
          f"numpy {np.__version__}, load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores; "
          f"OPENBLAS_CORETYPE in the environment: {os.environ.get('OPENBLAS_CORETYPE', '(unset)')}")
    print(f"{'combination':44s} {'kernels taken':42s} {'verdict':5s} {'identical':>9s} {'sim drift':>9s} "
          f"{'cal drift':>9s}  pytest")
    ok = True
    for label, env, plant in jobs:
        r = run(label, env, plant)
        verdict = "pass" if r["rc"] == 0 else "FAIL"
        expected = (r["rc"] != 0) if plant else (r["rc"] == 0)
        ok &= expected
        sim, cal = r.get("sim_drift", (np.nan, "")), r.get("cal_drift", (np.nan, ""))
        print(f"{label:44s} {r['seen']:42s} {verdict:5s} {r.get('identical', '-'):>9s} {sim[0]:9.3g} {cal[0]:9.3g}"
              f"  {r['summary']}{'' if expected else '   <- NOT AS EXPECTED'}", flush=True)
        if plant or not expected:
            for nodeid in r["failed"]:
                print(f"{'':6s}failed: {nodeid}")
    print("worst drift is max |now - golden| / tolerance (1 = at the tolerance); identical: simulator arrays "
          "bit-identical to the file")
    print("all kernel combinations passed and every plant failed" if ok else "NOT AS EXPECTED (see above)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
