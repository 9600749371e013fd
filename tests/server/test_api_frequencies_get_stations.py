"""GET /api/frequencies takes ``stations`` (issue 22 item 3): the JSON text of the list POST takes in
``params.stations``, the same answer, 422 naming ``stations`` or ``stations[i].field`` on bad input.

The frequencies of a GET with two further stations are checked against the independent FE model (solver/fem.py)
of the rig built here; GET and POST are compared on the same stations, refused or answered alike.
"""
from __future__ import annotations

import html
import json
import re
from pathlib import Path

import numpy as np
import pytest

from cablelink.server.api.limits import MAX_STATIONS
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.scenario import load_scenario
from cablelink.solver.stations import Hinge, PointMass

STATIONS = [{"kind": "point_mass", "s": 0.42, "m": 0.005}, {"kind": "hinge", "s": 0.3, "k": 5.0}]


def test_get_with_stations_is_the_fe_model_of_that_rig_and_posts_answer(client):
    r = client.get("/api/frequencies", params={"scenario": "tang2021-steel", "modes": 4,
                                               "stations": json.dumps(STATIONS)})
    assert r.status_code == 200, r.text
    a = r.json()
    rig = load_scenario("tang2021-steel").rig.replace(stations=(PointMass(s=0.42, m=0.005), Hinge(s=0.3, k=5.0)))
    fine, coarse = fe_frequencies(rig, 4, n_elements=160), fe_frequencies(rig, 4, n_elements=80)
    # the exact solver against the FE mesh: within twice the mesh's own change from 80 to 160 elements
    np.testing.assert_array_less(np.abs(np.array(a["with_cables_hz"]) - fine), 2 * np.abs(coarse - fine) + 1e-9 * fine)
    plain = fe_frequencies(rig.replace(stations=()), 4, n_elements=160)
    assert np.max(np.abs(plain - fine) / fine) > 1e-2                  # the stations matter
    assert a["params"]["stations"] == [{**STATIONS[0], "J": 0.0}, STATIONS[1]]
    post = client.post("/api/frequencies", json={"scenario": "tang2021-steel", "modes": 4, "params": {"stations": STATIONS}})
    assert a == post.json()
    # beside the flat view and other parameters, as POST's params; cached by its own ETag
    query = {"m_s": "0.008", "s_m": "0.15", "k": "5000", "stations": json.dumps(STATIONS[:1]), "modes": "3"}
    body = {"params": {"m_s": 0.008, "s_m": 0.15, "k": 5000.0, "stations": STATIONS[:1]}, "modes": 3}
    got = client.get("/api/frequencies", params=query)
    assert got.json() == client.post("/api/frequencies", json=body).json()
    assert got.headers["etag"] != client.get("/api/frequencies", params={**query, "stations": "[]"}).headers["etag"]
    # the URL docs/api.md writes, encoded by hand
    encoded = client.get("/api/frequencies?stations=%5B%7B%22kind%22%3A%22point_mass%22%2C%22s%22%3A0.15%2C%22m%22"
                         "%3A0.008%7D%5D")
    assert encoded.json()["params"]["stations"] == [{"kind": "point_mass", "s": 0.15, "m": 0.008, "J": 0.0}]
    # null is "not given", as in a POST body: the scenario's stations (here none)
    assert client.get("/api/frequencies", params={"stations": "null"}).json() == client.get("/api/frequencies").json()


TOO_MANY = json.dumps([{"kind": "point_mass", "s": 0.1, "m": 0.001}] * (MAX_STATIONS + 1))


@pytest.mark.parametrize("text, field, words", [
    ("[{", "stations", "must be a JSON list of station objects"),
    ("{\"kind\": \"hinge\", \"s\": 0.1}", "stations", "got an object"),
    ("[1, 2]", "stations", "got a list of other values"),
    ('[{"kind": "hinge", "s": 0.1, "k": NaN}]', "stations", "NaN is not a JSON number"),
    (TOO_MANY, "stations", f"at most {MAX_STATIONS} stations"),
    ("x" * 5000, "stations", "at most 4000 characters"),
    ('[{"kind": "crack", "s": 0.1}]', "stations[1].kind", "unknown station kind 'crack'"),
    ('[{"kind": "point_mass", "s": 0.1, "mass": 1}]', "stations[1].mass", "unknown field of a point_mass"),
    ('[{"kind": "point_mass", "m": 1}]', "stations[1].s", "missing"),
    ('[{"kind": "hinge", "s": 0.1}, {"kind": "point_mass", "s": 0.1, "m": -1}]', "stations[2].m", "must be >= 0, got -1"),
    ('[{"kind": "point_mass", "s": 0.1, "m": 1e5}]', "stations[1].m", "must be from 0 to 10000 in an API request"),
    ('[{"kind": "point_mass", "s": 0.9, "m": 0.01}]', "stations[1].s", "must be within the link"),
])
def test_get_refuses_bad_stations_naming_the_field(client, text, field, words):
    r = client.get("/api/frequencies", params={"stations": text})
    assert r.status_code == 422, r.text
    (item,) = r.json()["detail"]
    assert item["field"] == field and item["loc"] == ["query", field] and words in item["reason"], item
    assert "cache-control" not in r.headers
    try:                                # the same list in a POST body: refused naming the same station field
        stations = json.loads(text)
    except ValueError:
        return
    if field != "stations":
        posted = client.post("/api/frequencies", json={"params": {"stations": stations}}).json()["detail"][0]
        assert posted["field"] == field and posted["reason"] == item["reason"], posted


def test_the_query_documents_stations(client):
    (parameter,) = [p for p in client.get("/openapi.json").json()["paths"]["/api/frequencies"]["get"]["parameters"]
                    if p["name"] == "stations"]
    assert parameter["in"] == "query" and not parameter.get("required", False)
    assert "JSON text" in parameter["description"] and "point_mass" in parameter["description"]


def test_the_index_pages_quick_start_query_with_stations_is_answered(client):
    """The GET with stations the index page's quick start writes (static/index.html): its stations, answered."""
    page = html.unescape((Path(__file__).resolve().parents[2] / "static" / "index.html").read_text())
    (text,) = re.findall(r"--data-urlencode 'stations=(\[.*?\])'", page)
    r = client.get("/api/frequencies", params={"stations": text})
    assert r.status_code == 200, r.text
    assert r.json()["params"]["stations"] == [{**station, "J": 0.0} for station in json.loads(text)]
