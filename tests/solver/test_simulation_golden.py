"""Golden outputs of the time simulator: the split of solver/simulation.py into a package moves code, not numbers.

``tests/solver/data/simulation_golden.npz`` holds, at full precision, what ``simulate`` (and ``backbone``) answered
for eight manoeuvres on the code as it was before the split (commit of this file). Every array must come
back bit-identical (``np.array_equal``): a reordered sum, a formula written in another shape, a cache that
changes a step would show. This is a regression guard, not a physics check (the physics is checked in
tests/test_simulation.py and tests/test_simulation_parts.py against what the simulator did not compute).

Bit-identity holds for one build on one machine: the cases run in a subprocess with one BLAS thread
(OpenBLAS's threaded products round differently: 7e-21 m of tip deflection at two threads), and the file
records numpy's and scipy's versions and the machine; elsewhere the test is skipped, not failed.
Regenerate only for an intended change of the numbers, and say so in the commit::

    .venv/bin/python tests/test_simulation_golden.py --write

Changed since the split, on purpose, only these entries (the other arrays kept as recorded, the 2-ulp
``axial_load_N`` included): ``backbone/*`` and ``steel_hold_initial_tip/step_options``, by the default
step choice of a hold (solver/simulation/step_choice.py ``choose_hold_step``; it was 20 ms unchecked):
the backbone's 1 mm point was 2.6 % off in amplitude and 0.13 % in frequency against 0.25 ms steps
(1.70024 -> 1.74643 mm, 2.65411 -> 2.65075 Hz; 0.25 ms: 1.74611 mm, 2.65073 Hz); the hold case keeps
its 20 ms step and its arrays, its options now carry the step's error estimate (nan -> 0.00193).
"""
from __future__ import annotations

import os
import platform
import subprocess
import sys
from pathlib import Path

import scipy

import numpy as np
import pytest

from cablelink.solver.manoeuvre import Manoeuvre
from cablelink.solver.parameters import Rig
from cablelink.solver.scenario import rig_from
from cablelink.solver.simulation import backbone, simulate

DATA = Path(__file__).resolve().parent / "data" / "simulation_golden.npz"
STEEL = Rig()
# small outputs (the file stays small); fs = 100 Hz keeps h fs an integer (the dense output's fast path),
# 333 Hz does not (its general path)
SMALL = dict(fs=100.0, frame_fps=10.0, frame_points=11)

#: name -> (rig, simulate's keywords); the default step choice unless max_step is given
CASES = {
    "steel_paper": (STEEL, dict(duration=3.0, **SMALL)),
    "steel_pretension": (STEEL.replace(T0=0.5), dict(duration=3.0, fs=333.0, frame_fps=24.0, frame_points=11)),
    "steel_quintic_0.5s": (STEEL, dict(duration=2.5, manoeuvre=Manoeuvre(move_time=0.5), **SMALL)),
    "copper_cycloidal": (None, dict(duration=3.0, profile="cycloidal", centrifugal=True, **SMALL)),
    "steel_foreshortening": (STEEL, dict(duration=2.0, foreshortening=True, **SMALL)),
    "steel_fixed_step": (STEEL.replace(T0=0.2), dict(duration=2.0, max_step=5e-3, modes=6, zeta=[0.03, 0.06],
                                                     rotating_frame=False, **SMALL)),
    "steel_torque_drive": (STEEL, dict(duration=1.5, drive="torque", **SMALL)),
    "steel_hold_initial_tip": (STEEL, dict(duration=1.0, manoeuvre=Manoeuvre(profile="hold"), initial_tip=2e-3,
                                           axial_softening=False, zeta=0.0, **SMALL)),
}
FIELDS = ("time_s", "theta_rad", "tip_m", "d_rtp_m", "tension1_N", "tension2_N", "axial_load_N", "q", "qd",
          "energy_J", "modal_frequencies_hz")
FRAME_FIELDS = ("v_m", "x_m", "y_m", "tip_xy_m", "anchor1_xy_m", "tension1_N", "tension2_N")
STEP_OPTIONS = ("max_step", "move_step", "fine_step_until", "step_error_estimate")


def _outputs(name: str) -> dict[str, np.ndarray]:
    """The arrays of one case, keyed ``name/field``."""
    rig, kw = CASES[name]
    res = simulate(rig_from("tang2021-copper") if rig is None else rig, **kw)
    out = {f"{name}/{f}": np.asarray(getattr(res, f)) for f in FIELDS}
    out.update({f"{name}/frames.{f}": np.asarray(res.frames[f]) for f in FRAME_FIELDS})
    out[f"{name}/steps"] = np.array(res.steps)
    # events (time, cable, taut): taut is None for the torque drive's events (LSODA's root finder)
    out[f"{name}/events"] = np.array([(t, c, np.nan if s is None else float(s)) for t, c, s in res.events],
                                     float).reshape(-1, 3)
    out[f"{name}/step_options"] = np.array([float(res.options.get(k, np.nan)) for k in STEP_OPTIONS])
    f = res.summary()["free_vibration_hz"]
    out[f"{name}/free_vibration_hz"] = np.array(np.nan if f is None else f)
    return out


def _backbone_outputs() -> dict[str, np.ndarray]:
    bb = backbone(STEEL.replace(T0=0.3), [1e-4, 1e-3], modes=4, periods=6)
    return {f"backbone/{k}": np.asarray(bb[k], float) for k in ("amplitude_m", "frequency_hz", "linear_hz",
                                                                  "slack_threshold_m")}


def golden_outputs() -> dict[str, np.ndarray]:
    out = {}
    for name in CASES:
        out.update(_outputs(name))
    out.update(_backbone_outputs())
    return out


def _fingerprint() -> np.ndarray:
    """What bit-identity depends on besides the code: the numerical libraries and the machine."""
    return np.array(f"numpy {np.__version__}, scipy {scipy.__version__}, {platform.machine()}, "
                    f"{platform.python_implementation()}")


@pytest.fixture(scope="module")
def golden():
    with np.load(DATA) as f:
        data = {k: f[k] for k in f.files}
    recorded = str(data.pop("fingerprint"))
    if recorded != str(_fingerprint()):
        pytest.skip(f"golden outputs recorded with {recorded}, this is {_fingerprint()}: bit-identity undefined")
    return data


@pytest.fixture(scope="module")
def now(tmp_path_factory):
    """Every case's outputs today, computed in a subprocess with one BLAS thread (as the file's were)."""
    out = tmp_path_factory.mktemp("golden") / "now.npz"
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    subprocess.run([sys.executable, __file__, "--compute", str(out)], check=True, env=env, timeout=600)
    with np.load(out) as f:
        return {k: f[k] for k in f.files}


#: the one output allowed to move, by at most this many units in the last place: the reported compression
#: P was ``(T1/l1 + T2/l2) L`` for the tip at (L, v(L)) and ``T1 x/l1 + T2 x/l2`` in the integrators; the
#: split gave P one owner (solver/simulation/cables.py, the integrators' form), which rounds differently
#: in 1 or 2 ulp on about a third of the samples. Nothing the integrators compute depends on the reported P.
ULP_ALLOWED = {"axial_load_N": 2}


def _assert_identical(golden, now, prefix):
    keys = [k for k in now if k.startswith(prefix + "/")]
    assert keys and set(keys) <= set(golden), sorted(set(keys) - set(golden))
    wrong = []
    for key in keys:
        value, ref = now[key], golden[key]
        if value.shape != ref.shape:
            wrong.append(f"{key}: shape {value.shape}, golden {ref.shape}")
            continue
        if np.array_equal(value, ref, equal_nan=True):
            continue
        maxulp = ULP_ALLOWED.get(key.split("/", 1)[1])
        if maxulp is not None:
            ulps = np.abs(value - ref) / np.spacing(np.abs(ref))
            if np.all(np.isfinite(value)) and np.max(ulps) <= maxulp:
                continue
        diff = np.nanmax(np.abs(value.astype(float) - ref.astype(float)))
        wrong.append(f"{key}: max |difference| {diff:.3g}")
    if wrong:
        pytest.fail("not bit-identical to the golden output: " + "; ".join(wrong))


@pytest.mark.parametrize("name", list(CASES))
def test_simulation_is_bit_identical_to_the_golden_output(name, golden, now):
    _assert_identical(golden, now, name)


def test_backbone_is_bit_identical_to_the_golden_output(golden, now):
    _assert_identical(golden, now, "backbone")


def test_the_golden_file_has_every_case_and_field(golden, now):
    """A case or an output dropped from CASES, FIELDS or the file would pass unnoticed without this."""
    assert {k.split("/")[0] for k in golden} == set(CASES) | {"backbone"}
    assert set(golden) == set(now)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--compute"] and len(sys.argv) == 3:      # the test's subprocess
        np.savez(sys.argv[2], **golden_outputs())
    elif sys.argv[1:] == ["--write"]:
        if os.environ.get("OPENBLAS_NUM_THREADS") != "1":
            os.execve(sys.executable, [sys.executable, *sys.argv], {**os.environ, "OPENBLAS_NUM_THREADS": "1",
                                                                    "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
        DATA.parent.mkdir(exist_ok=True)
        np.savez_compressed(DATA, fingerprint=_fingerprint(), **golden_outputs())
        print(f"wrote {DATA} ({DATA.stat().st_size / 1024:.0f} KiB)")
    else:
        sys.exit("usage: test_simulation_golden.py --write   (regenerates tests/solver/data/simulation_golden.npz)")
