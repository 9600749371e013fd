"""Issue 25: GET /api/frequencies beside POST (same answer, cacheable), and answers a student understands:
k = 0 or D = 0 with cables on answered as cables off with a hint, a deflection beyond the small-deflection
range flagged, the flutter refusal in one sentence of cause and one of what to do."""
from __future__ import annotations

import numpy as np
import pytest

from cablelink.solver.fem import fe_frequencies
from cablelink.solver.parameters import Rig
from test_api import TABLE2_CABLE, TABLE2_NOCABLE, printed


def test_get_answers_table2_as_post_does(client):
    got = client.get("/api/frequencies", params={"scenario": "tang2021-steel"})
    assert got.status_code == 200, got.text
    a = got.json()
    assert [printed(x, p) for x, p in zip(a["without_cables_hz"], TABLE2_NOCABLE)] == TABLE2_NOCABLE
    assert [printed(x, p) for x, p in zip(a["with_cables_hz"], TABLE2_CABLE)] == TABLE2_CABLE
    assert a == client.post("/api/frequencies", json={"scenario": "tang2021-steel"}).json()
    # parameters flat beside scenario and modes, as POST's params: material first, cables as text
    query = {"material": "copper", "D": "0.15", "k": "5000", "cables": "true", "modes": "3"}
    post = {"params": {"material": "copper", "D": 0.15, "k": 5000.0, "cables": True}, "modes": 3}
    assert client.get("/api/frequencies", params=query).json() == client.post("/api/frequencies", json=post).json()


def test_get_is_cacheable_with_an_etag(client):
    url = "/api/frequencies?scenario=tang2021-steel&modes=3"
    first = client.get(url)
    etag, cache = first.headers["etag"], first.headers["cache-control"]
    assert etag.startswith('"') and etag.endswith('"') and len(etag) > 10
    assert "public" in cache and int(cache.split("max-age=")[1]) > 0
    assert client.get(url).headers["etag"] == etag                      # the same query, the same answer
    assert client.get(url + "&k=5000").headers["etag"] != etag          # another rig, another answer
    again = client.get(url, headers={"If-None-Match": etag})
    assert again.status_code == 304 and again.content == b"" and again.headers["etag"] == etag
    for held in (f'"other", W/{etag}', "*"):                              # a list, a weak validator, any
        assert client.get(url, headers={"If-None-Match": held}).status_code == 304, held
    stale = client.get(url, headers={"If-None-Match": '"not-this-one"'})
    assert stale.status_code == 200 and stale.json() == first.json()


@pytest.mark.parametrize("query, field", [
    ("k=-1", "k"), ("k=abc", "k"), ("EI=0", "EI"), ("modes=0", "modes"), ("modes=2.5", "modes"),
    ("kk=1", "kk"), ("material=wood", "material"), ("cables=maybe", "cables"), ("scenario=../etc", "scenario"),
    ("scenario=nope", "scenario"), ("T0=6", "T0"), ("s_m=0.7", "s_m"),
])
def test_get_refuses_a_bad_value_naming_the_field(client, query, field):
    r = client.get("/api/frequencies?" + query)
    assert r.status_code == 422, r.text
    item = r.json()["detail"][0]
    assert item["field"] == field and item["loc"] == ["query", field], item
    assert "cache-control" not in r.headers                             # a refusal is not kept


def test_buckling_refusal_of_get_is_posts():
    """The reason of T0 past buckling (Table 1 buckles at T0 = 5.0051 N) is the same text by GET and POST."""
    from fastapi.testclient import TestClient

    from cablelink.server.app import create_app
    with TestClient(create_app(viser_port=None)) as c:
        g = c.get("/api/frequencies?T0=6").json()["detail"][0]
        p = c.post("/api/frequencies", json={"params": {"T0": 6.0}}).json()["detail"][0]
    assert g["reason"] == p["reason"] and "5.0051" in g["reason"] and g["type"] == p["type"] == "buckling"


@pytest.mark.parametrize("inert", [{"k": 0.0}, {"D": 0.0}])
def test_inert_cables_are_the_rig_without_cables_with_a_hint(client, inert):
    """k = 0 or D = 0 (no pretension) with cables on: the independent FE model of the rig without cables."""
    a = client.post("/api/frequencies", json={"params": {**inert, "cables": True}, "modes": 4}).json()
    fe = fe_frequencies(Rig(cables=False), 4, n_elements=80)
    np.testing.assert_allclose(a["with_cables_hz"], fe, rtol=1e-6)
    np.testing.assert_allclose(a["with_cables_hz"], a["without_cables_hz"], rtol=1e-12)
    assert a["chi"] == [0.0] * 4
    (hint,) = a["hints"]
    assert hint["id"] == "cables_inert" and hint["docs"].startswith("/doc/conventions.html#")
    assert hint["cause"].endswith(".") and hint["what_to_do"].endswith(".")
    assert next(iter(inert)) + " = 0" in hint["cause"]
    # the same hint by GET
    assert client.get("/api/frequencies", params={**inert, "modes": 4}).json()["hints"] == a["hints"]


def test_cables_that_act_carry_no_hint(client):
    """A pretension acts even without stiffness (tip spring 2 T0 L^2/l^3, compression 2 T0 L/l, which softens
    the fundamental here by 20 %): not the rig without cables."""
    a = client.post("/api/frequencies", json={"params": {"k": 0.0, "T0": 1.0}, "modes": 2}).json()
    assert "hints" not in a and abs(a["chi"][0]) > 0.01
    assert "hints" not in client.post("/api/frequencies", json={}).json()


SHORT = {"duration": 2.0, "fs": 100.0}


def test_simulate_with_cables_along_the_link_is_the_run_without_cables(client):
    """D = 0 with cables on used to be refused as flutter; it is the rig without cables, with the hint."""
    inert = client.post("/api/simulate", json={"params": {"D": 0.0}, **SHORT})
    assert inert.status_code == 200, inert.text
    off = client.post("/api/simulate", json={"params": {"D": 0.0, "cables": False}, **SHORT}).json()
    a = inert.json()
    np.testing.assert_allclose(a["tip_m"], off["tip_m"], rtol=0, atol=1e-9 * max(map(abs, off["tip_m"])))
    assert max(a["tension1_N"]) == 0 and max(a["tension2_N"]) == 0
    ids = [h["id"] for h in a["hints"]]
    assert ids[0] == "cables_inert"


def test_simulate_flags_a_deflection_beyond_a_tenth_of_the_link(client):
    """The paper's rig without cables through its 90 degree manoeuvre bends its 0.6 m link by about 0.3 m."""
    a = client.post("/api/simulate", json={"params": {"cables": False}, **SHORT}).json()
    peak, L = max(abs(v) for v in a["tip_m"]), a["params"]["L"]
    assert peak > 0.1 * L
    check = a["summary"]["small_deflection"]
    assert check["within"] is False and check["limit_m"] == pytest.approx(0.1 * L) and check["peak_tip_m"] == pytest.approx(peak)
    (hint,) = a["hints"]
    assert hint["id"] == "beyond_small_deflection" and f"{peak:.3g} m" in hint["cause"]
    # with the cables (Table 1) it deflects a few mm: within, and no hint
    ok = client.post("/api/simulate", json={**SHORT}).json()
    assert ok["summary"]["small_deflection"]["within"] is True and not ok.get("hints")
    assert max(abs(v) for v in ok["tip_m"]) < 0.1 * L


def test_flutter_refusal_says_cause_and_what_to_do(client):
    """D = 0.01 m (cables nearly along the link): the model's flutter, said for a student."""
    r = client.post("/api/simulate", json={"params": {"D": 0.01}, **SHORT})
    assert r.status_code == 422, r.text
    item = r.json()["detail"][0]
    assert item["field"] == "cables"
    cause, what_to_do = item["reason"].split(". ", 1)
    assert "grows without bound" in cause and "P G q" not in item["reason"]
    assert what_to_do.startswith("Try ") and "docs/conventions.md" in what_to_do


def test_a_method_not_allowed_names_both_get_and_post(client):
    """GET and POST /api/frequencies are two routes; a 405 lists every method of the path (schemathesis's Allow check)."""
    for method in ("PUT", "DELETE", "OPTIONS"):
        r = client.request(method, "/api/frequencies")
        assert r.status_code == 405 and r.headers["allow"] == "GET, POST", (method, r.headers)
    assert client.request("PUT", "/api/sweep").headers["allow"] == "POST"


def _cli(capsys, *argv):
    from cablelink.server.cli import main
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_cli_says_the_same(capsys):
    """``cablelink freq``/``simulate``: the hint as a note on standard error (exit 0), the refusal in one line
    (exit 2), the same sentences as the API's."""
    from cablelink.solver.parameters import Rig, inert_cables_hint
    code, out, err = _cli(capsys, "freq", "--set", "k=0")
    hint = inert_cables_hint(Rig(k=0.0))
    assert code == 0 and err.strip() == (f"cablelink: note: {hint['cause']} {hint['what_to_do']} "
                                         "(the equations: docs/conventions.md, \"Hints and refusals\")")
    assert "without cables [Hz]" in out
    code, out, err = _cli(capsys, "simulate", "--set", "D=0.01", "--duration", "1")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert err.startswith("cablelink: error: cables: the simulated motion grows without bound")
    code, out, err = _cli(capsys, "simulate", "--set", "cables=false", "--duration", "2", "--fs", "100")
    assert code == 0 and "beyond" not in err and "more than 10 % of the link's length" in err
