"""`cablelink simulate` and `POST /api/simulate` take a rig with located effects (issue 22 item 3).

They used to answer the simulator's refusal; now they answer its run on the segmented link's modes,
the same run as :func:`solver.simulation.simulate` (the physics is checked against the FE time
integration in tests/solver/test_simulation_stations.py).
"""
from __future__ import annotations

import json

import numpy as np

from cablelink.server.cli import main
from cablelink.solver.scenario import load_scenario
from cablelink.solver.simulation import scenario_settings, simulate

POINT_MASS = {"m_s": 0.010, "s_m": 0.3}                     # 10 g at 0.5 L of the paper's steel link
HINGE = {"k_s": 2.0, "s_k": 0.18}


def reference_tip(scenario: str, changes: dict, duration: float, fs: float) -> np.ndarray:
    tables = load_scenario(scenario).tables
    manoeuvre, zeta = scenario_settings(tables)
    return simulate(load_scenario(scenario).rig.replace(**changes), duration=duration, fs=fs,
                    manoeuvre=manoeuvre, zeta=zeta).tip_m


def test_api_simulates_a_point_mass_and_a_hinge(client):
    changes = {**POINT_MASS, **HINGE}
    r = client.post("/api/simulate", json={"scenario": "tang2021-steel", "params": changes, "duration": 2.0,
                                            "fs": 100})
    assert r.status_code == 200, r.text
    tip = np.array(r.json()["tip_m"])
    ref = reference_tip("tang2021-steel", changes, 2.0, 100.0)
    uniform = reference_tip("tang2021-steel", {}, 2.0, 100.0)
    peak = np.max(np.abs(ref))
    assert np.max(np.abs(tip - ref)) < 1e-9 * peak
    assert np.max(np.abs(tip - uniform)) > 0.02 * peak        # the stations are in the run, not dropped


def test_cli_simulates_a_point_mass(tmp_path, capsys):
    out = tmp_path / "run.json"
    rc = main(["simulate", "--scenario", "tang2021-steel", "--duration", "1.5", "--fs", "200",
               "--set", f"m_s={POINT_MASS['m_s']}", "--set", f"s_m={POINT_MASS['s_m']}", "--json", str(out)])
    assert rc == 0, capsys.readouterr().err
    data = json.loads(out.read_text())
    assert data["params"]["m_s"] == POINT_MASS["m_s"] and data["params"]["s_m"] == POINT_MASS["s_m"]
    ref = reference_tip("tang2021-steel", POINT_MASS, 1.5, 200.0)
    assert np.max(np.abs(np.array(data["tip_m"]) - ref)) < 1e-9 * np.max(np.abs(ref))


def test_api_shapes_a_move_on_a_rig_with_a_point_mass(client):
    """The shaper is designed from the segmented link's frequencies, and its runs are simulated on them."""
    from cablelink.solver.frequencies import natural_frequencies

    r = client.post("/api/shape", json={"scenario": "tang2021-steel", "params": POINT_MASS, "duration": 2.0, "fs": 100})
    assert r.status_code == 200, r.text
    design = np.array(r.json()["design_frequencies_hz"])
    exact = natural_frequencies(load_scenario("tang2021-steel").rig.replace(**POINT_MASS), modes=design.size)
    assert np.allclose(design, exact, rtol=1e-9)
