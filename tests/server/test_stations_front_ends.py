"""``stations`` through the front ends (issue 22, item 3): the REST ``params`` and the CLI's ``--set stations=...``
(docs/conventions.md, "Stations").

References the front ends did not compute: the independent FE model (solver/fem.py) of Table 1's link with the
two point masses the issue names (8 g at 0.25 L, 5 g at 0.7 L), its layout written here by hand (not parsed from
a request nor taken from a rig's store), at two meshes (the exact frequency lies between the finer mesh's and
that minus the two meshes' difference: Hermite elements converge from above at h^4); and the same rig built in
Python. The bad-input cases: a 422 naming ``params.stations[i].field`` (exit 2 and one line from the CLI), in the
rig's words, never a 500.
"""
from __future__ import annotations

import json
import tomllib

import numpy as np
import pytest

from cablelink.server.cli import main
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.frequencies import analyse
from cablelink.solver.link_layout import LinkLayout, Segment, Station
from cablelink.solver.parameters import PAPER_RIG, Rig

L = PAPER_RIG.L
TWO_MASSES = [{"kind": "point_mass", "s": 0.25 * L, "m": 0.008}, {"kind": "point_mass", "s": 0.7 * L, "m": 0.005}]
TWO_MASSES_TOML = f'[{{kind = "point_mass", s = {0.25 * L!r}, m = 0.008}}, {{kind = "point_mass", s = {0.7 * L!r}, m = 0.005}}]'
MODES = 5


def assert_within_fe_bounds(exact, cables: bool, n: int = 40):
    """``exact`` [Hz] against the FE model of Table 1's link with the two masses as hand-written junctions."""
    layout = LinkLayout((Segment(L, PAPER_RIG.EI, PAPER_RIG.rho),),
                        (Station(0.25 * L, mass=0.008), Station(0.7 * L, mass=0.005)))
    rig = PAPER_RIG.replace(cables=cables)
    coarse, fine = (fe_frequencies(rig, MODES, m, layout=layout) for m in (n, 2 * n))
    roundoff = 2e-9 * fine
    assert np.all(fine - exact >= -roundoff), (exact, fine)
    assert np.all(fine - exact <= np.abs(coarse - fine) + roundoff), (exact, fine, coarse)
    assert np.all(np.abs(coarse - fine) < 1e-3 * fine), "the meshes are too coarse for a bound worth the name"


def test_api_stations_are_the_fe_models_two_point_masses_and_the_python_rigs(client):
    r = client.post("/api/frequencies", json={"params": {"stations": TWO_MASSES}, "modes": MODES})
    assert r.status_code == 200, r.text
    answer = r.json()
    assert answer["params"]["stations"] == [dict(st, J=0.0) for st in TWO_MASSES], "the answer echoes the stations"
    assert answer["params"]["m_s"] == 0.0, "listed stations are further ones: the flat view stays empty"
    python = analyse(Rig(stations=TWO_MASSES), MODES)
    np.testing.assert_allclose(answer["with_cables_hz"], python.with_cables_hz, rtol=1e-12)
    np.testing.assert_allclose(answer["without_cables_hz"], python.without_cables_hz, rtol=1e-12)
    assert_within_fe_bounds(np.array(answer["without_cables_hz"]), cables=False)
    assert_within_fe_bounds(np.array(answer["with_cables_hz"]), cables=True)


def test_api_flat_point_mass_is_the_first_and_the_listed_one_follows(client):
    """docs/conventions.md: given both, ``m_s, s_m`` are the first point mass and ``stations`` come after it (not
    written over it): the same two masses as the FE model's."""
    params = {"m_s": 0.008, "s_m": 0.25 * L, "stations": TWO_MASSES[1:]}
    r = client.post("/api/frequencies", json={"params": params, "modes": MODES})
    assert r.status_code == 200, r.text
    assert r.json()["params"]["m_s"] == 0.008 and r.json()["params"]["stations"] == [dict(TWO_MASSES[1], J=0.0)]
    assert_within_fe_bounds(np.array(r.json()["with_cables_hz"]), cables=True)


def test_api_batch_rigs_take_stations(client):
    r = client.post("/api/frequencies/batch", json={"rigs": [{}, {"stations": TWO_MASSES}], "modes": MODES})
    assert r.status_code == 200, r.text
    assert_within_fe_bounds(np.array(r.json()["with_cables_hz"][1]), cables=True)


def test_cli_set_stations_is_the_api_answer(client, tmp_path, capsys):
    out = tmp_path / "freq.json"
    assert main(["freq", "--set", f"stations={TWO_MASSES_TOML}", "--json", str(out)]) == 0
    cli = json.loads(out.read_text())
    assert cli["params"]["stations"] == [dict(st, J=0.0) for st in TWO_MASSES]
    assert_within_fe_bounds(np.array(cli["with_cables_hz"]), cables=True)
    api = client.post("/api/frequencies", json={"params": {"stations": TWO_MASSES}, "modes": MODES}).json()
    np.testing.assert_allclose(cli["with_cables_hz"], api["with_cables_hz"], rtol=1e-12)


BAD_STATIONS = [
    ([{"kind": "point_mass", "s": 0.15, "m": -1.0}], "stations[1].m", "must be >= 0, got -1"),
    ([{"kind": "point_mass", "s": 0.15, "m": 1e5}], "stations[1].m", "must be from 0 to 10000 in an API request"),
    ([{"kind": "point_mass", "s": 0.15, "m": 10**400}], "stations[1].m", "must be finite"),
    ([{"kind": "point_mass", "s": 0.15}, {"kind": "point_mass", "s": 0.9, "m": 0.01}], "stations[2].s",
     "within the link"),
    ([{"kind": "pointmass", "s": 0.1}], "stations[1].kind", "unknown station kind 'pointmass'"),
    ([{"kind": ["point_mass"], "s": 0.1}], "stations[1].kind", "unknown station kind"),
    ([{"s": 0.1, "m": 0.01}], "stations[1].kind", "unknown station kind None"),
    ([{"kind": "point_mass", "s": 0.1, "mass": 0.01}], "stations[1].mass", "unknown field of a point_mass"),
    ([{"kind": "point_mass", "m": 0.01}], "stations[1].s", "missing"),
    ([{"kind": "point_mass", "s": "0.1", "m": 0.01}], "stations[1].s", "must be a number"),
    ([{"kind": "point_mass", "s": 0.1, "m": True}], "stations[1].m", "must be a number"),
    ([{"kind": "point_mass", "s": 0.1, "m": None}], "stations[1].m", "must be finite"),
    ([{"kind": "hinge", "s": 0.1, "k": 1e-9}], "stations[1].k", "in an API request"),
    ([{"kind": "band", "s": 0.5, "length": 0.3, "EI_factor": 2.0}], "stations[1].length", "beyond the link"),
]


@pytest.mark.parametrize("stations, field, words", BAD_STATIONS)
def test_api_bad_stations_are_a_422_naming_params_stations_i_field(client, stations, field, words):
    r = client.post("/api/frequencies", json={"params": {"stations": stations}, "modes": 1})
    assert r.status_code == 422, r.text
    [detail] = r.json()["detail"]
    assert detail["loc"] == ["body", "params", field] and detail["field"] == field, detail
    assert words in detail["reason"] and detail["msg"] == f"{field}: {detail['reason']}", detail


def test_api_bad_station_of_a_batch_names_the_rig(client):
    r = client.post("/api/frequencies/batch", json={"rigs": [{}, {"stations": BAD_STATIONS[0][0]}], "modes": 1})
    assert r.status_code == 422, r.text
    assert [d["loc"] for d in r.json()["detail"]] == [["body", "rigs", 1, "stations[1].m"]]


@pytest.mark.parametrize("stations", ["point_mass", [1], [{}] * 21])
def test_api_stations_of_the_wrong_shape_are_a_422_naming_stations(client, stations):
    r = client.post("/api/frequencies", json={"params": {"stations": stations}, "modes": 1})
    assert r.status_code == 422, r.text
    assert {d["field"] for d in r.json()["detail"]} == {"stations"}


def test_a_query_string_takes_stations_as_json_text(client):
    """GET /api/frequencies' ``stations`` is the JSON text of POST's list (tests/server/test_api_frequencies_get_stations.py
    has the rest): an empty list is POST's, anything but a list of objects a 422 naming ``stations``."""
    r = client.get("/api/frequencies", params={"stations": "[]"})
    assert r.status_code == 200 and r.json() == client.post("/api/frequencies", json={"params": {"stations": []}}).json()
    r = client.get("/api/frequencies", params={"stations": "{}"})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "stations"


def _cli_refusal(argv, capsys) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("cablelink: error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    return err.removeprefix("cablelink: error: ").strip()


@pytest.mark.parametrize("text", ["[{kind = 'point_mass', s = 0.1", "{kind = 'point_mass', s = 0.1}", "0.5",
                                  "[{kind = point_mass}]"])
def test_cli_stations_that_are_not_a_toml_list_name_set_stations(capsys, text):
    line = _cli_refusal(["freq", "--set", f"stations={text}"], capsys)
    assert line.startswith("--set stations: must be a TOML list of tables"), line


#: the bad stations TOML can write (no null, no integer beyond a float) that the rig itself refuses
RIGS_REFUSALS = [b for b in BAD_STATIONS if "API request" not in b[2] and b[2] != "must be finite"
                 and not isinstance(b[0][0].get("kind", ""), list)]


@pytest.mark.parametrize("stations, field, words", RIGS_REFUSALS)
def test_cli_and_api_refuse_a_station_in_the_same_words(client, capsys, stations, field, words):
    toml = "[" + ", ".join("{" + ", ".join(f"{k} = {json.dumps(v)}" for k, v in st.items()) + "}"
                           for st in stations) + "]"
    line = _cli_refusal(["freq", "--set", f"stations={toml}"], capsys)
    api = client.post("/api/frequencies", json={"params": {"stations": stations}, "modes": 1}).json()["detail"]
    assert [d["msg"] for d in api] == [line] and line.startswith(f"{field}: ") and words in line, (line, api)


def test_calibrate_record_form_writes_its_stations_into_the_manifest():
    """POST /api/calibrate/record's ``params`` take stations as every ``params`` does, and the manifest it writes
    (and calibrates) holds them: read back, the manifest's rig is the form's (none is dropped on the way)."""
    from cablelink.server.api.calibrate_record import form_rig, record_manifest
    from cablelink.solver.scenario import rig_from

    params = {"m_s": 0.004, "s_m": 0.1, "stations": TWO_MASSES + [{"kind": "hinge", "s": 0.3, "k": None},
                                                                  {"kind": "hinge", "s": 0.5, "k": 40.0}]}
    name, rig, changed = form_rig("tang2021-steel", json.dumps(params))
    assert len(rig.stations) == 4 and rig.m_s == 0.004
    manifest = tomllib.loads(record_manifest(name, rig, changed, "a.csv", {}))
    assert rig_from(manifest["scenario"], manifest["params"]) == rig


def test_calibrate_record_form_refuses_a_bad_station_naming_it(client):
    bad = {"stations": [{"kind": "point_mass", "s": 0.1, "m": 1e5}]}
    r = client.post("/api/calibrate/record", files={"record": ("a.csv", b"time_s,tip_m\n0,0\n")},
                    data={"params": json.dumps(bad)})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "stations[1].m", r.text


def test_a_batch_rigs_buckling_is_its_single_answers_with_a_hinge_or_a_listed_one(client):
    """``POST /api/frequencies/batch`` with ``buckling``: each rig's row is what ``POST /api/frequencies`` answers
    for it; a hinge changes the static stiffness, so its buckling is the segmented link's (it was the uniform
    link's, 5.0051 N, for every rig of a batch)."""
    rigs = [{"k_s": 2.0, "s_k": 0.15}, {"stations": [{"kind": "hinge", "s": 0.15, "k": 2.0}]}, {}]
    batch = client.post("/api/frequencies/batch", json={"rigs": rigs, "modes": 2, "buckling": True}).json()
    single = [client.post("/api/frequencies", json={"params": p, "modes": 2}).json()["buckling_T0_N"] for p in rigs]
    np.testing.assert_allclose(batch["buckling_T0_N"], single, rtol=1e-9)
    assert single[0] < 0.99 * single[2], "the hinge must lower the buckling pretension"
