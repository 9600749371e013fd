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

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import chi2 as chi2_dist

from cablelink.server.cli import main
from cablelink.solver.calibration import ALPHA, calibrate, calibrate_manifest, match_modes, measured_records
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.records import load_manifest
from cablelink.solver.synthetic import generate_set

ROOT = Path(__file__).resolve().parents[2]
EXPERIMENT = ROOT / "scenarios" / "tang2021-experiment.toml"

# the paper's model (four independent methods) and its measured frequencies (Sect. 6)
PAPER_MODEL = {"steel-nocable": [1.044648], "copper-nocable": [0.76152], "steel-cable": [2.724224, 6.935316],
               "copper-cable": [2.003453, 6.130329]}
PAPER_MEASURED = {"steel-nocable": [1.28], "copper-nocable": [0.87], "steel-cable": [2.42, 8.60],
                  "copper-cable": [1.71, 6.06]}


def _check_verdict_rules(a):
    """The flag and the decision share one rule; explained <=> p >= ALPHA; the headline says the verdict."""
    gof = a["goodness_of_fit"]
    assert set(gof) == {"chi2", "dof", "p_value", "floor_pct"}
    if gof["p_value"] is not None:
        assert abs(gof["p_value"] - chi2_dist.sf(gof["chi2"], gof["dof"])) < 1e-9
    assert a["headline"].startswith("explained: " if a["explained"] else "not explained: ")
    by_name = {c["effect"]: c for c in a["candidates"]}
    if a["effect"] != "none":
        assert a["explained"] and by_name[a["effect"]]["significant"]
        assert a["goodness_of_fit"]["p_value"] >= ALPHA
    # nothing eligible ranked above the chosen (or above the partial explanation) is significant
    chosen = (a.get("partial_explanation") or {}).get("effect", a["effect"])
    for c in a["candidates"][1:]:
        if c["effect"] == chosen:
            break
        if not c["note"] and "+" not in c["effect"] and "+" not in chosen:
            assert not c["significant"], (c["effect"], chosen)


# --------------------------------------------------------------------------
# the paper's experiment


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
    _check_verdict_rules(a)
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


# --------------------------------------------------------------------------
# effects outside the library: never an explanation


@pytest.mark.parametrize("effect, seed", [("tapered_link", 7), ("weak_band", 7), ("hub_compliance+tapered_link", 8)])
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
    _check_verdict_rules(a)


# --------------------------------------------------------------------------
# located effects in the library: found


@pytest.mark.parametrize("effect, seed", [("point_mass", 5), ("point_mass", 9), ("hinge", 6), ("hinge", 10)])
def test_located_effect_is_found(tmp_path, effect, seed):
    s = generate_set(tmp_path, effect, seed=seed)
    a = calibrate_manifest(s.manifest)
    assert a["effect"] == effect and a["explained"], a["headline"]
    _check_verdict_rules(a)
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


def test_calibrate_function_floor_validation():
    recs = measured_records(load_manifest(EXPERIMENT))
    for bad in (float("nan"), -1.0, "x", 100.0):
        with pytest.raises(ParameterError, match="model_floor_pct"):
            calibrate(recs, ["cable_pretension"], model_floor_pct=bad)
