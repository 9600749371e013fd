"""The front ends take the rig's rules from the one table (solver/parameter_table.py): the REST models' fields and
bounds, the CLI's ``--set``, the explorer's sliders (issue 22 item 1)."""
from __future__ import annotations

import pytest

from cablelink.server.cli import main
from cablelink.solver.parameter_table import PARAMETERS, RULES, rule_text
from cablelink.solver.stations import STATION_KINDS

NUMBERS = [r for r in PARAMETERS if r.is_number]


def _rig_properties(schema: dict, model: str) -> dict:
    return schema["components"]["schemas"][model]["properties"]


def _bounds(prop: dict) -> tuple[float, float]:
    number = next(p for p in prop["anyOf"] if p.get("type") == "number")
    return number["minimum"], number["maximum"]


def test_openapi_rig_params_are_the_tables(client):
    """Every rule is a field of RigParams in the OpenAPI schema, its bounds the table's request range, its
    description its unit and rule; nothing else but ``material`` and ``stations``, whose items are the station
    kinds of solver/stations.py with their fields' request ranges."""
    props = _rig_properties(client.get("/openapi.json").json(), "RigParams")
    assert set(props) == {r.name for r in PARAMETERS} | {"material", "stations"}
    items = next(p for p in props["stations"]["anyOf"] if p.get("type") == "array")["items"]["oneOf"]
    assert [item["properties"]["kind"]["enum"] for item in items] == [[kind] for kind in STATION_KINDS]
    for item, kind in zip(items, STATION_KINDS.values()):
        for field in kind.FIELDS:
            prop = item["properties"][field.name]
            number = next(p for p in prop["anyOf"] if p.get("type") == "number") if "anyOf" in prop else prop
            assert (number["minimum"], number["maximum"]) == field.request_range, (kind.kind, field.name)
    for rule in NUMBERS:
        assert _bounds(props[rule.name]) == rule.request_range, rule.name
        assert f"[{rule.unit}]" in props[rule.name]["description"], rule.name
        assert props[rule.name]["description"].endswith(rule_text(rule)), rule.name
    assert {p.get("type") for p in props["cables"]["anyOf"]} == {"boolean", "null"}


def test_query_parameters_are_the_tables(client):
    """GET /api/frequencies takes the same names with the same bounds in its query string."""
    query = {p["name"]: p for p in client.get("/openapi.json").json()["paths"]["/api/frequencies"]["get"]["parameters"]}
    for rule in NUMBERS:
        assert _bounds(query[rule.name]["schema"]) == rule.request_range, rule.name


@pytest.mark.parametrize("rule", NUMBERS, ids=lambda r: r.name)
def test_beyond_the_request_range_is_a_422_naming_the_field(client, rule):
    low, high = rule.request_range
    for value in (high * 1.5 + 1.0, low - abs(low) - 1.0):
        r = client.post("/api/frequencies", json={"params": {rule.name: value}, "modes": 1})
        assert r.status_code == 422, (rule.name, value, r.text)
        assert [d["field"] for d in r.json()["detail"]] == [rule.name]


def test_cli_set_help_lists_every_parameter_with_its_unit(capsys):
    with pytest.raises(SystemExit):
        main(["freq", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    for rule in PARAMETERS:
        assert rule.label in text, rule.label


def test_cli_refuses_by_the_tables_rule(capsys):
    assert main(["freq", "--set", "k_s=0"]) == 2
    assert capsys.readouterr().err.strip() == "cablelink: error: k_s: must be > 0, got 0"
    assert main(["freq", "--set", f"D={-1.0}"]) == 2
    assert capsys.readouterr().err.strip() == "cablelink: error: D: must be >= 0, got -1"


def test_explorer_sliders_have_the_tables_labels_and_ranges():
    """The explorer's linear rig sliders, as a real ClientExplorer builds them: the table's label, range and step,
    starting at Table 1's value (T0 and e at 0)."""
    from test_scene_logic import _explorer       # (tests/server is on the path: prepend import mode)

    server, e = _explorer()
    try:
        for widget, name in (("w_k", "k"), ("w_T0", "T0"), ("w_mp", "mp"), ("w_D", "D"), ("w_Jp", "Jp"), ("w_e", "e")):
            rule, slider = RULES[name], getattr(e, widget)
            assert slider.label == rule.label, name
            assert (slider.min, slider.max, slider.step) == (rule.slider.low, rule.slider.high, rule.slider.step), name
            assert slider.value == rule.default, name
    finally:
        server.stop()
