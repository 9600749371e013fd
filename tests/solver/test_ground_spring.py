"""A new kind of station, a transverse spring to ground (issue 22, item 3: the kind added in a commit of its own).

``GroundSpring(s, k_g)`` [N/m] (solver/stations.py) against what the exact solver did not compute: the
independent FE model (its spring on the station node's deflection) at two meshes; the cables' tip spring of
Eq. 6 (a spring to ground at the tip is a tip spring); the clamped-pinned beam (an infinitely stiff spring at
the tip), approached at the rate 1/k_g; and the calibration library finding a hidden spring in FE frequencies.
"""
from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
from test_stations import assert_matches_converged_fe

from cablelink.solver.calibration import calibrate_manifest
from cablelink.solver.calibration.effects import AUTO_EFFECTS, EFFECTS
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.frequencies import natural_frequencies
from cablelink.solver.parameters import MATERIALS, PAPER_RIG, ParameterError, Rig, paper_cable_spring, paper_EI
from cablelink.solver.stations import GroundSpring, PointMass


@pytest.mark.parametrize("cables", [False, True])
def test_ground_spring_agrees_with_the_fe_model(cables):
    rig = PAPER_RIG.replace(cables=cables, stations=(GroundSpring(0.35, k_g=40.0),))
    assert_matches_converged_fe(rig)
    both = PAPER_RIG.replace(cables=cables, m_s=0.008, s_m=0.15,
                             stations=(GroundSpring(0.35, k_g=40.0), PointMass(0.42, m=0.005)))
    assert_matches_converged_fe(both)


def test_a_ground_spring_at_the_tip_is_the_cables_tip_spring():
    """Eq. 6: one taut cable (T0 = 0) is the tip spring k D^2/(D^2 + L^2) without compression."""
    spring = paper_cable_spring(PAPER_RIG)
    cabled = natural_frequencies(PAPER_RIG, 6)
    grounded = natural_frequencies(PAPER_RIG.replace(cables=False, stations=(GroundSpring(PAPER_RIG.L, k_g=spring),)), 6)
    np.testing.assert_allclose(grounded, cabled, rtol=1e-10)


def test_a_stiff_ground_spring_at_the_tip_pins_it_at_rate_one_over_k():
    """The clamped-pinned beam, beta_1 L = 3.926602312 (no payload, no cables), approached as 1/k_g."""
    rig = PAPER_RIG.replace(mp=0.0, Jp=0.0, cables=False)
    pinned = 3.926602312**2 / (2 * math.pi * rig.L**2) * math.sqrt(rig.EI / rig.rho)
    scaled = []
    for K in (1e5, 1e6):
        f1 = natural_frequencies(rig.replace(stations=(GroundSpring(rig.L, k_g=K * rig.EI / rig.L**3),)), 1)[0]
        assert f1 < pinned
        scaled.append(K * (1 - f1 / pinned))
    assert abs(scaled[1] / scaled[0] - 1) < 1e-3, scaled      # the error is c/K, the same c at both
    assert 0 < scaled[1] < 100


def test_ground_spring_fields_json_and_errors():
    rig = Rig.from_dict({"stations": [{"kind": "ground_spring", "s": 0.3, "k_g": 25.0}]})
    assert rig.stations == (GroundSpring(0.3, k_g=25.0),) and Rig.from_dict(rig.to_dict()) == rig
    with pytest.raises(ParameterError) as err:
        Rig.from_dict({"stations": [{"kind": "ground_spring", "s": 0.3, "k_g": -1.0}]})
    assert err.value.name == "stations[1].k_g"
    assert not PAPER_RIG.replace(stations=(GroundSpring(0.3),)).has_located_effects


def test_the_library_finds_a_hidden_ground_spring_in_fe_frequencies(tmp_path):
    """FE frequencies (120 elements) of four configurations with a 40 N/m spring at 0.35 m, listed with 0.05 %
    errors: ``ground_spring`` (in the library, chosen by name) recovers it."""
    truth = GroundSpring(0.35, k_g=40.0)
    records = []
    for material in ("steel", "copper"):
        for cables in (False, True):
            rig = PAPER_RIG.replace(EI=paper_EI(MATERIALS[material].E), cables=cables, stations=(truth,))
            fe = fe_frequencies(rig, 5, n_elements=120)
            freqs, errors = (", ".join(f"{x:.8g}" for x in values) for values in (fe, 5e-4 * fe))
            records.append(f'[[record]]\nname = "{material}-{cables}"\ncables = {str(cables).lower()}\n'
                           f"frequencies_hz = [{freqs}]\nfrequencies_se_hz = [{errors}]\n"
                           f"[record.params]\nEI = {rig.EI!r}\n")
    manifest = tmp_path / "manifest.toml"
    manifest.write_text(textwrap.dedent(f"""
        title = "a hidden spring to ground"
        [params]
        rho = {PAPER_RIG.rho}
        L = {PAPER_RIG.L}
        mp = {PAPER_RIG.mp}
        Jp = {PAPER_RIG.Jp}
        D = {PAPER_RIG.D}
        k = {PAPER_RIG.k}
    """) + "\n".join(records))
    assert "ground_spring" in EFFECTS and "ground_spring" not in AUTO_EFFECTS
    answer = calibrate_manifest(manifest, effects=["ground_spring"])
    assert answer["explained"] and answer["effect"] == "ground_spring", answer["headline"]
    found = [m["parameters"] for m in answer["minima"]
             if abs(m["parameters"]["k_g"] / truth.k_g - 1) < 0.05 and abs(m["parameters"]["s_g"] - truth.s) < 0.03]
    assert found, answer["minima"]
