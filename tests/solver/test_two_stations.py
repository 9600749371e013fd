"""Two stations in the calibration library (issue 22, item 3): "two point masses" and "a point mass and a hinge".

The truth is the FE model (solver/fem.py via solver/synthetic.py's free decays, identified from the records as a
measurement would be), never the exact frequency equation the calibration fits with. What must hold: the issue's
two point masses (8 g at 0.25 L and 5 g at 0.7 L) found by ``cablelink calibrate``, masses within 15 %, stations
within 0.05 L (or among the reported mirror minima); a point mass and a hinge found as such; one point mass
still found as one (no second station where the data need none).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cablelink.server.cli import main
from cablelink.solver.calibration import calibrate_manifest
from cablelink.solver.calibration.effects import EFFECTS, SECOND_STATIONS
from cablelink.solver.calibration.fit import Fit
from cablelink.solver.calibration.pairs import Combined, two_station_pairs
from cablelink.solver.synthetic import generate_set


def _stations_of(parameters: dict) -> list[tuple[float, float]]:
    """(mass, station) of each point mass of a two-point-mass answer's parameters."""
    return [(parameters["m_s"], parameters["s_m"]), (parameters["m_s2"], parameters["s_m2"])]


def _found(truth: list, minimum: dict, L: float) -> bool:
    """Every true (mass, station) matched by one of the minimum's two point masses (either order: the two are of
    one kind): mass within 15 %, station within 0.05 L."""
    got = _stations_of(minimum["parameters"])
    for order in (got, got[::-1]):
        if all(abs(m - mt) <= 0.15 * mt and abs(s - st) <= 0.05 * L for (m, s), (mt, st) in zip(order, truth)):
            return True
    return False


@pytest.mark.slow
def test_two_point_masses_are_found_by_cablelink_calibrate(tmp_path):
    s = generate_set(tmp_path / "set", "two_point_masses", seed=7)
    L = s.records[0][1].L
    truth = [(s.parameters["m_s"], s.parameters["s_m"]), (s.parameters["stations"][0].m, s.parameters["stations"][0].s)]
    assert truth == [(0.008, 0.25 * L), (0.005, 0.7 * L)]
    out = tmp_path / "answer.json"
    assert main(["calibrate", str(s.manifest), "--json", str(out)]) == 0
    answer = json.loads(out.read_text())
    assert answer["explained"] and answer["effect"] == "point_mass+point_mass_2", answer["headline"]
    assert answer["minima"], "the two-station answer lists its minima"
    assert any(_found(truth, m, L) for m in answer["minima"]), answer["minima"]
    assert answer["station_ambiguous"] == (len(answer["minima"]) > 1)
    # the single point mass alone does not explain two
    single = next(c for c in answer["candidates"] if c["effect"] == "point_mass")
    assert not single["explained"]


@pytest.mark.slow
def test_a_point_mass_and_a_hinge_are_found_as_such(tmp_path):
    truth = {"m_s": 0.008, "s_m": 0.2, "k_s": 12.0, "s_k": 0.4}
    s = generate_set(tmp_path, "point_mass+hinge", seed=11, value=truth)
    L = s.records[0][1].L
    answer = calibrate_manifest(s.manifest)
    assert answer["explained"] and answer["effect"] == "point_mass+hinge", answer["headline"]
    ok = [m["parameters"] for m in answer["minima"]
          if abs(m["parameters"]["m_s"] / truth["m_s"] - 1) <= 0.15 and abs(m["parameters"]["s_m"] - truth["s_m"]) <= 0.05 * L
          and abs(m["parameters"]["k_s"] / truth["k_s"] - 1) <= 0.15 and abs(m["parameters"]["s_k"] - truth["s_k"]) <= 0.05 * L]
    assert ok, answer["minima"]


@pytest.mark.slow
def test_one_point_mass_is_still_found_as_one(tmp_path):
    s = generate_set(tmp_path, "point_mass", seed=5)
    answer = calibrate_manifest(s.manifest)
    assert answer["explained"] and answer["effect"] == "point_mass", answer["headline"]
    assert not any("_2" in c["effect"] for c in answer["candidates"])
    m = answer["parameters"]
    assert abs(m["m"] / s.parameters["m_s"] - 1) <= 0.15 and abs(m["s"] - s.parameters["s_m"]) <= 0.05 * s.records[0][1].L


def _fit(effect, chi2, n=20, p=2):
    return Fit(effect.name, effect.params, {}, np.zeros(p), chi2, n, p, [], [], {}, effect=effect)


def test_two_station_pairs_only_where_the_data_point_to_a_located_effect_left_unexplained():
    pm, hinge, hub = EFFECTS["point_mass"], EFFECTS["hinge"], EFFECTS["hub_compliance"]
    unexplained, consistent = 1e3, 5.0          # chi2 for 18 dof: p ~ 0 and p ~ 1
    singles = [_fit(pm, unexplained), _fit(hub, 2e3, p=1), _fit(hinge, 3e3)]
    pairs = two_station_pairs(singles, 20)
    assert [c.name for c in pairs] == ["point_mass+point_mass_2", "point_mass+hinge"]
    assert pairs[0].effects[1] is SECOND_STATIONS["point_mass"]
    holding, plain = (_fit(Combined([pm, hub]), 500.0, p=3), _fit(Combined([hub, EFFECTS["link_stiffness"]]), 400.0))
    assert len(two_station_pairs(singles, 20, [holding])) == 2      # the best pair holds the point mass
    assert two_station_pairs(singles, 20, [holding, plain]) == []   # the best pair is of plain effects
    assert two_station_pairs(singles, 20, [_fit(Combined([pm, hub]), consistent, p=3)]) == []   # a pair explains
    assert two_station_pairs([_fit(pm, consistent), _fit(hinge, 3e3)], 20) == []           # explained: one is enough
    assert two_station_pairs([_fit(hub, unexplained, p=1), _fit(pm, 2e3)], 20) == []      # the best is not located
    assert two_station_pairs([_fit(pm, unexplained, n=4)], 4) == []                        # 4 parameters, 4 components


def test_a_second_station_goes_into_the_rigs_stations():
    from cablelink.solver.parameters import PAPER_RIG
    from cablelink.solver.stations import PointMass

    second = SECOND_STATIONS["point_mass"]
    rig = second.apply(PAPER_RIG.replace(m_s=0.008, s_m=0.15), {"m_s2": 0.005, "s_m2": 0.42}, None)
    assert rig.stations == (PointMass(0.42, m=0.005),) and rig.m_s == 0.008
    assert second.params == ("m_s2", "s_m2") and math.isclose(second.to_phys(np.log([0.005, 1.0]), None)["m_s2"], 0.005)
