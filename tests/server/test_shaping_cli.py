"""Input shaping where the user meets it: `cablelink simulate --shaper`, `cablelink shape`, `POST /api/shape`
and the 3D explorer's adapter (server.sim_adapter).

Moved from tests/solver/test_shaping.py (they test the command line, the API and the explorer's adapter).
"""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from cablelink.server.cli import main
from cablelink.solver.manoeuvre import Manoeuvre
from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.shaping import ShapedManoeuvre, design_shaper

STEEL = Rig()


@pytest.mark.parametrize("argv, name", [
    (["simulate", "--shaper", "ei", "--shaper-tolerance", "-5"], "shaper_tolerance"),
    (["simulate", "--shaper", "zvd", "--shaper-modes", "3", "--modes", "2"], "shaper_modes"),
    (["simulate", "--shaper", "zvd", "--shaper-modes", "2", "--duration", "1.2"], "duration"),
    (["shape", "--shaper", "ei", "--shaper-tolerance", "-1"], "shaper_tolerance"),
    (["shape", "--shaper-modes", "5"], "shaper_modes"),
    (["shape", "--shaper", "zvd", "--shaper-modes", "2", "--duration", "1.2"], "duration"),
])
def test_cli_bad_input_exit_2_one_line(argv, name, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"cablelink: error: {name}:")


def test_cli_simulate_with_a_shaper(tmp_path):
    out = tmp_path / "run.json"
    csv_path = tmp_path / "run.csv"
    assert main(["simulate", "--shaper", "zvd", "--shaper-modes", "2", "--zeta", "0.02", "--no-axial-softening",
                 "--duration", "6", "--fs", "200", "--csv", str(csv_path), "--json", str(out)]) == 0
    answer = json.loads(out.read_text())
    sh = answer["shaper"]
    assert sh["kind"] == "zvd" and sh["modes"] == 2 and len(sh["times_s"]) == 9
    ratio = answer["residual"]["shaped"]["tip_peak_m"] / answer["residual"]["unshaped"]["tip_peak_m"]
    assert ratio < 0.02
    rows = list(csv.DictReader(csv_path.open()))
    t = np.array([float(r["time_s"]) for r in rows])
    theta = np.array([float(r["theta_rad"]) for r in rows])
    man = ShapedManoeuvre(Manoeuvre(), design_shaper(STEEL, "zvd", 2, zeta=0.02))
    assert np.max(np.abs(theta - man.theta(t))) < 1e-9        # the CSV's theta is the shaped command
    assert np.max(np.abs(theta - Manoeuvre().theta(t))) > 0.1


def test_cli_shape_writes_csv_json_html(tmp_path):
    paths = {k: tmp_path / f"shape.{k}" for k in ("csv", "json", "html")}
    assert main(["shape", "--shaper", "zv,zvd,ei", "--shaper-modes", "1", "--modes", "4", "--duration", "4",
                 "--csv", str(paths["csv"]), "--json", str(paths["json"]), "--html", str(paths["html"])]) == 0
    answer = json.loads(paths["json"].read_text())
    assert [s["shaper"]["kind"] for s in answer["shapers"]] == ["zv", "zvd", "ei"]
    rows = list(csv.DictReader(paths["csv"].open()))
    assert len(rows) == 61 and set(rows[0]) >= {"delta_pct", "zv_residual_pct", "zvd_residual_pct", "ei_residual_pct"}
    at0 = [r for r in rows if abs(float(r["delta_pct"])) < 1e-9][0]
    # the robustness ordering of the literature at -30 %: ZV worst, then ZVD, EI best
    first = rows[0]
    assert float(first["zv_residual_pct"]) > float(first["zvd_residual_pct"]) > float(first["ei_residual_pct"])
    assert float(at0["zvd_residual_pct"]) < float(rows[0]["zvd_residual_pct"])
    text = paths["html"].read_text()
    assert "<script src=" not in text and "Plotly" in text        # plotly.js inlined: opens offline
    for title in ("Tip deflection", "Impulse sequences", "Sensitivity"):
        assert title in text


def test_api_shape():
    from fastapi.testclient import TestClient
    from cablelink.server.app import create_app

    with TestClient(create_app(viser_port=None)) as client:
        ok = client.post("/api/shape", json={"scenario": "tang2021-steel", "shapers": ["zvd"], "shaper_modes": 2,
                                             "zeta": 0.02, "duration": 4.0, "delta_num": 5})
        assert ok.status_code == 200, ok.text
        body = ok.json()
        assert body["shapers"][0]["shaper"]["kind"] == "zvd"
        assert len(body["sensitivity"]["delta_pct"]) == 5
        for payload, field in (({"shapers": ["ei"], "shaper_tolerance": -5}, "shaper_tolerance"),
                               ({"shapers": ["zvd"], "shaper_modes": 3, "modes": 2}, "shaper_modes"),
                               ({"shapers": ["zvd"], "shaper_modes": 2, "duration": 1.2}, "duration")):
            bad = client.post("/api/shape", json=payload)
            assert bad.status_code == 422, bad.text
            assert bad.json()["detail"][0]["field"] == field


def test_explorer_adapter_gives_both_runs_and_the_curve():
    """server.sim_adapter.shaped_runs / shaped_sensitivity: what the 3D explorer's shaper picker calls."""
    from cablelink.server.sim_adapter import shaped_runs, shaped_sensitivity

    runs = shaped_runs(STEEL, scenario="tang2021-steel", shaper="zvd", shaper_modes=2, duration=4.0, fs=200.0)
    assert runs.shaped.frame_v.shape == runs.unshaped.frame_v.shape and runs.shaped.frame_v.shape[0] > 100
    assert runs.shaper["kind"] == "zvd" and runs.time_penalty_s == pytest.approx(runs.shaper["duration_s"])
    shaped_theta = runs.shaped.frame_theta
    assert np.max(np.abs(shaped_theta - runs.unshaped.frame_theta)) > 0.1      # the shaped command differs
    assert runs.residual["ratio"]["tip_peak"] < 0.1
    curve = shaped_sensitivity(STEEL, scenario="tang2021-steel", shaper="zvd", shaper_modes=2,
                               deltas=np.array([-0.3, 0.0, 0.3]))
    assert len(curve["residual_pct"]) == 3
    assert curve["residual_pct"][1] < 0.3 * min(curve["residual_pct"][0], curve["residual_pct"][2])
    with pytest.raises(ParameterError) as err:
        shaped_runs(STEEL, shaper="zvd", shaper_modes=2, duration=1.0)
    assert err.value.name == "duration"
