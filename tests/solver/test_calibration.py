"""Calibration on FE-generated data with a hidden effect, the malformed-input table, the paper's experiment.

The truth is what solver.synthetic kept out of the manifest (FE model, not the
exact solver the calibration fits with); the paper's model values are those
of tests/solver/data/reference-figures.md (four independent methods).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cablelink.solver.calibration import calibrate, calibrate_manifest, measured_records
from cablelink.solver.parameters import ParameterError
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import free_decay, generate_set, write_uff

from malformed_inputs import write_record

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "scenarios" / "tang2021-experiment.toml"

CASES = [(effect, seed) for effect in ("hub_compliance", "cable_pretension", "payload_offset") for seed in (11, 12, 13)]
CASES += [("payload_inertia", 21), ("cable_stiffness", 22)]


@pytest.mark.parametrize("effect, seed", CASES)
def test_hidden_effect_is_found(tmp_path, effect, seed):
    s = generate_set(tmp_path, effect, seed=seed)
    text = s.manifest.read_text()
    declared = {}
    for line in text.splitlines():
        if "=" in line:
            k, v = (x.strip() for x in line.split("=", 1))
            declared[k] = v
    for name, value in s.parameters.items():        # the effect's value stays out of the manifest
        if effect in ("payload_inertia", "cable_stiffness"):   # a misdeclared value: the manifest has the wrong one
            assert abs(float(declared[name]) / value - 1) > 0.1
        else:
            assert name not in declared
    answer = calibrate_manifest(s.manifest)
    assert answer["effect"] == effect, [(c["effect"], c["score"]) for c in answer["candidates"][:4]]
    for name, value in s.parameters.items():
        assert abs(answer["parameters"][name] / value - 1) < 0.05, (answer["parameters"], s.parameters)
        assert answer["uncertainty"][name] > 0
    assert answer["error_after"]["rms_pct"] < 0.2
    assert answer["error_before"]["rms_pct"] > answer["error_after"]["rms_pct"]


@pytest.mark.parametrize("seed", [31, 32, 33])
def test_clean_set_answers_none(tmp_path, seed):
    s = generate_set(tmp_path, "none", seed=seed)
    answer = calibrate_manifest(s.manifest)
    assert answer["effect"] == "none", [(c["effect"], c["chi2"]) for c in answer["candidates"][:4]]
    assert answer["parameters"] == {}
    assert answer["error_after"] == answer["error_before"]
    assert answer["error_after"]["rms_pct"] < 0.2


def test_uff_records_and_progress(tmp_path):
    s = generate_set(tmp_path, "hub_compliance", seed=41, uff=True, materials=("steel",))
    assert all(p.suffix == ".uff" for p in tmp_path.iterdir() if p.name != "manifest.toml")
    calls = []
    answer = calibrate_manifest(s.manifest, progress=lambda stage, frac: calls.append((stage, frac)))
    assert answer["effect"] == "hub_compliance"
    assert abs(answer["parameters"]["k_hub"] / s.parameters["k_hub"] - 1) < 0.05
    assert calls and calls[-1][1] == 1.0


def test_parameter_precedence(tmp_path):
    (tmp_path / "m.toml").write_text(
        'scenario = "tang2021-steel"\n[params]\nk = 1000\nmp = 0.02\n'
        '[[record]]\nname = "a"\nfrequencies_hz = [2.0]\ncables = true\n[record.params]\nk = 2000\n'
        '[[record]]\nname = "b"\nfrequencies_hz = [1.0]\ncables = false\n'
        '[[record]]\nname = "c"\nfrequencies_hz = [1.0]\n')
    m = load_manifest(tmp_path / "m.toml")
    a, b, c = m.records
    assert c.rig.cables      # from the scenario
    assert a.rig.k == 2000 and a.rig.mp == 0.02 and a.rig.EI == 0.1775
    assert b.rig.k == 1000 and b.rig.mp == 0.02 and not b.rig.cables


def test_confinement_is_an_api_switch(tmp_path):
    write_record(tmp_path)
    sub = tmp_path / "upload"
    sub.mkdir()
    m = sub / "m.toml"
    m.write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\nfile = "../r.csv"\ncables = false\n')
    with pytest.raises(ParameterError) as info:
        load_manifest(m)
    assert info.value.name == "m.toml:record[1].file"
    assert load_manifest(m, confine=False).records[0].has_samples
    # a symbolic link out of the folder is refused too
    (sub / "link.csv").symlink_to(tmp_path / "r.csv")
    m.write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\nfile = "link.csv"\ncables = false\n')
    with pytest.raises(ParameterError, match="leaves the manifest's folder"):
        load_manifest(m)


def test_uff_round_trip(tmp_path):
    from cablelink.solver.parameters import Rig
    from cablelink.solver.records import read_uff_record
    t, y, _ = free_decay(Rig(), duration=3.0, rng=2)
    write_uff(tmp_path / "x.uff", t, y)
    t2, y2 = read_uff_record(tmp_path / "x.uff")
    assert np.allclose(t2, t, atol=1e-9) and np.allclose(y2, y, rtol=1e-6, atol=1e-12)


def test_calibrate_function_on_lists():
    m = load_manifest(EXPERIMENT)
    recs = measured_records(m)
    a = calibrate(recs, ["cable_pretension"])
    assert [c["effect"] for c in a["candidates"]][:2] == ["none", "cable_pretension"]
    with pytest.raises(ParameterError):
        calibrate(recs, ["nonsense"])


@pytest.mark.slow                      # every pair fitted: 5.2 s
def test_two_hidden_effects_need_a_pair(tmp_path):
    """One effect is not enough (chi2 far above the noise), so a pair is tried and kept."""
    truth = {"k_hub": 1.5, "T0": 1.0}
    s = generate_set(tmp_path, "pair", seed=61, value=truth)
    answer = calibrate_manifest(s.manifest)
    assert set(answer["effect"].split("+")) == {"hub_compliance", "cable_pretension"}
    for name, value in truth.items():
        assert abs(answer["parameters"][name] / value - 1) < 0.05
    assert answer["error_after"]["rms_pct"] < 0.2
