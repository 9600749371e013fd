"""Calibration on FE-generated data with a hidden effect, the malformed-input table, the paper's experiment.

The truth is what solver.synthetic kept out of the manifest (FE model, not the
exact solver the calibration fits with); the paper's model values are those
of /work/shared/notes/reference-figures.md (four independent methods).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cablelink.server.cli import main
from cablelink.solver.calibration import calibrate, calibrate_manifest, measured_records
from cablelink.solver.parameters import ParameterError
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import free_decay, generate_set, write_csv, write_uff

ROOT = Path(__file__).resolve().parent.parent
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


def test_answer_matches_conventions(tmp_path):
    s = generate_set(tmp_path, "payload_offset", seed=51, materials=("copper",))
    out = tmp_path / "answer.json"
    html = tmp_path / "report.html"
    assert main(["calibrate", str(s.manifest), "--json", str(out), "--html", str(html)]) == 0
    a = json.loads(out.read_text())
    for key in ("effect", "parameters", "uncertainty", "error_before", "error_after", "records", "candidates"):
        assert key in a
    for key in ("rms_pct", "max_pct"):
        assert key in a["error_before"] and key in a["error_after"]
    for r in a["records"]:
        for key in ("name", "measured_hz", "damping_ratio", "model_hz", "calibrated_hz"):
            assert key in r
        assert len(r["measured_hz"]) == len(r["model_hz"]) == len(r["calibrated_hz"]) == len(r["damping_ratio"])
        err = 100 * (np.array(r["model_hz"]) - r["measured_hz"]) / np.array(r["measured_hz"])
        assert np.allclose(err, r["error_before_pct"])
    for c in a["candidates"]:
        for key in ("effect", "parameters", "rms_pct", "score"):
            assert key in c
    text = html.read_text()
    assert "plotly" in text.lower() and "<script src=" not in text and len(text) > 1_000_000
    assert not list(tmp_path.glob(".*.tmp"))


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


# --------------------------------------------------------------------------
# the paper's experiment

PAPER_MODEL = {"steel-nocable": [1.044648], "copper-nocable": [0.76152], "steel-cable": [2.724224, 6.935316],
               "copper-cable": [2.003453, 6.130329]}
PAPER_MEASURED = {"steel-nocable": [1.28], "copper-nocable": [0.87], "steel-cable": [2.42, 8.60],
                  "copper-cable": [1.71, 6.06]}


def test_experiment_runs(tmp_path, capsys):
    assert main(["calibrate", str(EXPERIMENT)]) == 0
    text = capsys.readouterr().out
    assert "steel-cable" in text and "candidates" in text
    out = tmp_path / "exp.json"
    assert main(["calibrate", str(EXPERIMENT), "--json", str(out)]) == 0
    a = json.loads(out.read_text())
    err = np.concatenate([100 * (np.array(PAPER_MODEL[k]) - PAPER_MEASURED[k]) / np.array(PAPER_MEASURED[k])
                          for k in PAPER_MODEL])
    assert abs(a["error_before"]["rms_pct"] - math.sqrt(np.mean(err**2))) < 1e-3
    assert abs(a["error_before"]["max_pct"] - np.max(np.abs(err))) < 1e-3
    for r in a["records"]:
        assert np.allclose(r["model_hz"], PAPER_MODEL[r["name"]], rtol=2e-6)
    assert a["error_after"]["rms_pct"] <= a["error_before"]["rms_pct"]


# --------------------------------------------------------------------------
# malformed input: exit 2, one line naming the file/line/key


def _record(tmp_path, name="r.csv", duration=6.0, fs=200.0):
    from cablelink.solver.parameters import Rig
    t, y, _ = free_decay(Rig(cables=False), duration=duration, fs=fs, rng=1)
    write_csv(tmp_path / name, t, y)
    return t, y


def _manifest(tmp_path, body, file='"r.csv"'):
    text = ('scenario = "tang2021-steel"\n[[record]]\nname = "r"\n'
            f'file = {file}\ncables = false\n' + body)
    (tmp_path / "m.toml").write_text(text)
    return tmp_path / "m.toml"


def _csv_lines(tmp_path):
    return (tmp_path / "r.csv").read_text().splitlines()


def _break(tmp_path, case):
    """Build the broken input of ``case``; return the manifest path and extra CLI args."""
    _record(tmp_path)
    lines = _csv_lines(tmp_path)
    extra = []
    if case == "missing file":
        m = _manifest(tmp_path, "", file='"nope.csv"')
    elif case == "unreadable file":
        (tmp_path / "bin.csv").write_bytes(b"\xff\xfe\x00\x81garbage\x00\x9f")
        m = _manifest(tmp_path, "", file='"bin.csv"')
    elif case == "missing column":
        (tmp_path / "r.csv").write_text("\n".join(["time_s,tip"] + lines[1:]) + "\n")
        m = _manifest(tmp_path, "")
    elif case == "non-monotonic time":
        a, b = lines[17], lines[18]
        lines[17], lines[18] = b, a
        (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
        m = _manifest(tmp_path, "")
    elif case == "uneven time":
        parts = lines[40].split(",")
        parts[0] = f"{float(parts[0]) + 0.002:.6f}"
        lines[40] = ",".join(parts)
        (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
        m = _manifest(tmp_path, "")
    elif case == "NaN line":
        parts = lines[25].split(",")
        parts[1] = "nan"
        lines[25] = ",".join(parts)
        (tmp_path / "r.csv").write_text("\n".join(lines) + "\n")
        m = _manifest(tmp_path, "")
    elif case == "short record":
        _record(tmp_path, duration=1.0)
        m = _manifest(tmp_path, "")
    elif case == "misspelt parameter":
        m = _manifest(tmp_path, "[record.params]\nEi = 0.2\n")
    elif case == "path leaves folder":
        sub = tmp_path / "upload"
        sub.mkdir()
        m = sub / "m.toml"
        m.write_text('scenario = "tang2021-steel"\n[[record]]\nname = "r"\nfile = "../r.csv"\ncables = false\n')
    elif case == "absolute path":
        m = _manifest(tmp_path, "", file=json.dumps(str(tmp_path / "r.csv")))
    elif case == "not uff 58":
        (tmp_path / "r.uff").write_text("    -1\n   151\nmodel\n    -1\n")
        m = _manifest(tmp_path, "", file='"r.uff"')
    elif case == "missing parameter":
        (tmp_path / "m.toml").write_text('[params]\nEI = 0.1775\n[[record]]\nname = "r"\nfile = "r.csv"\ncables = false\n')
        m = tmp_path / "m.toml"
    elif case == "unknown effect":
        m = _manifest(tmp_path, "")
        extra = ["--effects", "hub_complience"]
    elif case == "bad toml":
        (tmp_path / "m.toml").write_text("scenario = \n[[record]\n")
        m = tmp_path / "m.toml"
    else:
        raise AssertionError(case)
    return m, extra


MALFORMED = [
    ("missing file", "nope.csv: cannot be read: no such file"),
    ("unreadable file", "bin.csv: cannot be read: not a UTF-8 text file"),
    ("missing column", "r.csv:1: missing column tip_m"),
    ("non-monotonic time", "r.csv:19: time_s is not increasing"),
    ("uneven time", "r.csv:41: time_s is unevenly spaced"),
    ("NaN line", "r.csv:26: tip_m is nan (NaN or infinite)"),
    ("short record", "r.csv: record is 0.995 s long, shorter than two cycles of the lowest model frequency"),
    ("misspelt parameter", "m.toml:record[1].params.Ei: unknown parameter 'Ei' (did you mean EI?"),
    ("path leaves folder", "m.toml:record[1].file: '../r.csv' leaves the manifest's folder"),
    ("absolute path", "is an absolute path; record files must lie in the manifest's folder"),
    ("not uff 58", "r.uff: has no dataset 58"),
    ("missing parameter", "m.toml:record[1].params.rho: missing: no scenario"),
    ("unknown effect", "--effects: unknown effect 'hub_complience'"),
    ("bad toml", "m.toml: is not valid TOML"),
]


@pytest.mark.parametrize("case, message", MALFORMED, ids=[c for c, _ in MALFORMED])
def test_malformed_input(tmp_path, capsys, case, message):
    manifest, extra = _break(tmp_path, case)
    assert main(["calibrate", str(manifest), *extra]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("cablelink: error: ")
    assert message in lines[0], lines[0]
    assert "Traceback" not in err


def test_confinement_is_an_api_switch(tmp_path):
    _record(tmp_path)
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


def test_two_hidden_effects_need_a_pair(tmp_path):
    """One effect is not enough (chi2 far above the noise), so a pair is tried and kept."""
    truth = {"k_hub": 1.5, "T0": 1.0}
    s = generate_set(tmp_path, "pair", seed=61, value=truth)
    answer = calibrate_manifest(s.manifest)
    assert set(answer["effect"].split("+")) == {"hub_compliance", "cable_pretension"}
    for name, value in truth.items():
        assert abs(answer["parameters"][name] / value - 1) < 0.05
    assert answer["error_after"]["rms_pct"] < 0.2
