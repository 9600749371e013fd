"""Issue 23, item 3: components matched to model modes in order, at the record's common ratio, a component off
that ratio by more than the others' spread left unmatched with its reason.

The assignment is checked against an exhaustive enumeration of every order-preserving assignment (not the
dynamic programme's recursion), and the calibration on listed frequencies made by the FE model
(:func:`solver.fem.fe_frequencies`, not the exact solver the calibration fits with) with a spurious line, a
missing mode and an extra one.
"""
from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from cablelink.server.cli import main
from cablelink.solver.calibration import calibrate_manifest, match_modes
from cablelink.solver.calibration.matching import (MATCH_TOL, OUTLIER_FLOOR, assign, monotone_assignment)
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.frequencies import natural_frequencies
from cablelink.solver.parameters import Rig


def _brute_force(d, shift, tol):
    """The least cost of every order-preserving partial assignment, by enumeration (no recursion shared)."""
    n, m = d.shape
    best = math.inf
    for k in range(0, min(n, m) + 1):
        for rows in itertools.combinations(range(n), k):
            for cols in itertools.combinations(range(m), k):
                cost = [abs(d[i, j] - shift) for i, j in zip(rows, cols)]
                if any(c > tol for c in cost):
                    continue
                best = min(best, sum(cost) + tol * (n - k))
    return best


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.5, 500.0), min_size=1, max_size=5, unique=True),
       st.lists(st.floats(0.5, 500.0), min_size=1, max_size=5, unique=True),
       st.floats(-0.4, 0.4))
def test_monotone_assignment_is_the_least_cost_order_preserving_one(measured, model, shift):
    f, F = np.sort(measured), np.sort(model)
    d = np.log(f[:, None] / F[None, :])
    j, total = monotone_assignment(d, shift)
    matched = j[j >= 0]
    assert np.all(np.diff(matched) > 0)                          # order kept, one-to-one
    cost = sum(abs(d[i, j[i]] - shift) for i in np.flatnonzero(j >= 0)) + MATCH_TOL * np.sum(j < 0)
    assert cost == pytest.approx(total, abs=1e-12)               # the reported cost is the assignment's
    assert total == pytest.approx(_brute_force(d, shift, MATCH_TOL), abs=1e-12)


def test_a_component_never_skips_a_mode_for_a_farther_one():
    """Measured modes all 20 % above the model: the fifth component (687.7 Hz) belongs to the model's 573 Hz
    (20 % below it, like the others) although 784 Hz is nearer in plain log; Hungarian on |ln f/F| takes 784."""
    model = np.array([8.0, 50.0, 140.0, 275.0, 573.0, 784.0])
    measured = np.append(1.2 * model[:4], 687.7)
    assert match_modes(measured, model, MATCH_TOL).tolist() == [0, 1, 2, 3, 5]     # the old pairing skips mode 5
    a = assign(measured, model)
    assert a.modes.tolist() == [0, 1, 2, 3, 4]
    assert math.exp(a.shift) == pytest.approx(1.2, rel=1e-9)


def test_a_component_off_the_common_ratio_is_unmatched_with_its_reason():
    """The issue's record: 118.6 Hz against a 169 Hz model mode (-30 %) while every other mode agrees within 1-3 %."""
    model = np.array([10.0, 62.0, 169.0, 330.0, 545.0])
    measured = np.array([10.1, 63.0, 118.6, 337.0, 551.0])
    assert match_modes(measured, model, MATCH_TOL).tolist() == [0, 1, 2, 3, 4]     # the old pairing: +42 %
    a = assign(measured, model)
    assert a.modes.tolist() == [0, 1, -1, 3, 4]
    assert "off the common ratio" in a.reasons[2] and "169" in a.reasons[2]
    # the same component within the floor of the others' ratio stays matched (the rule is a threshold, not
    # a preference): 20 % off
    assert assign(np.array([10.1, 63.0, 169.0 * 1.01 / 1.2, 337.0, 551.0]), model).modes.tolist() == [0, 1, 2, 3, 4]


def test_two_modes_have_no_spread_and_keep_the_tolerance():
    """A record of two modes 30 % apart in ratio (the paper's cable records: +12.6 % and -19.4 %): no spread of
    'the others' to judge by, both matched."""
    a = assign(np.array([2.42, 8.60]), np.array([2.724224, 6.935316, 14.378]))
    assert a.modes.tolist() == [0, 1] and a.scale is not None


def _list_manifest(path, records):
    lines = ['scenario = "tang2021-steel"']
    for name, cables, f in records:
        f = [float(x) for x in f]
        lines += ["[[record]]", f'name = "{name}"', f"frequencies_hz = {f}",
                  f"frequencies_se_hz = {[x * 1e-4 for x in f]}", f"cables = {'true' if cables else 'false'}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def _truth(cables, k_hub=5.0):
    """An FE truth with a hub spring the manifest does not declare (k_hub = 5 N m/rad: every mode 2-8 % low)."""
    return fe_frequencies(Rig(cables=cables).replace(k_hub=k_hub), 5, n_elements=120)


def _rms_error(measured_by_record):
    """The declared model's rms error [%] over the given (cables, frequencies, model modes 0-based)."""
    err = []
    for cables, f, modes in measured_by_record:
        model = natural_frequencies(Rig(cables=cables), 8)
        err += [100 * (model[j] - x) / x for x, j in zip(f, modes)]
    return math.sqrt(np.mean(np.square(err)))


@pytest.mark.parametrize("case", ["spurious_40pct", "missing_mode", "extra_between"])
def test_calibrate_with_a_spurious_line_a_missing_and_an_extra_mode(tmp_path, case):
    """FE truths with a hub spring missing; the no-cable record altered as the case says. The answer is the
    one without the alteration (hub_compliance, explained), the error before that of the true pairs."""
    nocable, cable = _truth(False), _truth(True)
    if case == "spurious_40pct":       # mode 3 not identified, a line 40 % above it instead (torsion, a harmonic)
        f = np.array([nocable[0], nocable[1], 1.4 * nocable[2], nocable[3], nocable[4]])
        true_modes, spurious = [0, 1, 3, 4], 1.4 * nocable[2]
    elif case == "missing_mode":       # mode 2 not identified
        f = np.delete(nocable, 1)
        true_modes, spurious = [0, 2, 3, 4], None
    else:                              # an extra line between modes 3 and 4 (their geometric mean)
        f = np.sort(np.append(nocable, math.sqrt(nocable[2] * nocable[3])))
        true_modes, spurious = [0, 1, 2, 3, 4], math.sqrt(nocable[2] * nocable[3])
    kept = [x for x in f if spurious is None or x != spurious]
    m = _list_manifest(tmp_path / "m.toml", [("nocable", False, f), ("cable", True, cable)])
    out = tmp_path / "a.json"
    assert main(["calibrate", str(m), "--effects", "hub_compliance,link_stiffness", "--json", str(out)]) == 0
    a = json.loads(out.read_text())
    rec = a["records"][0]
    modes = iter(true_modes)
    assert rec["model_mode"] == [None if x == spurious else next(modes) + 1 for x in f]
    if spurious is not None:
        assert rec["unmatched_hz"] == [pytest.approx(spurious)]
        (u,) = rec["matching"]["unmatched"]
        assert u["frequency_hz"] == pytest.approx(spurious) and u["reason"]
    else:
        assert rec["unmatched_hz"] == [] and rec["matching"]["unmatched"] == []
    # the common ratio: the hub spring lowers every mode by 2-8 %, the spread of the others is stated
    assert 0.9 < rec["matching"]["common_ratio"] < 1.0 and rec["matching"]["scale_log"] > 0
    assert rec["matching"]["outlier_floor_log"] == OUTLIER_FLOOR
    expected = _rms_error([(False, kept, true_modes), (True, cable, range(5))])
    assert a["error_before"]["rms_pct"] == pytest.approx(expected, rel=1e-9)
    assert a["effect"] == "hub_compliance" and a["explained"], a["headline"]
    assert a["parameters"]["k_hub"] == pytest.approx(5.0, rel=2e-3)


def test_the_old_pairing_would_inflate_the_error_before(tmp_path):
    """The spurious line 40 % off as the fixed factor 1.5 paired it: the error before is far above the true
    pairs' (the issue's 11.9 % instead of about 1 %), which the new matching reports. A stiff hub spring
    (40 N m/rad) leaves the true pairs 0.5-3 % off, as the issue's record."""
    nocable = _truth(False, k_hub=40.0)
    f = np.array([nocable[0], nocable[1], 1.4 * nocable[2], nocable[3], nocable[4]])
    model = natural_frequencies(Rig(cables=False), 8)
    old = match_modes(f, model, MATCH_TOL)
    assert old.tolist() == [0, 1, 2, 3, 4]
    old_rms = math.sqrt(np.mean(np.square(100 * (model[old] - f) / f)))
    new_rms = _rms_error([(False, np.delete(f, 2), [0, 1, 3, 4])])
    assert old_rms > 8 * new_rms and new_rms < 2.0, (old_rms, new_rms)
    m = _list_manifest(tmp_path / "m.toml", [("nocable", False, f)])
    a = calibrate_manifest(m, effects=["hub_compliance"])
    assert a["error_before"]["rms_pct"] == pytest.approx(new_rms, rel=1e-9)


def test_a_recorded_spurious_line_40pct_off_through_the_command_line(tmp_path, capsys):
    """A synthetic laser record (FE modes of a rig with a hub spring the manifest lacks) whose mode 3 is not
    excited and which carries a decaying line 40 % above it instead: identified, the line is unmatched with
    its reason, the hub spring found; the error before is that of the true modes."""
    from cablelink.solver.synthetic import free_decay, instrument_record, write_csv

    truth = Rig(cables=False).replace(k_hub=5.0)
    _, _, info = free_decay(truth, duration=12.0, fs=200.0, rng=3)
    f = np.array(info["frequencies_hz"], float)
    f[2] *= 1.4
    stamps, y, _ = instrument_record({**info, "frequencies_hz": f}, duration=12.0, fs=200.0, rng=3)
    write_csv(tmp_path / "r.csv", stamps, y)
    (tmp_path / "m.toml").write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\nfile = "r.csv"\n'
                                     "cables = false\n")
    out = tmp_path / "a.json"
    assert main(["calibrate", str(tmp_path / "m.toml"), "--effects", "hub_compliance", "--json", str(out)]) == 0
    a = json.loads(out.read_text())
    (rec,) = a["records"]
    spurious = [x for x in rec["measured_hz"] if abs(x / f[2] - 1) < 0.01]
    assert len(spurious) == 1 and rec["unmatched_hz"] == spurious
    assert "off the common ratio" in rec["matching"]["unmatched"][0]["reason"]
    kept = [(x, j - 1) for x, j in zip(rec["measured_hz"], rec["model_mode"]) if j is not None]
    assert [j for _, j in kept] == [k for k in (0, 1, 3, 4) if any(abs(x / f[k] - 1) < 0.01 for x, _ in kept)]
    model = natural_frequencies(Rig(cables=False), 8)
    expected = math.sqrt(np.mean([(100 * (model[j] - x) / x) ** 2 for x, j in kept]))
    assert a["error_before"]["rms_pct"] == pytest.approx(expected, rel=1e-9)
    assert a["effect"] == "hub_compliance" and abs(a["parameters"]["k_hub"] / 5.0 - 1) < 0.01
    text = capsys.readouterr().out
    assert f"r {spurious[0]:.4f} Hz: +" in text and "off the common ratio" in text
