"""`cablelink calibrate` on FE-generated data and the paper's experiment: the JSON answer's keys, the
HTML report, the malformed-input table (exit 2, one line naming the file, line or key).

Moved from tests/solver/test_calibration.py (they test the command line, not the solver).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from cablelink.server.cli import main
from cablelink.solver.synthetic import generate_set

from malformed_inputs import MALFORMED, broken_input

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "scenarios" / "tang2021-experiment.toml"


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


PAPER_MODEL = {"steel-nocable": [1.044648], "copper-nocable": [0.76152], "steel-cable": [2.724224, 6.935316],
               "copper-cable": [2.003453, 6.130329]}


PAPER_MEASURED = {"steel-nocable": [1.28], "copper-nocable": [0.87], "steel-cable": [2.42, 8.60],
                  "copper-cable": [1.71, 6.06]}


@pytest.mark.slow          # 7 s: the paper's experiment calibrated twice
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


@pytest.mark.parametrize("case, message", MALFORMED, ids=[c for c, _ in MALFORMED])
def test_malformed_input(tmp_path, capsys, case, message):
    manifest, extra = broken_input(tmp_path, case)
    assert main(["calibrate", str(manifest), *extra]) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("cablelink: error: ")
    assert message in lines[0], lines[0]
    assert "Traceback" not in err
