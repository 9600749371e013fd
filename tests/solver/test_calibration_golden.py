"""Golden answers of the calibration: the split of solver/calibration.py into a package moves code, not numbers.

``tests/solver/data/calibration_golden.json`` holds the full JSON answers of
:func:`solver.calibration.calibrate_manifest` for six sets, computed by the code as it was before the split
(commit of this file). Every answer must come back with every key, list and non-float in place and every float
within the tolerances below. The sets cover every path of the calibration:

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

**Tolerances** (derived, then measured under eight kernel variants of numpy and OpenBLAS by
benchmarks/golden_kernels.py; docs/validation.md, "Golden guards on every machine"). Another CPU rounds
differently and the optimisers carry that to about 1e-7 (k_s 18.036112640 against 18.036109458); a change
of the code must still fail:

* exactly: keys, list lengths, strings, booleans (verdicts, flags), integers (counts, modes), None, NaN and inf;
* every float ``|now - golden| <= RTOL |golden| + ATOL``:

  - ``RTOL = 1e-5``. The smallest standard error of a fitted parameter in these answers is 1.65e-3 of its
    value (k_hub of the unmatched set), so RTOL is 165 times below a physical difference; the largest
    drift of a parameter under the kernel variants is 8.5e-7 (k_s of the paper's point_mass+hinge pair), of any
    other float 5.8e-6 (the standard error of a parameter pinned at a bound): RTOL is above both. A fitted
    parameter may also move by ``SE_FRACTION = 1e-3`` of its own standard error (a parameter the data hardly
    determine, the mirror set's point mass, m = 8.0 +- 6.6 g, moves 3.3e-6 of its value on other kernels).
  - ``RTOL_LOOSE = 1e-3`` for standard errors (``uncertainty``, ``*_se*``, ``sigma_hz``: a standard error is
    itself uncertain by ``1/sqrt(2 dof)``, 20 % or more), the identification's stabilisation diagram (the poles
    of over-ordered models, most of them spurious; measured 5.4e-5 on a damping ratio) and a located effect's
    scan ``profile`` (two Gauss-Newton steps per station, kept where they lower chi2: not converged, so roundoff
    moves it; measured 2.3e-5), and ``separation_sigma`` (how many standard errors two candidates' predictions
    of a measurement differ: a ratio of differences of nearly equal predictions, measured 4.1e-6 in the mirror
    set; it ranks what to measure next, where a thousandth of a standard error is no difference).
  - ``ATOL`` for the quantities that are zero for an exact fit, far below what the verdict could notice:
    1e-5 percentage points (``*_pct``; a thousandth of the listed frequencies' noise, 0.01 %), 1e-4 in units of
    the noise (``noise_ratio``, ``*_sigma``, chi2 and the scores: a residual of one standard error adds 1 to
    chi2), 1e-9 for p-values, 1e-12 s and 1e-6 us for the clock's jitter; else 0. The mirror set's fit is exact to its FE truth within
    roundoff (2.6e-7 % rms, 9e-6 standard errors, chi2 1e-10), measured on other kernels 6e-8 %, 2e-6, 6e-12.
* numbers printed in strings (the headline, the labels of ``predictions_hz``) within one unit of their last
  printed digit, or both below 1e-6 (an exact fit's residual, as above); the text around them exactly;
* ranked lists (``candidates``, ranked by score; ``measure_next``, by separation) matched by name: the golden
  order, except that neighbours whose ranking values agree within the tolerance may swap (two equal
  separations, 4.3546199526, come in either order).

One candidate is a roundoff branch and not compared beyond its name and parameter keys
(:data:`ROUNDOFF_BRANCHES`): in the paper's experiment the pair ``point_mass+link_density`` refines, from its
two best starts, to the bound s = 0 (m = 9.8e-6 kg, score 4280.7, the golden) with numpy's AVX2 kernels and to
m = 2.49 g at s = 0.279 m (score 4151.9) with AVX-512 or OpenBLAS's SkylakeX and Sandybridge kernels: two basins
of a three-parameter fit, not a tolerance. The verdict and the best candidate do not depend on it. The branch is
set aside wherever the answer lists it by name: among the ``candidates`` and in ``implausible`` (its rho_factor,
0.7727 in one basin, moves its place in that list too).

The guard is skipped only where numpy's or scipy's MAJOR version differs from the one the file records, and the
skip is listed in pytest's summary (tests/conftest.py): a skip is not a pass. Regenerate (one command) only for an
intended change of the numbers, or when a branch adds keys to the answer, and say which in the commit::

    .venv/bin/python tests/solver/test_calibration_golden.py --write
"""
from __future__ import annotations

import copy
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
import scipy

# every case is computed in one subprocess by the module's fixture (about 7 s of CPU, the cost of any one test
# here): the `slow` lane (make test), not make check
pytestmark = pytest.mark.slow

DATA = Path(__file__).resolve().parent / "data" / "calibration_golden.json"
ROOT = Path(__file__).resolve().parents[2]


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
    """The numerical libraries and the machine the file was written with (its versions decide a skip)."""
    return (f"numpy {np.__version__}, scipy {scipy.__version__}, {platform.machine()}, "
            f"{platform.python_implementation()}")


def major_version_change(recorded: str) -> str | None:
    """Why the golden file does not apply here (numpy's or scipy's MAJOR version differs from the one in the
    fingerprint ``recorded``), or None. Minor versions and CPUs are held to the tolerances."""
    versions = dict(part.split() for part in recorded.split(", ")[:2])
    changed = [f"{lib} {versions[lib]} -> {mod.__version__}" for lib, mod in (("numpy", np), ("scipy", scipy))
               if versions[lib].split(".")[0] != mod.__version__.split(".")[0]]
    return "; ".join(changed) or None


RTOL = 1e-5
RTOL_LOOSE = 1e-3
#: a fitted parameter may also move by this fraction of its own standard error
SE_FRACTION = 1e-3
#: ranked lists: list key -> (the name an item is matched by, the value it is ranked by; None: the list follows
#: another list's ranking and has no value of its own, so its order must be the golden one, the roundoff branch's
#: place aside: ``implausible`` lists the candidates outside the plausible ranges in the candidates' order)
RANKED = {"candidates": ("effect", "score"), "measure_next": ("what", "separation_sigma"),
          "implausible": ("effect", None)}
#: (set, candidate) pairs whose fit lands in one of two basins by roundoff (see the docstring)
ROUNDOFF_BRANCHES = {("tang2021_experiment", "point_mass+link_density")}
_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def _tolerance(key: str, path: str, ref: float) -> float:
    """|now - golden| allowed for the float ``ref`` under dict key ``key`` at ``path`` (docstring)."""
    loose = ("/uncertainty/" in path or "_se" in key or key == "sigma_hz" or "/stabilisation" in path
             or "/profile/" in path or key == "separation_sigma")
    if key.endswith("_pct"):
        atol = 1e-5
    elif key in ("chi2", "chi2_after", "chi2_before", "score", "bic", "aicc", "noise_ratio") or key.endswith("_sigma"):
        atol = 1e-4
    elif key == "p_value":
        atol = 1e-9
    elif key.endswith("_us"):
        atol = 1e-6
    elif key.endswith("_s"):
        atol = 1e-12
    else:
        atol = 0.0
    return (RTOL_LOOSE if loose else RTOL) * abs(ref) + atol


def _printed_unit(text: str) -> float:
    """One unit of the last printed digit of the number ``text`` ("4.572" -> 1e-3, "6.3e-08" -> 1e-9)."""
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.partition(".")[2])
    return 10.0 ** (int(exponent or 0) - decimals)


def text_differs(now: str, ref: str) -> bool:
    """Whether two strings differ beyond their printed numbers (each within one unit of its last printed digit,
    or both below 1e-6)."""
    if _NUMBER.sub("#", now) != _NUMBER.sub("#", ref):
        return True
    for a, b in zip(_NUMBER.findall(now), _NUMBER.findall(ref)):
        x, y = float(a), float(b)
        if not (abs(x - y) <= _printed_unit(b) * (1 + 1e-9) or max(abs(x), abs(y)) < 1e-6):
            return True
    return False


def _ranked_differences(now: list, ref: list, path: str, name_key: str, rank_key: str | None, out: list,
                        drift=None) -> None:
    """Items matched by ``name_key``; the order may differ only between items ranked alike by ``rank_key``
    (within tolerance; with ``rank_key`` None not at all). A roundoff branch's item may stand anywhere and is
    compared by its keys only."""
    names_now, names_ref = [c.get(name_key) for c in now], [c.get(name_key) for c in ref]
    if sorted(map(str, names_now)) != sorted(map(str, names_ref)) or len(set(map(str, names_ref))) != len(ref):
        out.append(f"{path}: items {sorted(set(map(str, names_now)) ^ set(map(str, names_ref)))} differ")
        return
    case = path.split("/")[0]
    by_name = {c[name_key]: c for c in ref}
    branch = {name for s, name in ROUNDOFF_BRANCHES if s == case}
    order_now = [n for n in names_now if n not in branch]
    order_ref = [n for n in names_ref if n not in branch]
    # the golden order cut into runs of neighbours ranked alike; each run must hold the same names in both
    start = 0
    for i in range(1, len(order_ref) + 1):
        if i == len(order_ref) or rank_key is None or \
                abs(by_name[order_ref[i]][rank_key] - by_name[order_ref[i - 1]][rank_key]) > \
                _tolerance(rank_key, path, by_name[order_ref[i]][rank_key]):
            if set(order_now[start:i]) != set(order_ref[start:i]):
                out.append(f"{path}: order differs beyond ties (at {start}: {order_now[start]!r}, "
                           f"golden {order_ref[start]!r})")
                break
            start = i
    for c in now:
        name = c[name_key]
        if name in branch:
            if set(c) != set(by_name[name]) or set(c.get("parameters", {})) != set(by_name[name].get("parameters", {})):
                out.append(f"{path}[{name}]: keys differ")
            continue
        differences(c, by_name[name], f"{path}[{name}]", out, drift)


def differences(now, ref, path="", out=None, drift=None, standard_errors=None) -> list[str]:
    """Every place where ``now`` and ``ref`` (parsed JSON) differ beyond the tolerances of the module docstring;
    ``drift`` (a list) collects ``(|now - ref| / tolerance, path)`` of every float that differs;
    ``standard_errors`` are those of the fitted parameters in ``ref`` (a fit's ``uncertainty``)."""
    out = [] if out is None else out
    key = path.rsplit("/", 1)[-1].split("[", 1)[0]
    if isinstance(ref, dict):
        if not isinstance(now, dict) or len(now) != len(ref):
            out.append(f"{path}: keys differ ({set(now) ^ set(ref) if isinstance(now, dict) else 'not a dict'})")
            return out
        pairs = [(k, k) for k in ref if k in now]
        if len(pairs) != len(ref):                  # keys that print numbers (labels): matched in order
            if any(text_differs(a, b) for a, b in zip(now, ref)):
                out.append(f"{path}: keys differ ({set(now) ^ set(ref)})")
                return out
            pairs = list(zip(now, ref))
        errors = ref.get("uncertainty") if isinstance(ref.get("uncertainty"), dict) else None
        for a, b in pairs:
            differences(now[a], ref[b], f"{path}/{b}", out, drift, errors if b == "parameters" else standard_errors)
    elif isinstance(ref, list):
        if not isinstance(now, list) or len(now) != len(ref):
            out.append(f"{path}: length {len(now) if isinstance(now, list) else now!r}, golden {len(ref)}")
        elif key in RANKED and all(isinstance(c, dict) for c in ref + now):
            _ranked_differences(now, ref, path, *RANKED[key], out, drift)
        else:
            for i, (a, b) in enumerate(zip(now, ref)):
                differences(a, b, f"{path}[{i}]", out, drift)
    elif isinstance(ref, float) and isinstance(now, float):
        if math.isnan(ref) or math.isinf(ref) or math.isnan(now) or math.isinf(now):
            if not (now == ref or (math.isnan(now) and math.isnan(ref))):
                out.append(f"{path}: {now!r}, golden {ref!r}")
        elif now != ref:
            tolerance = _tolerance(key, path, ref)
            se = (standard_errors or {}).get(key)
            if isinstance(se, float) and math.isfinite(se):
                tolerance = max(tolerance, SE_FRACTION * se)
            if drift is not None:
                drift.append((abs(now - ref) / tolerance if tolerance else math.inf, path))
            if abs(now - ref) > tolerance:
                out.append(f"{path}: {now!r}, golden {ref!r} (tolerance {tolerance:.2g})")
    elif isinstance(ref, str) and isinstance(now, str):
        if text_differs(now, ref):
            out.append(f"{path}: {now!r}, golden {ref!r}")
    elif type(now) is not type(ref) or now != ref:
        out.append(f"{path}: {now!r}, golden {ref!r}")
    return out


@pytest.fixture(scope="module")
def golden():
    data = json.loads(DATA.read_text())
    change = major_version_change(data["fingerprint"])
    if change:
        pytest.skip(f"golden answers recorded with {data['fingerprint']}; a major version differs here ({change}): "
                    "regenerate them (--write) after checking the physics tests")
    return data["answers"]


@pytest.fixture(scope="module")
def now(tmp_path_factory):
    """Every case's answer today, computed in a subprocess with one BLAS thread: not for identity (the tolerances
    cover threads) but for speed, OpenBLAS's threads cost more CPU than they save on these small matrices (11 s
    of CPU against 7 s). benchmarks/golden_kernels.py keeps the answers (CABLELINK_GOLDEN_OUTPUT_DIR)."""
    out = Path(os.environ.get("CABLELINK_GOLDEN_OUTPUT_DIR") or tmp_path_factory.mktemp("golden")) / "calibration.json"
    subprocess.run([sys.executable, __file__, "--compute", str(out)], check=True, timeout=600,
                   env={**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"})
    return json.loads(out.read_text())


@pytest.mark.parametrize("name", list(CASES))
def test_calibration_answer_matches_the_golden_answer(name, golden, now):
    wrong = differences(now[name], golden[name], name)
    if wrong:
        pytest.fail(f"{len(wrong)} differences from the golden answer: " + "; ".join(wrong[:12]))


def test_the_golden_file_has_every_case(golden, now):
    """A case dropped from CASES or from the file would pass unnoticed without this."""
    assert set(golden) == set(now) == set(CASES)


def _moved(answer: dict, path: list, change):
    """A deep copy of ``answer`` with the value at ``path`` (keys and indices) replaced by ``change(value)``."""
    moved = copy.deepcopy(answer)
    node = moved
    for step in path[:-1]:
        node = node[step]
    node[path[-1]] = change(node[path[-1]])
    return moved


def test_the_guard_fails_on_a_tenth_of_a_standard_error(golden):
    """The fitted hub spring of the in-library set moved by a tenth of its standard error (0.0018 of 4.572 N m/rad,
    3.9e-4 of it) fails; moved by ten times the largest kernel drift of a parameter (8.5e-6 of it) it passes."""
    ref = golden["hub_compliance_in_library"]
    assert differences(json.loads(json.dumps(ref)), ref) == []
    se = ref["uncertainty"]["k_hub"]
    assert differences(_moved(ref, ["parameters", "k_hub"], lambda v: v + 0.1 * se), ref)
    assert differences(_moved(ref, ["parameters", "k_hub"], lambda v: v * (1 + 8.5e-6)), ref) == []
    # a standard error 1 % off fails, 1e-4 off passes; a residual 1e-4 % larger (a hundredth of the listed noise)
    # fails, 1e-6 % passes
    assert differences(_moved(ref, ["uncertainty", "k_hub"], lambda v: v * 1.01), ref)
    assert differences(_moved(ref, ["uncertainty", "k_hub"], lambda v: v * (1 + 1e-4)), ref) == []
    assert differences(_moved(ref, ["error_after", "rms_pct"], lambda v: v + 1e-4), ref)
    assert differences(_moved(ref, ["error_after", "rms_pct"], lambda v: v + 1e-6), ref) == []


def test_the_guard_fails_on_every_non_float_change(golden):
    """A verdict, a count, a string, a key, a length, a NaN: each changed fails; the order of two candidates
    that do not tie fails, of two measurements that tie passes."""
    ref = golden["tang2021_experiment"]
    for path, change in ((["explained"], lambda v: not v), (["n_modes"], lambda v: v + 1),
                         (["effect"], lambda v: v + "+hub_compliance"), (["candidates", 0, "note"], lambda v: v + "x"),
                         (["records", 0, "material"], lambda v: "copper" if v != "copper" else "steel"),
                         (["candidates"], lambda v: v[:-1]), (["candidates"], lambda v: [v[1], v[0], *v[2:]]),
                         (["records", 0, "model_hz"], lambda v: [math.nan, *v[1:]])):
        assert differences(_moved(ref, path, change), ref), path
    assert differences(_moved(ref, ["measure_next"], lambda v: [v[0], v[1], v[3], v[2], *v[4:]]), ref) == []
    assert differences(_moved(ref, ["headline"], lambda v: v.replace("8.02 %", "8.03 %")), ref) == []
    assert differences(_moved(ref, ["headline"], lambda v: v.replace("8.02 %", "8.04 %")), ref)
    assert ref["headline"].count("8.02 %") == 1


def test_the_roundoff_branch_is_set_aside_in_the_implausible_list(golden):
    """The branch's entry in ``implausible`` may move and change its reason (its other basin: rho_factor 0.7727
    -> another value, a place further up, as under AVX-512 with OpenBLAS's Sandybridge kernels); any other entry
    moved, reworded or dropped fails."""
    case = "tang2021_experiment"
    ref = golden[case]
    names = [c["effect"] for c in ref["implausible"]]
    branch = names.index("point_mass+link_density")

    def branch_moved(items):
        items = list(items)
        entry = dict(items.pop(branch), reason="rho_factor = 0.8112 outside 0.9031-1.103 (another basin)")
        return [entry, *items]
    assert differences(_moved(ref, ["implausible"], branch_moved), ref, case) == []
    others = [i for i in range(len(names)) if i != branch]
    a, b = others[0], others[1]
    assert differences(_moved(ref, ["implausible"], lambda v: [*v[:a], v[b], v[a], *v[b + 1:]]), ref, case)
    assert differences(_moved(ref, ["implausible", a, "reason"], lambda v: v.replace("outside", "inside")), ref, case)
    assert differences(_moved(ref, ["implausible"], lambda v: [c for c in v if c is not v[a]]), ref, case)


def test_printed_numbers_compared_by_their_last_digit():
    assert not text_differs("k_hub = 4.573 leaves 0.0584 %", "k_hub = 4.572 leaves 0.0584 %")
    assert text_differs("k_hub = 4.574", "k_hub = 4.572") and text_differs("k_s = 4.572", "k_hub = 4.572")
    assert not text_differs("6.33e-08 % rms, chi2 = 6.16e-12", "2.55e-07 % rms, chi2 = 1e-10")
    assert _printed_unit("6.3e-08") == pytest.approx(1e-9) and _printed_unit("12") == 1.0


if __name__ == "__main__":
    if sys.argv[1:2] == ["--compute"] and len(sys.argv) == 3:
        Path(sys.argv[2]).write_text(_json(golden_answers()))
    elif sys.argv[1:] == ["--write"]:
        DATA.parent.mkdir(exist_ok=True)
        DATA.write_text(_json({"fingerprint": _fingerprint(), "answers": golden_answers()}) + "\n")
        print(f"wrote {DATA} ({DATA.stat().st_size / 1024:.0f} KiB)")
    else:
        sys.exit("usage: test_calibration_golden.py --write   (regenerates tests/solver/data/calibration_golden.json)")
