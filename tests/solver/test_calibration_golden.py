"""Golden answers of the calibration: the split of solver/calibration.py into a package moves code, not numbers.

``tests/solver/data/calibration_golden.json`` holds the full JSON answers of
:func:`solver.calibration.calibrate_manifest` for six sets, computed by the code as it was before the split
(commit of this file). Every answer must come back identical, every float equal (``==``, NaN equal to NaN),
every key and list in place. The sets cover every path of the calibration:

* an in-library effect (a stiff hub spring missing) found and explained, an effect not applicable;
* a located effect (a point mass) found by the station scan, its profile and minimum;
* a station that frequencies alone cannot place (two minima, the mirror note, what to measure next);
* a component no model mode is near (unmatched, "not explained by the model"), a model-error floor given as
  an option;
* a tapered link, outside the library: not explained, pairs tried (plain pairs and a located effect with
  the best singles), what to measure next;
* the paper's experiment (scenarios/tang2021-experiment.toml) with the whole library: ten singles, every
  pair, fits pinned at a bound.

The records are made at test time by :func:`solver.synthetic.generate_set` and :func:`solver.fem.fe_frequencies`
(neither is part of the split); a change there changes the inputs and shows here too. This is a regression guard,
not a physics check (tests/solver/test_calibration.py and test_calibration_verdict.py check the physics).

Identity holds for one build on one machine: the cases run in a subprocess with one BLAS thread, and the file
records numpy's and scipy's versions and the machine; elsewhere the test is skipped, not failed. Regenerate only
for an intended change of the numbers, and say so in the commit::

    .venv/bin/python tests/solver/test_calibration_golden.py --write
"""
from __future__ import annotations

import json
import math
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import scipy

DATA = Path(__file__).resolve().parent / "data" / "calibration_golden.json"
ROOT = Path(__file__).resolve().parents[2]
ONE_THREAD = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _listed_manifest(path: Path, records) -> Path:
    """A manifest of listed frequencies (se 1e-4 f) on the paper's steel rig: ``records`` (name, cables, freqs)."""
    lines = ['scenario = "tang2021-steel"']
    for name, cables, f in records:
        lines += ["[[record]]", f'name = "{name}"', f"frequencies_hz = {list(f)}",
                  f"frequencies_se_hz = {[x * 1e-4 for x in f]}", f"cables = {'true' if cables else 'false'}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def _mirror_set(folder: Path) -> Path:
    """Two modes of two records of an FE truth with 8 g at 0.3 L: a second station fits within the noise."""
    from cablelink.solver.fem import fe_frequencies
    from cablelink.solver.parameters import Rig

    recs = [("cable" if c else "nocable", c, fe_frequencies(Rig(cables=c).replace(m_s=0.008, s_m=0.18), 2,
                                                             n_elements=120).tolist()) for c in (False, True)]
    return _listed_manifest(folder / "mirror.toml", recs)


def _unmatched_set(folder: Path) -> Path:
    """An FE truth with a hub spring missing, and a component (21 Hz) no bending mode is near."""
    from cablelink.solver.fem import fe_frequencies
    from cablelink.solver.parameters import Rig

    recs = []
    for c in (False, True):
        f = fe_frequencies(Rig(cables=c).replace(k_hub=5.0), 4, n_elements=120).tolist()
        if not c:
            f.insert(3, 21.0)
        recs.append(("cable" if c else "nocable", c, f))
    return _listed_manifest(folder / "unmatched.toml", recs)


def _generated(effect, seed):
    def make(folder: Path) -> Path:
        from cablelink.solver.synthetic import generate_set

        return generate_set(folder / effect, effect, seed=seed, materials=("steel",)).manifest
    return make


#: name -> (how to make the manifest in a folder, calibrate_manifest's keywords)
CASES = {
    "hub_compliance_in_library": (_generated("hub_compliance", 41),
                                  dict(effects=["hub_compliance", "cable_pretension", "payload_offset",
                                                "material_density"])),
    "point_mass_located": (_generated("point_mass", 5), dict(effects=["point_mass", "hub_compliance"])),
    "point_mass_mirror": (_mirror_set, dict(effects=["point_mass"])),
    "unmatched_component": (_unmatched_set, dict(effects=["hub_compliance", "link_stiffness"], model_floor_pct=0.02)),
    "tapered_link_outside": (_generated("tapered_link", 7),
                             dict(effects=["cable_pretension", "cable_stiffness", "hinge", "link_stiffness"])),
    "tang2021_experiment": (lambda folder: ROOT / "scenarios" / "tang2021-experiment.toml", dict(effects="auto")),
}


def golden_answers() -> dict:
    from cablelink.solver.calibration import calibrate_manifest

    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, (make, kw) in CASES.items():
            folder = Path(tmp) / name
            folder.mkdir()
            out[name] = calibrate_manifest(make(folder), **kw)
    return out


def _json(answers) -> str:
    """The answers as JSON text, NaN and inf kept (``json_safe`` would write both as null); numpy scalars (a
    ``numpy.bool_`` flag) and arrays as their Python values."""
    return json.dumps(answers, indent=1, default=lambda o: o.tolist())


def _fingerprint() -> str:
    """What identity depends on besides the code: the numerical libraries and the machine."""
    return (f"numpy {np.__version__}, scipy {scipy.__version__}, {platform.machine()}, "
            f"{platform.python_implementation()}")


def _differences(now, ref, path="", out=None) -> list[str]:
    """Every place where ``now`` and ``ref`` (parsed JSON) differ: type, keys, length or value (NaN == NaN)."""
    out = [] if out is None else out
    if isinstance(ref, dict):
        if not isinstance(now, dict) or set(now) != set(ref):
            keys = set(now) ^ set(ref) if isinstance(now, dict) else "not a dict"
            out.append(f"{path}: keys differ ({keys})")
        else:
            for k in ref:
                _differences(now[k], ref[k], f"{path}/{k}", out)
    elif isinstance(ref, list):
        if not isinstance(now, list) or len(now) != len(ref):
            out.append(f"{path}: length {len(now) if isinstance(now, list) else now!r}, golden {len(ref)}")
        else:
            for i, (a, b) in enumerate(zip(now, ref)):
                _differences(a, b, f"{path}[{i}]", out)
    elif isinstance(ref, float) and isinstance(now, float) and math.isnan(ref) and math.isnan(now):
        pass
    elif type(now) is not type(ref) or now != ref:
        out.append(f"{path}: {now!r}, golden {ref!r}")
    return out


@pytest.fixture(scope="module")
def golden():
    data = json.loads(DATA.read_text())
    if data["fingerprint"] != _fingerprint():
        pytest.skip(f"golden answers recorded with {data['fingerprint']}, this is {_fingerprint()}: identity undefined")
    return data["answers"]


@pytest.fixture(scope="module")
def now(tmp_path_factory):
    """Every case's answer today, computed in a subprocess with one BLAS thread (as the file's were)."""
    out = tmp_path_factory.mktemp("golden") / "now.json"
    subprocess.run([sys.executable, __file__, "--compute", str(out)], check=True, env={**os.environ, **ONE_THREAD},
                   timeout=600)
    return json.loads(out.read_text())


@pytest.mark.parametrize("name", list(CASES))
def test_calibration_answer_is_identical_to_the_golden_answer(name, golden, now):
    wrong = _differences(now[name], golden[name], name)
    if wrong:
        pytest.fail(f"{len(wrong)} differences from the golden answer: " + "; ".join(wrong[:12]))


def test_the_golden_file_has_every_case(golden, now):
    """A case dropped from CASES or from the file would pass unnoticed without this."""
    assert set(golden) == set(now) == set(CASES)


def test_the_comparison_sees_a_changed_float():
    """The comparison itself can fail: one ulp in a nested list, a NaN against a number, a key dropped."""
    ref = {"a": [1.0, {"b": math.nan}], "c": 2}
    assert _differences(json.loads(json.dumps(ref)), ref) == []
    assert _differences({"a": [np.nextafter(1.0, 2.0), {"b": math.nan}], "c": 2}, ref)
    assert _differences({"a": [1.0, {"b": 0.0}], "c": 2}, ref)
    assert _differences({"a": [1.0, {"b": math.nan}]}, ref)
    assert _differences({"a": [1.0, {"b": math.nan}], "c": 2.0}, ref)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--compute"] and len(sys.argv) == 3:      # the test's subprocess
        Path(sys.argv[2]).write_text(_json(golden_answers()))
    elif sys.argv[1:] == ["--write"]:
        if os.environ.get("OPENBLAS_NUM_THREADS") != "1":
            os.execve(sys.executable, [sys.executable, *sys.argv], {**os.environ, **ONE_THREAD})
        DATA.parent.mkdir(exist_ok=True)
        DATA.write_text(_json({"fingerprint": _fingerprint(), "answers": golden_answers()}) + "\n")
        print(f"wrote {DATA} ({DATA.stat().st_size / 1024:.0f} KiB)")
    else:
        sys.exit("usage: test_calibration_golden.py --write   (regenerates tests/solver/data/calibration_golden.json)")
