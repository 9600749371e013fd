"""Issue 17: ``POST /api/frequencies/batch``, many rigs in one request by the vectorised solver.

Rows against the independent finite-element model (solver/fem.py) and against what
``POST /api/frequencies`` answers for each rig; the layering of scenario, shared params and each
rig's own; 422s naming the rig's index; the limits; the fallback to the single request's solver;
the response cache. (Tables 2 and 4 through a batch: tests/server/test_api_client.py.)
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from fastapi.testclient import TestClient

import cablelink.server.api.frequencies as freq
from cablelink.server.api import limits
from cablelink.server.app import create_app
from cablelink.solver.fem import fe_frequencies
from cablelink.solver.parameters import Rig

JSON = {"content-type": "application/json"}

#: rigs around Table 1 that exercise every effect of the frequency equation
MIXED = [{}, {"material": "copper"}, {"k": 1000.0, "T0": 1.0}, {"k_hub": 30.0, "e": 0.02},
         {"D": 0.0}, {"mp": 0.2, "Jp": 0.0}, {"cables": False, "material": "aluminium", "T0": 1.5}]


@pytest.fixture(scope="module")
def client():
    with TestClient(create_app(viser_port=None)) as c:
        yield c


def batch(client, body):
    return client.post("/api/frequencies/batch", json=body)


def test_rows_are_the_fe_models_frequencies(client):
    """Each row against the FE model of its rig (Hermite cubics, 60 elements: O(h^4), 6e-7 here)."""
    r = batch(client, {"rigs": MIXED, "modes": 4})
    assert r.status_code == 200, r.text
    a = r.json()
    for row, params in enumerate(a["params"]):
        rig = Rig.from_dict(params)
        for cables, key in ((False, "without_cables_hz"), (True, "with_cables_hz")):
            fe = fe_frequencies(rig.replace(cables=cables), 4, n_elements=60)
            np.testing.assert_allclose(a[key][row], fe, rtol=1e-6, err_msg=f"rig {row}, cables={cables}")


def test_each_row_is_the_single_answer(client):
    body = {"scenario": "tang2021-steel", "params": {"Jm": 2e-4}, "rigs": MIXED, "modes": 5, "buckling": True}
    a = batch(client, body).json()
    assert a["modes"] == 5 and len(a["params"]) == len(MIXED)
    for row, own in enumerate(MIXED):
        single = client.post("/api/frequencies", json={"scenario": "tang2021-steel", "params": {"Jm": 2e-4, **own},
                                                       "modes": 5}).json()
        assert a["params"][row] == single["params"]
        for key in ("without_cables_hz", "with_cables_hz", "chi"):        # (chi is 0 where D = 0: atol)
            np.testing.assert_allclose(a[key][row], single[key], rtol=1e-12, atol=1e-14, err_msg=f"{key}, rig {row}")
        assert a["nondimensional"][row] == single["nondimensional"]
        assert a["empirical_fundamental_hz"][row] == single["empirical_fundamental_hz"]
        assert a["buckling_T0_N"][row] == single["buckling_T0_N"]
        assert a["buckling_load_N"][row] == single["buckling_load_N"]
    assert batch(client, {"rigs": [{}]}).json()["buckling_T0_N"] is None          # not asked


def test_every_parameter_reaches_the_vectorised_solver(client):
    """Each Rig parameter changed alone (a new one too): the batch's row is still the single answer."""
    import math

    from cablelink.solver.parameters import PARAMETER_NAMES
    table1 = Rig()
    for name in (n for n in PARAMETER_NAMES if n != "cables"):
        default = getattr(table1, name)
        value = 100.0 if math.isinf(default) else (default * 1.1 if default else 0.01)
        single = client.post("/api/frequencies", json={"params": {name: value}, "modes": 3})
        rows = batch(client, {"rigs": [{}, {name: value}], "modes": 3})
        assert rows.status_code == single.status_code, (name, rows.text, single.text)
        if single.status_code == 200:
            for key in ("without_cables_hz", "with_cables_hz"):
                np.testing.assert_allclose(rows.json()[key][1], single.json()[key], rtol=1e-12, err_msg=name)


def test_layers_scenario_then_shared_params_then_each_rig(client):
    a = batch(client, {"scenario": "tang2021-copper", "params": {"k": 2000.0, "EI": 0.3},
                       "rigs": [{}, {"k": 500.0}, {"material": "aluminium"}]}).json()
    copper, aluminium = (client.post("/api/frequencies", json={"params": {"material": m}}).json()["params"]["EI"]
                         for m in ("copper", "aluminium"))
    assert [p["k"] for p in a["params"]] == [2000.0, 500.0, 2000.0]
    assert [p["EI"] for p in a["params"]] == [0.3, 0.3, aluminium]     # a rig's material over the shared EI
    assert copper != 0.3 != aluminium


def test_the_vectorised_solver_answers_and_its_refusal_falls_back(monkeypatch):
    """The ordinary batch never calls the single request's solver; if the vectorised one refuses
    (SolverError), the rigs go through it one by one, with the same answer."""
    from cablelink.solver.frequency_equation import SolverError

    each = [{"k": float(k)} for k in (500, 1500, 4000)]
    calls = []
    real_analyse = freq.analyse
    monkeypatch.setattr(freq, "analyse", lambda rig, modes: calls.append(rig) or real_analyse(rig, modes))
    vectorised = json.loads(freq.encode_batch(None, {}, each, 3, False))
    assert calls == []

    def refuse(G, modes):
        raise SolverError("params", "cannot")
    monkeypatch.setattr(freq, "eigenvalues", refuse)
    fallback = json.loads(freq.encode_batch(None, {}, each, 3, False))
    assert len(calls) == 3
    for key in ("without_cables_hz", "with_cables_hz"):
        np.testing.assert_allclose(fallback[key], vectorised[key], rtol=1e-12)


@pytest.mark.parametrize("body, loc, kind", [
    ({"rigs": [{}, {}, {"k": -1}]}, ["body", "rigs", 2, "k"], "greater_than_equal"),
    ({"rigs": [{"kk": 1}]}, ["body", "rigs", 0, "kk"], "extra_forbidden"),
    ({"rigs": [{}, {"T0": 6.0}]}, ["body", "rigs", 1, "T0"], "buckling"),
    ({"rigs": [{}, {"EI": 1e9, "L": 1e-3, "k_hub": 1e-6}]}, ["body", "rigs", 1, "k_hub"], "parameter_error"),
    ({"params": {"EI": -1}, "rigs": [{}]}, ["body", "params", "EI"], "greater_than_equal"),
    ({"params": {"T0": 6.0}, "rigs": [{}, {}]}, ["body", "rigs", 0, "T0"], "buckling"),
    ({"scenario": "nope", "rigs": [{}]}, ["body", "scenario"], "parameter_error"),
    ({"rigs": []}, ["body", "rigs"], "too_short"),
    ({"rigs": [{}] * (limits.MAX_SWEEP_POINTS + 1)}, ["body", "rigs"], "too_long"),
    ({"rigs": [{}] * (limits.MAX_SWEEP_CELLS // 11 + 1), "modes": 11}, ["body", "rigs"], "parameter_error"),
    ({"rigs": [{}], "modes": limits.MAX_MODES + 1}, ["body", "modes"], "less_than_equal"),
    ({"rigs": [{}], "buckling": 1}, ["body", "buckling"], "bool_type"),
])
def test_422_names_the_rig(client, body, loc, kind):
    r = batch(client, body)
    assert r.status_code == 422, r.text
    item = r.json()["detail"][0]
    assert item["loc"] == loc and item["type"] == kind and item["reason"], item
    assert item["field"] == next(p for p in reversed(loc) if isinstance(p, str))


def test_buckled_rig_says_what_the_single_request_says(client):
    single = client.post("/api/frequencies", json={"params": {"T0": 6.0}}).json()["detail"][0]["reason"]
    assert batch(client, {"rigs": [{}, {"T0": 6.0}]}).json()["detail"][0]["reason"] == f"rig 1: {single}"


def test_the_largest_batch_is_answered(client):
    n = limits.MAX_SWEEP_CELLS // limits.MAX_SWEEP_POINTS
    r = batch(client, {"rigs": [{"k": 100.0 + i} for i in range(limits.MAX_SWEEP_POINTS)], "modes": n})
    assert r.status_code == 200, r.text[:300]
    a = r.json()
    assert len(a["with_cables_hz"]) == limits.MAX_SWEEP_POINTS and len(a["with_cables_hz"][-1]) == n
    f1 = [row[0] for row in a["with_cables_hz"]]
    assert all(x < y for x, y in zip(f1, f1[1:]))               # stiffer cables, higher fundamental


def test_repeated_batch_answered_from_its_bytes(monkeypatch):
    """The same small batch twice: the same bytes, solved once; another body or an error never cached."""
    calls = []

    async def in_process(fn, *args):
        calls.append(args)
        return fn(*args)
    monkeypatch.setattr(freq, "off_process", in_process)
    with TestClient(create_app(viser_port=None)) as c:
        body = json.dumps({"rigs": [{"k": 1234.5}, {"k": 2345.5}], "modes": 3})
        first = c.post("/api/frequencies/batch", content=body, headers=JSON)
        again = c.post("/api/frequencies/batch", content=body, headers=JSON)
        assert first.status_code == again.status_code == 200 and again.content == first.content
        assert len(calls) == 1
        other = c.post("/api/frequencies/batch", content=body.replace("2345.5", "2345.25"), headers=JSON)
        assert other.json()["params"][1]["k"] == 2345.25 and len(calls) == 2
        # the single path with the same bytes is another answer (the key holds the path)
        assert c.post("/api/frequencies", content=body, headers=JSON).status_code == 422
        bad = json.dumps({"rigs": [{"T0": 6.0}]})
        assert [c.post("/api/frequencies/batch", content=bad, headers=JSON).status_code for _ in range(2)] == [422, 422]
        assert len(calls) == 4


def test_a_rig_with_an_infinite_answer_is_named():
    """Never a null where the schema promises a number: the first rig whose row is not finite is a 422."""
    from cablelink.server.api.errors import RigError

    rows = np.array([[1.0, 2.0], [3.0, np.inf], [np.nan, 1.0]])
    with pytest.raises(RigError) as err:
        freq._require_finite_rows("frequency answer", rows, np.ones((3, 1)))
    assert err.value.index == 1 and err.value.name == "params" and "not finite" in err.value.reason
    freq._require_finite_rows("frequency answer", rows[:1], np.ones((1, 1)))      # finite: no error
