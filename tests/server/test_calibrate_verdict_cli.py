"""The calibration's verdict where the user meets it: `cablelink calibrate` on the paper's experiment
(terminal and JSON), its `--model-floor-pct` option, the HTML report, `POST /api/calibrate`, bad input in
one line.

Moved from tests/solver/test_calibration_verdict.py (they test the command line, the API and the report).
The verdict's rules are tests/verdict_rules.py's, shared with that file.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from verdict_rules import check_verdict_rules

from cablelink.server.cli import main
from cablelink.solver.calibration import calibrate_manifest
from cablelink.solver.synthetic import generate_set

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "scenarios" / "tang2021-experiment.toml"


PAPER_MODEL = {"steel-nocable": [1.044648], "copper-nocable": [0.76152], "steel-cable": [2.724224, 6.935316],
               "copper-cable": [2.003453, 6.130329]}


PAPER_MEASURED = {"steel-nocable": [1.28], "copper-nocable": [0.87], "steel-cable": [2.42, 8.60],
                  "copper-cable": [1.71, 6.06]}


@pytest.mark.slow          # 7 s: the experiment calibrated twice
def test_experiment_not_explained(tmp_path, capsys):
    out = tmp_path / "exp.json"
    assert main(["calibrate", str(EXPERIMENT), "--json", str(out)]) == 0
    a = json.loads(out.read_text())
    err = np.concatenate([100 * (np.array(PAPER_MODEL[k]) - PAPER_MEASURED[k]) / np.array(PAPER_MEASURED[k])
                          for k in PAPER_MODEL])
    assert abs(a["error_before"]["rms_pct"] - math.sqrt(np.mean(err**2))) < 1e-3
    assert round(a["error_before"]["rms_pct"], 2) == 14.84
    assert a["explained"] is False and a["effect"] == "none" and a["parameters"] == {}
    assert a["headline"].startswith("not explained: the best candidate ")
    assert "% rms" in a["headline"] and "times the noise" in a["headline"]
    check_verdict_rules(a)
    # ranked by BIC; pretension the best single one, T0 about 1.08 N, leaving about 9.9 %
    scores = [c["score"] for c in a["candidates"][1:]]
    assert scores == sorted(scores)
    singles = [c for c in a["candidates"][1:] if "+" not in c["effect"] and not c["note"]]
    assert singles[0]["effect"] == "cable_pretension"
    assert abs(singles[0]["parameters"]["T0"] - 1.08) < 0.03
    assert 9.7 < singles[0]["rms_pct"] < 10.1
    # the residual of the headline's candidate, per record and mode, in units of its sigma
    for r in a["records"]:
        assert len(r["residual_sigma"]) == len(r["measured_hz"])
        sig = np.array(r["sigma_hz"])
        assert np.allclose((np.array(r["best_candidate_hz"]) - r["measured_hz"]) / sig, r["residual_sigma"])
    # what to measure next: predictions of at least two candidates, separated by several standard errors,
    # including a configuration the manifest does not have
    nxt = a["measure_next"]
    assert nxt and all(len(m["predictions_hz"]) >= 2 for m in nxt)
    assert nxt[0]["separation_sigma"] > 3
    assert any(m["kind"] == "configuration" for m in nxt)
    for m in nxt:
        vals = list(m["predictions_hz"].values())
        assert min(abs(x - y) for i, x in enumerate(vals) for y in vals[i + 1:]) / m["expected_se_hz"] == \
            pytest.approx(m["separation_sigma"])
    # the terminal says the same
    assert main(["calibrate", str(EXPERIMENT)]) == 0
    text = capsys.readouterr().out
    assert a["headline"] in text and "what to measure next" in text


@pytest.mark.slow          # 7 s: three calibrations
def test_model_floor_option_and_manifest_key(tmp_path):
    """A large floor makes the same residual consistent with the noise; CLI option > manifest key > default."""
    base = EXPERIMENT.read_text()
    (tmp_path / "m.toml").write_text("model_floor_pct = 30\n" + base)
    a = calibrate_manifest(tmp_path / "m.toml", confine=False)
    assert a["goodness_of_fit"]["floor_pct"] == 30 and a["model_floor_pct"] == 30
    default = calibrate_manifest(EXPERIMENT)
    assert default["goodness_of_fit"]["floor_pct"] == 0.05
    # the same best candidate, its chi2 smaller by the larger sigma
    assert a["explained"] and a["goodness_of_fit"]["chi2"] < default["goodness_of_fit"]["chi2"] / 10
    out = tmp_path / "a.json"
    assert main(["calibrate", str(tmp_path / "m.toml"), "--model-floor-pct", "0.5", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["model_floor_pct"] == 0.5


def test_html_report_has_verdict_candidates_and_profile(tmp_path):
    s = generate_set(tmp_path, "point_mass", seed=5, materials=("steel",))
    html = tmp_path / "r.html"
    out = tmp_path / "a.json"
    assert main(["calibrate", str(s.manifest), "--html", str(html), "--json", str(out)]) == 0
    a = json.loads(out.read_text())
    text = html.read_text()
    assert f'<p id="headline" class="ok">{a["headline"]}</p>' in text
    assert "<table id='candidates'>" in text and "where along the link" in text
    for c in a["candidates"]:
        assert f"<td>{c['effect']}</td>" in text


@pytest.mark.slow          # 7 s: the experiment over the API
def test_api_calibrate_verdict_and_floor():
    from fastapi.testclient import TestClient
    from cablelink.server.app import create_app
    with TestClient(create_app()) as client:
        manifest = EXPERIMENT.read_bytes()
        r = client.post("/api/calibrate", files=[("manifest", ("m.toml", manifest))], data={"model_floor_pct": "0.5"})
        assert r.status_code == 200, r.text
        a = r.json()
        assert a["explained"] is False and a["goodness_of_fit"]["floor_pct"] == 0.5
        assert a["headline"].startswith("not explained") and a["measure_next"]
        for bad in ("abc", "-1", "nan", "100"):
            r = client.post("/api/calibrate", files=[("manifest", ("m.toml", manifest))], data={"model_floor_pct": bad})
            assert r.status_code == 422, (bad, r.text)
            assert "model_floor_pct" in r.text
        for head, name in (("s_m = 0.7\nm_s = 0.01\n", "s_m"), ("m_s = -0.01\n", "m_s"), ("k_s = -1.0\n", "k_s")):
            bad = EXPERIMENT.read_text().replace('scenario = "tang2021-steel"\n',
                                                 'scenario = "tang2021-steel"\n[params]\n' + head)
            r = client.post("/api/calibrate", files=[("manifest", ("m.toml", bad.encode()))])
            assert r.status_code == 422 and name in r.text, r.text
        spec = client.get("/openapi.json").json()
        props = spec["components"]["schemas"]["CalibrateAnswer"]["properties"]
        assert {"explained", "headline", "goodness_of_fit", "measure_next", "best_candidate"} <= set(props)


BAD = [
    (["--model-floor-pct", "abc"], "", "--model-floor-pct: must be a number"),
    (["--model-floor-pct", "-0.1"], "", "--model-floor-pct: must be between 0 and 100"),
    ([], 'model_floor_pct = "big"\n', "m.toml:model_floor_pct: must be a number"),
    ([], "model_floor_pct = 150\n", "m.toml:model_floor_pct: must be between 0 and 100"),
    ([], "[params]\ns_m = 0.7\nm_s = 0.01\n", "s_m: must be within the link"),
    ([], "[params]\nm_s = -0.01\n", "m_s: must be >= 0"),
    ([], "[params]\nk_s = -1.0\n", "k_s: must be > 0"),
]


@pytest.mark.parametrize("args, head, message", BAD)
def test_bad_input_is_one_line(tmp_path, capsys, args, head, message):
    body = EXPERIMENT.read_text()
    if head.startswith("[params]"):
        body = body.replace('scenario = "tang2021-steel"\n', 'scenario = "tang2021-steel"\n' + head)
        head = ""
    (tmp_path / "m.toml").write_text(head + body)
    assert main(["calibrate", str(tmp_path / "m.toml"), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
