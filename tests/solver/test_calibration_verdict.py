"""Issue 11 (and issue 14, item 4): the calibration's verdict, located effects, unmatched components,
what to measure next, bad input.

The truth is never the exact solver the calibration fits with: FE records
(:mod:`solver.synthetic`, :func:`solver.fem.fe_frequencies`) with effects the
manifest does not declare, some of them outside the calibration's library
(a tapered link, a weak band: FE layouts the exact solver cannot even
represent); the paper's experiment is its published frequencies against its
published model values (tests/solver/data/reference-figures.md).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from verdict_rules import check_verdict_rules

from cablelink.solver.calibration import calibrate, calibrate_manifest, match_modes, measured_records
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import generate_set

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "scenarios" / "tang2021-experiment.toml"


# --------------------------------------------------------------------------
# effects outside the library: never an explanation


@pytest.mark.parametrize("effect, seed", [("tapered_link", 7), ("weak_band", 7),
                                          # 5.3 s of CPU on 2 quiet cores, 2026-12-24
                                          pytest.param("hub_compliance+tapered_link", 8, marks=pytest.mark.slow)])
def test_outside_library_is_not_explained(tmp_path, effect, seed):
    s = generate_set(tmp_path, effect, seed=seed)
    text = s.manifest.read_text()
    for name in s.parameters:
        assert name not in text
    a = calibrate_manifest(s.manifest)
    assert a["explained"] is False, a["headline"]
    assert a["effect"] == "none" and a["parameters"] == {} and a["error_after"] == a["error_before"]
    assert a["headline"].startswith("not explained: the best candidate ")
    assert a["best_candidate"]["noise_ratio"] > 10
    assert not any(c["explained"] for c in a["candidates"])
    assert a["measure_next"]
    check_verdict_rules(a)


# --------------------------------------------------------------------------
# located effects in the library: found


@pytest.mark.parametrize("effect, seed", [("point_mass", 5), ("point_mass", 9), ("hinge", 6), ("hinge", 10)])
def test_located_effect_is_found(tmp_path, effect, seed):
    s = generate_set(tmp_path, effect, seed=seed)
    a = calibrate_manifest(s.manifest)
    assert a["effect"] == effect and a["explained"], a["headline"]
    check_verdict_rules(a)
    # the truth in the Rig's fields, the answer in docs/conventions.md's names (m, s; k_s, s)
    (amp, true_amp), (station, true_station) = ((("m", "m_s"), ("s", "s_m")) if effect == "point_mass"
                                                else (("k_s", "k_s"), ("s", "s_k")))
    assert set(a["parameters"]) == {amp, station} and set(a["uncertainty"]) == {amp, station}
    L = s.records[0][1].L
    assert abs(a["parameters"][amp] / s.parameters[true_amp] - 1) < 0.15
    stations = [m["parameters"][station] for m in a["minima"]]
    assert min(abs(x - s.parameters[true_station]) for x in stations) < 0.05 * L
    cand = next(c for c in a["candidates"] if c["effect"] == effect)
    prof = cand["profile"]
    assert len(prof["stations_m"]) == len(prof["chi2"]) > 20
    assert prof["stations_m"][-1] == pytest.approx(L)
    # the profile's lowest station is next to the answer
    i = int(np.nanargmin(np.array(prof["chi2"], float)))
    assert abs(prof["stations_m"][i] - a["parameters"][station]) < 0.05 * L


def test_ambiguous_station_is_reported(tmp_path):
    """Two modes of two records (FE truth, 8 g at 0.3 L): a second station fits within the noise; both are
    reported, the answer says so, and what to measure next separates them."""
    lines = ['scenario = "tang2021-steel"']
    for c in (False, True):
        f = fe_frequencies(Rig(cables=c).replace(m_s=0.008, s_m=0.18), 2, n_elements=120)
        lines += ["[[record]]", f'name = "{"cable" if c else "nocable"}"', f"frequencies_hz = {f.tolist()}",
                  f"frequencies_se_hz = {(f * 1e-4).tolist()}", f"cables = {'true' if c else 'false'}"]
    (tmp_path / "m.toml").write_text("\n".join(lines) + "\n")
    a = calibrate_manifest(tmp_path / "m.toml", effects=["point_mass"])
    assert a["station_ambiguous"] and "mirror" in a["mirror_note"]
    stations = [m["parameters"]["s"] for m in a["minima"]]
    assert len(stations) >= 2 and min(abs(x - 0.18) for x in stations) < 0.03
    assert max(stations) - min(stations) > 0.05
    nxt = a["measure_next"]
    assert nxt and nxt[0]["separation_sigma"] > 1
    assert len(nxt[0]["predictions_hz"]) == len(a["minima"])


# --------------------------------------------------------------------------
# matching that may leave components unmatched (issue 14, item 4)


def test_match_modes_leaves_far_components_unmatched():
    measured = np.array([6.62, 40.1, 229.8])
    model = np.array([6.5, 41.0, 115.0, 2683.0])
    assert match_modes(measured, model).tolist() == [0, 1, 2]           # one-to-one: 229.8 Hz to 115 Hz
    assert match_modes(measured, model, math.log(1.5)).tolist() == [0, 1, -1]
    # one-to-one within the tolerance: two components near one model mode, the nearer one wins it
    assert match_modes(np.array([6.0, 6.6]), np.array([6.5, 40.0]), math.log(1.5)).tolist() == [-1, 0]


def test_extra_component_is_not_explained_by_the_model(tmp_path):
    """An FE truth with a stiffer hub spring missing, plus a component no bending mode is near (a torsion
    mode between modes 3 and 4): it is listed as not explained and the answer is the one without it."""
    def manifest(extra):
        lines = ['scenario = "tang2021-steel"']
        for c in (False, True):
            truth = Rig(cables=c).replace(k_hub=5.0)
            f = fe_frequencies(truth, 4, n_elements=120).tolist()
            if extra and not c:
                f.insert(3, 21.0)
            lines += ["[[record]]", f'name = "{"cable" if c else "nocable"}"', f"frequencies_hz = {f}",
                      f"frequencies_se_hz = {[x * 1e-4 for x in f]}", f"cables = {'true' if c else 'false'}"]
        path = tmp_path / f"m{int(extra)}.toml"
        path.write_text("\n".join(lines) + "\n")
        return calibrate_manifest(path, effects=["hub_compliance", "link_stiffness", "payload_inertia"])
    clean, with_extra = manifest(False), manifest(True)
    rec = with_extra["records"][0]
    assert rec["unmatched_hz"] == [21.0]
    i = rec["measured_hz"].index(21.0)
    assert rec["model_hz"][i] is None and rec["calibrated_hz"][i] is None
    assert with_extra["not_explained_by_model"] == [{"record": "nocable", "frequency_hz": 21.0}]
    assert with_extra["effect"] == clean["effect"] == "hub_compliance" and with_extra["explained"]
    k, dk = clean["parameters"]["k_hub"], clean["uncertainty"]["k_hub"]
    assert abs(with_extra["parameters"]["k_hub"] - k) < max(dk, 1e-9 * k)
    assert abs(k / 5.0 - 1) < 1e-3


# --------------------------------------------------------------------------
# everywhere the user meets it


def test_calibrate_function_floor_validation():
    recs = measured_records(load_manifest(EXPERIMENT))
    for bad in (float("nan"), -1.0, "x", 100.0):
        with pytest.raises(ParameterError, match="model_floor_pct"):
            calibrate(recs, ["cable_pretension"], model_floor_pct=bad)
