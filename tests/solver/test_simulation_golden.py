"""Golden outputs of the time simulator: a refactoring moves code, not numbers, on any CPU.

``tests/solver/data/simulation_golden.npz`` holds, at full precision, what ``simulate`` (and ``backbone``) answered
for eight manoeuvres on the code as it was before the split of solver/simulation.py into a package (commit of this
file). This is a regression guard, not a physics check (the physics is checked in tests/solver/test_simulation.py
and test_simulation_parts.py against what the simulator did not compute).

**Tolerances** (derived, then measured; benchmarks/golden_kernels.py and docs/validation.md, "Golden guards on
every machine"). numpy dispatches exp, sin, ... to AVX-512, AVX2 or SSE kernels by CPU and OpenBLAS picks its
kernels by CPU, so the same code rounds differently on another machine; the guard must pass there and fail on a
change of the code's numbers:

* every float array of a case, against its own peak ``P = max |golden|`` (per case and field)::

      |now - golden| <= RTOL P

  - the modal integrators (fixed steps, :mod:`.etd` / :mod:`.fast`): ``RTOL = 1e-9``. Roundoff is a few eps of
    the terms, amplified by cancellation (a tension is ``k (l - l0)``, 3700 N/m times a 1-ulp length, about
    4e-13 N on 1-2 N) and carried over about 1e3 steps: the largest drift measured under eight kernel variants
    (numpy AVX-512 / AVX2 / SSE4.2, OpenBLAS Haswell / SkylakeX / Sandybridge / Nehalem) is 2.6e4 eps of the
    peak (5.7e-12 P, a step error estimate), tensions 4.6e3 eps (1.0e-12 P): RTOL is 170 times that. It is 1e6
    times below the integrator's own error (its step error estimate, 1e-3..1e-5, and 0.09 % of the peak tip
    deflection against the FE integration): a damping ratio 0.1 % off, or a tip deflection 1 nm off (5e-7 P),
    fails (tests below).
  - the torque drive (LSODA, ``rtol = 1e-8``, adaptive): ``RTOL = 1e-5``. Its step sequence depends on roundoff
    (its stiff/non-stiff switch: 6857 to 9661 accepted steps under the same kernels), so it differs at its
    error control, not at roundoff: about ``sqrt(N) rtol = 1e-6`` over N = 1e4 steps; measured 6.5e-7 P (qd);
    RTOL leaves a factor 15.
* event times the same way against the case's duration; per cable the count of events and each event's taut
  flag exactly (two cables switching at one instant may be listed in either order: they are compared per cable);
* exactly: shapes, NaN where the golden has NaN, the step counts of the modal integrators (``steps``). The torque
  drive's step count is LSODA's (above) and not compared.

The cases are computed in this process (no BLAS threads to pin: two threads round differently by 7e-21 m of
tip deflection, far inside the tolerances). The file records numpy's and scipy's versions; the guard is
skipped only where a MAJOR version differs from the recorded one, and the skip is listed in pytest's summary
(tests/conftest.py): a skip is not a pass. Regenerate only for an intended change of the numbers, and say which
in the commit (one command; tests/solver/test_calibration_golden.py has its own)::

    .venv/bin/python tests/solver/test_simulation_golden.py --write

Changed since the split, on purpose, only these entries: ``backbone/*`` and ``steel_hold_initial_tip/step_options``,
by the default step choice of a hold (solver/simulation/step_choice.py ``choose_hold_step``; it was 20 ms
unchecked): the backbone's 1 mm point was 2.6 % off in amplitude and 0.13 % in frequency against 0.25 ms steps
(1.70024 -> 1.74643 mm, 2.65411 -> 2.65075 Hz; 0.25 ms: 1.74611 mm, 2.65073 Hz); the hold case keeps its 20 ms
step and its arrays, its options now carry the step's error estimate (nan -> 0.00193).
"""
from __future__ import annotations

import os
import platform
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
    """The numerical libraries and the machine the file was written with (its versions decide a skip)."""
    return np.array(f"numpy {np.__version__}, scipy {scipy.__version__}, {platform.machine()}, "
                    f"{platform.python_implementation()}")


def major_version_change(recorded: str) -> str | None:
    """Why the golden file does not apply here (numpy's or scipy's MAJOR version differs from the one in the
    fingerprint ``recorded``), or None. Minor versions and CPUs are held to the tolerances."""
    versions = dict(part.split() for part in recorded.split(", ")[:2])
    changed = [f"{lib} {versions[lib]} -> {mod.__version__}" for lib, mod in (("numpy", np), ("scipy", scipy))
               if versions[lib].split(".")[0] != mod.__version__.split(".")[0]]
    return "; ".join(changed) or None


#: |now - golden| <= RTOL x (the golden array's peak): the fixed-step modal integrators, and LSODA (torque drive)
MODAL_RTOL = 1e-9
TORQUE_RTOL = 1e-5


def case_rtol(name: str) -> float:
    """The relative tolerance (of each array's peak) of a case: LSODA's for the torque drive, else roundoff's."""
    return TORQUE_RTOL if CASES.get(name, (None, {}))[1].get("drive") == "torque" else MODAL_RTOL


def _event_differences(key, value, ref, time_tol) -> list[str]:
    """Events (t, cable, taut) compared per cable: counts and taut flags exact, times within ``time_tol`` [s]."""
    out = []
    for cable in np.union1d(value[:, 1], ref[:, 1]):
        a, b = value[value[:, 1] == cable], ref[ref[:, 1] == cable]
        if len(a) != len(b):
            out.append(f"{key}: cable {cable:g} has {len(a)} events, golden {len(b)}")
            continue
        a, b = a[np.argsort(a[:, 0], kind="stable")], b[np.argsort(b[:, 0], kind="stable")]
        if not np.array_equal(a[:, 2], b[:, 2], equal_nan=True):
            out.append(f"{key}: cable {cable:g} taut flags differ")
        dt = np.max(np.abs(a[:, 0] - b[:, 0]), initial=0.0)
        if dt > time_tol:
            out.append(f"{key}: cable {cable:g} event times off by {dt:.3g} s (tolerance {time_tol:.3g} s)")
    return out


def differences(golden, now, prefix, drift=None) -> list[str]:
    """Every output of case ``prefix`` that differs from the golden one beyond the tolerances of the docstring;
    ``drift`` (a list) collects ``(max |difference| / tolerance, key)`` of every float array compared."""
    keys = sorted(k for k in golden if k.startswith(prefix + "/"))
    wrong = [f"{prefix}: outputs {sorted(set(keys) ^ {k for k in now if k.startswith(prefix + '/')})} "
             "missing on one side"] if {k for k in now if k.startswith(prefix + "/")} != set(keys) else []
    rtol = case_rtol(prefix)
    duration = CASES[prefix][1]["duration"] if prefix in CASES else None
    for key in keys:
        if key not in now:
            continue
        value, ref = np.asarray(now[key]), np.asarray(golden[key])
        field = key.split("/", 1)[1]
        if value.shape != ref.shape:
            wrong.append(f"{key}: shape {value.shape}, golden {ref.shape}")
        elif field == "steps":
            if rtol == MODAL_RTOL and not np.array_equal(value, ref):
                wrong.append(f"{key}: {value} steps, golden {ref}")
        elif field == "events":
            wrong += _event_differences(key, value, ref, rtol * duration)
        elif not np.array_equal(np.isnan(value), np.isnan(ref)):
            wrong.append(f"{key}: NaN at other places")
        elif ref.size and np.any(~np.isnan(ref)):
            peak = np.nanmax(np.abs(ref))
            diff = np.nanmax(np.abs(value - ref))
            if drift is not None:
                drift.append((diff / (rtol * peak) if peak else (0.0 if diff == 0 else np.inf), key))
            if not diff <= rtol * peak:
                wrong.append(f"{key}: max |difference| {diff:.3g} = {diff / peak if peak else np.inf:.3g} of the "
                             f"peak {peak:.3g} (tolerance {rtol:g} of it)")
    return wrong


def test_only_a_major_version_change_skips():
    """Another minor version or CPU is held to the tolerances; a major version of numpy or scipy skips."""
    here = f"numpy {np.__version__}, scipy {scipy.__version__}"
    assert major_version_change(f"{here}, x86_64, CPython") is None
    minor = f"numpy {np.__version__.split('.')[0]}.0.0, scipy {scipy.__version__.split('.')[0]}.0.0, aarch64, CPython"
    assert major_version_change(minor) is None
    old = f"numpy 1.26.4, scipy {scipy.__version__}, x86_64, CPython"
    assert major_version_change(old) == f"numpy 1.26.4 -> {np.__version__}"


@pytest.fixture(scope="module")
def golden():
    with np.load(DATA) as f:
        data = {k: f[k] for k in f.files}
    recorded = str(data.pop("fingerprint"))
    change = major_version_change(recorded)
    if change:
        pytest.skip(f"golden outputs recorded with {recorded}; a major version differs here ({change}): "
                    "regenerate them (--write) after checking the physics tests")
    return data


@pytest.fixture(scope="module")
def now():
    """Every case's outputs today (benchmarks/golden_kernels.py keeps them: CABLELINK_GOLDEN_OUTPUT_DIR)."""
    out = golden_outputs()
    if os.environ.get("CABLELINK_GOLDEN_OUTPUT_DIR"):
        np.savez(Path(os.environ["CABLELINK_GOLDEN_OUTPUT_DIR"]) / "simulation.npz", **out)
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_simulation_matches_the_golden_output(name, golden, now):
    wrong = differences(golden, now, name)
    if wrong:
        pytest.fail("differs from the golden output beyond its tolerance: " + "; ".join(wrong))


def test_backbone_matches_the_golden_output(golden, now):
    wrong = differences(golden, now, "backbone")
    if wrong:
        pytest.fail("differs from the golden output beyond its tolerance: " + "; ".join(wrong))


def test_the_golden_file_has_every_case_and_field(golden, now):
    """A case or an output dropped from CASES, FIELDS or the file would pass unnoticed without this."""
    assert {k.split("/")[0] for k in golden} == set(CASES) | {"backbone"}
    assert set(golden) == set(now)


def test_the_guard_fails_on_one_nanometre_of_tip_deflection(golden):
    """One sample of the tip deflection 1 nm off (5e-7 of its 2 mm peak; a laser sensor resolves about 1 um)
    fails; the same sample moved by the largest drift the kernels gave (2.6e4 eps of the peak) passes."""
    ref = {k: v for k, v in golden.items() if k.startswith("steel_paper/")}
    assert differences(ref, ref, "steel_paper") == []
    peak = np.max(np.abs(ref["steel_paper/tip_m"]))
    for shift, fails in ((1e-9, True), (2.6e4 * np.finfo(float).eps * peak, False)):
        moved = dict(ref, **{"steel_paper/tip_m": ref["steel_paper/tip_m"].copy()})
        moved["steel_paper/tip_m"][150] += shift
        assert bool(differences(ref, moved, "steel_paper")) is fails, shift
    # the exact parts: a step more, an event's taut flag flipped, a NaN where a number was
    for field, change in (("steps", lambda a: a + 1), ("events", lambda a: a * [1, 1, -1] + [0, 0, 1]),
                          ("free_vibration_hz", lambda a: np.array(np.nan))):
        moved = dict(ref, **{f"steel_paper/{field}": change(ref[f"steel_paper/{field}"])})
        assert differences(ref, moved, "steel_paper"), field


def test_the_guard_fails_on_a_damping_ratio_0_1_percent_off(golden, monkeypatch):
    """The simulator itself with its damping ratios 0.1 % higher (zeta 0.052 -> 0.052052, far inside any
    damping measurement's uncertainty) fails the guard on a case; unchanged, the same run passes."""
    import cablelink.solver.simulation.model as model

    assert differences(golden, _outputs("steel_paper"), "steel_paper") == []
    zeta_array = model.zeta_array
    monkeypatch.setattr(model, "zeta_array", lambda zeta, n: zeta_array(zeta, n) * 1.001)
    wrong = differences(golden, _outputs("steel_paper"), "steel_paper")
    assert any(w.startswith("steel_paper/tip_m") for w in wrong), wrong


if __name__ == "__main__":
    if sys.argv[1:] == ["--write"]:
        DATA.parent.mkdir(exist_ok=True)
        np.savez_compressed(DATA, fingerprint=_fingerprint(), **golden_outputs())
        print(f"wrote {DATA} ({DATA.stat().st_size / 1024:.0f} KiB)")
    else:
        sys.exit("usage: test_simulation_golden.py --write   (regenerates tests/solver/data/simulation_golden.npz)")
